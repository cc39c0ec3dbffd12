r"""
Plan on your own graph
======================

A learned planner should plan on any graph: nothing in the network may depend on the number of nodes,
their degree or their layout. This tutorial takes a graph built with ``networkx`` (a street-like grid with
closed junctions), plans on it **zero-shot** with GrMPN-BF trained on other graphs, and compares the
greedy plan with Dijkstra's shortest path.

GrMPN-BF (:mod:`torchrl_grmpn.modules.bellman`) learns a cost :math:`\hat c_{sj}` for every edge and
iterates the Bellman backup on those costs, one hop per processing step, to its fixed point:

.. math::
    V^{(t)}_s = \max_{j \in \mathcal N(s)} \big(V^{(t-1)}_j - \hat c_{sj}\big), \qquad V_g = 0, \qquad
    s_{t+1} = \operatorname*{arg\,max}_{j \in \mathcal N(s_t)} V(j) - \hat c_{s_t j},

so more steps never change a converged plan, on a graph of any size. Its walk's cost is compared with
the optimal cost-to-go :math:`d(s_0)` of Dijkstra's algorithm.

If the shipped ``grmpn-bf-general`` is there (``tg.list_pretrained()``), it is used; otherwise a
GrMPN-BF is trained for a short while on random irregular graphs with
:class:`~torchrl_grmpn.trainers.ImitationTrainer`. ``GRMPN_TUTORIAL_SCALE=tiny`` shrinks the run.
"""

# %%
# A planner trained on other graphs
# ---------------------------------
import os
import tempfile

import matplotlib.pyplot as plt
import networkx as nx
import numpy as np
import torch

import torchrl_grmpn as tg

TINY = os.environ.get("GRMPN_TUTORIAL_SCALE", "full") == "tiny"
torch.manual_seed(0)
workdir = tempfile.mkdtemp(prefix="grmpn-tut2-")

# trained on a mix of small mazes, irregular graphs, PRM roadmaps and Delaunay triangulations
shipped = "grmpn-bf-general"
if shipped in tg.list_pretrained():
    net = tg.load_pretrained(shipped)
    print("using the shipped checkpoint", shipped)
else:
    # Random irregular graphs (geographical threshold graphs + a Euclidean MST) with Dijkstra labels.
    data = tg.data.load(
        tg.data.generate(
            "irregular", f"{workdir}/irregular", splits={"train": 16 if TINY else 300, "val": 4 if TINY else 50},
            num_nodes=15 if TINY else 30, kind="dense", seed=0, progress=False,
        )
    )
    model = {"_target_": "torchrl_grmpn.modules.BellmanGrMPN", "hidden": 16, "steps": "auto"}
    net = tg.trainers.build_model(model)
    trainer = tg.trainers.ImitationTrainer(
        tg.objectives.GrMPNImitationLoss(net, nodes="all", **tg.objectives.BELLMAN_LOSS),
        data.split("train"), data.split("val"),
        epochs=2 if TINY else 20, batch_size=16, optimizer="adam", lr=3e-3, eval_kwargs={"threshold": 0.1},
        logger="none", checkpoint_dir=f"{workdir}/checkpoints", model_spec=model, progress_bar=False, seed=0,
    )
    trainer.train()
    net = tg.trainers.load_model(f"{workdir}/checkpoints/best.pt")
    print("trained GrMPN-BF for", 2 if TINY else 20, "epochs on", len(data.split("train")), "irregular graphs")

# %%
# Your graph, in networkx
# -----------------------
# A grid of streets with jittered junctions, a few junctions closed, diagonal short-cuts in some
# blocks. Node attribute ``"pos"`` holds the coordinates; without an edge ``"weight"``, the edge cost
# is the Euclidean length. :func:`torchrl_grmpn.graphs.from_networkx` builds a one-graph batch.

rng = np.random.default_rng(1)
side = 5 if TINY else 8
G = nx.grid_2d_graph(side, side)
G.remove_nodes_from([n for n in list(G.nodes) if rng.random() < 0.12 and n not in ((0, 0), (side - 1, side - 1))])
G.add_edges_from(
    ((i, j), (i + 1, j + 1)) for i in range(side - 1) for j in range(side - 1)
    if rng.random() < 0.3 and (i, j) in G and (i + 1, j + 1) in G
)
G = G.subgraph(max(nx.connected_components(G), key=len)).copy()
pos = {n: ((n[0] + 0.25 * rng.standard_normal()) / side, (n[1] + 0.25 * rng.standard_normal()) / side) for n in G}
nx.set_node_attributes(G, pos, "pos")
goal, start = (side - 1, side - 1), (0, 0)
g = tg.graphs.from_networkx(G, goal=goal, pos="pos", weight=None)
nodes = list(G.nodes)
print(f"{G.number_of_nodes()} junctions, {G.number_of_edges()} streets -> N, K =", tuple(g["graph", "nbr"].shape[1:]))

# %%
# Plan zero-shot, compare with Dijkstra
# -------------------------------------
# ``steps="auto"`` (the shipped planner's default) iterates until no value changes: as many steps as
# the longest planned path has hops, plus one. ``net.last_steps`` says how many ran.

with torch.no_grad():
    out = net(g.clone(), steps="auto")
steps = net.last_steps
logits, value = out["logits"][0], out["value"][0]
print(f"fixed point after {steps} steps (graph diameter {nx.diameter(G)} hops)")


def greedy_walk(s: int) -> list:
    walk, nbr = [s], g["graph", "nbr"][0]
    while walk[-1] != nodes.index(goal) and len(walk) <= len(nodes):
        walk.append(int(nbr[walk[-1], logits[walk[-1]].argmax()]))
    return walk


def cost(walk: list) -> float:
    return sum(float(np.linalg.norm(np.subtract(pos[nodes[a]], pos[nodes[b]]))) for a, b in zip(walk, walk[1:]))


s = nodes.index(start)
planned = greedy_walk(s)
optimal = tg.graphs.shortest_path(g, s)
reference = nx.dijkstra_path_length(G, start, goal, weight=lambda u, v, _: float(np.linalg.norm(np.subtract(pos[u], pos[v]))))
print(f"GrMPN-BF:   {len(planned) - 1} moves, cost {cost(planned):.3f}, reaches goal: {planned[-1] == nodes.index(goal)}")
print(f"Dijkstra:   {len(optimal) - 1} moves, cost {cost(optimal):.3f} (networkx says {reference:.3f})")

# %%
# The same comparison from every junction, pooled: :func:`torchrl_grmpn.metrics.evaluate` rolls the
# greedy policy out from every node (Succ: reached the goal with an excess cost of at most
# ``threshold``; Diff: mean excess cost).

m = tg.metrics.evaluate(net, g, threshold=0.1, steps=steps)
print({k: round(m[k], 3) for k in ("acc", "succ", "diff_gvin", "gppn_succ")}, f"over {m['num_starts']} starts")

# %%
# The value map and both paths, drawn by :func:`torchrl_grmpn.report.plots.figures.value_maps` (as
# ``grmpn plot values`` draws them): the values after a few processing steps on the colour scale of
# the final ones (a node the goal's value has not reached yet shows the lowest colour), then the
# planner's greedy path beside Dijkstra's from the same start.

from torchrl_grmpn.report.plots.figures import value_maps

fig = value_maps(net, g, None, steps=steps, start=s, title="GrMPN-BF on your own graph (zero-shot)")
plt.show()
