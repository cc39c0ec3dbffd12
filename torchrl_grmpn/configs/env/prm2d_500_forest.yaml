# Table 4's 500-configuration test set on the basic PRM (forest roadmaps), the same scenes and milestones
# as prm2d_500 (same seed); see prm2d_200_forest.
name: prm2d_500_forest
generator: prm2d
params:
  num_nodes: 500
  min_obstacles: 4
  max_obstacles: 10
  robot_radius: 0.0
  resolution: 0.005
  connection: forest
  planner: batched
splits:
  test: 1000
split_params: {}
seed: 1
root: data/prm2d_500_forest
