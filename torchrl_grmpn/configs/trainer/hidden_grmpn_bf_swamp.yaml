# @package _global_
# GrMPN-BF (ours) on the swamp probe (issue 36): an edge into the right half of the square costs 4x its length
# for the expert; the planner sees positions and lengths. Trained on 15-node graphs; tested on 60-node ones.
defaults:
  - /trainer/grmpn_imitation@trainer
  - override /env: swamp15
  - override /model: grmpn_bf
  - _self_
model:
  steps: auto
  hidden: 16
  node_inputs: position
  edge_inputs: cost
loss:
  nodes: all
  deep_supervision: false
  target_temperature: 0.05
  temperature_unit: edge
trainer:
  optimizer: adam
  lr: 0.003
  lr_schedule: cosine
  batch_size: 16
  epochs: 30
  patience: 30
  threshold: 5%
  exp_name: hidden_grmpn_bf_swamp
  log_dir: runs/hidden/hidden_grmpn_bf_swamp/logs
  checkpoint_dir: runs/hidden/hidden_grmpn_bf_swamp
test_sets:
  test60: {env: swamp15, split: test60, steps: auto}
