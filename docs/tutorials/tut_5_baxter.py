r"""
Baxter: a scene, a roadmap, a planned motion
============================================

The paper's 7-DoF domain: Baxter's right arm (the real URDF of ``example-robot-data``) among random
tables and objects. A batched PRM* roadmap is built in joint space (collision checking with a torch
checker over the arm's links; the SRDF's disabled pairs for self-collision), and the graph batch it
gives is planned on like any other: here with the Dijkstra expert, whose walk over roadmap edges is
the motion drawn below. Edge costs are joint-space lengths,

.. math::
    c_{ij} = \lVert q_j - q_i \rVert_2, \qquad q \in \mathbb R^7 .

``GRMPN_TUTORIAL_SCALE=tiny`` shrinks the roadmap.
"""

# %%
# A scene and a roadmap
# ---------------------
import os

import matplotlib.pyplot as plt
import numpy as np
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.domains.baxter import Scene, baxter_generator
from torchrl_grmpn.report.baxter_plot import plot_arm_motion

TINY = os.environ.get("GRMPN_TUTORIAL_SCALE", "full") == "tiny"
rng = np.random.default_rng(0)
sample = baxter_generator(rng, num_nodes=60 if TINY else 300, num_starts=5)
g = tg.graphs.with_expert(
    tg.graphs.from_edge_list(sample.edges, len(sample.pos), cost=sample.cost, pos=sample.pos, goal=sample.goal)
)
print(f"roadmap: {len(sample.pos)} configurations, {len(sample.edges)} directed edges; goal node {sample.goal}")

# %%
# A planned motion
# ----------------
# From the demonstration start farthest from the goal, the optimal walk over the roadmap.

dist = g["expert", "dist"][0]
start = max((int(s) for s in sample.demo_starts), key=lambda s: float(dist[s]))
path = tg.graphs.shortest_path(g, start)
print(f"start {start}: {len(path) - 1} roadmap edges, joint-space cost {float(dist[start]):.3f}")

# %%
# An untrained GrMPN (7-D configurations, the node encoder over the kinematic chain) runs on the same
# graph batch; training it is the ``grmpn train env=baxter`` preset.

net = tg.modules.GrMPN(variant="gat", hidden=32, steps=10, pos_dim=7, node_inputs="config", node_encoder="mlp")
with torch.no_grad():
    print("GrMPN value map:", tuple(net(g.exclude("expert").clone())["value"].shape))

# %%
# The scene and the arm along the motion (colour: time).

fig = plt.figure(figsize=(6, 6))
ax = fig.add_subplot(projection="3d")
plot_arm_motion(Scene.from_extra(sample.extra), sample.pos[path], ax=ax,
                title="Baxter right arm along the Dijkstra plan")
plt.show()
