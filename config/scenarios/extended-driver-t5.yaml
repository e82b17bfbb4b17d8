# Extended Driver (spec §7.2): Driver plus six features, d = 10 (extended-12 for d = 12).
# Extra features normalised by their std over uniform random controls (frozen in driver.py).
name: extended-driver-t5
description: Extended Driver (10 features), generalisation test T5, human x0 (0.17, 0.0, pi/2, 0.2)
environment: driver
sense: reward
# Test case T5 of the generalisation experiment (spec §8): only the human car's start
# changes; its schedule uses its own v0; the training normalisation constants are kept.
driver:
  features: extended-10          # driver + dist_road, lat_move, sum_lat_acc, max_ang_acc,
                                 # min_speed, min_dist (extended-12: the d = 12 reading)
  human_x0: [0.17, 0.0, 1.5707963267948966, 0.2]   # x, y, heading (rad), speed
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
