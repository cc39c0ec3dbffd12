r"""Anytime planning: keep, at every node, the best move any processing step proposed, by exact policy evaluation.

A planner's step :math:`t` proposes the greedy policy :math:`\pi_t(i) = \arg\max_k \ell^{(t)}_{ik}`. The
graph's edge costs are part of the planner's input, so the cost of following a policy from every node
is known exactly (:func:`~torchrl_grmpn.graphs.hops.policy_cost`, :math:`C_\pi(i) = \infty` when the walk
loops or gets stuck). :class:`AnytimeKeeper` keeps a policy :math:`\pi^*` and its costs :math:`V^*` and,
at every step, takes the proposal at the nodes where it is strictly cheaper,

.. math::
    \pi'(i) = \begin{cases} \pi_t(i) & C_{\pi_t}(i) < V^*(i) \\ \pi^*(i) & \text{otherwise,} \end{cases}
    \qquad (\pi^*, V^*) \leftarrow (\pi', C_{\pi'}) \text{ if } C_{\pi'} \le V^* \text{ everywhere.}

With positive edge costs the acceptance always holds: :math:`V' = \min(V^*, C_{\pi_t})` satisfies
:math:`V'(i) \ge c_{i\pi'(i)} + V'(\pi'(i))`, so the walk of :math:`\pi'` from :math:`i` costs at most
:math:`V'(i)` (policy improvement), unless it circles: a cycle of :math:`\pi'` can only be one of zero
cost (duplicate points, zero-length edges) that mixes kept and proposed moves. Such a merge is not thrown
away: the proposed moves of the nodes whose merged walk is not cheaper than the kept one (it circles, or
leads into a dropped proposal) fall back to the kept moves, round after round, until every remaining
proposal is cheaper (a node without one then walks the kept moves into cheaper walks, so it costs no
more), and a step's progress elsewhere is kept. So the kept policy's cost never rises
with more steps, at any node: Succ and Diff of the greedy walk are monotone in :math:`k`; a circling walk
costs :math:`\infty`, so any step's walk that reaches the goal replaces it. The outputs at a node are
those of the step whose move is kept.
"""
from __future__ import annotations

import torch

from torchrl_grmpn.graphs.hops import policy_cost

__all__ = ["AnytimeKeeper"]

#: relative margin by which a proposal must be cheaper to replace the kept move
_RTOL = 1e-9


class AnytimeKeeper:
    """The best-so-far policy of a planner's steps (module docstring), for one batch of graphs.

    Shapes:
        - **nbr**, **nbr_mask**, **edge_cost**: ``[B, N, K]``; **goal**: ``[B]``
        - :meth:`update` takes and returns ``value [B, N]``, ``logits [B, N, K]``

    Examples:
        >>> nbr = torch.tensor([[[1, 2], [2, 0], [2, 2]]])
        >>> mask = torch.tensor([[[True, True], [True, True], [False, False]]])
        >>> cost = torch.tensor([[[1.0, 5.0], [1.0, 1.0], [0.0, 0.0]]])
        >>> keeper = AnytimeKeeper(nbr, mask, cost, torch.tensor([2]))
        >>> good = torch.tensor([[[1.0, 0.0], [1.0, 0.0], [0.0, 0.0]]])  # 0 -> 1 -> 2: cost 2 from node 0
        >>> _ = keeper.update(torch.zeros(1, 3), good)
        >>> _, logits, improved = keeper.update(torch.zeros(1, 3), -good)  # 0 -> 2 (cost 5), 1 -> 0
        >>> logits.argmax(-1).tolist(), keeper.cost.tolist(), improved
        ([[0, 0, 0]], [[2.0, 1.0, 0.0]], False)
    """

    def __init__(self, nbr: torch.Tensor, nbr_mask: torch.Tensor, edge_cost: torch.Tensor, goal: torch.Tensor) -> None:
        self.nbr, self.nbr_mask, self.edge_cost, self.goal = nbr, nbr_mask, edge_cost, goal
        self.value = self.logits = self.action = self.cost = None

    def _cost(self, action: torch.Tensor) -> torch.Tensor:
        return policy_cost(self.nbr, self.nbr_mask, self.edge_cost, self.goal, action)

    @torch.no_grad()
    def _merge(self, logits: torch.Tensor):
        """``(better [B, N], merged action, its cost)``, or ``None`` when no node has a cheaper proposal."""
        action = logits.argmax(-1)
        better = self._cost(action) < self.cost * (1 - _RTOL)
        while bool(better.any()):
            merged = torch.where(better, action, self.action)
            cost = self._cost(merged)
            # a proposal whose merged walk is no cheaper: it circles (a zero-cost cycle of kept and proposed
            # moves) or leads into a proposal dropped before; the others keep the step's progress
            worse = better & ~(cost < self.cost * (1 - _RTOL))
            if not bool(worse.any()):
                return better, merged, cost
            better = better & ~worse
        return None

    def update(self, value: torch.Tensor, logits: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, bool]:
        """Offer one step's outputs; return the kept ``(value, logits)`` and whether any node's cost fell."""
        if self.cost is None:
            self.value, self.logits = value, logits
            self.action = logits.argmax(-1)
            self.cost = self._cost(self.action)
            return value, logits, True
        merge = self._merge(logits)
        if merge is None or not bool((merge[2] <= self.cost).all()):
            return self.value, self.logits, False
        better, action, cost = merge
        improved = bool((cost < self.cost * (1 - _RTOL)).any())
        self.value = torch.where(better, value, self.value)
        self.logits = torch.where(better.unsqueeze(-1), logits, self.logits)
        self.action, self.cost = action, cost
        return self.value, self.logits, improved
