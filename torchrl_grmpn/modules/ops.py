r"""Tensor operations on padded neighbour lists shared by every planner.

A graph batch stores, for every node :math:`i`, ``K`` out-neighbour slots ``nbr[b, i, k] = j`` (an edge
:math:`i \to j`, the action "move to :math:`j`") and ``nbr_mask[b, i, k]`` (a real edge). Values flow
from :math:`j` back to :math:`i`, so each node aggregates over its out-neighbours' features:

.. math::
    x^{\mathrm{nbr}}_{b,i,k} = x_{b,\,\mathrm{nbr}[b,i,k]}, \qquad
    \mathrm{softmax}_K(s)_{b,i,k} = \frac{m_{b,i,k}\, e^{s_{b,i,k}}}{\sum_{k'} m_{b,i,k'}\, e^{s_{b,i,k'}}}

Everything here is one gather or one reduction over the slot dimension: no ``.item()``, no shape that
depends on the data, so ``torch.compile`` traces it once per ``(B, N, K)``.
"""
from __future__ import annotations

import torch

__all__ = ["flat_index", "gather_nodes", "masked_softmax", "slot_logits", "goal_flag", "gather_goal", "mean_edge_cost",
           "MIN_UNIT"]


def flat_index(nbr: torch.Tensor) -> torch.Tensor:
    """Row indices into a ``[B * N, F]`` view for every slot: ``b * N + nbr[b, i, k]``, shape ``[B * N * K]``.

    Examples:
        >>> flat_index(torch.tensor([[[1], [0]], [[1], [1]]])).tolist()
        [1, 0, 3, 3]
    """
    B, N, _ = nbr.shape
    offset = torch.arange(B, device=nbr.device).view(B, 1, 1) * N
    return (nbr + offset).reshape(-1)


def gather_nodes(x: torch.Tensor, index: torch.Tensor, nbr_shape: torch.Size) -> torch.Tensor:
    """The features of every slot's neighbour.

    Shapes:
        - **x**: ``[B, N, *F]``; **index**: ``[B * N * K]`` from :func:`flat_index`
        - **output**: ``[B, N, K, *F]``

    Examples:
        >>> nbr = torch.tensor([[[1, 0], [0, 1]]])
        >>> x = torch.tensor([[10.0, 20.0]])
        >>> gather_nodes(x, flat_index(nbr), nbr.shape).tolist()
        [[[20.0, 10.0], [10.0, 20.0]]]
    """
    B, N, K = nbr_shape
    feat = x.shape[2:]
    return x.reshape(B * N, *feat).index_select(0, index).view(B, N, K, *feat)


def masked_softmax(scores: torch.Tensor, mask: torch.Tensor, dim: int = 2, sink: bool = False) -> torch.Tensor:
    r"""Softmax over ``dim`` restricted to ``mask``; rows without a real entry give all zeros (not NaN).

    With ``sink=True`` the row also holds an implicit entry of score 0 whose mass is dropped,
    :math:`p_j = m_j e^{s_j} / (1 + \sum_l m_l e^{s_l})`: the weights sum to less than one.

    Shapes:
        - **scores**: ``[B, N, K, ...]``; **mask**: broadcastable to ``scores``
        - **output**: like ``scores``

    Examples:
        >>> s = torch.tensor([[[0.0, 0.0, 5.0], [1.0, 2.0, 3.0]]])
        >>> m = torch.tensor([[[True, True, False], [False, False, False]]])
        >>> masked_softmax(s, m).tolist()
        [[[0.5, 0.5, 0.0], [0.0, 0.0, 0.0]]]
        >>> [round(v, 4) for v in masked_softmax(s, m, sink=True)[0, 0].tolist()]
        [0.3333, 0.3333, 0.0]
    """
    low = torch.finfo(scores.dtype).min
    masked = scores.masked_fill(~mask, low)
    if sink:
        null = torch.zeros_like(masked.narrow(dim, 0, 1))
        p = torch.softmax(torch.cat([masked, null], dim=dim), dim=dim).narrow(dim, 0, scores.shape[dim])
    else:
        p = torch.softmax(masked, dim=dim)
    return p * mask.to(p.dtype)


def slot_logits(values: torch.Tensor, nbr: torch.Tensor, nbr_mask: torch.Tensor) -> torch.Tensor:
    """Each slot's logit is its neighbour's value; ``-inf`` on padded and missing slots.

    Works on one value map ``[B, N]`` or a stack of them ``[B, k, N]``.

    Shapes:
        - **values**: ``[B, N]`` or ``[B, k, N]``; **nbr**, **nbr_mask**: ``[B, N, K]``
        - **output**: ``[B, N, K]`` or ``[B, k, N, K]``

    Examples:
        >>> nbr = torch.tensor([[[1, 0], [1, 1]]])
        >>> mask = torch.tensor([[[True, False], [False, False]]])
        >>> slot_logits(torch.tensor([[1.0, 2.0]]), nbr, mask).tolist()
        [[[2.0, -inf], [-inf, -inf]]]
    """
    B, N, K = nbr.shape
    if values.dim() == 2:
        out = values.gather(1, nbr.reshape(B, N * K)).view(B, N, K)
        return out.masked_fill(~nbr_mask, float("-inf"))
    steps = values.shape[1]
    out = values.gather(2, nbr.reshape(B, 1, N * K).expand(B, steps, N * K)).view(B, steps, N, K)
    return out.masked_fill(~nbr_mask.unsqueeze(1), float("-inf"))


def goal_flag(goal: torch.Tensor, num_nodes: int, dtype: torch.dtype = torch.float32) -> torch.Tensor:
    """One-hot goal indicator ``[B, N]``.

    Examples:
        >>> goal_flag(torch.tensor([2]), 3).tolist()
        [[0.0, 0.0, 1.0]]
    """
    return torch.nn.functional.one_hot(goal, num_nodes).to(dtype)


def gather_goal(x: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """The goal's row of ``x`` ``[B, N, F]`` as ``[B, 1, F]``.

    Examples:
        >>> gather_goal(torch.arange(6.0).view(1, 3, 2), torch.tensor([1])).tolist()
        [[[2.0, 3.0]]]
    """
    return x.gather(1, goal.view(-1, 1, 1).expand(-1, 1, x.shape[-1]))


#: the smallest length unit :func:`mean_edge_cost` returns: below it, positions of order 1 in units of the
#: mean edge cost would overflow float32 through a network (a graph whose positive edge costs average less
#: than this is planned in units of ``MIN_UNIT``: finite, no longer free of its scale)
MIN_UNIT = 1e-6


def mean_edge_cost(edge_cost: torch.Tensor, nbr_mask: torch.Tensor) -> torch.Tensor:
    r"""Each graph's mean **positive** edge cost over its real slots, :math:`\bar c_b`, ``[B]``.

    .. math::
        \bar c_b = \max\Big(\frac{\sum_{ik} m_{bik}\, c_{bik}}{\sum_{ik} m_{bik}\, \mathbb 1[c_{bik} > 0]},\;
        c_{\min}\Big), \qquad \bar c_b = 1 \text{ without a positive cost,}

    with :math:`c_{\min}` = :data:`MIN_UNIT`. Zero-cost edges (duplicate points, zero-length links) do
    not count, so they cannot drag the unit towards zero, and a denormal or zero mean never becomes a
    divisor: everything divided by :math:`\bar c` stays finite. The length unit of a graph drawn at any
    scale (``length_scale="edge"``, GrMPN-BF, soft targets in ``temperature_unit="edge"``).

    Examples:
        >>> mean_edge_cost(torch.tensor([[[2.0, 9.0], [4.0, 0.0]]]), torch.tensor([[[True, False], [True, True]]]))
        tensor([3.])
        >>> mean_edge_cost(torch.tensor([[[1.2e-38], [0.0]]]), torch.ones(1, 2, 1, dtype=torch.bool))
        tensor([1.0000e-06])
    """
    real = nbr_mask.to(edge_cost.dtype if edge_cost.is_floating_point() else torch.float32)
    cost = edge_cost.to(real.dtype) * real
    count = (cost > 0).to(real.dtype).sum((-2, -1))
    mean = cost.sum((-2, -1)) / count.clamp_min(1.0)
    return torch.where(count > 0, mean.clamp_min(MIN_UNIT), torch.ones_like(mean))
