name: maze20_5000
generator: maze
params: {size: 20, cost: gppn, num_demos: 7}
splits: {train: 5000, val: 200, test: 1000}
split_params: {}
seed: 0
root: data/maze20_5000
