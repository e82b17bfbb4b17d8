# Parameters of the planner node (python -m pref_learning_ros.nodes.planner_node
#   --ros-args --params-file config/planner.yaml). `/**/` keeps the key matching under a namespace.
/**/planner:
  ros__parameters:
    scenario: mobile-s          # bundled scenario name or path to a scenario file
    start_goal_pair: 0          # index into the scenario's start_goal_pairs
    frame_id: map               # frame of plan, plan/features' path and ~/map
    max_request_rows: 1000      # larger planner/request messages get an error reply
