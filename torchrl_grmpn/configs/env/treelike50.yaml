name: treelike50
generator: irregular
params: {kind: tree, num_nodes: 50, num_demos: 1}
splits: {train: 7714, val: 857, test: 1429}
split_params: {test: {num_nodes: 150}}
seed: 0
root: data/treelike50
