# @package _global_
# GrMPN-BF (ours) on hidden costs: terrain types seen through noisy colours (issue 36). A cell's cost is its
# type's, which the planner must read from its own colour and its neighbours' (4 rounds of perception over the
# colours and their differences along an edge, each edge carrying its own message: perception message, so a cell
# tells a neighbour across a patch boundary from one inside its patch; %Opt on val30 85.2 / 83.1 at seeds 0 / 1
# against 83.6 / 80.9 with the plain mean, docs/probes.md 2026-12-21). Trained on 12x12 maps only; shipped as grmpn-bf-terrain-types.
# Targets are Boltzmann over the expert's excess costs at 5% of the mean edge cost (the BELLMAN_LOSS targets): they
# say how much worse a move is, not only whether it is optimal. The value loss (value_scale free: every node's
# learned cost-to-go matched to the expert's up to a factor per map, weight 100) calibrates the types' cost ratios
# (1 : 1.97 : 3.86 : 6.73 : 9.6 for the true 1 : 2 : 4 : 7 : 10, against 1 : 1.67 : 3.08 : 5.24 : 7.58 without it).
defaults:
  - /trainer/grmpn_imitation@trainer
  - override /env: terrain_types12
  - override /model: grmpn_bf
  - _self_
model:
  steps: auto
  hidden: 32
  node_inputs: goal
  edge_inputs: cost
  node_features: 3
  feature_inputs: node+diff
  perception_layers: 4
  perception: message
  cost_range: 3.0
loss:
  nodes: all
  deep_supervision: false
  target_temperature: 0.05
  temperature_unit: edge
  value_weight: 100.0
  value_scale: free
trainer:
  optimizer: adam
  lr: 0.003
  lr_schedule: cosine
  batch_size: 16
  epochs: 10
  patience: 10
  threshold: 5%
  exp_name: hidden_grmpn_bf_terrain_types
  log_dir: runs/hidden/hidden_grmpn_bf_terrain_types/logs
  checkpoint_dir: runs/hidden/hidden_grmpn_bf_terrain_types
test_sets:
  val30: {env: terrain_types12, split: val30, steps: auto}
  test18: {env: terrain_types12, split: test18, steps: auto}
  test24: {env: terrain_types12, split: test24, steps: auto}
  test30: {env: terrain_types12, split: test30, steps: auto}
  test96: {env: terrain_types12, split: test96, steps: auto}
