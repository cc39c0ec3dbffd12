# GVIN (Niu et al.): 8 learned direction channels from a 2-layer kernel MLP of 32 units, gamma 0.99.
defaults:
  - gvin_base
  - _self_
steps: 20
channels: 8
hidden: 32
pos_dim: 2
gamma: 0.99
learn_gamma: false
activation: relu
kernel_norm: softmax
readout: value
