r"""Planning metrics on a model's neighbour-slot logits: Acc, Succ, Diff (two conventions), %Opt.

Notation. For a graph with goal :math:`g`, :math:`d(i)` is the optimal cost-to-go (Dijkstra) and
:math:`\pi(i) = \arg\max_k \ell_{ik}` the greedy slot of node :math:`i` under the slot logits
:math:`\ell` (``-inf`` on padded or missing slots). Every metric is **pooled over all nodes of all
graphs** of the batch (never a mean of per-graph or per-batch means).

*Acc* — over the evaluated nodes :math:`\mathcal{A}` (by default every real non-goal node with
:math:`d(i) < \infty`; with ``nodes="demo"`` the nodes of ``("demo","mask")`` among them):

.. math::
    \mathrm{Acc} = \frac{1}{|\mathcal{A}|} \sum_{i \in \mathcal{A}}
        \mathbb{1}\big[\pi(i) \in \mathcal{O}(i)\big],

where :math:`\mathcal{O}(i)` is the set of every optimal slot (ties within a relative
:data:`~torchrl_grmpn.graphs.expert.TIE_RTOL` count), except a tied move that closes a cycle of tied
moves: where zero-cost edges tie two nodes' cost-to-go, each may point at the other, every move on the
cycle is optimal and the walk still circles. A node whose optimal greedy moves lead round such a cycle
back to itself counts as wrong (:func:`~torchrl_grmpn.graphs.hops.policy_loops` on the greedy moves that
are optimal); with positive costs no cycle of optimal moves exists and this changes nothing.

*Greedy rollouts* start at every real non-goal node :math:`s` with :math:`d(s) < \infty` (the set
:math:`\mathcal{S}`), all of them at once, and follow :math:`\pi` for at most ``max_steps`` steps
(default ``N``). A rollout stops when it reaches the goal, picks a padded slot (stuck) or runs out of
steps. A rollout *loops* when its walk enters a cycle without the goal (it would circle forever, at
any ``max_steps``); ``evaluate`` reports the share of such starts as ``"loops"``. :math:`C_s` is the
cost walked until the goal is first reached and :math:`e_s = C_s - d(s)` its excess. Success:

.. math::
    \mathrm{succ}(s) = \mathbb{1}[\text{goal reached}] \cdot \mathbb{1}[e_s \le \tau],
    \qquad \mathrm{Succ} = \frac{1}{|\mathcal{S}|} \sum_{s \in \mathcal{S}} \mathrm{succ}(s),

with threshold :math:`\tau` (3.0 on lattices, 0.1 on irregular graphs in the original evaluation).
With ``starts="demo"`` :math:`\mathcal{S}` keeps only the nodes of the demonstration paths (a test
set labelled by one expert path per graph, as the paper's Table 4).

A failed start contributes :math:`f_s`, the excess when its rollout was abandoned: the walked cost
minus :math:`d(s)` at the first step where it exceeded :math:`\tau` (so :math:`f_s > \tau`), or, for a
rollout that never exceeded it (stuck or out of steps), :math:`\max(C^{\text{end}}_s - d(s), 0)`.
With :math:`n = \sum_s \mathrm{succ}(s)`:

.. math::
    \mathrm{Diff}_{\text{grmpn}} = \frac{\sum_{s:\,\mathrm{succ}} e_s + \sum_{s:\,\neg\mathrm{succ}} f_s}{n},
    \qquad
    \mathrm{Diff}_{\text{gvin}} = \frac{1}{n} \sum_{s:\,\mathrm{succ}} e_s .

The GrMPN code divides the total excess over **all** starts by the number of successes; GVIN
averages over successful starts only. Both are ``nan`` when :math:`n = 0`.

*Succ under the GrMPN code's rule* (``succ_grmpn``). The original evaluation walks on while the cost
walked so far is below :math:`d(s) + \tau` and counts the walk as a success if it stands on the goal
when it stops, so the step that reaches the goal counts however much it adds. With :math:`C^{-}_s` the
cost walked before that last step:

.. math::
    \mathrm{succ}_{\text{grmpn}}(s) = \mathbb{1}[\text{goal reached}] \cdot \mathbb{1}[C^{-}_s - d(s) < \tau].

With positive edge costs it is never below ``succ``; it equals ``succ`` where every edge costs 1 and
:math:`\tau` is an integer (Table 1's mazes), and is higher where one edge can carry a walk from below
the threshold to far past it (irregular graphs and roadmaps, :math:`\tau = 0.1`). ``diff_grmpn``
divides by ``succ``'s count of successes, not by this one, so it is at least the original code's Diff.

*The expert's cost.* Every cost above (:math:`d`, :math:`C_s`, the optimal slots) is that of the
expert, :func:`~torchrl_grmpn.graphs.expert.expert_edge_cost`: ``("expert","cost")`` when the batch
holds one (a hidden cost the planner never sees), ``("graph","edge_cost")`` otherwise.

GPPN's metrics (lattices, no threshold): ``gppn_succ`` is the share of starts whose greedy path
reaches the goal within ``max_steps``; ``opt`` (%Opt) the share that reach it at optimal cost,
:math:`e_s \le 10^{-6} \max(d(s), 1)`.
"""
from __future__ import annotations

import logging
import math
from typing import Any, Callable

import torch
from tensordict import TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.expert import cost_to_go, expert_edge_cost, optimal_slots
from torchrl_grmpn.graphs.hops import policy_loops
from torchrl_grmpn.graphs.validation import check_graph_batch
from torchrl_grmpn.modules.base import PlannerModule

__all__ = ["evaluate", "values_to_logits", "greedy_rollout", "accuracy", "optimal_moves", "counted_nodes", "THRESHOLDS",
           "OPT_RTOL", "route_match", "parse_threshold"]

logger = logging.getLogger(__name__)

#: the Succ thresholds of the original evaluation
THRESHOLDS = {"lattice": 3.0, "irregular": 0.1}
#: relative tolerance under which a rollout's cost counts as optimal (%Opt)
OPT_RTOL = 1e-6

_CONVENTIONS = ("grmpn", "gvin")


def values_to_logits(values: torch.Tensor, gb: TensorDictBase) -> torch.Tensor:
    r"""Turn node values ``[B, N]`` into slot logits ``[B, N, K]``: each slot scores its neighbour.

    .. math::
        \ell_{ik} = V(\mathrm{nbr}_{ik}) \text{ on real slots}, \quad -\infty \text{ elsewhere.}

    Shapes:
        - **values**: [B, N]; **output**: [B, N, K].

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [0, 2]], cost=[1.0, 1.0], goal=2)
        >>> values_to_logits(torch.tensor([[0.0, -1.0, 5.0]]), g)[0].tolist()
        [[-1.0, 5.0], [-inf, -inf], [-inf, -inf]]
    """
    gb = check_graph_batch(gb, "gb")
    nbr, mask = gb.get(K.NBR), gb.get(K.NBR_MASK)
    if not isinstance(values, torch.Tensor) or values.shape != nbr.shape[:2]:
        raise ValueError(f"values must be a tensor of shape {list(nbr.shape[:2])}, got {getattr(values, 'shape', values)}")
    logits = torch.gather(values, 1, nbr.flatten(1)).view_as(nbr)
    return logits.masked_fill(~mask, float("-inf"))


def _masked(logits: torch.Tensor, gb: TensorDictBase) -> torch.Tensor:
    nbr = gb.get(K.NBR)
    if logits.shape != nbr.shape:
        raise ValueError(f"logits must have shape [B, N, K] = {list(nbr.shape)}, got {list(logits.shape)}")
    return logits.detach().float().masked_fill(~gb.get(K.NBR_MASK), float("-inf"))


def _logits_of(policy_or_logits: Any, gb: TensorDictBase, call_kwargs: dict) -> torch.Tensor:
    if isinstance(policy_or_logits, torch.Tensor):
        t = policy_or_logits
        if t.dim() == 2:
            return values_to_logits(t.detach().float(), gb)
        return _masked(t, gb)
    if not callable(policy_or_logits):
        raise TypeError(
            "policy_or_logits must be a callable writing 'logits' (or 'value') into a TensorDict, "
            f"or a logits [B, N, K] / values [B, N] tensor, got {type(policy_or_logits).__name__}"
        )
    td = gb.exclude(K.EXPERT, "demo")  # a policy never sees the labels
    if isinstance(policy_or_logits, PlannerModule):
        call_kwargs = {"history": False, **call_kwargs}  # only the last step is scored
    with torch.no_grad():
        out = policy_or_logits(td, **call_kwargs)
    out = out if isinstance(out, TensorDictBase) else td
    keys = out.keys(include_nested=True)
    if K.LOGITS in keys:
        return _masked(out.get(K.LOGITS), gb)
    if K.VALUE in keys:
        return values_to_logits(out.get(K.VALUE).detach().float(), gb)
    raise ValueError(f"the policy wrote neither {K.LOGITS!r} [B, N, K] nor {K.VALUE!r} [B, N] into the TensorDict")


def counted_nodes(gb: TensorDictBase, dist: torch.Tensor) -> torch.Tensor:
    """The nodes every metric counts, ``[B, N]`` bool: real, not the goal, and with a finite ``dist``
    (a cost-to-go or hop count ``[B, N]``: the node can reach the goal).

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1]], num_nodes=3, cost=[1.0], goal=1)
        >>> counted_nodes(g, torch.tensor([[1.0, 0.0, float("inf")]])).tolist()
        [[True, False, False]]
    """
    not_goal = torch.arange(dist.shape[1]).unsqueeze(0) != gb.get(K.GOAL).unsqueeze(1)
    return gb.get(K.NODE_MASK) & torch.isfinite(dist) & not_goal


def accuracy(logits: torch.Tensor, optimal: torch.Tensor, mask: torch.Tensor) -> tuple[int, int]:
    """Number of nodes of ``mask`` whose argmax slot is optimal, and the number of nodes of ``mask``.

    A node whose logits are all ``-inf`` has no prediction and counts as wrong.

    Shapes:
        - **logits**, **optimal**: [B, N, K]; **mask**: [B, N].

    Examples:
        >>> import torch
        >>> logits = torch.tensor([[[0.0, 1.0], [2.0, 1.0]]])
        >>> optimal = torch.tensor([[[True, True], [False, True]]])
        >>> accuracy(logits, optimal, torch.tensor([[True, True]]))
        (1, 2)
    """
    hit = _hits(logits, optimal)
    return int((hit & mask).sum()), int(mask.sum())


def _hits(logits: torch.Tensor, optimal: torch.Tensor) -> torch.Tensor:
    """``[B, N]``: the argmax slot is optimal (a node whose slots are all -inf has no prediction: wrong)."""
    pred = logits.argmax(-1, keepdim=True)
    return torch.gather(optimal, -1, pred).squeeze(-1) & torch.isfinite(logits.max(-1).values)


def _without_tie_cycles(logits: torch.Tensor, optimal: torch.Tensor, gb: TensorDictBase) -> torch.Tensor:
    """``optimal`` without the greedy slot of the nodes on a cycle of optimal greedy moves (module docstring)."""
    pred = logits.argmax(-1, keepdim=True)
    hit = _hits(logits, optimal)
    action = torch.where(hit, pred.squeeze(-1), torch.full_like(hit, -1, dtype=torch.long))
    _, on_cycle = policy_loops(gb.get(K.NBR), gb.get(K.NBR_MASK), gb.get(K.GOAL), action)
    if not bool(on_cycle.any()):
        return optimal
    closes = torch.zeros_like(optimal).scatter_(-1, pred, on_cycle.unsqueeze(-1))
    return optimal & ~closes


def optimal_moves(policy_or_logits: Callable[..., Any] | torch.Tensor, gb: TensorDictBase, *,
                  dist: torch.Tensor | None = None, **call_kwargs: Any) -> tuple[torch.Tensor, torch.Tensor]:
    """Per node: is the planner's greedy move optimal, and does the node count for Acc.

    The per-node form of :func:`evaluate`'s Acc (pooling ``hit & counted`` over ``counted`` gives
    it), for breaking Acc down by any node property (hops to the goal, degree, ...). ``dist``: the
    cost-to-go ``[B, N]`` when the caller has it already (default: Dijkstra on ``gb``); other
    keyword arguments go to the planner.

    Returns:
        ``(hit, counted)``, both ``[B, N]`` bool: the argmax slot is among the optimal ones, and the
        node is real, not the goal and can reach it.

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 3.0], goal=2)
        >>> hit, counted = optimal_moves(torch.tensor([[0.0, -1.0, 0.0]]), g)
        >>> hit.tolist(), counted.tolist()
        ([[False, True, False]], [[True, True, False]])
    """
    gb = check_graph_batch(gb, "gb")
    logits = _logits_of(policy_or_logits, gb, call_kwargs)
    dist = cost_to_go(gb) if dist is None else dist
    return _hits(logits, _without_tie_cycles(logits, optimal_slots(gb, dist), gb)), counted_nodes(gb, dist)


def greedy_rollout(
    logits: torch.Tensor,
    gb: TensorDictBase,
    dist: torch.Tensor | None = None,
    *,
    threshold: float | torch.Tensor = math.inf,
    max_steps: int | None = None,
    starts: torch.Tensor | None = None,
) -> dict[str, torch.Tensor]:
    r"""Follow the argmax slot from every node of every graph at once.

    All ``B * N`` rollouts advance together (one gather per step, no loop over nodes); the loop over
    steps stops early once every rollout has stopped.

    Returns a dict of ``[B, N]`` tensors: ``start`` (the rollout counts: real, reachable, not the
    goal, and in ``starts`` when that ``[B, N]`` bool mask is given), ``reached`` (goal reached
    within ``max_steps``), ``cost`` (walked cost when the goal was first reached, or at the end),
    ``excess`` (``cost - d``), ``abandon`` (the failure excess :math:`f_s` of the module docstring),
    ``reached_open`` (the goal reached by a step that began with the walked excess below
    ``threshold``: the GrMPN code's success), ``looped`` (the walk enters a cycle without the goal:
    it would circle forever, whatever ``max_steps``) and ``steps``. ``threshold`` is a number or a ``[B, N]``
    tensor (one per start, e.g. a share of each start's optimal cost).

    Shapes:
        - **logits**: [B, N, K]; **dist**: [B, N]; **threshold**: a number or [B, N]; every output: [B, N].

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 3.0], goal=2)
        >>> out = greedy_rollout(torch.tensor([[[0.0, 1.0], [1.0, 0.0], [0.0, 0.0]]]), g)
        >>> out["reached"].tolist(), out["excess"].tolist()
        ([[True, True, False]], [[1.0, 0.0, 0.0]])
        >>> line = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 1.0], goal=2, directed=False)
        >>> greedy_rollout(torch.tensor([[[1.0, 0.0], [1.0, 0.0], [0.0, 0.0]]]), line)["looped"].tolist()  # 0 <-> 1
        [[True, True, False]]
    """
    gb = check_graph_batch(gb, "gb")
    logits = _masked(logits, gb)
    if dist is None:
        dist = cost_to_go(gb)
    dist = dist.double()
    nbr, mask, cost = gb.get(K.NBR), gb.get(K.NBR_MASK), expert_edge_cost(gb).double()
    B, N, _ = nbr.shape
    steps_cap = N if max_steps is None else int(max_steps)
    if steps_cap < 0:
        raise ValueError(f"max_steps must be >= 0, got {max_steps}")
    pred = logits.argmax(-1, keepdim=True)
    legal = torch.gather(mask, -1, pred).squeeze(-1) & torch.isfinite(logits.max(-1).values)
    nxt = torch.gather(nbr, -1, pred).squeeze(-1)
    step_cost = torch.gather(cost, -1, pred).squeeze(-1)
    goal = gb.get(K.GOAL).unsqueeze(1)
    start = counted_nodes(gb, dist)
    if starts is not None:
        if not isinstance(starts, torch.Tensor) or starts.dtype != torch.bool:
            raise TypeError(f"starts must be a bool tensor, got {getattr(starts, 'dtype', type(starts).__name__)}")
        if starts.shape != start.shape:
            raise ValueError(f"starts must have shape {tuple(start.shape)} (B, N), got {tuple(starts.shape)}")
        start = start & starts
    d0 = torch.where(start, dist, torch.zeros_like(dist))
    cur = torch.arange(N).expand(B, N).clone()
    walked = torch.zeros(B, N, dtype=torch.float64)
    steps = torch.zeros(B, N, dtype=torch.long)
    active = start.clone()
    reached = torch.zeros_like(start)
    reached_open = torch.zeros_like(start)
    crossed = torch.zeros_like(start)
    abandon = torch.zeros(B, N, dtype=torch.float64)
    tol = 1e-9 * torch.clamp(d0, min=1.0)
    for _ in range(steps_cap):
        if not bool(active.any()):
            break
        active = active & torch.gather(legal, 1, cur)
        open_ = walked - d0 < threshold - tol  # the GrMPN code takes this step
        walked = walked + torch.where(active, torch.gather(step_cost, 1, cur), 0.0)
        cur = torch.where(active, torch.gather(nxt, 1, cur), cur)
        steps = steps + active.long()
        over = active & ~crossed & (walked - d0 > threshold + tol)
        abandon = torch.where(over, walked - d0, abandon)
        crossed = crossed | over
        at_goal = active & (cur == goal)
        reached = reached | at_goal
        reached_open = reached_open | (at_goal & open_)
        active = active & ~at_goal
    looped, _ = policy_loops(nbr, mask, gb.get(K.GOAL), torch.where(legal, pred.squeeze(-1), -1))
    excess = torch.where(start, walked - d0, torch.zeros_like(walked))
    abandon = torch.where(crossed, abandon, torch.clamp(excess, min=0.0))
    return {"start": start, "reached": reached, "reached_open": reached_open, "cost": walked, "excess": excess,
            "abandon": abandon, "looped": start & looped, "steps": steps}


def parse_threshold(threshold: float | str) -> tuple[float, bool]:
    """A Succ threshold as ``(value, relative)``: a number >= 0 is absolute, ``"5%"`` is 5% of the optimal cost.

    Examples:
        >>> parse_threshold(0.1), parse_threshold("5%")
        ((0.1, False), (0.05, True))
    """
    relative = isinstance(threshold, str)
    value = threshold
    if relative:
        text = threshold.strip()
        try:
            value = float(text[:-1]) / 100.0 if text.endswith("%") else math.nan
        except ValueError:
            value = math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
        raise ValueError(f"threshold must be a number >= 0 (in cost units) or a percentage such as '5%' "
                         f"(of each start's optimal cost), got {threshold!r}")
    return float(value), relative


def evaluate(
    policy_or_logits: Callable[..., Any] | torch.Tensor,
    gb: TensorDictBase,
    convention: str = "grmpn",
    threshold: float | str = 3.0,
    nodes: str = "all",
    *,
    starts: str = "all",
    max_steps: int | None = None,
    **call_kwargs: Any,
) -> dict[str, float]:
    """Acc, Succ, Diff (both conventions), %Opt of a planner on a graph batch, pooled over all nodes.

    Args:
        policy_or_logits: a callable (e.g. a ``TensorDictModule``) that writes ``"logits"``
            [B, N, K] or ``"value"`` [B, N] into the TensorDict it gets (the batch without its
            ``"expert"``/``"demo"`` entries), or a logits [B, N, K] or values [B, N] tensor.
        gb: the graph batch (design §3 keys). The expert labels are recomputed from the graphs, in the
            expert's cost: ``("expert","cost")`` when ``gb`` holds one (the planner never sees it),
            else ``("graph","edge_cost")``.
        convention: which Diff ``"diff"`` reports: ``"grmpn"`` or ``"gvin"`` (both are returned as
            ``"diff_grmpn"``/``"diff_gvin"``).
        threshold: Succ threshold on the excess cost: a number, in cost units (3.0 lattices, 0.1 irregular
            graphs), or a percentage string, a share of each start's optimal cost (``"5%"``: a walk within 5%
            of the optimum, for costs such as times whose scale grows with the graph; :func:`parse_threshold`).
        nodes: the nodes Acc is computed on: ``"all"`` reachable non-goal nodes, or ``"demo"``, the
            nodes of ``("demo","mask")`` among them.
        starts: the nodes Succ, Diff and %Opt roll out from: ``"all"`` reachable non-goal nodes, or
            ``"demo"``, the demonstration-path nodes among them. ``nodes="demo", starts="demo"`` is
            the protocol of a test set labelled by one expert path per graph (the paper's Table 4).
        max_steps: rollout step cap (default ``N``).
        **call_kwargs: passed to the policy (e.g. ``steps=40`` or ``steps="auto"``). A planner of
            this package runs with ``history=False`` unless told otherwise: only its last step is scored.

    Returns:
        ``{"acc", "succ", "succ_grmpn", "diff", "diff_grmpn", "diff_gvin", "opt", "gppn_succ", "num_nodes",
        "num_starts", "num_success", "loops"}`` (``"loops"``: the share of starts whose greedy walk circles
        forever), and ``"steps"`` (the processing steps it ran) for a planner of
        this package; rates are fractions in ``[0, 1]``.

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 3.0], goal=2)
        >>> m = evaluate(torch.tensor([[0.0, -1.0, 0.0]]), g)   # values: 0 -> 2 directly, 1 -> 2
        >>> m["acc"], m["succ"], m["diff_grmpn"], m["opt"]
        (0.5, 1.0, 0.5, 0.5)
    """
    gb = check_graph_batch(gb, "gb")
    if convention not in _CONVENTIONS:
        raise ValueError(f"convention must be one of {_CONVENTIONS}, got {convention!r}")
    if nodes not in ("all", "demo"):
        raise ValueError(f"nodes must be 'all' or 'demo', got {nodes!r}")
    if starts not in ("all", "demo"):
        raise ValueError(f"starts must be 'all' or 'demo', got {starts!r}")
    if "demo" in (nodes, starts) and K.DEMO_MASK not in gb.keys(include_nested=True):
        raise ValueError(f"nodes='demo' or starts='demo' needs the {K.DEMO_MASK!r} entry in gb")
    share, relative = parse_threshold(threshold)
    logits = _logits_of(policy_or_logits, gb, call_kwargs)
    dist = cost_to_go(gb)
    threshold = share * torch.where(torch.isfinite(dist), dist.double(), 0.0) if relative else share
    optimal = _without_tie_cycles(logits, optimal_slots(gb, dist), gb)
    counted = counted_nodes(gb, dist)
    demo = gb.get(K.DEMO_MASK) if "demo" in (nodes, starts) else None
    hits, num_nodes = accuracy(logits, optimal, counted & demo if nodes == "demo" else counted)
    roll = greedy_rollout(logits, gb, dist, threshold=threshold, max_steps=max_steps,
                          starts=demo if starts == "demo" else None)
    excess, start = roll["excess"], roll["start"]
    success = start & roll["reached"] & (excess <= threshold + 1e-9 * torch.clamp(dist.abs(), min=1.0))
    optimal_path = start & roll["reached"] & (excess <= OPT_RTOL * torch.clamp(dist.abs(), min=1.0))
    n_start, n_succ = int(start.sum()), int(success.sum())
    succ_excess = float(excess[success].sum())
    fail_excess = float(roll["abandon"][start & ~success].sum())
    nan = float("nan")
    out = {
        "acc": hits / num_nodes if num_nodes else nan,
        "succ": n_succ / n_start if n_start else nan,
        "diff_grmpn": (succ_excess + fail_excess) / n_succ if n_succ else nan,
        "diff_gvin": succ_excess / n_succ if n_succ else nan,
        "opt": int(optimal_path.sum()) / n_start if n_start else nan,
        "succ_grmpn": int((start & roll["reached_open"]).sum()) / n_start if n_start else nan,
        "gppn_succ": int((start & roll["reached"]).sum()) / n_start if n_start else nan,
        "num_nodes": num_nodes,
        "num_starts": n_start,
        "num_success": n_succ,
        "loops": int(roll["looped"].sum()) / n_start if n_start else nan,
    }
    out["diff"] = out[f"diff_{convention}"]
    if isinstance(policy_or_logits, PlannerModule):
        out["steps"] = policy_or_logits.last_steps
    logger.debug("evaluate: %s", out)
    return out


def route_match(policy_or_logits: Callable[..., Any] | torch.Tensor, gb: TensorDictBase, *,
                max_steps: int | None = None, **call_kwargs: Any) -> dict[str, float]:
    r"""How well a planner reproduces held-out recorded routes (``("demo","next")``), with no cost at all.

    *Moves matched*: over the demonstrated nodes :math:`\mathcal{D} = \{i : \mathrm{next}(i) \ge 0\}`,

    .. math::
        \mathrm{move\_match} = \frac{1}{|\mathcal{D}|} \sum_{i \in \mathcal{D}}
            \mathbb{1}\big[\mathrm{nbr}(i, \pi(i)) = \mathrm{next}(i)\big].

    *Route overlap*: the routes are read back from the labels: every demonstrated node that no other
    node's label points to starts one, :math:`r = (r_0, \mathrm{next}(r_0), \dots, g)`. The greedy walk
    :math:`w` from :math:`r_0` follows :math:`\pi` until it reaches the goal, is stuck, revisits a node
    or has taken ``max_steps`` steps (default ``N``). With :math:`V(\cdot)` the node set and
    :math:`E(\cdot)` the set of consecutive pairs, pooled over the routes :math:`R`:

    .. math::
        \mathrm{node\_overlap} = \frac{\sum_{r \in R} |V(r) \cap V(w_r)|}{\sum_{r \in R} |V(r)|}, \qquad
        \mathrm{edge\_overlap} = \frac{\sum_{r \in R} |E(r) \cap E(w_r)|}{\sum_{r \in R} |E(r)|},

    and ``reached`` is the share of routes whose walk reaches the goal.

    Args:
        policy_or_logits: as in :func:`evaluate` (the planner sees the batch without its ``"expert"``
            and ``"demo"`` entries).
        gb: a graph batch with ``("demo","next")`` (:func:`~torchrl_grmpn.graphs.from_paths`).

    Returns:
        ``{"move_match", "node_overlap", "edge_overlap", "reached", "num_moves", "num_routes"}``.

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 3], [0, 2], [2, 3]], cost=[1.0] * 4, goal=3)
        >>> g = tg.graphs.from_paths(g, [[0, 1, 3]])
        >>> m = route_match(torch.tensor([[0.0, -1.0, 0.0, 1.0]]), g)   # values: 0 -> 2 -> 3
        >>> m["move_match"], m["node_overlap"], m["edge_overlap"]
        (0.5, 0.6666666666666666, 0.0)
    """
    gb = check_graph_batch(gb, "gb")
    if K.DEMO_NEXT not in gb.keys(include_nested=True):
        raise ValueError(f"route_match needs the recorded routes {K.DEMO_NEXT!r} in gb (tg.graphs.from_paths)")
    logits = _logits_of(policy_or_logits, gb, call_kwargs)
    nbr, nxt, goal = gb.get(K.NBR), gb.get(K.DEMO_NEXT), gb.get(K.GOAL)
    B, N, _ = nbr.shape
    legal = torch.isfinite(logits.max(-1).values)
    step = torch.gather(nbr, -1, logits.argmax(-1, keepdim=True)).squeeze(-1)
    step = torch.where(legal, step, torch.full_like(step, -1))
    demo = nxt >= 0
    matched = int((demo & (step == nxt)).sum())
    num_moves = int(demo.sum())
    pointed = torch.zeros(B, N, dtype=torch.bool)
    pointed.scatter_(1, nxt.clamp(min=0), demo)
    cap = N if max_steps is None else int(max_steps)
    steps, nexts = step.tolist(), nxt.tolist()
    shared = {"nodes": 0, "edges": 0, "reached": 0}
    total = {"nodes": 0, "edges": 0}
    starts = (demo & ~pointed).nonzero().tolist()
    for b, s in starts:
        route, node = [s], s
        while nexts[b][node] >= 0 and len(route) <= N:
            node = nexts[b][node]
            route.append(node)
        walk, node, seen = [s], s, {s}
        while node != int(goal[b]) and len(walk) - 1 < cap and steps[b][node] >= 0 and steps[b][node] not in seen:
            node = steps[b][node]
            walk.append(node)
            seen.add(node)
        shared["reached"] += int(walk[-1] == int(goal[b]))
        shared["nodes"] += len(set(route) & seen)
        shared["edges"] += len(set(zip(route, route[1:])) & set(zip(walk, walk[1:])))
        total["nodes"] += len(set(route))
        total["edges"] += len(set(zip(route, route[1:])))
    nan = float("nan")
    return {
        "move_match": matched / num_moves if num_moves else nan,
        "node_overlap": shared["nodes"] / total["nodes"] if total["nodes"] else nan,
        "edge_overlap": shared["edges"] / total["edges"] if total["edges"] else nan,
        "reached": shared["reached"] / len(starts) if starts else nan,
        "num_moves": num_moves,
        "num_routes": len(starts),
    }
