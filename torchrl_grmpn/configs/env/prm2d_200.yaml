# 2D navigation on PRM* roadmaps, paper §4.3 / Table 4: 2000 training roadmaps of 200 configurations,
# a different random workspace per roadmap, one random start/goal demonstration per roadmap.
name: prm2d_200
generator: prm2d
params:
  num_nodes: 200
  min_obstacles: 4
  max_obstacles: 10
  robot_radius: 0.0
  resolution: 0.005
  planner: batched
splits:
  train: 2000
  val: 200
  test: 1000
split_params: {}
seed: 0
root: data/prm2d_200
