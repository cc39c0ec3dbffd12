r"""One loop-safe greedy walk on one graph of a batch: the walk every user-facing plan returns.

From a start :math:`s`, follow the arg-max slot :math:`\pi(i) = \arg\max_k \ell_{ik}`,
:math:`s = v_0 \to v_1 = \mathrm{nbr}_{v_0, \pi(v_0)} \to \dots`, and stop at the first of

* the goal (``reached``);
* a node whose arg-max is not a real slot (stuck: all ``-inf``, or a padded slot);
* a node already on the walk (``looped``: the policy circles; across a zero-cost edge both ends have the
  same cost-to-go and may point at each other). The walk stops *before* the repeat, so the returned path
  is simple and never circles.

The batched form of the same rule, from every node at once, is the Succ rollout
(:func:`torchrl_grmpn.metrics.greedy_rollout`, ``"looped"``).
"""
from __future__ import annotations

from typing import NamedTuple

import torch
from tensordict import TensorDictBase

from torchrl_grmpn.graphs import keys as K

__all__ = ["GreedyWalk", "greedy_walk"]


class GreedyWalk(NamedTuple):
    """A greedy walk: its nodes, their summed edge cost, whether it ends at the goal, whether it circled."""

    path: list[int]
    cost: float
    reached: bool
    looped: bool


@torch.no_grad()
def greedy_walk(logits: torch.Tensor, td: TensorDictBase, start: int, index: int = 0) -> GreedyWalk:
    """Follow the arg-max slot of ``logits`` from ``start`` on graph ``index`` of ``td`` (module docstring).

    Shapes:
        - **logits**: ``[B, N, K]`` (the slots of ``td``); **start**, **index**: ints

    Raises:
        ValueError: ``logits`` not of the slots' shape, ``index`` or ``start`` outside the batch.

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 0.0], goal=2, directed=False)
        >>> greedy_walk(torch.tensor([[[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]]), g, 0)
        GreedyWalk(path=[0, 1, 2], cost=1.0, reached=True, looped=False)
        >>> greedy_walk(torch.tensor([[[1.0, 0.0], [1.0, 0.0], [0.0, 0.0]]]), g, 0)   # 0 -> 1 -> 0 circles
        GreedyWalk(path=[0, 1], cost=1.0, reached=False, looped=True)
    """
    nbr = td.get(K.NBR)
    if not isinstance(logits, torch.Tensor) or logits.shape != nbr.shape:
        raise ValueError(f"logits must have the slots' shape {list(nbr.shape)}, "
                         f"got {list(getattr(logits, 'shape', []))}")
    B, N, _ = nbr.shape
    if not 0 <= index < B:
        raise ValueError(f"index={index} is outside [0, {B})")
    if not 0 <= start < N:
        raise ValueError(f"start={start} is outside [0, {N})")
    nbr, mask, cost = nbr[index].tolist(), td.get(K.NBR_MASK)[index].tolist(), td.get(K.EDGE_COST)[index].tolist()
    row = logits[index].detach().float()
    slots = row.argmax(-1).tolist()
    finite = torch.isfinite(row.max(-1).values).tolist()
    goal = int(td.get(K.GOAL)[index])
    path, node, total, seen = [start], start, 0.0, {start}
    while node != goal:
        k = slots[node]
        if not (finite[node] and mask[node][k]):
            return GreedyWalk(path, total, False, False)
        nxt = nbr[node][k]
        if nxt in seen:
            return GreedyWalk(path, total, False, True)
        total += float(cost[node][k])
        node = nxt
        path.append(node)
        seen.add(node)
    return GreedyWalk(path, total, True, False)
