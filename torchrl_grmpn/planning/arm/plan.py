r"""Plan a Baxter right-arm motion with a learned graph planner, checked exactly and set beside baselines.

:func:`plan_arm_motion` answers one query ``start -> goal`` (7 joint angles each) in a
:class:`~torchrl_grmpn.domains.baxter.scene.Scene`:

1. **roadmap** (:mod:`~torchrl_grmpn.planning.arm.roadmap`): a batched PRM*
   (:func:`~torchrl_grmpn.domains.baxter.prm.batched_prm`, the torch checker) of ``num_nodes`` configurations
   with the start as node 0 and the goal as node 1; edge costs are joint-space lengths
   :math:`c_{ij} = \lVert q_j - q_i \rVert_2`;
2. **learned plan**: the planner runs once on the roadmap's graph batch (goal node 1; it never sees the
   expert labels) and its greedy policy is followed from node 0,

   .. math:: v_{t+1} = \mathcal N(v_t)\bigl[\arg\max_k \ell_{v_t k}\bigr], \qquad v_0 = 0,

   until the goal, a dead end or a revisit (:func:`~torchrl_grmpn.graphs.greedy_walk`;
   :mod:`~torchrl_grmpn.planning.arm.rollout`);
3. **exact check** (:mod:`~torchrl_grmpn.planning.arm.check`): every state of the joint path at the edge resolution
   (:func:`~torchrl_grmpn.domains.baxter.prm.motion_states`: each joint moves at most ``resolution`` of
   its range between checked states) goes through the FCL checker
   (:class:`~torchrl_grmpn.domains.baxter.fcl_checker.FCLChecker`);
4. **baselines** (:mod:`~torchrl_grmpn.planning.arm.baselines`): Dijkstra on the same roadmap (the scipy expert of
   :func:`~torchrl_grmpn.graphs.with_expert`) and, optionally, OMPL's PRM* solving the same query with
   the FCL validity checker in a wall-time budget
   (:func:`~torchrl_grmpn.domains.baxter.ompl_expert.ompl_prm_star_solve`).

Every reported cost is the float64 joint-space length of a path :math:`q_0, \dots, q_{T-1}`,

.. math:: C = \sum_{t=0}^{T-2} \lVert q_{t+1} - q_t \rVert_2 ,

and ``excess`` is :math:`C_{ours} - C_{Dijkstra}` (``inf`` when the goal is not reached).

Also here: :func:`format_arm_plan` (the comparison table). Elsewhere:
:func:`~torchrl_grmpn.planning.arm.inputs.random_free_configuration` (a collision-free configuration for
examples), :func:`~torchrl_grmpn.domains.baxter.scene_file.save_scene` /
:func:`~torchrl_grmpn.domains.baxter.scene_file.load_scene` (a scene as a JSON file).

Shapes:
    - ``start``, ``goal``: ``[7]``; :attr:`ArmPlan.path`: ``[T, 7]`` float64; the planner's graph batch
      ``batch_size=[1]`` with ``N = num_nodes`` nodes and its ``"logits"`` ``[1, N, K]``.

Examples:
    >>> import numpy as np
    >>> import torchrl_grmpn as tg
    >>> from torchrl_grmpn.domains.baxter.scene import random_scene
    >>> scene = random_scene(np.random.default_rng(0))
    >>> rng = np.random.default_rng(1)
    >>> start, goal = random_free_configuration(scene, rng), random_free_configuration(scene, rng)
    >>> net = tg.modules.GrMPN(variant="gat", hidden=8, steps=3, pos_dim=7, node_inputs="config")
    >>> res = plan_arm_motion(net, scene, start, goal, num_nodes=60, ompl=False, fallback="dijkstra")
    >>> res.path.shape[1], res.nodes[0], res.nodes[-1], res.collision_free, res.num_nodes
    (7, 0, 1, True, 60)
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from torchrl_grmpn.domains.baxter.checkers import fcl_checker
from torchrl_grmpn.domains.baxter.scene import Scene
from torchrl_grmpn.planning.arm.baselines import dijkstra_path, ompl_solution
from torchrl_grmpn.planning.arm.check import checked_states
from torchrl_grmpn.planning.arm.inputs import (Configuration, _as_rng, _check_steps, _configuration, _positive_int,
                                                random_free_configuration)
from torchrl_grmpn.planning.arm.roadmap import _not_connected, query_roadmap
from torchrl_grmpn.planning.arm.rollout import learned_rollout

__all__ = ["ArmPlan", "plan_arm_motion", "format_arm_plan"]

log = logging.getLogger(__name__)

_FALLBACKS = (None, "dijkstra")


@dataclass(frozen=True)
class ArmPlan:
    """The result of :func:`plan_arm_motion`.

    ``path``, ``nodes``, ``reached``, ``collision_free``, ``cost`` and ``excess`` describe the motion
    returned: the learned planner's, or Dijkstra's when ``fallback == "dijkstra"`` (the learned one missed
    the goal or collided under FCL and ``plan_arm_motion(..., fallback="dijkstra")`` replaced it).

    Attributes:
        path: ``[T, 7]`` joint configurations along the motion (row 0 the start; the goal last if reached).
        nodes: the roadmap node of every row of ``path`` (0 the start, 1 the goal).
        reached: whether the motion ends at the goal.
        collision_free: whether every state of the motion at the edge resolution is free under FCL.
        learned_reached, learned_collision_free: the same two of the learned planner's own motion (equal to
            ``reached`` and ``collision_free`` unless Dijkstra's replaced it).
        cost: joint-space length of ``path``.
        dijkstra_cost: joint-space length of Dijkstra's path on the same roadmap.
        excess: ``cost - dijkstra_cost`` (``inf`` when not reached).
        plan_time_s: the planner's forward pass plus the greedy rollout.
        roadmap_time_s: putting the scene into the torch checker, PRM* and the graph batch.
        dijkstra_time_s: the expert's cost-to-go (scipy Dijkstra from the goal) and the path read-out.
        check_time_s: the FCL check of the returned motion.
        ompl_cost: length of OMPL PRM*'s raw (not simplified) solution; ``inf``: none within the budget;
            ``None``: OMPL not run.
        ompl_time_s: wall time of OMPL's ``solve`` (``None``: not run).
        ompl_milestones: OMPL's roadmap size when its budget ran out (``None``: not run).
        steps: processing steps the planner ran (``None`` for a module that does not say).
        num_nodes: roadmap nodes.
        num_edges: undirected roadmap edges (each is two slots of the graph batch).
        checked_states: states of ``path`` the FCL check looked at (nodes included).
        dijkstra_path: ``[T', 7]`` Dijkstra's motion; dijkstra_nodes: its roadmap nodes.
        ompl_path: ``[T'', 7]`` OMPL's raw solution, or ``None``.
        fallback: ``None`` (the learned motion) or ``"dijkstra"`` (Dijkstra's, replacing a failed learned one).
        learned_looped: the learned planner's greedy walk circled (it stops before the repeat,
            :func:`torchrl_grmpn.graphs.greedy_walk`: a returned motion never circles).
    """

    path: np.ndarray
    nodes: list[int]
    reached: bool
    collision_free: bool
    learned_reached: bool
    learned_collision_free: bool
    cost: float
    dijkstra_cost: float
    excess: float
    plan_time_s: float
    roadmap_time_s: float
    dijkstra_time_s: float
    check_time_s: float
    ompl_cost: float | None
    ompl_time_s: float | None
    ompl_milestones: int | None
    steps: int | None
    num_nodes: int
    num_edges: int
    checked_states: int
    dijkstra_path: np.ndarray
    dijkstra_nodes: list[int]
    ompl_path: np.ndarray | None = None
    fallback: str | None = None
    learned_looped: bool = False

    @property
    def success(self) -> bool:
        """The returned motion reaches the goal and is collision-free."""
        return bool(self.reached and self.collision_free)

    def summary(self) -> dict[str, Any]:
        """The scalar fields (no paths) as plain Python values, e.g. for JSON."""
        keys = ("reached", "collision_free", "learned_reached", "learned_collision_free", "cost", "dijkstra_cost",
                "excess", "plan_time_s", "roadmap_time_s",
                "dijkstra_time_s", "check_time_s", "ompl_cost", "ompl_time_s", "ompl_milestones", "steps",
                "num_nodes", "num_edges", "checked_states", "fallback", "learned_looped")
        return {"nodes": list(self.nodes), **{k: getattr(self, k) for k in keys}}


def _length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=-1).sum()) if len(path) > 1 else 0.0


# ---------------------------------------------------------------------------------------------- planning
def plan_arm_motion(
    net: Callable,
    scene: Scene,
    start: Configuration,
    goal: Configuration,
    *,
    num_nodes: int = 1200,
    seed: int | np.random.Generator = 0,
    steps: int | str | None = "auto",
    anytime: bool | None = True,
    k: int | None = None,
    resolution: float = 0.01,
    ompl: bool = True,
    ompl_time: float = 10.0,
    fallback: str | None = None,
    device: str = "cpu",
) -> ArmPlan:
    r"""Plan Baxter's right arm from ``start`` to ``goal`` in ``scene`` with the planner ``net``.

    Builds a PRM* roadmap holding ``start`` (node 0) and ``goal`` (node 1), plans on it with ``net`` and
    follows the greedy policy, checks the motion with FCL at the edge resolution, and measures the
    same query with Dijkstra on the roadmap and (``ompl=True``) OMPL's PRM* in ``ompl_time`` seconds
    (see the module docstring for the math).

    Args:
        net: a planner: a :class:`~torchrl_grmpn.modules.base.PlannerModule` (called with ``steps``,
            ``anytime`` and ``history=False``), or any module that reads a graph batch and writes
            ``"logits"`` ``[1, N, K]``.
        scene: the obstacles.
        start, goal: ``[7]`` joint angles, within the joint limits and collision-free (FCL).
        num_nodes: roadmap nodes, start and goal included.
        seed: an int or a numpy generator; the roadmap's samples and OMPL's seed come from it.
        steps: the planner's processing steps (an int, ``"auto"`` from the graph, ``None``: its default).
        anytime: keep at every node the best move any step found (``None``: the planner's default).
        k: PRM* neighbours (default :func:`~torchrl_grmpn.domains.baxter.prm.prm_star_k`).
        resolution: edge checking step as a fraction of each joint's range (roadmap and FCL check).
        ompl: also solve the query with OMPL's PRM* (FCL validity checker).
        ompl_time: OMPL's wall-time budget in seconds (PRM* is anytime and uses all of it).
        fallback: ``None``, or ``"dijkstra"``: return Dijkstra's motion (flagged in
            :attr:`ArmPlan.fallback`) when the learned one misses the goal or collides under FCL.
        device: device of the torch collision checker (the planner runs on its own parameters' device).

    Returns:
        An :class:`ArmPlan`.

    Raises:
        TypeError, ValueError: bad arguments (each names its argument): ``start``/``goal`` not 7 finite
            numbers within the joint limits, or in collision; start and goal not connected in the
            roadmap (more nodes may connect them).

    Shapes:
        - ``start``, ``goal``: ``[7]``; returns ``path [T, 7]``, ``nodes [T]``.

    Examples:
        >>> import numpy as np
        >>> from torchrl_grmpn.domains.baxter.scene import random_scene
        >>> plan_arm_motion(lambda td: td, random_scene(np.random.default_rng(0)), np.zeros(6), np.zeros(7))
        Traceback (most recent call last):
        ...
        ValueError: start must hold 7 joint angles (shape (7,)), got shape (6,)
    """
    if not callable(net):
        raise TypeError(f"net must be a planner module (callable on a graph batch), got {type(net).__name__}")
    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    fcl = fcl_checker(scene)
    arm = fcl.arm
    q_start, q_goal = _configuration(start, "start", arm), _configuration(goal, "goal", arm)
    num_nodes = _positive_int(num_nodes, "num_nodes", 2)
    if k is not None:
        k = _positive_int(k, "k", 1)
    _check_steps(steps)
    if not isinstance(resolution, (int, float, np.floating)) or isinstance(resolution, bool) or not 0 < resolution <= 1:
        raise ValueError(f"resolution must be a number in (0, 1], got {resolution!r}")
    if fallback not in _FALLBACKS:
        raise ValueError(f"fallback must be None or 'dijkstra', got {fallback!r}")
    if ompl and (isinstance(ompl_time, bool) or not isinstance(ompl_time, (int, float, np.floating))
                 or not math.isfinite(ompl_time) or ompl_time <= 0):
        raise ValueError(f"ompl_time must be a positive number of seconds, got {ompl_time!r}")
    rng = _as_rng(seed)
    for name, q in (("start", q_start), ("goal", q_goal)):
        if fcl.check(q[None])[0]:
            raise ValueError(f"{name} is in collision (FCL) in this scene")

    # 1. the roadmap and its graph batch
    roadmap = query_roadmap(scene, q_start, q_goal, num_nodes, rng, k=k, resolution=resolution, device=device)
    pos, edges, td, roadmap_time = roadmap.pos, roadmap.edges, roadmap.graph, roadmap.time_s

    # 2. Dijkstra on the same roadmap (also tells whether start and goal are connected)
    opt, dijkstra_time = dijkstra_path(td)
    if opt is None:
        raise ValueError(_not_connected(roadmap.checker, pos, edges))
    opt_path = pos[opt]
    opt_cost = _length(opt_path)

    # 3. the learned plan: one forward pass, then the greedy rollout from node 0
    nodes, reached, plan_time, ran, looped = learned_rollout(net, td, steps=steps, anytime=anytime)

    # 4. the exact check
    t0 = time.perf_counter()
    states, free = checked_states(fcl, pos[nodes], resolution)
    used, learned = None, (bool(reached), free)
    if fallback == "dijkstra" and not (reached and free):
        log.info("learned motion %s: Dijkstra's replaces it",
                 "collides" if reached else "loops" if looped else "misses the goal")
        nodes, reached, used = list(opt), True, "dijkstra"
        states, free = checked_states(fcl, opt_path, resolution)
    check_time = time.perf_counter() - t0
    if not free:
        log.warning("the planned motion collides under FCL")
    path = pos[nodes]
    c = _length(path)

    # 5. OMPL PRM* on the same query
    o_cost = o_time = o_path = o_ms = None
    if ompl:
        o_cost, o_time, o_path, o_ms = ompl_solution(scene, q_start, q_goal, ompl_time=ompl_time, rng=rng,
                                                     resolution=resolution, checker=fcl)
    return ArmPlan(
        path=path, nodes=[int(v) for v in nodes], reached=bool(reached), collision_free=free,
        learned_reached=learned[0], learned_collision_free=learned[1], cost=c,
        dijkstra_cost=opt_cost, excess=c - opt_cost if reached else float("inf"), plan_time_s=plan_time,
        roadmap_time_s=roadmap_time, dijkstra_time_s=dijkstra_time, check_time_s=check_time,
        ompl_cost=o_cost, ompl_time_s=o_time, ompl_milestones=o_ms, steps=ran, num_nodes=len(pos),
        num_edges=len(edges) // 2, checked_states=len(states), dijkstra_path=opt_path,
        dijkstra_nodes=[int(v) for v in opt], ompl_path=o_path, fallback=used, learned_looped=bool(looped),
    )


def _num(v: float | None, fmt: str = ".4f") -> str:
    if v is None:
        return "-"
    return "inf" if math.isinf(v) else format(v, fmt)


def format_arm_plan(res: ArmPlan) -> str:
    """A markdown table of the learned planner beside Dijkstra (same roadmap) and OMPL PRM* (same query).

    ``time [s]``: the learned planner's forward pass and rollout; Dijkstra's expert; OMPL's ``solve``
    (the roadmap's build time is on the Dijkstra row's note: both share it).

    Examples:
        >>> r = ArmPlan(path=np.zeros((2, 7)), nodes=[0, 1], reached=True, collision_free=True,
        ...             learned_reached=True, learned_collision_free=True, cost=1.0, dijkstra_cost=1.0,
        ...             excess=0.0, plan_time_s=0.1, roadmap_time_s=2.0, dijkstra_time_s=0.01, check_time_s=0.02,
        ...             ompl_cost=None, ompl_time_s=None, ompl_milestones=None, steps=5, num_nodes=60,
        ...             num_edges=400, checked_states=12, dijkstra_path=np.zeros((2, 7)), dijkstra_nodes=[0, 1])
        >>> print(format_arm_plan(r).splitlines()[2])
        | ours | 1.0000 | +0.0000 | 0.100 | reached, collision-free (FCL), 5 steps |
    """
    learned = res.fallback is None
    ours = "reached" if res.learned_reached else "goal not reached"
    ours += ", collision-free (FCL)" if res.learned_collision_free else ", COLLIDES (FCL)"
    if not learned:
        ours += (f"; returned {res.fallback.capitalize()}'s motion instead, "
                 + ("collision-free (FCL)" if res.collision_free else "which COLLIDES (FCL)"))
    if res.steps is not None:
        ours += f", {res.steps} steps"
    shown = learned and res.reached
    rows = [("ours", _num(res.cost) if shown else "-", f"{res.excess:+.4f}" if shown else "-",
             _num(res.plan_time_s, ".3f"), ours),
            ("Dijkstra", _num(res.dijkstra_cost), "+0.0000", _num(res.dijkstra_time_s, ".3f"),
             f"same roadmap: {res.num_nodes} nodes, {res.num_edges} edges, built in {res.roadmap_time_s:.2f} s")]
    if res.ompl_time_s is not None:
        solved = res.ompl_cost is not None and math.isfinite(res.ompl_cost)
        rows.append(("OMPL PRM*", _num(res.ompl_cost) if solved else "-",
                     f"{res.ompl_cost - res.dijkstra_cost:+.4f}" if solved else "-", _num(res.ompl_time_s, ".3f"),
                     (f"raw solution, {res.ompl_milestones} milestones" if solved
                      else f"no solution in the budget ({res.ompl_milestones} milestones)")))
    lines = ["| planner | cost | excess | time [s] | note |", "|---|---|---|---|---|"]
    lines += [f"| {' | '.join(r)} |" for r in rows]
    return "\n".join(lines)


