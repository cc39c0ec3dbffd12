r"""The fixed point of value iteration on given costs, solved at once by Dijkstra.

GrMPN-BF's processor is the Bellman backup over its learned costs :math:`\hat c \ge 0`,

.. math::
    V_g = 0, \qquad V_i = \max_{j \in \mathcal N(i)} \big(V_j - \hat c_{ij}\big),

iterated from below until no value changes (:mod:`~torchrl_grmpn.modules.bellman`). Its fixed point is
:math:`V^* = -d_{\hat c}`, minus the shortest-path cost to the goal under :math:`\hat c`, which Dijkstra
computes in :math:`O(E \log N)` instead of the :math:`O(E \cdot \text{hops})` of the iteration: on a
256×256 terrain the iteration needs hundreds of sweeps over every edge to carry values across the map.
:func:`bellman_fixed_point` returns that fixed point, the slot of an acyclic optimal move at every node
(the expert's rule of :func:`~torchrl_grmpn.graphs.expert.with_expert`, on :math:`\hat c`) and the number
of steps the iteration would have run: the depth of that move tree plus the step that changes nothing.
"""
from __future__ import annotations

import torch
from tensordict import TensorDict

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.expert import with_expert

__all__ = ["bellman_fixed_point", "tree_depth", "prefer_slot"]


def tree_depth(nbr: torch.Tensor, action: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """Hops from every node to the goal along ``action`` (a move tree), ``[B, N]`` (0 at the goal and where none).

    Pointer doubling: :math:`\\lceil \\log_2 N \\rceil` gathers, no loop over nodes.

    Examples:
        >>> nbr = torch.tensor([[[1], [2], [2]]]); action = torch.tensor([[0, 0, -1]])
        >>> tree_depth(nbr, action, torch.tensor([2])).tolist()
        [[2, 1, 0]]
    """
    B, N, _ = nbr.shape
    has = action >= 0
    node = torch.arange(N, device=nbr.device).expand(B, N)
    jump = torch.where(has, nbr.gather(-1, action.clamp_min(0).unsqueeze(-1)).squeeze(-1), node)
    depth, reach = has.long(), 1
    while reach < N:
        depth = depth + depth.gather(1, jump)
        jump = jump.gather(1, jump)
        reach *= 2
    return depth


def bellman_fixed_point(costs: torch.Tensor, nbr: torch.Tensor, nbr_mask: torch.Tensor, node_mask: torch.Tensor,
                        goal: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, int]:
    r"""Shortest-path costs under ``costs``, an acyclic optimal slot per node, and the iteration's step count.

    Shapes:
        - **costs**: ``[B, N, K]`` (:math:`\hat c \ge 0`); **nbr**, **nbr_mask**: ``[B, N, K]``;
          **node_mask**: ``[B, N]``; **goal**: ``[B]``
        - **output**: ``dist`` ``[B, N]`` (float64, ``inf`` where the goal cannot be reached),
          ``action`` ``[B, N]`` (``-1`` at the goal and where unreachable), and an int: the steps value
          iteration from below takes to its fixed point, counted as :class:`~torchrl_grmpn.modules.base.PlannerCore`
          counts them (the last step changes nothing)

    Examples:
        >>> nbr = torch.tensor([[[1, 2], [2, 2], [2, 2]]])
        >>> mask = torch.tensor([[[True, True], [True, False], [False, False]]])
        >>> costs = torch.tensor([[[1.0, 5.0], [1.0, 0.0], [0.0, 0.0]]])
        >>> node_mask, goal = torch.ones(1, 3, dtype=torch.bool), torch.tensor([2])
        >>> dist, action, steps = bellman_fixed_point(costs, nbr, mask, node_mask, goal)
        >>> dist.tolist(), action.tolist(), steps
        ([[2.0, 1.0, 0.0]], [[0, 0, -1]], 3)
    """
    B, N, _ = nbr.shape
    graph = TensorDict({
        K.POS: torch.zeros(B, N, 0, dtype=torch.float64), K.NODE_MASK: node_mask, K.NBR: nbr, K.NBR_MASK: nbr_mask,
        K.EDGE_COST: costs.detach().double().masked_fill(~nbr_mask, 0.0), K.GOAL: goal,
    }, batch_size=[B])
    graph = with_expert(graph)
    action = graph.get(K.EXPERT_ACTION)
    depth = tree_depth(nbr, action, goal)
    return graph.get(K.EXPERT_DIST), action, int(depth.max()) + 1 if depth.numel() else 1


def prefer_slot(logits: torch.Tensor, slot: torch.Tensor) -> torch.Tensor:
    """``logits`` ``[B, N, K]`` with ``slot`` ``[B, N]`` (``-1``: none) lifted one ulp above the node's largest logit.

    Where ``slot`` is already the largest (GrMPN-BF's kept predecessor during the iteration,
    :mod:`~torchrl_grmpn.modules.bellman`) this is one ulp, which decides exact ties and nothing else; where float
    rounding left it an ulp or two below a tied slot (Dijkstra's move on the solved fixed point), it is lifted past
    it, so the arg-max is ``slot`` either way. The lift is a constant: gradients are
    those of ``logits``.

    Examples:
        >>> lg = torch.tensor([[[-1.0, -1.0000001], [0.5, -2.0]]])
        >>> prefer_slot(lg, torch.tensor([[1, -1]])).argmax(-1).tolist()
        [[1, 0]]
    """
    has = slot >= 0
    index = slot.clamp_min(0).unsqueeze(-1)
    kept = logits.detach().gather(-1, index)
    top = torch.maximum(logits.detach().amax(-1, keepdim=True), kept)
    lift = torch.nextafter(top, torch.full_like(top, float("inf"))) - kept
    lift = torch.where(has.unsqueeze(-1) & torch.isfinite(lift), lift, torch.zeros_like(lift))
    return logits + torch.zeros_like(logits).scatter(-1, index, lift)
