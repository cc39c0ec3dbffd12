name: gridworld8
generator: gridworld
params: {size: 8, cost: vin, num_demos: 7}
splits: {train: 5000, val: 500, test: 1000}
split_params: {}
seed: 0
root: data/gridworld8
