# Table 4 on OMPL PRM's default connection rule (each milestone to its 10 nearest): the same scenes and
# milestones as prm2d_200 (same seed), about half of PRM*'s edges; see docs/design.md.
name: prm2d_200_k10
generator: prm2d
params:
  num_nodes: 200
  min_obstacles: 4
  max_obstacles: 10
  robot_radius: 0.0
  resolution: 0.005
  k: 10
  planner: batched
splits:
  train: 2000
  val: 200
  test: 1000
split_params: {}
seed: 0
root: data/prm2d_200_k10
