# Parameters of the learner node (python -m pref_learning_ros.nodes.learner_node
#   --ros-args --params-file config/learner.yaml).
/**/learner:
  ros__parameters:
    scenario: mobile-s          # weight space, feature names and defaults come from here
    seed: 0                     # Omega = run_streams(seed, run).bank, as experiment.run_once
    run: 0
    bank_size: 200              # |Omega|
    p: 0.85                     # p-model: probability that an answer is right, in (0.5, 1]
    method: lookahead           # any `pref-learning simulate --method` name; regret = the paper
    form: excess                # excess | literal (regret form)
    max_iterations: 10          # answers to collect
    stop_threshold: 0.0         # stop early at path error tau (docs/nodes.md); 0 = never
    request_block: 50           # weights per planner request while building Omega
    request_timeout: 2.0        # s before an unanswered planner request is sent again
    planner_name: ''            # only replies from this planner ('' = first reply wins)
    frame_id: map
    request_window: 8           # planner requests in flight at once (paced below its queue)
    planner_timeout: 5.0        # s without planner progress before status says waiting: no planner
    answer_timeout: 120.0       # s without an answer before status says waiting (0 = never)
    heartbeat_period: 1.0       # s between status heartbeats
    session: auto               # journal answers and resume them on restart; auto = a name
                                #   derived from scenario, seed, run, method; '' = no journal
    journal_repair: false       # true: a damaged journal resumes its readable answers
    journal_folder: ''          # '' = $PREF_LEARNING_STATE or ~/.local/state/pref_learning_ros
    planner_services: ['']      # ComputePaths services asked for Omega too ('' = none)
