name: sparse100
generator: irregular
params: {kind: sparse, num_nodes: 100, num_demos: 1}
splits: {train: 7714, val: 857, test: 1429}
split_params: {test: {num_nodes: 100}}
seed: 0
root: data/sparse100
