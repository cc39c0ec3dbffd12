# @package _global_
# GrMPN-BF (ours) on hidden costs: the clearance roadmaps seen by 16 range readings (issue 36). Two rounds of
# perception over the readings and their differences along an edge; the cost MLP also sees both ends' scans turned
# into the edge's frame (feature_inputs "scan": reading 0 looks along the edge) and the edge's direction
# (edge_inputs cost_rel). Trained on 2,000 roadmaps of 200 nodes, 20 epochs (2,500 updates; chosen on val800 over
# 500 roadmaps x 40 epochs, 97.7 against 96.1); shipped as grmpn-bf-clearance.
defaults:
  - /trainer/grmpn_imitation@trainer
  - override /env: prm2d_clearance16_200
  - override /model: grmpn_bf
  - _self_
model:
  steps: auto
  hidden: 32
  node_inputs: goal
  edge_inputs: cost_rel
  node_features: 16
  edge_features: 1
  feature_inputs: node+diff+scan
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
  epochs: 20
  patience: 20
  threshold: 5%
  exp_name: hidden_grmpn_bf_clearance16
  log_dir: runs/hidden/hidden_grmpn_bf_clearance16/logs
  checkpoint_dir: runs/hidden/hidden_grmpn_bf_clearance16
test_sets:
  val800: {env: prm2d_clearance16_200, split: val800, steps: auto}
  test800: {env: prm2d_clearance16_200, split: test800, steps: auto}
