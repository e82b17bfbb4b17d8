# Mobile-S: the warehouse substitute for the paper's Mobile experiment (spec §7.3.4).
# A 16 x 13 grid of 30 m cells: four vertical aisles, four horizontal aisles, nine racks.
# Cost task with 19 features: metres driven inside each of 18 areas, then time in seconds.
name: mobile-s
description: 16x13 warehouse lattice, 18 areas, 4 headings, 3 start-goal pairs (Mobile-S)
environment: lattice
sense: cost
grid:
  width: 16
  height: 13
  cell_size: 30.0          # metres per cell
  origin: [0.0, 0.0]       # map-frame position of the bottom-left corner of cell (0, 0)
  obstacles:               # rectangles [x0, x1, y0, y1] in cells, half-open
    - [1, 5, 1, 4]
    - [6, 10, 1, 4]
    - [11, 15, 1, 4]
    - [1, 5, 5, 8]
    - [6, 10, 5, 8]
    - [11, 15, 5, 8]
    - [1, 5, 9, 12]
    - [6, 10, 9, 12]
    - [11, 15, 9, 12]
areas:                     # name: {cells: [x0, x1, y0, y1] (half-open, non-overlapping), label}
  aisle_y0_a: {cells: [1, 5, 0, 1], label: bottom aisle (left)}
  aisle_y0_b: {cells: [6, 10, 0, 1], label: bottom aisle (middle)}
  aisle_y0_c: {cells: [11, 15, 0, 1], label: bottom aisle (right)}
  aisle_y4_a: {cells: [1, 5, 4, 5], label: lower cross aisle (left)}
  aisle_y4_b: {cells: [6, 10, 4, 5], label: lower cross aisle (middle)}
  aisle_y4_c: {cells: [11, 15, 4, 5], label: lower cross aisle (right)}
  aisle_y8_a: {cells: [1, 5, 8, 9], label: upper cross aisle (left)}
  aisle_y8_b: {cells: [6, 10, 8, 9], label: upper cross aisle (middle)}
  aisle_y8_c: {cells: [11, 15, 8, 9], label: upper cross aisle (right)}
  aisle_y12_a: {cells: [1, 5, 12, 13], label: top aisle (left)}
  aisle_y12_b: {cells: [6, 10, 12, 13], label: top aisle (middle)}
  aisle_y12_c: {cells: [11, 15, 12, 13], label: top aisle (right)}
  aisle_x0_mid: {cells: [0, 1, 5, 8], label: left side aisle}
  aisle_x5_low: {cells: [5, 6, 1, 4], label: left passage (low)}
  aisle_x5_mid: {cells: [5, 6, 5, 8], label: left passage (middle)}
  aisle_x10_mid: {cells: [10, 11, 5, 8], label: right passage (middle)}
  aisle_x10_high: {cells: [10, 11, 9, 12], label: right passage (high)}
  aisle_x15_mid: {cells: [15, 16, 5, 8], label: right side aisle}
lattice:
  headings: 4
  speed: 1.0               # m/s on forward moves
  rotation_time: 20.0      # s per 90-degree turn in place
start_goal_pairs:          # start [x, y, heading]; goal [x, y], any heading
  - {start: [0, 0, E], goal: [15, 12]}
  - {start: [0, 12, E], goal: [15, 0]}
  - {start: [0, 8, E], goal: [15, 0]}
weights:
  distribution: cone       # sphere | box | cone
  eta: 0.1                 # cone margin: every forward edge costs >= eta * w_time * cell / speed
learning:
  bank_size: 200           # |Omega| per start-goal pair
  p: 0.85                  # the learner's probability that an answer is right
