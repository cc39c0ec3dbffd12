r"""Hops from every node of a graph batch to its goal: along the expert's optimal path, or the fewest.

One message-passing step carries value information one hop, so a planner with :math:`k` processing
steps knows nothing of the goal at a node :math:`i` with :math:`h(i) > k`. The hop counts choose
:math:`k` at test time (:mod:`torchrl_grmpn.modules.steps`), mask the step outputs that
cannot know the expert's move yet (:class:`~torchrl_grmpn.objectives.GrMPNImitationLoss` with
``horizon_mask=True``) and split a planner's Acc by distance (:mod:`torchrl_grmpn.report.experiments.analysis`).
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra
from tensordict import TensorDictBase
import torch

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.validation import check_graph_batch

__all__ = ["goal_hops", "expert_hops", "fewest_hops", "policy_cost", "policy_loops"]


def goal_hops(gb: TensorDictBase, mode: str = "auto") -> torch.Tensor:
    """Hops from every node to its graph's goal, ``[B, N]`` float64 (``inf`` if it cannot reach it).

    ``mode="expert"`` counts the hops of the expert's optimal path (needs ``("expert", "action")``),
    ``"fewest"`` the fewest hops (a breadth-first search), ``"auto"`` the first when labels exist.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 5.0], goal=2)
        >>> goal_hops(g, "fewest").tolist(), goal_hops(tg.graphs.with_expert(g)).tolist()
        ([[1.0, 1.0, 0.0]], [[2.0, 1.0, 0.0]])
    """
    gb = check_graph_batch(gb, "gb")
    if mode not in ("auto", "expert", "fewest"):
        raise ValueError(f"mode must be 'auto', 'expert' or 'fewest', got {mode!r}")
    has_expert = K.EXPERT_ACTION in gb.keys(include_nested=True)
    if mode == "expert" and not has_expert:
        raise ValueError("mode='expert' needs ('expert', 'action'): run tg.graphs.with_expert first")
    nbr = gb.get(K.NBR)
    if mode == "fewest" or not has_expert:
        return fewest_hops(nbr, gb.get(K.NBR_MASK), gb.get(K.NODE_MASK), gb.get(K.GOAL))
    reach = torch.isfinite(gb.get(K.EXPERT_DIST)) & gb.get(K.NODE_MASK)
    return expert_hops(nbr, gb.get(K.EXPERT_ACTION), reach)


def expert_hops(nbr: torch.Tensor, action: torch.Tensor, reach: torch.Tensor) -> torch.Tensor:
    r"""Hops of the expert's path from every node to its goal, by pointer doubling (no validation).

    With :math:`\mathrm{next}(i) = \mathrm{nbr}_{i, a^*_i}` (the goal and the unreachable nodes point to
    themselves) and :math:`h^{(0)}(i) = \mathbb 1[a^*_i \ge 0]`, each of :math:`\lceil \log_2 N \rceil + 1`
    rounds sets :math:`h(i) \leftarrow h(i) + h(\mathrm{next}(i))`, then
    :math:`\mathrm{next}(i) \leftarrow \mathrm{next}(\mathrm{next}(i))`.

    Shapes:
        - **nbr**: ``[B, N, K]`` long; **action**: ``[B, N]`` long (``-1`` at the goal and unreachable nodes)
        - **reach**: ``[B, N]`` bool, the real nodes that reach their goal
        - **output**: ``[B, N]`` float64, ``inf`` where ``reach`` is False

    Examples:
        >>> nbr = torch.tensor([[[1], [2], [2]]])  # the path 0 -> 1 -> 2
        >>> expert_hops(nbr, torch.tensor([[0, 0, -1]]), torch.tensor([[True, True, True]])).tolist()
        [[2.0, 1.0, 0.0]]
    """
    B, N = action.shape
    nxt = torch.gather(nbr, 2, action.clamp(min=0).unsqueeze(-1)).squeeze(-1)
    nxt = torch.where(action >= 0, nxt, torch.arange(N, device=nbr.device).expand(B, N))
    depth = (action >= 0).double()
    for _ in range(max(1, math.ceil(math.log2(max(N, 2)))) + 1):
        depth = depth + torch.gather(depth, 1, nxt)
        nxt = torch.gather(nxt, 1, nxt)
    return depth.masked_fill(~reach, math.inf)


def fewest_hops(nbr: torch.Tensor, nbr_mask: torch.Tensor, node_mask: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """Fewest hops from every node to its goal along real edges, ``[B, N]`` float64 (``inf`` if none).

    One breadth-first search from every goal over the reversed edges of the whole batch
    (:func:`scipy.sparse.csgraph.dijkstra` with ``unweighted=True``); padded nodes get ``inf``.

    Shapes:
        - **nbr**, **nbr_mask**: ``[B, N, K]``; **node_mask**: ``[B, N]``; **goal**: ``[B]``
        - **output**: ``[B, N]`` float64

    Examples:
        >>> nbr = torch.tensor([[[1], [2], [2]]])  # the path 0 -> 1 -> 2
        >>> fewest_hops(nbr, torch.tensor([[[True], [True], [False]]]), torch.ones(1, 3, dtype=torch.bool),
        ...             torch.tensor([2])).tolist()
        [[2.0, 1.0, 0.0]]
    """
    B, N, _ = nbr.shape
    nbr, nbr_mask, goal = nbr.detach().cpu(), nbr_mask.detach().cpu(), goal.detach().cpu()
    b, i, k = nbr_mask.nonzero(as_tuple=True)
    src, dst = (b * N + i).numpy(), (b * N + nbr[b, i, k]).numpy()
    rev = sp.csr_matrix((np.ones(len(src)), (dst, src)), shape=(B * N, B * N))
    goals = (torch.arange(B) * N + goal.reshape(B)).numpy()
    hops = dijkstra(rev, directed=True, unweighted=True, indices=goals, min_only=True)
    return torch.from_numpy(hops).view(B, N).masked_fill(~node_mask.detach().cpu(), math.inf)


def policy_cost(nbr: torch.Tensor, nbr_mask: torch.Tensor, edge_cost: torch.Tensor, goal: torch.Tensor,
                action: torch.Tensor) -> torch.Tensor:
    r"""Exact cost-to-goal of a deterministic policy from every node, by pointer doubling (no validation).

    With :math:`\mathrm{next}(i) = \mathrm{nbr}_{i, a_i}` and :math:`c(i) = c_{i, a_i}` (the goal points to
    itself at cost 0; a node whose action is not a real slot points to itself at cost :math:`\infty`),
    each of :math:`\lceil \log_2 N \rceil + 1` rounds sets :math:`c(i) \leftarrow c(i) + c(\mathrm{next}(i))`
    and :math:`\mathrm{next}(i) \leftarrow \mathrm{next}(\mathrm{next}(i))`. A node whose walk has not
    reached the goal after :math:`2^{\text{rounds}} \ge N` moves never will (it loops or is stuck) and
    gets :math:`\infty`.

    Shapes:
        - **nbr**, **nbr_mask**, **edge_cost**: ``[B, N, K]``; **goal**: ``[B]``; **action**: ``[B, N]`` slots
        - **output**: ``[B, N]`` float64

    Examples:
        >>> nbr = torch.tensor([[[1, 2], [2, 0], [2, 2]]])  # 0 -> 1 -> 2 (goal) or 0 -> 2
        >>> mask = torch.tensor([[[True, True], [True, True], [False, False]]])
        >>> cost = torch.tensor([[[1.0, 5.0], [1.0, 1.0], [0.0, 0.0]]])
        >>> policy_cost(nbr, mask, cost, torch.tensor([2]), torch.tensor([[0, 0, 0]])).tolist()
        [[2.0, 1.0, 0.0]]
        >>> policy_cost(nbr, mask, cost, torch.tensor([2]), torch.tensor([[0, 1, 0]])).tolist()  # 0 <-> 1 loop
        [[inf, inf, 0.0]]
    """
    B, N, _ = nbr.shape
    a = action.clamp(min=0).unsqueeze(-1)
    legal = torch.gather(nbr_mask, 2, a).squeeze(-1) & (action >= 0)
    nxt = torch.gather(nbr, 2, a).squeeze(-1)
    cost = torch.gather(edge_cost, 2, a).squeeze(-1).double()
    at_goal = torch.arange(N, device=nbr.device).view(1, N) == goal.view(B, 1)
    me = torch.arange(N, device=nbr.device).expand(B, N)
    nxt = torch.where(at_goal | ~legal, me, nxt)
    cost = torch.where(at_goal, torch.zeros_like(cost), torch.where(legal, cost, torch.full_like(cost, math.inf)))
    for _ in range(max(1, math.ceil(math.log2(max(N, 2)))) + 1):
        cost = cost + torch.gather(cost, 1, nxt)
        nxt = torch.gather(nxt, 1, nxt)
    return torch.where(nxt == goal.view(B, 1), cost, torch.full_like(cost, math.inf))


def policy_loops(nbr: torch.Tensor, nbr_mask: torch.Tensor, goal: torch.Tensor,
                 action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    r"""Which walks of a deterministic policy circle forever, and which nodes lie on those circles.

    With :math:`\mathrm{next}` as in :func:`policy_cost` (the goal and a node without a legal action point
    to themselves: the walk stops there), :math:`e(i) = \mathrm{next}^{m}(i)` for an :math:`m \ge N`
    (pointer doubling) lies on the cycle the walk from :math:`i` ends in. The walk *loops* when that
    cycle is not a stop, :math:`\mathrm{next}(e(i)) \ne e(i)`; the nodes on such cycles are the
    :math:`e(i)` of the looping walks (no validation).

    Shapes:
        - **nbr**, **nbr_mask**: ``[B, N, K]``; **goal**: ``[B]``; **action**: ``[B, N]`` slots (``-1``: none)
        - **output**: ``(looped, on_cycle)``, both ``[B, N]`` bool

    Examples:
        >>> nbr = torch.tensor([[[1, 2], [0, 2], [2, 2], [1, 1]]])  # 0 <-> 1 (both could go on to 2); 3 -> 1
        >>> mask = torch.tensor([[[True, True], [True, True], [False, False], [True, False]]])
        >>> looped, on_cycle = policy_loops(nbr, mask, torch.tensor([2]), torch.tensor([[0, 0, -1, 0]]))
        >>> looped.tolist(), on_cycle.tolist()
        ([[True, True, False, True]], [[True, True, False, False]])
    """
    B, N, _ = nbr.shape
    a = action.clamp(min=0).unsqueeze(-1)
    legal = torch.gather(nbr_mask, 2, a).squeeze(-1) & (action >= 0)
    me = torch.arange(N, device=nbr.device).expand(B, N)
    at_goal = me == goal.view(B, 1)
    step = torch.where(at_goal | ~legal, me, torch.gather(nbr, 2, a).squeeze(-1))
    end = step
    for _ in range(max(1, math.ceil(math.log2(max(N, 2)))) + 1):
        end = torch.gather(end, 1, end)
    looped = torch.gather(step, 1, end) != end
    on_cycle = torch.zeros_like(looped).scatter_(1, end, looped)
    return looped, on_cycle
