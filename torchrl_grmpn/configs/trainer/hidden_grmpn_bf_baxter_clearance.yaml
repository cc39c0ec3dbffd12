# @package _global_
# GrMPN-BF (ours) on hidden costs: the Baxter arm kept clear of the tables (issue 36). Nodes observe 4 proximity
# sensors on the arm, never its clearance; edges their joint-space length. Two rounds of perception over the
# readings and their differences along an edge. Trained on 300-node roadmaps, tested on 1,200-node ones.
defaults:
  - /trainer/grmpn_imitation@trainer
  - override /env: baxter_clearance_300
  - override /model: grmpn_bf
  - _self_
model:
  steps: auto
  hidden: 32
  pos_dim: 7
  node_inputs: goal
  edge_inputs: cost
  node_features: 4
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
  batch_size: 8
  epochs: 30
  patience: 30
  threshold: 5%
  exp_name: hidden_grmpn_bf_baxter_clearance
  log_dir: runs/hidden/hidden_grmpn_bf_baxter_clearance/logs
  checkpoint_dir: runs/hidden/hidden_grmpn_bf_baxter_clearance
test_sets:
  test1200: {env: baxter_clearance_300, split: test1200, steps: auto}
