"""OMPL's PRM* on a Baxter scene, with the exact FCL checker as validity checker.

The roadmap is grown with ``PRMstar.growRoadmapPtc`` until it holds ``num_nodes`` milestones (a Python
termination condition is safe there: unlike ``solve``, growing runs in the calling thread). OMPL checks
motions every ``resolution * min(joint range)`` radians, i.e. OMPL's state-validity-checking
resolution (a fraction of the space's maximum extent :math:`\\sqrt{\\sum_j r_j^2}`) is set to

.. math:: \\rho_{OMPL} = \\frac{\\text{resolution} \\cdot \\min_j r_j}{\\sqrt{\\sum_j r_j^2}}.

``PlannerData`` has no edge-weight accessor, so edge costs are recomputed as joint-space lengths.

:func:`ompl_prm_star_solve` answers one start-goal query with PRM* in a wall-time budget (the baseline of
:func:`~torchrl_grmpn.planning.plan_arm_motion`).

Examples:
    >>> import numpy as np
    >>> from torchrl_grmpn.domains.baxter.scene import random_scene
    >>> pos, edges, cost = ompl_prm_star(random_scene(np.random.default_rng(0)), 30, seed=0)
    >>> pos.shape
    (30, 7)
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Tuple

import numpy as np

from torchrl_grmpn.domains.baxter.fcl_checker import FCLChecker
from torchrl_grmpn.domains.baxter.prm import prm_star_k
from torchrl_grmpn.domains.baxter.scene import Scene

__all__ = ["ompl_prm_star", "ompl_prm_star_solve", "OMPLSolution"]

log = logging.getLogger(__name__)


def _space_information(chk: FCLChecker, scene: Scene, seed: int, resolution: float):
    """OMPL's joint space (the arm's limits) and its space information with ``chk`` as validity checker.

    Seeds OMPL's global generator and puts ``scene`` into ``chk``; returns ``(space, si)``.
    """
    from ompl import base as ob, util as ou

    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    ou.RNG.setSeed(int(seed) + 1)  # OMPL treats seed 0 as "not set"
    chk.set_scene(scene)
    arm = chk.arm
    space = ob.RealVectorStateSpace(7)
    bounds = ob.RealVectorBounds(7)
    for j in range(7):
        bounds.setLow(j, float(arm.lower[j]))
        bounds.setHigh(j, float(arm.upper[j]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(chk.is_valid)
    rng_ = arm.joint_range
    si.setStateValidityCheckingResolution(float(resolution * rng_.min() / np.sqrt((rng_**2).sum())))
    si.setup()
    return space, si


def _state(space, q):
    st = space.allocState()
    for j in range(7):
        st[j] = float(q[j])
    return st


def ompl_prm_star(
    scene: Scene,
    num_nodes: int,
    seed: int = 0,
    resolution: float = 0.01,
    fixed: np.ndarray | None = None,
    checker: FCLChecker | None = None,
) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grow an OMPL PRM* roadmap of ``num_nodes`` milestones in ``scene``.

    Args:
        scene: the obstacles.
        num_nodes: milestones to grow (``fixed`` included).
        seed: OMPL's random seed.
        resolution: motion checking step as a fraction of the smallest joint range.
        fixed: ``[F, 7]`` configurations added as the first milestones (start and goal states).
        checker: an :class:`FCLChecker` to reuse (its scene is replaced by ``scene``).

    Returns:
        ``pos [N, 7]``, ``edges [E, 2]`` (both directions), ``cost [E]`` joint-space lengths.
    """
    from ompl import base as ob, geometric as og

    if num_nodes < 2:
        raise ValueError(f"num_nodes must be >= 2, got {num_nodes}")
    chk = checker if checker is not None else FCLChecker(scene)
    space, si = _space_information(chk, scene, seed, resolution)
    pdef = ob.ProblemDefinition(si)  # required: growing without one crashes the wheel
    planner = og.PRMstar(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    fixed = np.zeros((0, 7)) if fixed is None else np.asarray(fixed, dtype=np.float64).reshape(-1, 7)
    grow = num_nodes - len(fixed)
    ptc = ob.PlannerTerminationCondition(lambda: planner.milestoneCount() >= grow)
    planner.growRoadmapPtc(ptc)
    data = ob.PlannerData(si)
    planner.getPlannerData(data)
    n = data.numVertices()
    pos = np.empty((n, 7))
    for v in range(n):
        s = data.getVertex(v).getState()
        pos[v] = [s[j] for j in range(7)]
    src, dst = [], []
    for v in range(n):
        for w in data.getEdges(v):
            src.append(v)
            dst.append(int(w))
    if len(fixed):
        # connect the fixed states like PRM* connects a query: k nearest milestones, OMPL's motion check

        def state(q):
            return _state(space, q)

        F, k = len(fixed), prm_star_k(n + len(fixed))
        src, dst = [u + F for u in src], [w + F for w in dst]
        for i, q in enumerate(fixed):
            if not chk.is_valid(q):
                raise ValueError(f"fixed[{i}] is in collision")
            near = np.argsort(np.linalg.norm(pos - q, axis=-1))[:k]
            sq = state(q)
            for w in near:
                if si.checkMotion(sq, state(pos[w])):
                    src += [i, int(w) + F]
                    dst += [int(w) + F, i]
        pos = np.concatenate([fixed, pos])
    edges = np.stack([np.asarray(src, dtype=np.int64), np.asarray(dst, dtype=np.int64)], -1).reshape(-1, 2)
    cost = np.linalg.norm(pos[edges[:, 1]] - pos[edges[:, 0]], axis=-1)
    log.debug("OMPL PRM*: %d milestones, %d directed edges", n, len(edges))
    return pos, edges, cost


@dataclass(frozen=True)
class OMPLSolution:
    """What :func:`ompl_prm_star_solve` found.

    Attributes:
        path: ``[T, 7]`` the raw (not simplified) PRM* solution from start to goal, or ``None``.
        cost: its joint-space length :math:`\\sum_t \\|q_{t+1} - q_t\\|_2` (``inf`` without a solution).
        time_s: wall time of the ``solve`` call (set-up excluded).
        milestones: roadmap size when the budget ran out.
    """

    path: np.ndarray | None
    cost: float
    time_s: float
    milestones: int

    @property
    def solved(self) -> bool:
        """Whether an exact solution was found within the budget."""
        return self.path is not None


def ompl_prm_star_solve(
    scene: Scene,
    start: np.ndarray,
    goal: np.ndarray,
    time_limit: float = 10.0,
    seed: int = 0,
    resolution: float = 0.01,
    checker: FCLChecker | None = None,
) -> OMPLSolution:
    """Solve the query ``start -> goal`` with OMPL's PRM* in ``time_limit`` seconds of wall time.

    PRM* is anytime: it grows its roadmap (FCL validity checker, the motion resolution of
    :func:`ompl_prm_star`) for the whole budget and returns the shortest roadmap path found. The budget
    is a float passed to ``PRMstar.solve`` (OMPL's own timed termination condition): a Python
    termination condition there deadlocks the 2.0.1 bindings. OMPL checks the condition between
    milestones, so the call may overrun the budget by one milestone's connection checks.

    Args:
        scene: the obstacles.
        start, goal: ``[7]`` joint configurations (collision-free).
        time_limit: seconds for ``solve``.
        seed: OMPL's random seed.
        resolution: motion checking step as a fraction of the smallest joint range.
        checker: an :class:`FCLChecker` to reuse (its scene is replaced by ``scene``).

    Examples:
        >>> from torchrl_grmpn.domains.baxter.scene import random_scene
        >>> sol = ompl_prm_star_solve(random_scene(np.random.default_rng(0)), np.zeros(7),
        ...                           np.array([0.3, 0, 0, 0.5, 0, 0, 0]), time_limit=0.2)
        >>> sol.solved, sol.path.shape[1], round(sol.cost, 3)   # a free straight motion
        (True, 7, 0.583)
    """
    from ompl import base as ob, geometric as og

    if not (isinstance(time_limit, (int, float)) and np.isfinite(time_limit) and time_limit > 0):
        raise ValueError(f"time_limit must be a positive number of seconds, got {time_limit!r}")
    start = np.asarray(start, dtype=np.float64).reshape(7)
    goal = np.asarray(goal, dtype=np.float64).reshape(7)
    chk = checker if checker is not None else FCLChecker(scene)
    space, si = _space_information(chk, scene, seed, resolution)
    for name, q in (("start", start), ("goal", goal)):
        if not chk.is_valid(q):
            raise ValueError(f"{name} is in collision")
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(_state(space, start), _state(space, goal))
    planner = og.PRMstar(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    t0 = time.perf_counter()
    planner.solve(float(time_limit))
    wall = time.perf_counter() - t0
    path, cost = None, float("inf")
    if pdef.hasExactSolution():
        sol = pdef.getSolutionPath()
        path = np.array([[sol.getState(i)[j] for j in range(7)] for i in range(sol.getStateCount())])
        cost = float(np.linalg.norm(np.diff(path, axis=0), axis=-1).sum())
    log.debug("OMPL PRM* solve: %d milestones in %.2f s, cost %s", planner.milestoneCount(), wall, cost)
    return OMPLSolution(path, cost, wall, int(planner.milestoneCount()))
