# GrMPN-BF (ours): value iteration over learned edge costs, run to its fixed point (steps "auto").
defaults:
  - grmpn_bf_base
  - _self_
hidden: 16
steps: auto
node_inputs: goal
edge_inputs: cost_rel
cost_range: 2.0
temperature: 0.5
cost_init: given
