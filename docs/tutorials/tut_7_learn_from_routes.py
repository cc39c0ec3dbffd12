r"""
Learn a cost from recorded routes
=================================

A hiker's GPS tracks say where people walked, never what it cost them. This tutorial trains GrMPN-BF from
such routes alone: no cost is written down anywhere, only the demonstrated next cell ``("demo", "next")`` at the
cells the routes pass (:func:`torchrl_grmpn.graphs.from_paths`). The planner sees the map as a map shows it,
elevations and horizontal lengths, and must find out that climbing is slow.

GrMPN-BF (:mod:`torchrl_grmpn.modules.bellman`) learns a cost for every edge from what it observes, here the
slope (``feature_inputs="rate"``: elevation change per metre of horizontal length), and plans by value
iteration on those costs:

.. math::
    \hat c_{ij} = \frac{d_{ij}}{\bar d}\, e^{\rho \tanh f_c(\Delta z_{ij} / d_{ij})}, \qquad
    V_i = \max_{j} \big(V_j - \hat c_{ij}\big), \qquad
    \mathcal L = -\sum_{s:\ \mathrm{next}(s) \ge 0} \log \pi\big(\mathrm{next}(s) \mid s\big).

The routes here are simulated, the fastest routes under Tobler's hiking function on procedural terrain, so that
at the end we can also score the planner in the hidden time it never saw. Routes recorded by people would be used
the same way. ``GRMPN_TUTORIAL_SCALE=tiny`` shrinks the run.
"""

# %%
# Maps and recorded routes
# ------------------------
# Each map gets a goal (a hut) and a few routes to it from random cells: the fastest hikes, as if recorded.
# The planner will see neither the hiking time nor the expert's labels, only the routes.
import os

import matplotlib.pyplot as plt
import numpy as np
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.domains.terrain import from_elevation, value_noise
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.objectives import GrMPNImitationLoss
from torchrl_grmpn.report.plots.hidden_plot import plot_terrain

TINY = os.environ.get("GRMPN_TUTORIAL_SCALE", "full") == "tiny"
torch.manual_seed(0)
rng = np.random.default_rng(0)


def a_map(size: int) -> "tg.TensorDict":
    z = rng.uniform(20, 120) * (value_noise(rng, (size, size), 16.0, 4, 0.5) + 1) / 2
    return from_elevation(z, cell_size=10.0, goal=int(rng.integers(size * size)))


def recorded_routes(g, count: int) -> list[list[int]]:
    starts = rng.choice(g.get(K.NODE_MASK).shape[1], size=count, replace=False)
    return [r for s in starts if (r := tg.graphs.shortest_path(g, int(s))) is not None and len(r) > 1]


maps = [a_map(16) for _ in range(16 if TINY else 96)]
train = tg.graphs.stack([tg.graphs.from_paths(g, recorded_routes(g, 8)) for g in maps])
train = train.exclude(K.EXPERT)  # from here on, nothing knows the hiking time: routes only
print(f"{train.batch_size[0]} maps, {int(train.get(K.DEMO_MASK).sum())} cells on recorded routes")

# %%
# Train on the routes alone
# -------------------------
# ``target="demo"`` supervises the demonstrated moves; the loss needs no cost and no expert.
net = tg.modules.BellmanGrMPN(node_inputs="goal", edge_inputs="cost", node_features=1, feature_inputs="rate",
                              cost_range=6.0)
loss_fn = GrMPNImitationLoss(net, nodes="demo", target="demo", deep_supervision=False)
opt = torch.optim.Adam(loss_fn.parameters(), lr=3e-3)
for update in range(150 if TINY else 600):
    batch = train[torch.randint(0, train.batch_size[0], (8,))]
    loss = loss_fn(batch)["loss_imitation"]
    opt.zero_grad()
    loss.backward()
    opt.step()
    if update % 100 == 0:
        print(f"update {update}: loss {loss.item():.4f}")

# %%
# Held-out routes, and larger maps
# --------------------------------
# :func:`~torchrl_grmpn.metrics.route_match` scores the planner against routes it did not see, still without
# any cost: the share of demonstrated moves it makes, and how much of each route its own walk retraces.
held_out = [a_map(16) for _ in range(8)]
routes = tg.graphs.stack([tg.graphs.from_paths(g, recorded_routes(g, 8)) for g in held_out])
print("held-out routes:", {k: round(v, 3) for k, v in tg.metrics.route_match(net, routes.exclude(K.EXPERT)).items()
                           if k in ("move_match", "edge_overlap")})

# Because these routes were simulated, the hidden time is known here: score the planner in it, on maps 4x
# larger than any it trained on, beside Dijkstra on the horizontal length (what a planner on the map's own
# distances would walk).
big = tg.graphs.stack([a_map(32) for _ in range(4)])
learned = tg.metrics.evaluate(net, big, threshold="5%", steps="auto")
lengths = tg.modules.BellmanGrMPN(node_inputs="goal", edge_inputs="cost")  # untrained: Dijkstra on the lengths
naive = tg.metrics.evaluate(lengths, big, threshold="5%", steps="auto")
print(f"32x32 maps, within 5% of the fastest hike: learned from routes {100 * learned['succ']:.1f}%, "
      f"shortest route {100 * naive['succ']:.1f}%")

# %%
# The learned hike on one of the larger maps
# ------------------------------------------
g = big[0:1]
with torch.no_grad():
    logits = net(g.exclude(K.EXPERT), steps="auto", history=False)["logits"]
start = int(torch.where(torch.isfinite(g.get(K.EXPERT_DIST)[0]), g.get(K.EXPERT_DIST)[0], 0.0).argmax())
walk = tg.graphs.greedy_walk(logits, g, start)
plot_terrain(g, start, learned=walk.path)
plt.show()
