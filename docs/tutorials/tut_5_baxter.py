r"""
Baxter: a scene, a roadmap, a planned motion
============================================

The paper's 7-DoF domain: Baxter's right arm (the real URDF of ``example-robot-data``) among random
tables and objects. :func:`~torchrl_grmpn.planning.plan_arm_motion` answers one query
``start -> goal`` end to end:

1. a batched PRM* roadmap in joint space holds the start (node 0) and the goal (node 1); collision
   checking is a torch checker over the arm's links (the SRDF's disabled pairs for self-collision), and
   edge costs are joint-space lengths

   .. math::
       c_{ij} = \lVert q_j - q_i \rVert_2, \qquad q \in \mathbb R^7 ;

2. the planner runs once on the roadmap's graph batch and its greedy policy is followed from the start;
3. every state of the motion at the edge resolution (each joint moves at most 1% of its range between
   checked states) goes through the exact FCL checker;
4. Dijkstra on the same roadmap and OMPL's PRM* on the same query (a wall-time budget) stand beside it.

``GRMPN_TUTORIAL_SCALE=tiny`` shrinks the roadmap and OMPL's budget. ``grmpn plan-arm`` does the same
on the command line (``--gif arm.gif`` animates the motion).
"""

# %%
# A scene, a start and a goal
# ---------------------------
# Random configurations within the joint limits, redrawn until they are collision-free.
import os

import matplotlib.pyplot as plt
import numpy as np

import torchrl_grmpn as tg
from torchrl_grmpn.domains.baxter import random_scene
from torchrl_grmpn.report.plots.baxter_plot import plot_arm_motion
from torchrl_grmpn.planning import format_arm_plan, plan_arm_motion, random_free_configuration

TINY = os.environ.get("GRMPN_TUTORIAL_SCALE", "full") == "tiny"
rng = np.random.default_rng(0)
scene = random_scene(rng)
start, goal = random_free_configuration(scene, rng), random_free_configuration(scene, rng)
print(f"scene: {scene.num_obstacles} obstacles; start {np.round(start, 2)}; goal {np.round(goal, 2)}")

# %%
# The planner
# -----------
# The best shipped Baxter planner: GrMPN-BF over 7-D roadmaps (value iteration over learned edge costs,
# :mod:`torchrl_grmpn.modules.bellman`), trained by ``grmpn reproduce table5`` (the row "GrMPN-BF (ours)": every
# node of 280 roadmaps of 300 configurations supervised). It runs to its fixed point
# (``steps="auto"``). ``grmpn-gat-baxter`` is the MLP-GrMPN-GAT row; it plans *anytime*.
# ``fallback="dijkstra"`` would return Dijkstra's motion, flagged, if the planner missed.

net = tg.load_pretrained("grmpn-bf-baxter")

# %%
# Planning, beside Dijkstra and OMPL PRM*
# ---------------------------------------
# Costs are joint-space lengths; ``excess`` is the cost above Dijkstra's on the same roadmap (OMPL builds
# its own roadmap in its budget, so it may be cheaper or dearer).

plan = plan_arm_motion(net, scene, start, goal, num_nodes=100 if TINY else 1200, seed=0, steps="auto",
                       ompl_time=1.0 if TINY else 10.0, fallback="dijkstra")
print(format_arm_plan(plan))
print(f"motion: {len(plan.path)} configurations, {plan.checked_states} states checked with FCL, "
      f"collision-free: {plan.collision_free}; returned: {'Dijkstra' if plan.fallback else 'the planner'}'s motion")

# %%
# The scene and the arm along the motion (colour: time).

fig = plt.figure(figsize=(6, 6))
ax = fig.add_subplot(projection="3d")
whose = "Dijkstra's motion (the planner missed)" if plan.fallback else "the planner's motion"
plot_arm_motion(scene, plan.path, ax=ax, optimal=plan.dijkstra_path, kind="optimal" if plan.fallback else "greedy",
                title=f"Baxter right arm: {whose}")
plt.show()
