# GrMPN-GAT (paper §4): 2-layer ReLU MLPs with 16 hidden units, GAT heads summed.
defaults:
  - grmpn
  - _self_
variant: gat
hidden: 16
steps: 20
heads: 4
head_reduce: sum
