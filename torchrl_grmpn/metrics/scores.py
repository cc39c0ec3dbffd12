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

*Acc without near-ties* (``acc_clear``): Acc over the nodes of :math:`\mathcal{A}` whose runner-up move costs
more than :data:`~torchrl_grmpn.metrics.moves.NEAR_TIE` (1%) above the best one
(:func:`~torchrl_grmpn.metrics.moves.runner_up_gap`); ``clear_share`` is their share of :math:`\mathcal{A}`.
Beside Acc it tells a planner that misses clear moves from one that ranks near-tied ones wrong (a cheap error).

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
from torchrl_grmpn.graphs.expert import cost_to_go, optimal_slots
from torchrl_grmpn.graphs.validation import check_graph_batch
from torchrl_grmpn.metrics.moves import NEAR_TIE, accuracy, counted_nodes, logits_of, runner_up_gap, without_tie_cycles
from torchrl_grmpn.metrics.rollout import greedy_rollout
from torchrl_grmpn.modules.base import PlannerModule

__all__ = ["evaluate", "parse_threshold", "THRESHOLDS", "OPT_RTOL"]

logger = logging.getLogger(__name__)

#: the Succ thresholds of the original evaluation
THRESHOLDS = {"lattice": 3.0, "irregular": 0.1}
#: relative tolerance under which a rollout's cost counts as optimal (%Opt)
OPT_RTOL = 1e-6

_CONVENTIONS = ("grmpn", "gvin")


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
        ``{"acc", "acc_clear", "clear_share", "succ", "succ_grmpn", "diff", "diff_grmpn", "diff_gvin", "opt",
        "gppn_succ", "num_nodes", "num_starts", "num_success", "loops"}`` (``"loops"``: the share of starts whose
        greedy walk circles forever), and ``"steps"`` (the processing steps it ran) for a planner of
        this package; rates are fractions in ``[0, 1]``.

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 3.0], goal=2)
        >>> m = evaluate(torch.tensor([[0.0, -1.0, 0.0]]), g)   # values: 0 -> 2 directly, 1 -> 2
        >>> m["acc"], m["succ"], m["diff_grmpn"], m["opt"]
        (0.5, 1.0, 0.5, 0.5)
        >>> m["acc_clear"], m["clear_share"]  # both nodes' runner-ups are far worse (or missing): no near-tie
        (0.5, 1.0)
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
    logits = logits_of(policy_or_logits, gb, call_kwargs)
    dist = cost_to_go(gb)
    threshold = share * torch.where(torch.isfinite(dist), dist.double(), 0.0) if relative else share
    optimal = without_tie_cycles(logits, optimal_slots(gb, dist), gb)
    counted = counted_nodes(gb, dist)
    demo = gb.get(K.DEMO_MASK) if "demo" in (nodes, starts) else None
    scored = counted & demo if nodes == "demo" else counted
    hits, num_nodes = accuracy(logits, optimal, scored)
    hits_clear, num_clear = accuracy(logits, optimal, scored & (runner_up_gap(gb, dist) > NEAR_TIE))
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
        "acc_clear": hits_clear / num_clear if num_clear else nan,
        "clear_share": num_clear / num_nodes if num_nodes else nan,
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
