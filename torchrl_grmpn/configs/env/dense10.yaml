name: dense10
generator: irregular
params: {kind: dense, num_nodes: 10, num_demos: 1}
splits: {train: 7714, val: 857, test: 1429, test150: 1429}
split_params: {test: {num_nodes: 100}, test150: {num_nodes: 150}}
seed: 0
root: data/dense10
