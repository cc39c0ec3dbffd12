# Hidden costs (issue 36): the swamp probe. 15-node k-nearest + MST graphs in the unit square; an edge
# into the right half (x > 0.5) costs 4x its length for the expert. Tested on graphs 4x larger.
name: swamp15
generator: swamp
params: {num_nodes: 15, k: 3, factor: 4.0, boundary: 0.5, num_demos: 1}
splits: {train: 1000, val: 100, test: 200, test60: 200}
split_params: {test60: {num_nodes: 60}}
seed: 0
root: data/swamp15
