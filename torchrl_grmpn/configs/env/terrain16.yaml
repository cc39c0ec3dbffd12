# Hidden costs (issue 36): hiking over procedural terrain. The planner sees pos (metres), x = elevation
# and edge_cost = horizontal length; the expert plans on Tobler's hiking time (("expert","cost"), seconds).
# Trained on 16x16 maps with reliefs of 10-150 m (slopes up to ~1.5); tested at the training size, at 4x and
# 16x the nodes, on 128x128 / 256x256, and on a steeper family no training map holds (steep64: slopes up
# to ~2.5; steep_val is its validation split, for choosing a recipe without looking at steep64).
name: terrain16
generator: terrain
params: {size: 16, cell_size: 10.0, relief: [10.0, 150.0], wavelength: 16.0, octaves: 4, persistence: 0.5, num_demos: 7}
splits: {train: 2000, val: 200, test: 200, test32: 200, test64: 100, test128: 20, test256: 5, steep_val: 50, steep64: 50}
split_params: {test32: {size: 32}, test64: {size: 64}, test128: {size: 128}, test256: {size: 256},
               steep_val: {size: 64, relief: [150.0, 250.0], wavelength: 12.0},
               steep64: {size: 64, relief: [150.0, 250.0], wavelength: 12.0}}
seed: 0
root: data/terrain16
