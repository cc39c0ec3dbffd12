r"""The OMPL reference: the same scene through OMPL's PRM* (``ompl.geometric.PRMstar``).

OMPL grows the roadmap incrementally: milestone :math:`m` is joined to its
:math:`\lceil e (1 + 1/d) \ln m \rceil` nearest earlier milestones whose motion is valid. To make the
result comparable with :func:`.prm.build_roadmaps` and reproducible, OMPL is driven with the
project's own pieces:

* a Python ``ValidStateSampler`` that draws uniform configurations from the given numpy generator
  and rejects those in collision (so the same ``rng`` gives the same roadmap);
* a Python ``MotionValidator`` that calls :func:`.collision.motions_in_collision` (the same local
  planner, same resolution); OMPL asks one motion at a time, so the first question about a new
  milestone checks it against every earlier milestone in one vectorised call and caches the answers;
* ``growRoadmapPtc`` with a termination condition on the milestone count, for an exact vertex count
  (OMPL 2.0 wheel: a Python termination condition passed to ``solve`` deadlocks, and
  ``constructRoadmap`` without a ``ProblemDefinition`` segfaults, so neither is used).

``PlannerData`` has no edge-weight accessor: costs are the Euclidean lengths, recomputed.
"""
from __future__ import annotations

import gc
import importlib.util
import logging

import numpy as np
import torch

from torchrl_grmpn.domains.prm2d.collision import (
    as_obstacles,
    motions_in_collision,
    points_in_collision,
    single_threaded,
)
from torchrl_grmpn.domains.prm2d.prm import Roadmap

__all__ = ["ompl_available", "ompl_roadmap"]

log = logging.getLogger(__name__)


def ompl_available() -> bool:
    """Whether the ``ompl`` Python bindings are importable."""
    return importlib.util.find_spec("ompl") is not None


class _Obstacles:
    """One scene's obstacles and the robot, with buffered free-configuration sampling."""

    def __init__(self, params, kind, mask, rng: np.random.Generator, robot_radius: float, resolution):
        self.obs = as_obstacles(params, kind, mask)
        if self.obs[0].shape[0] != 1:
            raise ValueError(f"ompl_roadmap takes one scene, got a batch of {self.obs[0].shape[0]}")
        self.rng, self.r, self.res = rng, float(robot_radius), resolution
        self.buffer: list[tuple[float, float]] = []
        self.issued: list[tuple[float, float]] = []
        self.index: dict[tuple[float, float], int] = {}
        self.rows: dict[int, list[bool]] = {}
        self.draws = 0

    def free(self, x: float, y: float) -> bool:
        p = torch.tensor([[[x, y]]], dtype=torch.float64)
        return not bool(points_in_collision(p, *self.obs, self.r)[0, 0])

    def next_free(self) -> tuple[float, float]:
        while not self.buffer:
            cand = torch.from_numpy(self.rng.uniform(self.r, 1.0 - self.r, size=(1, 64, 2)))
            ok = ~points_in_collision(cand, *self.obs, self.r)[0]
            self.buffer = [tuple(c) for c in cand[0][ok].tolist()][::-1]
            self.draws += 1
            if self.draws > 10_000 and not self.buffer:
                raise ValueError("could not sample a free configuration: the free space is too small")
        state = self.buffer.pop()
        self.index.setdefault(state, len(self.issued))
        self.issued.append(state)
        return state

    def motion_free(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        # OMPL checks a new milestone against its nearest earlier ones, one call at a time: the first
        # call for milestone m checks m against every earlier milestone in one batch and caches it
        i, j = self.index.get(a), self.index.get(b)
        if i is None or j is None or i == j:
            return not bool(self._check(torch.tensor([a]), torch.tensor([b]))[0])
        m, o = max(i, j), min(i, j)
        row = self.rows.get(m)
        if row is None:
            pts = torch.tensor(self.issued[: m + 1], dtype=torch.float64)
            row = self.rows[m] = (~self._check(pts[m].expand(m, 2), pts[:m])).tolist()
        return row[o]

    def _check(self, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        a, b = a.to(torch.float64), b.to(torch.float64)
        return motions_in_collision(a, b, torch.zeros(len(a), dtype=torch.long), *self.obs, self.r, self.res)


def ompl_roadmap(
    params,
    kind,
    mask,
    num_nodes: int,
    rng: np.random.Generator,
    *,
    robot_radius: float = 0.0,
    resolution: float | None = 0.005,
) -> Roadmap:
    """An OMPL PRM* roadmap of exactly ``num_nodes`` milestones on one scene.

    Args:
        params, kind, mask: the scene's obstacles (``[M, 5]``, ``[M]``, ``[M]``), see :mod:`.scene`.
        num_nodes: milestones (exact).
        rng: source of the sampled configurations.
        robot_radius: disc robot radius (0: a point robot).
        resolution: edge-check spacing (``None``: exact), as for :func:`.prm.build_roadmaps`.

    Shapes:
        - **output**: ``pos [num_nodes, 2]``, ``edges [E, 2]`` (both directions), ``cost [E]``

    Examples:
        >>> from torchrl_grmpn.domains.prm2d.scene import random_scene
        >>> s = random_scene(np.random.default_rng(0))
        >>> m = ompl_roadmap(s.params, s.kind, s.mask, 60, np.random.default_rng(0))
        >>> m.pos.shape, bool(np.allclose(m.cost, np.linalg.norm(m.pos[m.edges[:, 1]] - m.pos[m.edges[:, 0]], axis=1)))
        ((60, 2), True)
    """
    from ompl import base as ob
    from ompl import geometric as og

    if not isinstance(num_nodes, (int, np.integer)) or num_nodes < 2:
        raise ValueError(f"num_nodes must be an int >= 2, got {num_nodes!r}")
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if not 0 <= robot_radius < 0.5:
        raise ValueError(f"robot_radius must be in [0, 0.5), got {robot_radius}")
    with single_threaded():
        return _grow(params, kind, mask, int(num_nodes), rng, robot_radius, resolution)


def _grow(params, kind, mask, num_nodes: int, rng, robot_radius: float, resolution) -> Roadmap:
    from ompl import base as ob
    from ompl import geometric as og

    world = _Obstacles(params, kind, mask, rng, robot_radius, resolution)

    class Sampler(ob.ValidStateSampler):
        def sample(self, state) -> bool:
            state[0], state[1] = world.next_free()
            return True

        def sampleNear(self, state, near, distance) -> bool:  # not used by PRM's growRoadmap
            return False

    class Motions(ob.MotionValidator):
        def checkMotion(self, s1, s2, *rest) -> bool:
            return world.motion_free((s1[0], s1[1]), (s2[0], s2[1]))

    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(robot_radius)
    bounds.setHigh(1.0 - robot_radius)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: world.free(s[0], s[1]))
    si.setMotionValidator(Motions(si))
    si.setValidStateSamplerAllocator(lambda info: Sampler(info))
    si.setup()
    pdef = ob.ProblemDefinition(si)
    planner = og.PRMstar(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    planner.growRoadmapPtc(ob.PlannerTerminationCondition(lambda: planner.milestoneCount() >= num_nodes))
    data = ob.PlannerData(si)
    planner.getPlannerData(data)
    # PlannerData may leave out milestones without edges and orders vertices its own way: map its
    # vertices back to the milestones (every configuration the sampler handed out became one)
    if planner.milestoneCount() != num_nodes or len(world.issued) != num_nodes:
        raise RuntimeError(f"OMPL PRM* grew {planner.milestoneCount()} milestones, expected {num_nodes}")
    pos = np.array(world.issued, dtype=np.float64)
    ids = []
    for v in range(data.numVertices()):
        st = data.getVertex(v).getState()
        ids.append(world.index[(st[0], st[1])])
    pairs = {(min(ids[u], ids[v]), max(ids[u], ids[v])) for u in range(len(ids)) for v in data.getEdges(u)}
    e = np.array(sorted(p for p in pairs if p[0] != p[1]), dtype=np.int64).reshape(-1, 2)
    edges = np.concatenate([e, e[:, ::-1]], 0)
    cost = np.linalg.norm(pos[edges[:, 1]] - pos[edges[:, 0]], axis=1)
    planner.clear()
    del data, planner, pdef, si, space, bounds
    gc.collect()
    log.debug("OMPL PRM*: %d milestones, %d edges", num_nodes, len(e))
    return Roadmap(pos, edges, cost)
