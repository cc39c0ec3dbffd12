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
"""
from __future__ import annotations

import torch
from torch import nn

__all__ = ["cost_to_go_loss", "check_value_weight"]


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


def check_value_weight(value_weight, target: str, deep_supervision: bool) -> float:
    """The validated weight of the value loss (a finite number >= 0; > 0 needs expert labels and every step).

    Examples:
        >>> check_value_weight(1, "expert", True)
        1.0
    """
    if isinstance(value_weight, bool) or not isinstance(value_weight, (int, float)) or not 0 <= value_weight < float("inf"):
        raise ValueError(f"value_weight must be a finite number >= 0, got {value_weight!r}")
    if value_weight and (target == "demo" or not deep_supervision):
        raise ValueError("value_weight > 0 teaches the expert's cost-to-go at every step: it needs expert labels "
                         "(target != 'demo') and deep_supervision=True")
    return float(value_weight)
