# Hidden costs (issue 36) on the Baxter arm: the roadmaps of `baxter` (300 nodes among two tables) whose expert keeps
# the arm clear of the tables, cost = joint-space length x the mean of (1 + 4 exp(-clearance / 0.15 m)) over 8
# configurations along the edge. The planner sees pos (7 joint angles), edge_cost = the length and x = 4 proximity
# sensors (elbow, forearm, wrist, gripper base: distance to the nearest obstacle, capped at 0.5 m), never the
# arm's clearance. Trained on 300-node roadmaps; tested at 4x the nodes (1,200, the size of Table 5's tests).
name: baxter_clearance_300
generator: baxter_clearance
params: {num_nodes: 300, num_starts: 20, resolution: 0.01, n_tables: 2, weight: 4.0, scale: 0.15, cost_points: 8,
         max_range: 0.5}
splits: {train: 160, val: 16, test: 32, test1200: 16}
split_params: {test1200: {num_nodes: 1200}}
seed: 0
root: data/baxter_clearance_300
