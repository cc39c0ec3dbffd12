# the same problems with OMPL's PRM* (FCL validity checker) as the roadmap expert, as in the paper
name: baxter_ompl
generator: baxter
params:
  num_nodes: 300
  num_starts: 20
  resolution: 0.01
  n_tables: 2
  expert: ompl
splits: {train: 280, val: 20, test: 80}
split_params: {test: {num_nodes: 1200}}
seed: 0
root: data/baxter_ompl
