# @package _global_
# GrMPN-GAT past its training size (issue 38), shipped as grmpn-gat-maze16-deep: the deep recipe of
# deep_grmpn_gn_maze16 with the paper's attention in place of max aggregation (GrMPN-GAT has no edge state to drop),
# trained on 16x16 mazes and selected on two 96x96 validation mazes at steps="auto", as the planner is. The row
# deep_gat of `grmpn reproduce deep`.
defaults:
  - /trainer/grmpn_imitation@trainer
  - override /env: maze16_deep
  - override /model: grmpn_gat
  - _self_
model:
  steps: auto
  hidden: 16
  norm: spectral
  gamma: 1.0
  state_update: mlp
  node_inputs: goal
  absorbing_goal: true
loss:
  nodes: all
  horizon_mask: true
  train_steps: [20, 60]
  value_weight: 1.0
trainer:
  optimizer: adam
  lr: 0.001
  lr_schedule: cosine
  clip_norm: 1.0
  batch_size: 32
  eval_steps: null
  epochs: 10
  patience: 10
  threshold: 3.0
  exp_name: deep_gat
  log_dir: runs/deep/deep_gat/logs
  checkpoint_dir: runs/deep/deep_gat
test_sets:
  val32: {env: maze16_deep, split: val32, steps: auto}
