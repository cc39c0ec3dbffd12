r"""The value loss: a planner's per-step values taught the expert's cost-to-go in units of the mean edge cost.

.. math::
    \mathcal{L}_V = \operatorname{mean}_{(t, s) \in M}\;
        \mathrm{Huber}\big(V^{(t)}_s - V^{(t)}_g,\; -d_s / \bar c\big)

over the supervised (step, node) pairs :math:`M`, with :math:`g` the goal, :math:`d` the expert's cost-to-go and
:math:`\bar c` each graph's mean edge cost (:func:`~torchrl_grmpn.modules.ops.mean_edge_cost`). Relative to the
goal's value, so that a constant offset costs nothing; in edge units, so that one weight fits graphs drawn at
any scale. The ranking loss on the expert's moves is blind to how the values scale with the distance: an update
whose value steps shrink by 1% a hop ranks 16x16 mazes as well as one whose steps stay, and loses the ranking
hundreds of hops out (docs/design.md, "Why the learned values fade"). ``GrMPNImitationLoss(value_weight=...)``
adds this loss, the horizon mask applied.

A planner whose values are in the graph's own units and whose costs are only defined up to a factor (GrMPN-BF:
:math:`-V` is the cost-to-go over its learned costs, and doubling every cost changes no move) is taught the
expert's cost-to-go up to that factor instead, ``value_scale="free"`` (:func:`free_scale_cost_to_go_loss`):

.. math::
    r_s = \log\big(V_g - V_s\big) - \log d_s, \qquad
    \mathcal{L}_V = \operatorname{mean}_{(t, s) \in M}\; \mathrm{Huber}\big(r_s - \bar r_b\big)

with :math:`\bar r_b` the mean of :math:`r` over graph :math:`b`'s supervised nodes (its best log-factor), over the
nodes other than the goal with :math:`0 < d_s < \infty`. Where the expert's cost is hidden, this is the densest
signal the labels give about the learned costs: every node's cost-to-go is a sum of them along its route.
"""
from __future__ import annotations

import torch
from torch import nn

__all__ = ["VALUE_SCALES", "cost_to_go_loss", "free_scale_cost_to_go_loss", "scaled_cost_to_go_loss",
           "check_value_weight",
           "check_value_scale"]

#: the units a value loss compares the values in: mean edge costs, or the graph's own up to a factor per graph
VALUE_SCALES = ("edge", "free")


def cost_to_go_loss(values: torch.Tensor, dist: torch.Tensor, goal: torch.Tensor, unit: torch.Tensor,
                    mask: torch.Tensor) -> torch.Tensor:
    """:math:`\\mathcal{L}_V` (see the module docstring); nodes with an infinite ``dist`` are left out.

    Shapes:
        - **values**, **mask**: ``[B, k, N]``; **dist**: ``[B, N]``; **goal**, **unit**: ``[B]``
        - **output**: ``[]``

    Examples:
        >>> dist = torch.tensor([[2.0, 1.0, 0.0]])
        >>> exact = (-dist / 2.0).unsqueeze(1) + 5.0  # the cost-to-go in units of 2, any offset
        >>> mask = torch.ones(1, 1, 3, dtype=torch.bool)
        >>> float(cost_to_go_loss(exact, dist, torch.tensor([2]), torch.tensor([2.0]), mask))
        0.0
        >>> round(float(cost_to_go_loss(2 * exact, dist, torch.tensor([2]), torch.tensor([2.0]), mask)), 4)
        0.2083
    """
    dist = dist.to(values.dtype)
    index = goal.view(-1, 1, 1).expand(-1, values.shape[1], 1)
    relative = values - values.gather(2, index)
    keep = mask & torch.isfinite(dist).unsqueeze(1)
    target = torch.where(keep, -dist.unsqueeze(1) / unit.to(values.dtype).view(-1, 1, 1), torch.zeros_like(relative))
    err = nn.functional.smooth_l1_loss(relative, target, reduction="none")
    return (err * keep).sum() / keep.sum().clamp_min(1).to(values.dtype)


def free_scale_cost_to_go_loss(values: torch.Tensor, dist: torch.Tensor, goal: torch.Tensor,
                               mask: torch.Tensor) -> torch.Tensor:
    """:math:`\mathcal{L}_V` with ``value_scale="free"`` (module docstring): the cost-to-go matched up to a factor per graph.

    Shapes:
        - **values**, **mask**: ``[B, k, N]``; **dist**: ``[B, N]``; **goal**: ``[B]``; **output**: ``[]``

    Examples:
        >>> dist = torch.tensor([[2.0, 1.0, 0.0]])
        >>> mask = torch.ones(1, 1, 3, dtype=torch.bool)
        >>> float(free_scale_cost_to_go_loss((-7.0 * dist).unsqueeze(1), dist, torch.tensor([2]), mask))  # any factor
        0.0
        >>> float(free_scale_cost_to_go_loss(-dist.square().unsqueeze(1), dist, torch.tensor([2]), mask)) > 0
        True
    """
    dist = dist.to(values.dtype)
    index = goal.view(-1, 1, 1).expand(-1, values.shape[1], 1)
    to_go = values.gather(2, index) - values  # the planner's cost-to-go, in its own units
    keep = mask & (torch.isfinite(dist) & (dist > 0)).unsqueeze(1) & (to_go > 0)
    ratio = torch.where(keep, torch.log(torch.where(keep, to_go, torch.ones_like(to_go)))
                        - torch.log(torch.where(keep, dist.unsqueeze(1), torch.ones_like(to_go))),
                        torch.zeros_like(to_go))
    count = keep.sum((1, 2), keepdim=True).clamp_min(1).to(values.dtype)
    centred = ratio - (ratio * keep).sum((1, 2), keepdim=True) / count
    err = nn.functional.smooth_l1_loss(centred, torch.zeros_like(centred), reduction="none")
    return (err * keep).sum() / keep.sum().clamp_min(1).to(values.dtype)


def scaled_cost_to_go_loss(scale: str, values: torch.Tensor, dist: torch.Tensor, goal: torch.Tensor, unit: torch.Tensor,
               mask: torch.Tensor) -> torch.Tensor:
    """:func:`cost_to_go_loss` (``scale="edge"``) or :func:`free_scale_cost_to_go_loss` (``"free"``, no ``unit``)."""
    if scale == "free":
        return free_scale_cost_to_go_loss(values, dist, goal, mask)
    return cost_to_go_loss(values, dist, goal, unit, mask)


def check_value_weight(value_weight, target: str) -> float:
    """The validated weight of the value loss (a finite number >= 0; > 0 needs expert labels).

    Examples:
        >>> check_value_weight(1, "expert")
        1.0
    """
    if (isinstance(value_weight, bool) or not isinstance(value_weight, (int, float))
            or not 0 <= value_weight < float("inf")):
        raise ValueError(f"value_weight must be a finite number >= 0, got {value_weight!r}")
    if value_weight and target == "demo":
        raise ValueError("value_weight > 0 teaches the expert's cost-to-go: it needs expert labels (target != 'demo')")
    return float(value_weight)


def check_value_scale(value_scale) -> str:
    """The validated ``value_scale`` (one of :data:`VALUE_SCALES`)."""
    if value_scale not in VALUE_SCALES:
        raise ValueError(f"value_scale must be one of {VALUE_SCALES}, got {value_scale!r}")
    return value_scale
