r"""Plan a Baxter right-arm motion with a learned graph planner, checked exactly and set beside baselines.

:func:`plan_arm_motion` answers one query ``start -> goal`` (7 joint angles each) in a
:class:`~torchrl_grmpn.domains.baxter.scene.Scene`:

1. **roadmap**: a batched PRM* (:func:`~torchrl_grmpn.domains.baxter.prm.batched_prm`, the torch
   checker) of ``num_nodes`` configurations with the start as node 0 and the goal as node 1; edge costs
   are joint-space lengths :math:`c_{ij} = \lVert q_j - q_i \rVert_2`;
2. **learned plan**: the planner runs once on the roadmap's graph batch (goal node 1; it never sees the
   expert labels) and its greedy policy is followed from node 0,

   .. math:: v_{t+1} = \mathcal N(v_t)\bigl[\arg\max_k \ell_{v_t k}\bigr], \qquad v_0 = 0,

   until the goal, a dead end or a revisit (:func:`~torchrl_grmpn.graphs.greedy_walk`);
3. **exact check**: every state of the joint path at the edge resolution
   (:func:`~torchrl_grmpn.domains.baxter.prm.motion_states`: each joint moves at most ``resolution`` of
   its range between checked states) goes through the FCL checker
   (:class:`~torchrl_grmpn.domains.baxter.fcl_checker.FCLChecker`);
4. **baselines**: Dijkstra on the same roadmap (the scipy expert of
   :func:`~torchrl_grmpn.graphs.with_expert`) and, optionally, OMPL's PRM* solving the same query with
   the FCL validity checker in a wall-time budget
   (:func:`~torchrl_grmpn.domains.baxter.ompl_expert.ompl_prm_star_solve`).

Every reported cost is the float64 joint-space length of a path :math:`q_0, \dots, q_{T-1}`,

.. math:: C = \sum_{t=0}^{T-2} \lVert q_{t+1} - q_t \rVert_2 ,

and ``excess`` is :math:`C_{ours} - C_{Dijkstra}` (``inf`` when the goal is not reached).

Also here: :func:`random_free_configuration` (a collision-free configuration for examples),
:func:`save_scene` / :func:`load_scene` (a scene as a JSON file), :func:`path_is_collision_free` and
:func:`format_arm_plan` (the comparison table).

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

import json
import logging
import math
import os
import pathlib
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Sequence, Union

import numpy as np
import torch
from tensordict import TensorDictBase

from torchrl_grmpn import graphs as G
from torchrl_grmpn.domains.baxter.scene import Scene
from torchrl_grmpn.graphs import keys as K

if TYPE_CHECKING:
    from torchrl_grmpn.domains.baxter.fcl_checker import FCLChecker

#: 7 joint angles (radians, ``right_s0 ... right_w2``): a sequence, an array or a tensor
Configuration = Union[Sequence[float], np.ndarray, torch.Tensor]

__all__ = [
    "ArmPlan",
    "plan_arm_motion",
    "path_is_collision_free",
    "random_free_configuration",
    "format_arm_plan",
    "save_scene",
    "load_scene",
    "SCENE_FORMAT",
    "Configuration",
]

log = logging.getLogger(__name__)

#: the ``"format"`` entry of a scene JSON file (:func:`save_scene`)
SCENE_FORMAT = "grmpn-baxter-scene/1"
_SCENE_FIELDS = ("box_center", "box_half", "box_yaw", "cyl_center", "cyl_radius", "cyl_half")
_FALLBACKS = (None, "dijkstra")
_FCL: list = []  # one FCLChecker per process (its scene is replaced per call)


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
        keys = ("reached", "collision_free", "learned_reached", "learned_collision_free", "cost", "dijkstra_cost", "excess", "plan_time_s", "roadmap_time_s",
                "dijkstra_time_s", "check_time_s", "ompl_cost", "ompl_time_s", "ompl_milestones", "steps",
                "num_nodes", "num_edges", "checked_states", "fallback", "learned_looped")
        return {"nodes": list(self.nodes), **{k: getattr(self, k) for k in keys}}


# ---------------------------------------------------------------------------------------------- checkers
def _torch_checker(scene: Scene, device: str, *, force: bool = False):
    """The process's cached torch checker on ``device`` (shared with the ``"baxter"`` generator), holding ``scene``."""
    from torchrl_grmpn.domains.baxter.generator import _torch_checker as cached

    chk = cached(str(device))
    if force or chk.scene is not scene:
        chk.set_scene(scene)
    return chk


def _fcl_checker(scene: Scene):
    from torchrl_grmpn.domains.baxter.fcl_checker import FCLChecker

    if not _FCL:
        _FCL.append(FCLChecker(scene))
    chk = _FCL[0]
    if chk.scene is not scene:
        chk.set_scene(scene)
    return chk


def path_is_collision_free(checker: FCLChecker, path: np.ndarray | Sequence[Configuration],
                           resolution: float = 0.01) -> bool:
    """Whether the joint-space polyline ``path`` is free under ``checker`` at the edge resolution.

    Checks every state of :func:`~torchrl_grmpn.domains.baxter.prm.motion_states` (the path's nodes and the
    interior states the roadmap's edge validation checks: each joint moves at most ``resolution`` of its
    range :math:`r_j` between consecutive states).

    Args:
        checker: an :class:`~torchrl_grmpn.domains.baxter.fcl_checker.FCLChecker` (anything with
            ``check(q [B, 7]) -> [B]`` bool and an ``arm``).
        path: ``[T, 7]`` configurations.
        resolution: the checking step as a fraction of each joint's range.

    Examples:
        >>> import numpy as np
        >>> from torchrl_grmpn.domains.baxter.fcl_checker import FCLChecker
        >>> from torchrl_grmpn.domains.baxter.scene import random_scene
        >>> chk = FCLChecker(random_scene(np.random.default_rng(0)))
        >>> path_is_collision_free(chk, np.zeros((2, 7)))
        True
    """
    from torchrl_grmpn.domains.baxter.prm import motion_states

    states = motion_states(path, checker.arm.joint_range, resolution)
    return not bool(np.asarray(checker.check(states)).any())


# ---------------------------------------------------------------------------------------------- inputs
def _as_rng(seed) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed must be an int or a numpy.random.Generator, got {type(seed).__name__}")
    return np.random.default_rng(int(seed))


def _configuration(q, name: str, arm) -> np.ndarray:
    """``q`` as a float64 ``[7]`` within ``arm``'s joint limits, or a ``TypeError`` / ``ValueError`` naming ``name``."""
    if isinstance(q, (str, bytes)) or q is None:
        raise TypeError(f"{name} must be 7 joint angles (a sequence or an array of numbers), got {type(q).__name__}")
    try:
        a = np.asarray(q.detach().cpu() if torch.is_tensor(q) else q)
    except (TypeError, ValueError) as err:
        raise TypeError(f"{name} must be 7 joint angles, got {type(q).__name__} ({err})") from None
    if a.dtype == bool or not (np.issubdtype(a.dtype, np.number)):
        raise TypeError(f"{name} must hold numbers, got dtype {a.dtype}")
    if np.iscomplexobj(a):
        raise TypeError(f"{name} must hold real numbers, got dtype {a.dtype}")
    if a.shape != (7,):
        raise ValueError(f"{name} must hold 7 joint angles (shape (7,)), got shape {a.shape}")
    a = a.astype(np.float64)
    bad = np.flatnonzero(~np.isfinite(a))
    if len(bad):
        raise ValueError(f"{name} has non-finite joint angles at {bad.tolist()}: {a[bad].tolist()}")
    out = np.flatnonzero((a < arm.lower) | (a > arm.upper))
    if len(out):
        j = int(out[0])
        more = f" (and {len(out) - 1} more joints)" if len(out) > 1 else ""
        raise ValueError(f"{name}: joint {j} ({arm.joint_names[j]}) = {a[j]:.4f} is outside its limits "
                         f"[{arm.lower[j]:.4f}, {arm.upper[j]:.4f}]{more}")
    return a


def _positive_int(value, name: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an int, got {type(value).__name__}")
    if value < low:
        raise ValueError(f"{name} must be >= {low}, got {value}")
    return int(value)


def _check_steps(steps) -> None:
    if steps is None or steps == "auto":
        return
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"steps must be a positive int, 'auto' or None, got {steps!r}")


def _length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=-1).sum()) if len(path) > 1 else 0.0


def _net_device(net) -> torch.device:
    if isinstance(net, torch.nn.Module):
        for p in net.parameters():
            return p.device
    return torch.device("cpu")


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
    from torchrl_grmpn.domains.baxter.prm import batched_prm, motion_states
    from torchrl_grmpn.modules.base import PlannerModule

    if not callable(net):
        raise TypeError(f"net must be a planner module (callable on a graph batch), got {type(net).__name__}")
    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    fcl = _fcl_checker(scene)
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
    t0 = time.perf_counter()
    chk = _torch_checker(scene, device, force=True)
    pos, edges, cost = batched_prm(chk, num_nodes, rng, k=k, resolution=resolution, fixed=np.stack([q_start, q_goal]))
    td = G.from_edge_list(edges, len(pos), cost=cost, pos=pos, goal=1)
    roadmap_time = time.perf_counter() - t0
    log.info("roadmap: %d nodes, %d edges in %.2f s", len(pos), len(edges) // 2, roadmap_time)

    # 2. Dijkstra on the same roadmap (also tells whether start and goal are connected)
    t0 = time.perf_counter()
    expert = G.with_expert(td.clone())
    opt = G.shortest_path(expert, 0)
    dijkstra_time = time.perf_counter() - t0
    if opt is None:
        raise ValueError(_not_connected(chk, pos, edges))
    opt_path = pos[opt]
    opt_cost = _length(opt_path)

    # 3. the learned plan: one forward pass, then the greedy rollout from node 0
    call: dict[str, Any] = {}
    if isinstance(net, PlannerModule):
        call["history"] = False
        if steps is not None:
            call["steps"] = steps
        if anytime is not None:
            call["anytime"] = bool(anytime)
    dev = _net_device(net)
    inp = td.clone().to(dev)
    t0 = time.perf_counter()
    with torch.no_grad():
        out = net(inp, **call)
        if not isinstance(out, TensorDictBase) or K.LOGITS not in out.keys():
            raise TypeError(f"net must return the graph batch with {K.LOGITS!r} [1, N, K] written into it, "
                            f"got {type(out).__name__}" + (" without it" if isinstance(out, TensorDictBase) else ""))
        logits = out.get(K.LOGITS).to("cpu")
    if logits.shape != td.get(K.NBR).shape:
        raise ValueError(f"net's {K.LOGITS!r} have shape {list(logits.shape)}, the roadmap's slots "
                         f"{list(td.get(K.NBR).shape)}")
    nodes, _, reached, looped = G.greedy_walk(logits, td, 0)
    plan_time = time.perf_counter() - t0
    ran = net.last_steps if isinstance(net, PlannerModule) else None
    log.info("planner: %s in %.3f s (%s steps)", "reached" if reached else "loops" if looped else "missed",
             plan_time, ran)

    # 4. the exact check
    t0 = time.perf_counter()
    states = motion_states(pos[nodes], arm.joint_range, resolution)
    free = not bool(fcl.check(states).any())
    used, learned = None, (bool(reached), free)
    if fallback == "dijkstra" and not (reached and free):
        log.info("learned motion %s: Dijkstra's replaces it",
                 "collides" if reached else "loops" if looped else "misses the goal")
        nodes, reached, used = list(opt), True, "dijkstra"
        states = motion_states(opt_path, arm.joint_range, resolution)
        free = not bool(fcl.check(states).any())
    check_time = time.perf_counter() - t0
    if not free:
        log.warning("the planned motion collides under FCL")
    path = pos[nodes]
    c = _length(path)

    # 5. OMPL PRM* on the same query
    o_cost = o_time = o_path = o_ms = None
    if ompl:
        from torchrl_grmpn.domains.baxter.ompl_expert import ompl_prm_star_solve

        sol = ompl_prm_star_solve(scene, q_start, q_goal, time_limit=float(ompl_time),
                                  seed=int(rng.integers(2**31 - 1)), resolution=resolution, checker=fcl)
        o_cost, o_time, o_path, o_ms = sol.cost, sol.time_s, sol.path, sol.milestones
        log.info("OMPL PRM*: %s in %.2f s (%d milestones)", "cost %.4f" % o_cost if sol.solved else "no solution",
                 o_time, o_ms)
    return ArmPlan(
        path=path, nodes=[int(v) for v in nodes], reached=bool(reached), collision_free=free,
        learned_reached=learned[0], learned_collision_free=learned[1], cost=c,
        dijkstra_cost=opt_cost, excess=c - opt_cost if reached else float("inf"), plan_time_s=plan_time,
        roadmap_time_s=roadmap_time, dijkstra_time_s=dijkstra_time, check_time_s=check_time,
        ompl_cost=o_cost, ompl_time_s=o_time, ompl_milestones=o_ms, steps=ran, num_nodes=len(pos),
        num_edges=len(edges) // 2, checked_states=len(states), dijkstra_path=opt_path,
        dijkstra_nodes=[int(v) for v in opt], ompl_path=o_path, fallback=used, learned_looped=bool(looped),
    )


def _not_connected(chk, pos: np.ndarray, edges: np.ndarray) -> str:
    """Why start (node 0) and goal (node 1) share no roadmap path, and what may help."""
    text = f"start and goal are not connected in the {len(pos)}-node roadmap (no collision-free roadmap path joins them)"
    degree = np.bincount(edges[:, 0], minlength=len(pos)) if len(edges) else np.zeros(len(pos), dtype=np.int64)
    flagged = chk.check(torch.as_tensor(pos[:2])).cpu().numpy()
    for i, name in enumerate(("start", "goal")):
        if flagged[i]:
            text += (f"; {name} is free under FCL but the roadmap's conservative torch checker calls it colliding "
                     f"(its edges are likely blocked): move it away from the obstacles")
        elif degree[i] == 0:
            text += f"; {name} has no roadmap edge"
    return text + f"; build a larger roadmap, e.g. num_nodes={2 * len(pos)}"


def random_free_configuration(scene: Scene, rng: int | np.random.Generator, *, device: str = "cpu",
                              max_tries: int = 100) -> np.ndarray:
    """A configuration drawn uniformly within the joint limits until it is free in ``scene``.

    Free means free under FCL *and* under the (conservative) torch checker the roadmap is built with, so
    that the roadmap can connect it. Draws batches of 64; ``max_tries`` batches at most.

    Shapes:
        - returns ``[7]`` float64.

    Examples:
        >>> import numpy as np
        >>> from torchrl_grmpn.domains.baxter.scene import random_scene
        >>> random_free_configuration(random_scene(np.random.default_rng(0)), 0).shape
        (7,)
    """
    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    rng = _as_rng(rng)
    fcl = _fcl_checker(scene)
    chk = _torch_checker(scene, device)
    for _ in range(_positive_int(max_tries, "max_tries", 1)):
        q = fcl.arm.sample(64, rng)
        ok = ~chk.check(torch.from_numpy(q)).cpu().numpy()
        for i in np.flatnonzero(ok):
            if not fcl.check(q[i : i + 1])[0]:
                return q[i]
    raise RuntimeError(f"no collision-free configuration in {64 * max_tries} draws (scene too cluttered?)")


# ---------------------------------------------------------------------------------------------- reports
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


def save_scene(scene: Scene, path: str | os.PathLike) -> pathlib.Path:
    """Write ``scene`` as a JSON file (atomically): ``{"format": SCENE_FORMAT, "box_center": [[x, y, z], ...], ...}``.

    Examples:
        >>> import tempfile, numpy as np
        >>> from torchrl_grmpn.domains.baxter.scene import random_scene
        >>> s = random_scene(np.random.default_rng(0))
        >>> with tempfile.TemporaryDirectory() as d:
        ...     np.array_equal(load_scene(save_scene(s, f"{d}/scene.json")).box_half, s.box_half)
        True
    """
    from torchrl_grmpn.data.atomic import write_json_atomic

    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    obj = {"format": SCENE_FORMAT}
    obj.update({k: np.asarray(getattr(scene, k), dtype=np.float64).tolist() for k in _SCENE_FIELDS})
    write_json_atomic(path, obj, sort_keys=False)
    return pathlib.Path(path)


def load_scene(path: str | os.PathLike) -> Scene:
    """Read a scene written by :func:`save_scene`; a ``ValueError`` naming the file when it is not one."""
    path = pathlib.Path(path)
    try:
        obj = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"scene file {str(path)!r} is not JSON ({err})") from None
    if not isinstance(obj, dict) or obj.get("format") != SCENE_FORMAT:
        raise ValueError(f"scene file {str(path)!r} is not a {SCENE_FORMAT} file (no matching 'format' entry)")
    missing = [k for k in _SCENE_FIELDS if k not in obj]
    if missing:
        raise ValueError(f"scene file {str(path)!r} lacks {missing}")
    shapes = {"box_center": (-1, 3), "box_half": (-1, 3), "box_yaw": (-1,), "cyl_center": (-1, 3),
              "cyl_radius": (-1,), "cyl_half": (-1,)}
    arrays = {}
    for k in _SCENE_FIELDS:
        try:
            a = np.asarray(obj[k], dtype=np.float64).reshape(shapes[k])
        except (TypeError, ValueError) as err:
            raise ValueError(f"scene file {str(path)!r}: {k} is not a numeric array of shape {shapes[k]} "
                             f"({err})") from None
        if not np.isfinite(a).all():
            raise ValueError(f"scene file {str(path)!r}: {k} has non-finite values")
        arrays[k] = a
    if not (len(arrays["box_center"]) == len(arrays["box_half"]) == len(arrays["box_yaw"])
            and len(arrays["cyl_center"]) == len(arrays["cyl_radius"]) == len(arrays["cyl_half"])):
        raise ValueError(f"scene file {str(path)!r}: box or cylinder arrays disagree in length")
    return Scene(**arrays)

