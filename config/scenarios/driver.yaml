# Driver (spec §7.1): the robot car on a three-lane road beside a human-driven car.
# Reward task with 4 features (lane, speed, heading, collision), EAL normalisation.
name: driver
description: Driver, 4 features, robot x0 (0, -0.3, pi/2, 0.4), human x0 (0.17, 0, pi/2, 0.41)
environment: driver
sense: reward
driver:
  features: driver               # lane, speed, heading, collision
  human_x0: [0.17, 0.0, 1.5707963267948966, 0.41]   # x, y, heading (rad), speed
  robot_x0: [0.0, -0.3, 1.5707963267948966, 0.4]
planner:                         # optimal trajectories: screening + L-BFGS-B polish
  starts: 64                     # random starts screened together by projected Adam
  pool_starts: 8                 # best pool trajectories added as starts
  screen_iters: 100
  polish: 3                      # best screened candidates run through L-BFGS-B
  seed: 0
pool:                            # random trajectories: the look-up table (spec §7.1.5)
  size: 1000000
  seed: 0
weights:
  distribution: sphere           # w_u and Omega uniform on the unit sphere (spec §4)
learning:
  bank_size: 200                 # |Omega| per run
  global_bank: 1000              # weights with cached optimal paths; each run draws bank_size
  bank_seed: 0
  p: 0.85
  entropy_pairs: 500000         # random trajectory pairs scored by Entropy (spec §5.2)
