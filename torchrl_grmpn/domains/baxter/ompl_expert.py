"""OMPL's PRM* on a Baxter scene, with the exact FCL checker as validity checker.

The roadmap is grown with ``PRMstar.growRoadmapPtc`` until it holds ``num_nodes`` milestones (a Python
termination condition is safe there: unlike ``solve``, growing runs in the calling thread). OMPL checks
motions every ``resolution * min(joint range)`` radians, i.e. OMPL's state-validity-checking
resolution (a fraction of the space's maximum extent :math:`\\sqrt{\\sum_j r_j^2}`) is set to

.. math:: \\rho_{OMPL} = \\frac{\\text{resolution} \\cdot \\min_j r_j}{\\sqrt{\\sum_j r_j^2}}.

``PlannerData`` has no edge-weight accessor, so edge costs are recomputed as joint-space lengths.

Examples:
    >>> import numpy as np
    >>> from torchrl_grmpn.domains.baxter.scene import random_scene
    >>> pos, edges, cost = ompl_prm_star(random_scene(np.random.default_rng(0)), 30, seed=0)
    >>> pos.shape
    (30, 7)
"""
from __future__ import annotations

import logging
from typing import Tuple

import numpy as np

from torchrl_grmpn.domains.baxter.fcl_checker import FCLChecker
from torchrl_grmpn.domains.baxter.scene import Scene

__all__ = ["ompl_prm_star"]

log = logging.getLogger(__name__)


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
    from ompl import base as ob, geometric as og, util as ou

    if num_nodes < 2:
        raise ValueError(f"num_nodes must be >= 2, got {num_nodes}")
    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    ou.RNG.setSeed(int(seed) + 1)  # OMPL treats seed 0 as "not set"
    chk = checker if checker is not None else FCLChecker(scene)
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
        from torchrl_grmpn.domains.baxter.prm import prm_star_k

        def state(q):
            st = space.allocState()
            for j in range(7):
                st[j] = float(q[j])
            return st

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
