r"""
Quickstart: mazes, GrMPN-GAT, value maps
========================================

Generate a small maze dataset, train GrMPN-GAT by imitating Dijkstra's expert, evaluate it with the
paper's metrics, and look at its value map after each processing step.

GrMPN encodes the graph, runs :math:`k` shared-weight message-passing steps and decodes a value per
node after every step; the action at node :math:`s` is the softmax over its out-neighbours' values,

.. math::
    \pi(j \mid s) = \frac{\exp V^{(k)}(j)}{\sum_{j' \in \mathcal N(s)} \exp V^{(k)}(j')},

trained with cross-entropy against the expert's next node, averaged over the :math:`k` step outputs.

``GRMPN_TUTORIAL_SCALE=tiny`` shrinks the run (the test suite uses it).
"""

# %%
# A maze dataset
# --------------
# :func:`torchrl_grmpn.data.generate` writes a memmapped dataset (GPPN's depth-first mazes, 7
# demonstration starts per maze, Dijkstra labels) with a ``manifest.json``; :func:`~torchrl_grmpn.data.load`
# reads it back and checks it. Free cells are the nodes; 8-connected moves are the edges.
import os
import tempfile

import matplotlib.pyplot as plt
import torch

import torchrl_grmpn as tg

TINY = os.environ.get("GRMPN_TUTORIAL_SCALE", "full") == "tiny"
SIZE, STEPS = (8, 6) if TINY else (12, 10)  # maze side and processing steps k (paper: k = 10 on 12x12)
SPLITS = {"train": 16, "val": 8, "test": 8} if TINY else {"train": 400, "val": 50, "test": 100}
EPOCHS = 2 if TINY else 12
torch.manual_seed(0)
workdir = tempfile.mkdtemp(prefix="grmpn-tut1-")

path = tg.data.generate("maze", f"{workdir}/maze{SIZE}", splits=SPLITS, size=SIZE, seed=0, progress=False)
ds = tg.data.load(path)
print({name: len(ds.split(name)) for name in SPLITS}, "mazes in", path)
test = ds.split("test")[0 : len(ds.split("test"))]
print("a test batch:", test.batch_size, "graphs,", tuple(test["graph", "nbr"].shape[1:]), "(N, K)")

# %%
# Train GrMPN-GAT
# ---------------
# :class:`~torchrl_grmpn.trainers.ImitationTrainer` is a TorchRL :class:`~torchrl.trainers.Trainer`:
# minibatches of graphs, the :class:`~torchrl_grmpn.objectives.GrMPNImitationLoss` on the
# demonstration nodes, validation after every epoch, the best model (on the validation split) in
# ``best.pt``. ``train_steps=(k, 2k)`` draws each minibatch's number of processing steps from
# :math:`k..2k`, so that the shared step learns to keep improving when run longer (see the last cell).

model = {"_target_": "torchrl_grmpn.modules.GrMPN", "variant": "gat", "hidden": 16, "steps": STEPS,
         "node_inputs": "goal", "edge_inputs": "cost"}
net = tg.trainers.build_model(model)
trainer = tg.trainers.ImitationTrainer(
    tg.objectives.GrMPNImitationLoss(net, nodes="demo", train_steps=(STEPS, 2 * STEPS)), ds.split("train"),
    ds.split("val"),
    epochs=EPOCHS, batch_size=16, optimizer="adam", lr=3e-3, logger="none",
    checkpoint_dir=f"{workdir}/checkpoints", model_spec=model, progress_bar=False, seed=0,
)
trainer.train()
best = tg.trainers.load_model(f"{workdir}/checkpoints/best.pt")

# %%
# Evaluate
# --------
# :func:`torchrl_grmpn.metrics.evaluate` pools over every node of every test maze: Acc (the greedy
# move is optimal), Succ (the greedy walk reaches the goal with an excess cost of at most 3.0) and
# Diff (the mean excess cost), beside an untrained network of the same shape.

untrained = tg.trainers.build_model(model)
with torch.no_grad():
    for name, m in (("untrained", untrained), ("trained", best)):
        r = tg.metrics.evaluate(m, test, threshold=3.0)
        print(f"{name:>9}: Acc {r['acc']:.3f}  Succ {r['succ']:.3f}  Diff {r['diff']:.3f}")

# %%
# Value maps per processing step
# ------------------------------
# ``"values"`` holds the decoded value of every node after every step (``[B, k, N]``).
# :func:`torchrl_grmpn.report.plots.figures.value_maps` draws them, as ``grmpn plot values`` and ``make demo``
# do: nodes sit at their ``(row, col)`` cell, obstacle cells stay blank, one colour bar; the last panel
# adds the greedy path of the planner beside Dijkstra's from the farthest reachable cell. The value
# spreads out from the goal one neighbourhood per step, as value iteration would.

from torchrl_grmpn.report.plots.figures import value_maps

fig = value_maps(best, test[:1], None, title="GrMPN-GAT on a test maze")

# %%
# The same network runs any number of steps: ``net(g, steps=...)``. Trained over a range of
# :math:`k`, it gets better with more of them: value information from the goal reaches nodes
# farther than :math:`k` hops away (docs/design.md measures this on the paper's mazes).

with torch.no_grad():
    for k in (STEPS, 2 * STEPS):
        r = tg.metrics.evaluate(best, test, threshold=3.0, steps=k)
        print(f"k = {k:2d}: Acc {r['acc']:.3f}  Succ {r['succ']:.3f}")
plt.show()
