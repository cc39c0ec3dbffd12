"""The arm planner's baselines: Dijkstra on the same roadmap, OMPL's PRM* on the same query.

Dijkstra is the scipy expert of :func:`~torchrl_grmpn.graphs.with_expert`; OMPL's PRM* solves the query
with the FCL validity checker in a wall-time budget
(:func:`~torchrl_grmpn.domains.baxter.ompl_expert.ompl_prm_star_solve`).
"""
from __future__ import annotations

import logging
import time

import numpy as np
from tensordict import TensorDictBase

from torchrl_grmpn import graphs as G
from torchrl_grmpn.domains.baxter.ompl_expert import ompl_prm_star_solve

__all__ = ["dijkstra_path", "ompl_solution"]

log = logging.getLogger(__name__)


def dijkstra_path(td: TensorDictBase) -> tuple[list[int] | None, float]:
    """Dijkstra's node path from node 0 to the goal of ``td`` (``None``: not connected) and its wall time."""
    t0 = time.perf_counter()
    expert = G.with_expert(td.clone())
    opt = G.shortest_path(expert, 0)
    return opt, time.perf_counter() - t0


def ompl_solution(scene, q_start: np.ndarray, q_goal: np.ndarray, *, ompl_time: float, rng: np.random.Generator,
                  resolution: float, checker):
    """OMPL PRM*'s solution of the query in ``ompl_time`` seconds: ``(cost, time_s, path, milestones)``."""
    sol = ompl_prm_star_solve(scene, q_start, q_goal, time_limit=float(ompl_time),
                              seed=int(rng.integers(2**31 - 1)), resolution=resolution, checker=checker)
    log.info("OMPL PRM*: %s in %.2f s (%d milestones)", "cost %.4f" % sol.cost if sol.solved else "no solution",
             sol.time_s, sol.milestones)
    return sol.cost, sol.time_s, sol.path, sol.milestones
