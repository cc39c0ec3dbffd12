r"""What a policy does at every node: its slot logits, the nodes that count, and which of its moves are optimal.

The definitions (Acc, ties, the expert's cost) are those of :mod:`~torchrl_grmpn.metrics.scores`.
"""
from __future__ import annotations

import math
from typing import Any, Callable

import torch
from tensordict import TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.expert import cost_through_slots, cost_to_go, expert_edge_cost, optimal_slots
from torchrl_grmpn.graphs.hops import policy_loops
from torchrl_grmpn.graphs.validation import check_graph_batch
from torchrl_grmpn.modules.base import PlannerModule

__all__ = ["values_to_logits", "masked_logits", "logits_of", "counted_nodes", "accuracy", "optimal_moves",
           "without_tie_cycles", "runner_up_gap", "NEAR_TIE"]

#: a node's move is a near-tie when its runner-up move reaches the goal within this share of the best move's cost
#: (:func:`runner_up_gap`); ``evaluate``'s ``"acc_clear"`` is Acc on the nodes without one
NEAR_TIE = 0.01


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
        raise ValueError(f"values must be a tensor of shape {list(nbr.shape[:2])}, "
                         f"got {getattr(values, 'shape', values)}")
    logits = torch.gather(values, 1, nbr.flatten(1)).view_as(nbr)
    return logits.masked_fill(~mask, float("-inf"))


def masked_logits(logits: torch.Tensor, gb: TensorDictBase) -> torch.Tensor:
    nbr = gb.get(K.NBR)
    if logits.shape != nbr.shape:
        raise ValueError(f"logits must have shape [B, N, K] = {list(nbr.shape)}, got {list(logits.shape)}")
    return logits.detach().float().masked_fill(~gb.get(K.NBR_MASK), float("-inf"))


def logits_of(policy_or_logits: Any, gb: TensorDictBase, call_kwargs: dict) -> torch.Tensor:
    if isinstance(policy_or_logits, torch.Tensor):
        t = policy_or_logits
        if t.dim() == 2:
            return values_to_logits(t.detach().float(), gb)
        return masked_logits(t, gb)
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
        return masked_logits(out.get(K.LOGITS), gb)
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


def without_tie_cycles(logits: torch.Tensor, optimal: torch.Tensor, gb: TensorDictBase) -> torch.Tensor:
    """``optimal`` without the greedy slot of the nodes on a cycle of optimal greedy moves: a tied move that
    closes a cycle of tied moves never reaches the goal, so Acc does not count it
    (:mod:`~torchrl_grmpn.metrics.scores`)."""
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
    logits = logits_of(policy_or_logits, gb, call_kwargs)
    dist = cost_to_go(gb) if dist is None else dist
    return _hits(logits, without_tie_cycles(logits, optimal_slots(gb, dist), gb)), counted_nodes(gb, dist)


def runner_up_gap(gb: TensorDictBase, dist: torch.Tensor | None = None) -> torch.Tensor:
    r"""The relative gap between each node's best and second-best move, in the expert's cost: ``[B, N]``.

    With :math:`q_{ik} = c_{ik} + d(\mathrm{nbr}_{ik})` the cost to the goal through slot :math:`k` and
    :math:`q_{(1)} \le q_{(2)}` its two smallest values at node :math:`i`,

    .. math::
        g(i) = \frac{q_{(2)} - q_{(1)}}{q_{(1)}},

    ``inf`` where a node has fewer than two moves that reach the goal (no runner-up). Two optimal moves give
    :math:`g = 0`. A node with :math:`g \le` :data:`NEAR_TIE` has a near-tie: a wrong move there costs
    little, and a learned value must be precise to rank it.

    Shapes:
        - **dist**: [B, N] (default: :func:`~torchrl_grmpn.graphs.expert.cost_to_go` of ``gb``); **output**: [B, N].

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 2.01], goal=2)
        >>> [round(v, 3) for v in runner_up_gap(g)[0].tolist()]
        [0.005, inf, inf]
    """
    gb = check_graph_batch(gb, "gb")
    dist = cost_to_go(gb) if dist is None else dist
    through = cost_through_slots(expert_edge_cost(gb), gb.get(K.NBR), gb.get(K.NBR_MASK), dist)
    if through.shape[-1] < 2:
        return torch.full_like(dist, math.inf)
    best2 = through.topk(2, dim=-1, largest=False).values
    gap = (best2[..., 1] - best2[..., 0]) / best2[..., 0].clamp_min(1e-12)
    return torch.nan_to_num(gap, nan=math.inf, posinf=math.inf)
