r"""The ``"prm2d"`` dataset generator: one random workspace, its PRM roadmap and a start/goal pair.

Paper protocol (§4.3): each roadmap has its own obstacles; one random start/goal pair per roadmap
gives the demonstration (``demo_starts = [start]``), and the dataset writer's Dijkstra expert labels
every node with its cost-to-go :math:`d(i)` (``inf`` for a node that cannot reach the goal, so a
start in another connected component ends up labelled unreachable).

The goal is uniform over the milestones; the start is uniform over the goal's connected component
(other than the goal) when ``start_in_goal_component`` and that component has another node, and
uniform over the other milestones otherwise.
"""
from __future__ import annotations

import multiprocessing

import numpy as np
import scipy.sparse as sp
import torch
from scipy.sparse.csgraph import connected_components

from torchrl_grmpn.domains.prm2d.collision import single_threaded
from torchrl_grmpn.domains.prm2d.ompl_prm import ompl_roadmap
from torchrl_grmpn.domains.prm2d.prm import Roadmap, build_roadmaps
from torchrl_grmpn.domains.prm2d.scene import random_scene
from torchrl_grmpn.domains.registry import GraphSample, register_generator

__all__ = ["prm2d", "pick_start_goal"]

_PLANNERS = ("batched", "ompl")


def pick_start_goal(roadmap: Roadmap, rng: np.random.Generator, start_in_goal_component: bool = True):
    """A random ``(start, goal)`` pair of distinct milestones (see the module docstring).

    Examples:
        >>> m = Roadmap(np.zeros((4, 2)), np.array([[0, 1], [1, 0]]), np.ones(2))
        >>> s, g = pick_start_goal(m, np.random.default_rng(0))
        >>> s != g
        True
    """
    n = roadmap.pos.shape[0]
    goal = int(rng.integers(n))
    e = roadmap.edges
    adj = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    _, label = connected_components(adj, directed=False)
    others = np.flatnonzero(label == label[goal]) if start_in_goal_component else np.arange(n)
    others = others[others != goal]
    if others.size == 0:
        others = np.flatnonzero(np.arange(n) != goal)
    return int(others[rng.integers(others.size)]), goal


@register_generator("prm2d")
def prm2d(
    rng: np.random.Generator,
    num_nodes: int = 200,
    *,
    min_obstacles: int = 4,
    max_obstacles: int = 10,
    box_half_extent: tuple[float, float] = (0.03, 0.12),
    disc_radius: tuple[float, float] = (0.04, 0.12),
    kinds: tuple[str, ...] = ("box", "rotated_box", "disc"),
    robot_radius: float = 0.0,
    resolution: float | None = 0.005,
    k: int | None = None,
    connection: str = "all",
    planner: str = "batched",
    start_in_goal_component: bool = True,
) -> GraphSample:
    """One 2D navigation problem on a PRM roadmap (a :class:`~torchrl_grmpn.domains.GraphSample`).

    Args:
        rng: the only random source (same state, same bytes).
        num_nodes: milestones (exact).
        min_obstacles, max_obstacles, box_half_extent, disc_radius, kinds: the workspace, see
            :func:`.scene.random_scene`; obstacles are padded to ``max_obstacles`` rows.
        robot_radius: disc robot radius (0: a holonomic point robot).
        resolution: edge-check spacing (``None``: exact swept-disc check).
        k: PRM neighbours (default :math:`\\lceil e (1 + 1/d) \\ln n \\rceil`; batched planner only).
        connection: ``"all"`` (PRM*: every free edge to the k nearest) or ``"forest"`` (LaValle's basic
            PRM: only edges that join two components, so one path per pair); batched planner only,
            see :func:`.prm.build_roadmaps`.
        planner: ``"batched"`` (:func:`.prm.build_roadmaps`) or ``"ompl"`` (OMPL's PRM*,
            :func:`.ompl_prm.ompl_roadmap`).
        start_in_goal_component: draw the demonstration start from the goal's component.

    Shapes:
        - **pos**: ``[num_nodes, 2]``; **edges**: ``[E, 2]`` (both directions); **cost**: ``[E]``
        - **extra**: ``obstacle_params [M, 5]``, ``obstacle_kind [M]``, ``obstacle_mask [M]``,
          ``robot_radius [1]`` with ``M = max_obstacles``

    Examples:
        >>> s = prm2d(np.random.default_rng(0), num_nodes=50)
        >>> s.pos.shape, s.demo_starts.shape, sorted(s.extra)
        ((50, 2), (1,), ['obstacle_kind', 'obstacle_mask', 'obstacle_params', 'robot_radius'])
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if planner not in _PLANNERS:
        raise ValueError(f"planner must be one of {_PLANNERS}, got {planner!r}")
    scene = random_scene(rng, min_obstacles=min_obstacles, max_obstacles=max_obstacles,
                         box_half_extent=tuple(box_half_extent), disc_radius=tuple(disc_radius), kinds=tuple(kinds))
    if multiprocessing.parent_process() is not None:
        torch.set_num_threads(1)  # a worker of a generator pool: one thread per process
    with single_threaded():
        if planner == "ompl":
            if k is not None:
                raise ValueError("k is set by OMPL's PRM* itself; leave k=None with planner='ompl'")
            if connection != "all":
                raise ValueError(f"connection={connection!r} needs planner='batched' (OMPL's PRM* keeps every edge)")
            roadmap = ompl_roadmap(scene.params, scene.kind, scene.mask, num_nodes, rng,
                                   robot_radius=robot_radius, resolution=resolution)
        else:
            roadmap = build_roadmaps(scene.params, scene.kind, scene.mask, num_nodes, rng,
                                     robot_radius=robot_radius, resolution=resolution, k=k,
                                     connection=connection)[0]
    start, goal = pick_start_goal(roadmap, rng, start_in_goal_component)
    extra = {**scene.as_extra(), "robot_radius": np.array([robot_radius], dtype=np.float64)}
    return GraphSample(roadmap.edges, roadmap.cost, roadmap.pos, goal,
                       demo_starts=np.array([start], dtype=np.int64), extra=extra)
