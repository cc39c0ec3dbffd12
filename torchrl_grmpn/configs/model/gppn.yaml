# GPPN (Lee et al.) on lattice mazes: LSTM planner, 150 hidden channels, 7x7 kernel, 1 input channel.
defaults:
  - gppn_base
  - _self_
steps: 20
l_h: 150
kernel: 7
l_i: 1
