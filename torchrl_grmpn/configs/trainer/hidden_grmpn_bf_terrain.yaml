# @package _global_
# GrMPN-BF (ours) on hidden costs: hiking time over terrain (issue 36). The planner sees elevations and
# horizontal lengths; it learns Tobler's time from the slope ("rate": elevation change per metre of the
# given length) and plans with it. Trained on 16x16 maps; shipped as grmpn-bf-terrain.
defaults:
  - /trainer/grmpn_imitation@trainer
  - override /env: terrain16
  - override /model: grmpn_bf
  - _self_
model:
  steps: auto
  hidden: 16
  node_inputs: goal
  edge_inputs: cost
  node_features: 1
  feature_inputs: rate
  cost_range: 4.0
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
  epochs: 10
  patience: 10
  threshold: 5%
  exp_name: hidden_grmpn_bf_terrain
  log_dir: runs/hidden/hidden_grmpn_bf_terrain/logs
  checkpoint_dir: runs/hidden/hidden_grmpn_bf_terrain
test_sets:
  test: {env: terrain16, split: test, steps: auto}
  test32: {env: terrain16, split: test32, steps: auto}
  test64: {env: terrain16, split: test64, steps: auto}
  test128: {env: terrain16, split: test128, steps: auto}
  test256: {env: terrain16, split: test256, steps: auto}
  steep_val: {env: terrain16, split: steep_val, steps: auto}
  steep64: {env: terrain16, split: steep64, steps: auto}
