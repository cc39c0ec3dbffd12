name: gridworld16
generator: gridworld
params: {size: 16, cost: vin, num_demos: 7}
splits: {train: 5000, val: 500, test: 1000}
split_params: {}
seed: 0
root: data/gridworld16
