"""The ``"baxter"`` dataset generator: one scene, one PRM* roadmap, one goal and 20 demo starts.

Each call draws a scene (:func:`~torchrl_grmpn.domains.baxter.scene.random_scene`), builds a roadmap
in it (the batched torch PRM* by default, OMPL's PRM* with the FCL checker with ``expert="ompl"``),
picks the goal uniformly in the roadmap's largest connected component and ``num_starts`` distinct
start nodes in that component. ``pos`` holds the 7 joint angles; the scene rides in ``extra``
(``scene_*`` arrays of fixed shapes). Roadmaps whose largest component is too small are redrawn.

Examples:
    >>> import numpy as np
    >>> s = baxter_generator(np.random.default_rng(0), num_nodes=40, num_starts=5)
    >>> s.pos.shape, len(s.demo_starts), sorted(s.extra)[:2]
    ((40, 7), 5, ['scene_box_center', 'scene_box_half'])
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from torchrl_grmpn.domains.baxter.checkers import torch_checker
from torchrl_grmpn.domains.baxter.ompl_expert import ompl_prm_star
from torchrl_grmpn.domains.baxter.prm import batched_prm
from torchrl_grmpn.domains.baxter.scene import random_scene
from torchrl_grmpn.domains.registry import GraphSample, register_generator

__all__ = ["baxter_generator"]


@register_generator("baxter")
def baxter_generator(
    rng: np.random.Generator,
    num_nodes: int = 300,
    num_starts: int = 20,
    k: int | None = None,
    resolution: float = 0.01,
    n_tables: int = 2,
    expert: str = "torch",
    device: str = "cpu",
    max_tries: int = 10,
) -> GraphSample:
    """One Baxter planning problem (see the module docstring).

    Args:
        rng: the item's generator (all randomness comes from it).
        num_nodes: roadmap size (300 for training, about 1200 for test in the paper).
        num_starts: demonstration start nodes.
        k: PRM* neighbours (default :func:`~torchrl_grmpn.domains.baxter.prm.prm_star_k`).
        resolution: edge checking step, fraction of each joint's range.
        n_tables: tables in the scene (1 or 2).
        expert: ``"torch"`` (batched PRM*) or ``"ompl"`` (OMPL PRM* with the FCL checker).
        device: device of the torch checker.
    """
    if expert not in ("torch", "ompl"):
        raise ValueError(f"expert must be 'torch' or 'ompl', got {expert!r}")
    if num_nodes <= num_starts:
        raise ValueError(f"num_nodes ({num_nodes}) must exceed num_starts ({num_starts})")
    for _ in range(max_tries):
        scene = random_scene(rng, n_tables=n_tables)
        if expert == "torch":
            chk = torch_checker(device)
            chk.set_scene(scene)
            pos, edges, cost = batched_prm(chk, num_nodes, rng, k=k, resolution=resolution)
        else:
            pos, edges, cost = ompl_prm_star(scene, num_nodes, seed=int(rng.integers(2**31 - 1)), resolution=resolution)
        n = len(pos)
        A = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
        _, label = connected_components(A, directed=False)
        big = np.flatnonzero(label == np.bincount(label).argmax())
        if len(big) > num_starts:
            goal = int(rng.choice(big))
            starts = rng.choice(big[big != goal], size=num_starts, replace=False).astype(np.int64)
            return GraphSample(edges, cost, pos, goal, np.sort(starts), scene.to_extra())
    raise RuntimeError(f"no roadmap with a component of more than {num_starts} nodes in {max_tries} tries")
