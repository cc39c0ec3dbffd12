# GrMPN-GN (paper Algorithm 1): 2-layer ReLU MLPs with 16 hidden units, sum aggregation.
defaults:
  - grmpn
  - _self_
variant: gn
hidden: 16
steps: 20
