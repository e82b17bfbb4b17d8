# Parameters of the user-proxy node (python -m pref_learning_ros.nodes.user_proxy_node
#   --ros-args --params-file config/user_proxy.yaml).
/**/user_proxy:
  ros__parameters:
    mode: simulated             # simulated | operator (operator reads A/B from the keyboard)
    scenario: mobile-s
    seed: 0                     # simulated: true weights and answers from run_streams(seed, run)
    run: 0
    # true_weights: [...]       # simulated: hidden weights (one per feature) instead of the seed
    user_model: logistic        # logistic | pstep | deterministic
    temperature: 1.0            # logistic: P(A) = sigmoid((u_a - u_b) / T)
    p: 0.85                     # pstep: probability of choosing the better path
    answer_delay: 0.0           # simulated: seconds before each answer is published
    indifference: 0.0           # simulated: delta, say "same" when |u_a - u_b| < delta and the
                                #   learner takes it (0 = never; the study: 5 mobile-s, 0.1 driver)
    map_topic: ''               # operator: grid to draw on; '' = every */map grid on the graph
