# Planning past the training size (issue 38): 16x16 mazes to train on, validation on two 96x96 mazes (6x the side,
# about 330 hops from the goal at the farthest), so that a recipe for the learned updates is selected on how far
# its values carry, never on the scale test sets (torchrl_grmpn.report.experiments.scale: other seeds, 32x32 to
# 128x128). Validation on 32x32 mazes could not tell the runs apart: three reached Acc 100.0 there, and on
# 128x128 mazes one of them planned at Succ 99.0 and another at 20.0 (docs/probes.md).
name: maze16_deep
generator: maze
params: {size: 16, cost: gppn, num_demos: 7}
splits: {train: 1000, val: 2, val32: 48, test: 200}
split_params: {val: {size: 96}, val32: {size: 32}}
seed: 16
root: data/maze16_deep
