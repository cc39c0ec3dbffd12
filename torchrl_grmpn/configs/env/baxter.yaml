# Baxter right arm, paper §4.3 / Table 5: 280 training roadmaps of 300 nodes, 80 test roadmaps of ~1200
name: baxter
generator: baxter
params:
  num_nodes: 300
  num_starts: 20
  resolution: 0.01
  n_tables: 2
  expert: torch
  device: cpu
splits: {train: 280, val: 20, test: 80}
split_params: {test: {num_nodes: 1200}}
seed: 0
root: data/baxter
