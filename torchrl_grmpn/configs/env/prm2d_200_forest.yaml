# Table 4 on the basic PRM of LaValle (2006, Fig. 5.25), the "standard PRM" the paper names: the same
# scenes and milestones as prm2d_200 (same seed), each milestone joined to its 22 nearest earlier ones only
# across components, so each roadmap is a forest (one path per pair); see docs/design.md.
name: prm2d_200_forest
generator: prm2d
params:
  num_nodes: 200
  min_obstacles: 4
  max_obstacles: 10
  robot_radius: 0.0
  resolution: 0.005
  connection: forest
  planner: batched
splits:
  train: 2000
  val: 200
  test: 1000
split_params: {}
seed: 0
root: data/prm2d_200_forest
