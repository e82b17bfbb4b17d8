# Wire the learner's latched preference_mask into Nav2 as a keepout / preferred-lanes filter.
# See docs/map.md ("Wire the mask into Nav2"). The mask holds 0 in the cheapest zone, more in
# dearer ones (scaled for the planner named in the scenario's preference_mask: block) and -1
# where the robot may not be; Nav2's KeepoutFilter keeps the larger of it and the costmap's cost.
#
# Every name here is relative and every node key matches in any namespace (/**/), so one file
# serves a robot started under a namespace; use_sim_time is left to the launch (-p or a launch
# argument), as for the rest of your Nav2 stack:
#
#   ros2 run nav2_map_server costmap_filter_info_server --ros-args -r __ns:=/robot1 \
#       -p use_sim_time:=true --params-file config/nav2_preference_filter.yaml
#   ros2 run nav2_lifecycle_manager lifecycle_manager --ros-args -r __ns:=/robot1 \
#       -r __node:=lifecycle_manager_filters -p use_sim_time:=true \
#       --params-file config/nav2_preference_filter.yaml
#
# (drop the -r __ns:=... without a namespace; start the learner in the same namespace so its
# preference_mask is /robot1/preference_mask), and merge the global_costmap block below into
# your Nav2 parameter file. Nav2's costmap filters resolve a relative filter_info_topic in the
# robot's (parent) namespace.
/**/costmap_filter_info_server:
  ros__parameters:
    type: 0                             # keepout zones / preferred lanes
    filter_info_topic: preference_filter_info
    mask_topic: preference_mask         # published by the learner node, transient local
    base: 0.0                           # filter value = base + multiplier * mask value;
    multiplier: 1.0                     # the keepout filter wants exactly 0 and 1

/**/lifecycle_manager_filters:
  ros__parameters:
    autostart: true
    node_names: [costmap_filter_info_server]

global_costmap:
  global_costmap:
    ros__parameters:
      filters: [preference_filter]
      preference_filter:
        plugin: nav2_costmap_2d::KeepoutFilter
        enabled: true
        filter_info_topic: preference_filter_info
