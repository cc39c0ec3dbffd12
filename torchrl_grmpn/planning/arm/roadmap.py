r"""The arm planner's roadmap: a batched PRM* holding the query's start (node 0) and goal (node 1).

Edge costs are joint-space lengths :math:`c_{ij} = \lVert q_j - q_i \rVert_2`; the graph batch is the
planner's input (goal node 1, no expert labels).

Shapes:
    - ``pos``: ``[N, 7]``; ``edges``: ``[E, 2]`` (both directions); the graph batch ``batch_size=[1]``.
"""
from __future__ import annotations

import logging
import time
from typing import NamedTuple

import numpy as np
import torch
from tensordict import TensorDictBase

from torchrl_grmpn import graphs as G
from torchrl_grmpn.domains.baxter.checkers import torch_checker
from torchrl_grmpn.domains.baxter.prm import batched_prm
from torchrl_grmpn.domains.baxter.scene import Scene

__all__ = ["Roadmap", "query_roadmap"]

log = logging.getLogger(__name__)


class Roadmap(NamedTuple):
    """A query's roadmap: configurations, directed edges and their costs, the graph batch, its build time."""

    pos: np.ndarray
    edges: np.ndarray
    cost: np.ndarray
    graph: TensorDictBase
    time_s: float
    checker: object


def query_roadmap(scene: Scene, q_start: np.ndarray, q_goal: np.ndarray, num_nodes: int, rng: np.random.Generator,
                  *, k: int | None, resolution: float, device: str) -> Roadmap:
    """PRM* of ``num_nodes`` configurations in ``scene`` (the torch checker on ``device``), start 0 and goal 1."""
    t0 = time.perf_counter()
    chk = torch_checker(device, scene, force=True)
    pos, edges, cost = batched_prm(chk, num_nodes, rng, k=k, resolution=resolution, fixed=np.stack([q_start, q_goal]))
    td = G.from_edge_list(edges, len(pos), cost=cost, pos=pos, goal=1)
    roadmap_time = time.perf_counter() - t0
    log.info("roadmap: %d nodes, %d edges in %.2f s", len(pos), len(edges) // 2, roadmap_time)
    return Roadmap(pos, edges, cost, td, roadmap_time, chk)


def _not_connected(chk, pos: np.ndarray, edges: np.ndarray) -> str:
    """Why start (node 0) and goal (node 1) share no roadmap path, and what may help."""
    text = (f"start and goal are not connected in the {len(pos)}-node roadmap "
            "(no collision-free roadmap path joins them)")
    degree = np.bincount(edges[:, 0], minlength=len(pos)) if len(edges) else np.zeros(len(pos), dtype=np.int64)
    flagged = chk.check(torch.as_tensor(pos[:2])).cpu().numpy()
    for i, name in enumerate(("start", "goal")):
        if flagged[i]:
            text += (f"; {name} is free under FCL but the roadmap's conservative torch checker calls it colliding "
                     f"(its edges are likely blocked): move it away from the obstacles")
        elif degree[i] == 0:
            text += f"; {name} has no roadmap edge"
    return text + f"; build a larger roadmap, e.g. num_nodes={2 * len(pos)}"
