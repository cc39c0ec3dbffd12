# VIN (Tamar et al.) on lattice mazes: k = 40 recurrences, 150 reward channels, 10 Q channels, 3x3 kernel.
defaults:
  - vin_base
  - _self_
steps: 40
l_h: 150
l_q: 10
kernel: 3
