# Table 4, 500-configuration test set: 1000 roadmaps of 500 nodes (models trained on prm2d_200 or on
# the irregular Tree-like graphs; paper k = 40, or tg.domains.prm2d.suggest_steps at test time).
name: prm2d_500
generator: prm2d
params:
  num_nodes: 500
  min_obstacles: 4
  max_obstacles: 10
  robot_radius: 0.0
  resolution: 0.005
  planner: batched
splits:
  test: 1000
split_params: {}
seed: 1
root: data/prm2d_500
