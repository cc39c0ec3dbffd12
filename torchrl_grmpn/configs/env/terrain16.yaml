# Hidden costs (issue 36): hiking over procedural terrain. The planner sees pos (metres), x = elevation
# and edge_cost = horizontal length; the expert plans on Tobler's hiking time (("expert","cost"), seconds).
# Trained on 16x16 maps; tested at the training size, at 4x and 16x the nodes, and on 128x128 / 256x256.
name: terrain16
generator: terrain
params: {size: 16, cell_size: 10.0, relief: [20.0, 80.0], wavelength: 16.0, octaves: 4, persistence: 0.5, num_demos: 7}
splits: {train: 2000, val: 200, test: 200, test32: 200, test64: 100, test128: 20, test256: 5}
split_params: {test32: {size: 32}, test64: {size: 64}, test128: {size: 128}, test256: {size: 256}}
seed: 0
root: data/terrain16
