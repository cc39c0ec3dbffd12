r"""Greedy rollouts from every node at once: the walks Succ, Diff and %Opt score
(:mod:`~torchrl_grmpn.metrics.scores`)."""
from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.expert import cost_to_go, expert_edge_cost
from torchrl_grmpn.graphs.hops import policy_loops
from torchrl_grmpn.graphs.validation import check_graph_batch
from torchrl_grmpn.metrics.moves import counted_nodes, masked_logits

__all__ = ["greedy_rollout"]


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
    logits = masked_logits(logits, gb)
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
