"""Cross-entropies over a node's neighbour slots: one target slot, any optimal slot, or soft targets.

With slot logits :math:`\ell_{ik}` (``-inf`` on padded or missing slots) and
:math:`\log p_{ik} = \log \mathrm{softmax}_k(\ell_{ik})`:

.. math::
    \mathrm{nll}(i) = -\log p_{i a_i}, \qquad
    \mathrm{nll}_{\mathcal O}(i) = -\log \textstyle\sum_{k \in \mathcal O(i)} p_{ik}, \qquad
    \mathrm{nll}_{q}(i) = -\textstyle\sum_k q_{ik} \log p_{ik}

for one target slot :math:`a_i`, the set :math:`\mathcal O(i)` of every optimal slot, and soft targets
:math:`q_{i\cdot}`. ``-inf`` logits are clamped to a large finite negative number, so nothing is NaN.
"""
from __future__ import annotations

import torch

__all__ = ["slot_log_probs", "masked_slot_nll", "any_optimal_nll", "soft_slot_nll"]

_NEG = -1e9  # finite stand-in for -inf logits: keeps log-softmax and its gradient finite


def slot_log_probs(logits: torch.Tensor) -> torch.Tensor:
    """Log-softmax over the slots, ``-inf`` logits clamped to :data:`_NEG` so that nothing is NaN."""
    return torch.log_softmax(logits.clamp_min(_NEG), dim=-1)


def masked_slot_nll(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Negative log-likelihood of ``target`` slots under masked slot logits.

    ``-inf`` logits (padded or missing slots) are clamped to a large finite negative number, so a
    node without any real slot gives a finite (uniform) distribution instead of NaN; such nodes
    never carry a target and are masked out by the caller.

    Shapes:
        - **logits**: ``[..., N, K]``
        - **target**: ``[..., N]`` slot indices (negative entries are ignored: their nll is 0)
        - **output**: ``[..., N]``

    Examples:
        >>> logits = torch.tensor([[[0.0, float("-inf")], [1.0, 1.0]]])
        >>> [round(v, 4) for v in masked_slot_nll(logits, torch.tensor([[0, 1]]))[0].abs().tolist()]
        [0.0, 0.6931]
    """
    logp = slot_log_probs(logits)
    idx = target.clamp_min(0).unsqueeze(-1)
    nll = -logp.gather(-1, idx).squeeze(-1)
    return torch.where(target >= 0, nll, torch.zeros_like(nll))


def any_optimal_nll(logits: torch.Tensor, optimal: torch.Tensor) -> torch.Tensor:
    """Negative log-probability of moving along *some* optimal slot, :math:`-\log \sum_{k \in O} p_k`.

    Ties between optimal moves then cost nothing: nothing pushes a planner to break them the way
    the expert happened to. Nodes without an optimal slot give 0.

    Shapes:
        - **logits**: ``[..., N, K]``; **optimal**: broadcastable to ``logits`` (bool)
        - **output**: ``[..., N]``

    Examples:
        >>> logits = torch.tensor([[[0.0, 0.0, float("-inf")], [1.0, 1.0, 1.0]]])
        >>> optimal = torch.tensor([[[True, True, False], [False, False, False]]])
        >>> any_optimal_nll(logits, optimal).abs().tolist()
        [[0.0, 0.0]]
    """
    logp = slot_log_probs(logits)
    optimal = optimal.expand_as(logp)
    best = torch.logsumexp(logp.masked_fill(~optimal, float("-inf")), -1)
    return torch.where(optimal.any(-1), -best, torch.zeros_like(best))


def soft_slot_nll(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Cross-entropy ``-sum_k target_k log softmax(logits)_k`` over the last dim (0 where target is 0)."""
    logp = slot_log_probs(logits)
    return -torch.where(target > 0, target * logp, torch.zeros_like(logp)).sum(-1)
