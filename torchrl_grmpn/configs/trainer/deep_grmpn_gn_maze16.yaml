# @package _global_
# GrMPN-GN past its training size (issue 38), shipped as grmpn-gn-maze16-deep: trained on 16x16 mazes, selected on
# two 96x96 validation mazes at steps="auto", as the planner is. What the measurements of docs/design.md ("Why the
# learned values fade") point to: max aggregation (the max over actions of value iteration); MLPs without
# LayerNorm (piecewise linear, so a message can grow with the cost-to-go it carries) whose linear layers have
# spectral norm 1, with no edge state and gamma 1, so that a step cannot amplify a change of the node states
# (without it the latent grows by 12% a step and overflows float32 on 128x128 mazes); the step's output as the new
# state (no residual drift); an absorbing goal (the terminal state: it backs up nothing); the goal flag as the only
# node input (no offset that grows with the maze); k drawn beyond the training mazes' hop eccentricity, every step
# supervised from the hop it can know its move; and the values taught the cost-to-go in mean-edge units
# (value_weight: without it the value steps shrink with the distance, and 128x128 mazes plan at 20% Succ). The
# rows of `grmpn reproduce deep` undo one choice each.
defaults:
  - /trainer/grmpn_imitation@trainer
  - override /env: maze16_deep
  - override /model: grmpn_gn
  - _self_
model:
  steps: auto
  hidden: 16
  aggregate: max
  norm: spectral
  gamma: 1.0
  edge_state: false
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
  exp_name: deep_gn
  log_dir: runs/deep/deep_gn/logs
  checkpoint_dir: runs/deep/deep_gn
test_sets:
  val32: {env: maze16_deep, split: val32, steps: auto}
