# A Nav2 user's depot (environment: map): their map plus the speed and keepout filter masks
# they already serve, read as Nav2 reads them (scripts/make_depot_map.py draws all three the way
# Nav2's costmap-filter tutorials do). The format is documented in docs/map.md.
name: depot
environment: map
description: >
  A 16 x 10 m depot at 0.05 m: zones named by speed limit from a speed filter mask (scale mode,
  base 100, multiplier -1), a keepout mask whose black area becomes an obstacle and whose grey
  lane is a zone.
map: ../maps/depot.yaml
zones:
  - mask: ../maps/depot_speed_mask.yaml
    filter: {type: speed_percent, base: 100.0, multiplier: -1.0}   # costmap_filter_info_server's
    filter_values:                                                 # speed limit in % -> zone
      50: {name: slow, label: 'Slow (50 %)'}                        # dock and office door
      80: {name: aisles, label: 'Rack aisles (80 %)'}
      75: {name: crossing, label: 'Crossing (75 %)'}
  - mask: ../maps/depot_keepout_mask.yaml
    filter: {type: keepout}
    obstacles: 100                                                 # lethal keepout: obstacle
    ranges:
      - {name: office_lane, mask: [1, 99], label: 'Lane past the office'}
planning:
  planning_resolution: 0.25
  robot_radius: 0.25
  headings: 8
  speed: 0.5
  rotation_time: 4.0
  path_spacing: 0.05
start_goal_pairs:
  - {start: [1.0, 1.0, 0.0], goal: [14.5, 5.0]}
  - {start: [3.0, 8.5, 0.0], goal: [13.0, 1.0]}
preference_mask: {planner: navfn}    # the global planner the mask is scaled for (docs/map.md)
weights: {distribution: cone, eta: 0.1}
learning: {bank_size: 200, p: 0.85}
