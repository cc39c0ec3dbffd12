# @package _global_
# GrMPN-BF (ours) on the Table 1 16x16 maze data, every node supervised: the maze planner of the
# scale evaluation (torchrl_grmpn.report.experiments.scale), shipped as grmpn-bf-maze16.
defaults:
  - /trainer/grmpn_imitation@trainer
  - override /env: maze16_1000
  - override /model: grmpn_bf
  - _self_
loss:
  nodes: all
  deep_supervision: false
  target_temperature: 0.05
  temperature_unit: edge
trainer:
  optimizer: adam
  lr: 0.003
  lr_schedule: cosine
  batch_size: 32
  epochs: 4
  patience: 4
  threshold: 3.0
  exp_name: scale_grmpn_bf_maze16
  log_dir: runs/scale/scale_grmpn_bf_maze16/logs
  checkpoint_dir: runs/scale/scale_grmpn_bf_maze16
test_sets:
  test_demo: {env: maze16_1000, split: test, steps: auto, nodes: demo, starts: demo}
