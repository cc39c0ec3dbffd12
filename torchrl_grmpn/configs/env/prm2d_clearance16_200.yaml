# Hidden costs (issue 36): the clearance roadmaps of prm2d_clearance_200 seen by a finer range sensor: 16 rays
# (22.5 degrees apart) instead of 8, still capped at 0.25 = 5 sigma and never the clearance itself. With 8 rays the
# smallest reading alone over-reads the clearance enough to cap Succ at 4x the nodes near 93.6 (docs/probes.md),
# under the issue's 95. 2,000 training roadmaps (500 gave val800 Succ 96.1, 2,000 give 97.7). val800 (800-node
# roadmaps) is for choosing a recipe; test800 is the 4x test.
name: prm2d_clearance16_200
generator: prm2d_clearance
params: {num_nodes: 200, weight: 4.0, scale: 0.05, cost_resolution: 0.005, num_rays: 16, max_range: 0.25,
         min_obstacles: 4, max_obstacles: 10, robot_radius: 0.0, resolution: 0.005, planner: batched}
splits: {train: 2000, val: 50, val800: 20, test: 100, test800: 50}
split_params: {val800: {num_nodes: 800}, test800: {num_nodes: 800}}
seed: 0
root: data/prm2d_clearance16_200
