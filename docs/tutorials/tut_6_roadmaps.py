r"""
2D roadmaps: PRM* or basic PRM, and what Acc can measure
========================================================

The paper's 2D navigation domain (§4.3, Table 4): a point robot in the unit square among random boxes,
rotated boxes and discs. A roadmap samples collision-free configurations and joins nearby pairs whose
straight segment is free; edge costs are Euclidean lengths,

.. math::
    c_{ij} = \lVert q_j - q_i \rVert_2, \qquad q \in [0, 1]^2 .

The paper says "a standard PRM" without a connection rule, and the two usual rules give very different
graphs from the same milestones:

* ``connection="all"`` (PRM*): every free edge to the :math:`k = \lceil e (1 + 1/d) \ln n \rceil` nearest;
* ``connection="forest"`` (LaValle's basic PRM): each new milestone joins its nearest earlier ones only
  across connected components, so the roadmap is a forest with one path per pair.

This tutorial builds both on one scene, measures how often the best move has a near-tied runner-up and
how much Acc a planner that ranks moves by its neighbours' values alone can reach, and plans on each
with the shipped GrMPN-GAT checkpoint trained on that kind of roadmap.
``GRMPN_TUTORIAL_SCALE=tiny`` shrinks the roadmaps.
"""

# %%
# One scene, two roadmaps
# -----------------------
# The same generator state gives the same scene and the same milestones; only the edges differ.
import os

import matplotlib.pyplot as plt
import numpy as np
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.domains.prm2d import prm2d
from torchrl_grmpn.report.experiments.analysis import neighbour_gaps, value_readout_ceiling
from torchrl_grmpn.report.plots.prm2d_plot import plot_prm2d
from torchrl_grmpn.planning import greedy_path

TINY = os.environ.get("GRMPN_TUTORIAL_SCALE", "full") == "tiny"
n = 80 if TINY else 200
samples = {c: prm2d(np.random.default_rng(3), num_nodes=n, connection=c) for c in ("all", "forest")}
graphs = {
    c: tg.graphs.with_expert(tg.graphs.from_edge_list(s.edges, n, cost=s.cost, pos=s.pos, goal=s.goal))
    for c, s in samples.items()
}
for c, s in samples.items():
    print(f"{c:>6}: {len(s.edges) // 2} edges, start {int(s.demo_starts[0])}, goal {s.goal}")
assert np.array_equal(samples["all"].pos, samples["forest"].pos)

# %%
# Near-ties
# ---------
# Acc counts a move as right only when it is the expert's. Where a second neighbour's cost-to-go is
# within 1% of the best, a good planner can pick either; on PRM* roadmaps that is most nodes.

for c, g in graphs.items():
    gaps = neighbour_gaps(g)
    print(f"{c:>6}: mean out-degree {gaps['out_degree']:.1f}, runner-up within 1%: {gaps['within_0.01']:.1%}")

# %%
# What a value readout can reach
# ------------------------------
# The paper's GrMPN scores a move :math:`s \to j` by :math:`V_j` alone. Fed the exact value
# :math:`V = -d`, that picks the neighbour nearest the goal, while the optimal move minimises
# :math:`c_{sj} + d(j)`: on PRM* roadmaps the two often differ. On a forest there is one path, and they
# agree. The shipped PRM* checkpoint therefore scores :math:`V_j + u^\top \hat e_{sj}`
# (``readout="q"``, docs/design.md); the forest checkpoint keeps the value readout.

for c, g in graphs.items():
    print(f"{c:>6}: Acc of the value readout fed the exact cost-to-go: {value_readout_ceiling(g):.1%}")

# %%
# Planning with the shipped checkpoints
# -------------------------------------
# ``grmpn-gat-prm2d`` was trained on PRM* roadmaps, ``grmpn-gat-prm2d-forest`` on basic-PRM ones
# (Table 4 of docs/results.md). Each plans greedily from the demonstration start; Dijkstra gives the
# optimal cost beside it.

names = {"all": "grmpn-gat-prm2d", "forest": "grmpn-gat-prm2d-forest"}
predicted = {}
for c, g in graphs.items():
    net = tg.load_pretrained(names[c])
    start = int(samples[c].demo_starts[0])
    with torch.no_grad():
        logits = net(g.exclude("expert").clone())["logits"]
    metrics = tg.metrics.evaluate(logits, g, threshold=0.1)  # the same forward pass, not a second one
    path, cost, reached = greedy_path(logits, g, start)
    predicted[c] = path
    optimal = float(g["expert", "dist"][0, start])
    print(f"{c:>6}: reached={reached}, cost {cost:.3f} (Dijkstra {optimal:.3f}); "
          f"this roadmap: Acc {metrics['acc']:.1%}, Succ {metrics['succ']:.1%}")

# %%
# The two roadmaps, the optimal path (orange) and the planner's (red, dashed); nodes coloured by the
# expert's value :math:`-d(i)`.

fig, axes = plt.subplots(1, 2, figsize=(10, 5))
for ax, (c, g) in zip(axes, graphs.items()):
    extra = samples[c].extra
    plot_prm2d(g, obstacles=(extra["obstacle_params"], extra["obstacle_kind"], extra["obstacle_mask"]),
               start=int(samples[c].demo_starts[0]), predicted_path=predicted[c], ax=ax,
               title="PRM*" if c == "all" else "basic PRM (forest)")
fig.tight_layout()
