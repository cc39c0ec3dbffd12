name: maze16_1000
generator: maze
params: {size: 16, cost: gppn, num_demos: 7}
splits: {train: 1000, val: 200, test: 1000}
split_params: {}
seed: 0
root: data/maze16_1000
