# @package _global_
# GrMPN-BF (ours) on hidden costs: 2D roadmaps whose expert keeps clear of obstacles (issue 36). Nodes observe 8
# range readings, never the clearance; edges their length. Two rounds of perception over the readings and their
# differences along an edge; the cost MLP also sees the edge's direction (edge_inputs cost_rel), so it can tell
# which of the (world-frame) rays look along the edge. Trained on 200-node roadmaps. The shipped grmpn-bf-clearance
# learns from 16 rays (hidden_grmpn_bf_clearance16): with 8, Succ at 4x stays under 93 (docs/probes.md).
defaults:
  - /trainer/grmpn_imitation@trainer
  - override /env: prm2d_clearance_200
  - override /model: grmpn_bf
  - _self_
model:
  steps: auto
  hidden: 32
  node_inputs: goal
  edge_inputs: cost_rel
  node_features: 8
  edge_features: 1
  feature_inputs: node+diff
  perception_layers: 2
  cost_range: 3.0
loss:
  nodes: all
  deep_supervision: false
  target: optimal
trainer:
  optimizer: adam
  lr: 0.003
  lr_schedule: cosine
  batch_size: 16
  epochs: 40
  patience: 40
  threshold: 5%
  exp_name: hidden_grmpn_bf_clearance
  log_dir: runs/hidden/hidden_grmpn_bf_clearance/logs
  checkpoint_dir: runs/hidden/hidden_grmpn_bf_clearance
test_sets:
  test800: {env: prm2d_clearance_200, split: test800, steps: auto}
