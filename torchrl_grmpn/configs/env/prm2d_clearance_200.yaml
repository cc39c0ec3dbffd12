# Hidden costs (issue 36): 2D PRM* roadmaps whose expert keeps clear of obstacles: cost = length x
# (1 + weight exp(-clearance / scale)) integrated along the edge. The planner sees pos, edge_cost = length
# and x = 8 range readings capped at 0.25. Trained on 200-node roadmaps; tested at 4x the nodes.
name: prm2d_clearance_200
generator: prm2d_clearance
params: {num_nodes: 200, weight: 4.0, scale: 0.05, cost_resolution: 0.005, num_rays: 8, max_range: 0.25,
         min_obstacles: 4, max_obstacles: 10, robot_radius: 0.0, resolution: 0.005, planner: batched}
splits: {train: 500, val: 50, test: 100, test800: 50}
split_params: {test800: {num_nodes: 800}}
seed: 0
root: data/prm2d_clearance_200
