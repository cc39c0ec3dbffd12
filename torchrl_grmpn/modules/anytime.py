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

**Loop repair.** Where no step proposes a walk that reaches the goal (the zero-cost cycles of twin points
and zero-length edges), the kept walk may still circle. :func:`repair_loops`, which
:class:`~torchrl_grmpn.modules.base.PlannerCore` applies to the logits it returns on request
(``repair_loops=True``, with or without ``anytime``; the keeper itself and the step count are untouched),
sends every such node to the goal if it can reach it: let :math:`A` be the nodes whose greedy walk
arrives, :math:`D` the others. Each round, the nodes :math:`i \in D` with a real slot :math:`k` into
:math:`A` (:math:`\mathrm{nbr}_{ik} \in A`) switch to the highest-logit such slot, by raising :math:`\ell_{ik}` to one
ulp above :math:`\max_{k'} \ell_{ik'}` (as :func:`~torchrl_grmpn.modules.fixed_point.prefer_slot` does; the
values and every other logit are untouched). In a graph where a node on a cycle of the policy can switch,
only those nodes do (breaking a cycle brings its tail along, so fewer moves change); otherwise every node
of :math:`D` that can. Properties:

- *Only nodes of* :math:`D` *change.* A node of :math:`A` keeps its logits, and its walk passes through
  nodes of :math:`A` only (a walk through a node of :math:`D` would not arrive), so its walk, its cost and
  its move stay as they were: so do Succ, Diff and Acc over those nodes (Acc's hits at the nodes of
  :math:`D` may change: a circling walk's nodes get a new move, optimal or not).
- *A switched node arrives.* Its new successor's walk lies in :math:`A`, which no switch changes, so
  :math:`A` grows every round.
- *Every node that can reach the goal ends in* :math:`A`. If a node of :math:`D` can reach the goal, its
  path there leaves :math:`D` along some edge :math:`(u, v)`, :math:`u \in D`, :math:`v \in A`: some node
  switches, so the rounds stop (at most one per node) only when no node of :math:`D` can reach the goal.

It is off by default: the moves it gives are a backward reachability search's, not the network's, and
the learned planners' circling walks are not ties (their logits there differ by about 1, not by an ulp),
so with it a planner's Succ is 100 wherever the goal is reachable, by construction, and no longer
measures the planner (docs/reliability.md, issue 39, has the numbers).
"""
from __future__ import annotations

import math

import torch

from torchrl_grmpn.graphs.hops import policy_cost, policy_loops

__all__ = ["AnytimeKeeper", "repair_loops"]

#: relative margin by which a proposal must be cheaper to replace the kept move
_RTOL = 1e-9


def repair_loops(nbr: torch.Tensor, nbr_mask: torch.Tensor, goal: torch.Tensor, logits: torch.Tensor) -> torch.Tensor:
    r"""The logits with every greedy walk that can reach the goal but does not sent there (module docstring).

    A node whose greedy walk circles or gets stuck switches, round after round, to its highest-logit slot
    whose successor's walk arrives, by a raise to one ulp above its largest logit; nodes whose walk
    arrives keep their logits exactly, gradient included (a raised logit carries none; no validation).

    Shapes:
        - **nbr**, **nbr_mask**: ``[B, N, K]``; **goal**: ``[B]``; **logits**: ``[B, N, K]`` float32 or
          float64 (masked slots ``-inf``); **output**: ``[B, N, K]``, the same dtype

    Examples:
        >>> nbr = torch.tensor([[[1, 2], [0, 2], [2, 2]]])  # 0 <-> 1 at cost 0, both also go on to 2 (goal)
        >>> mask = torch.tensor([[[True, True], [True, True], [False, False]]])
        >>> logits = torch.tensor([[[2.0, 1.0], [2.0, 0.5], [0.0, 0.0]]])  # greedy: 0 -> 1 -> 0 -> ...
        >>> repaired = repair_loops(nbr, mask, torch.tensor([2]), logits)
        >>> repaired.argmax(-1).tolist(), bool(repaired[0, 0, 1] > 2.0), repaired[0, 0, 0].item()
        ([[1, 1, 0]], True, 2.0)
    """
    B, N, K = nbr.shape
    lg, changed = logits.detach(), torch.zeros(nbr.shape, dtype=torch.bool, device=nbr.device)
    zero = torch.zeros(nbr.shape, dtype=torch.float64, device=nbr.device)
    flat = nbr.reshape(B, N * K)
    for _ in range(N):
        action = lg.argmax(-1)
        arrive = torch.isfinite(policy_cost(nbr, nbr_mask, zero, goal, action))
        into = torch.gather(arrive, 1, flat).view(B, N, K) & nbr_mask & ~arrive.unsqueeze(-1)
        can = into.any(-1)
        if not bool(can.any()):
            break
        _, on_cycle = policy_loops(nbr, nbr_mask, goal, action)
        cyc = can & on_cycle
        switch = torch.where(cyc.any(1, keepdim=True), cyc, can)
        slot = lg.masked_fill(~into, -math.inf).argmax(-1, keepdim=True)
        top = lg.max(-1, keepdim=True).values
        raised = torch.nextafter(top, torch.full_like(top, math.inf))
        hit = torch.zeros_like(changed).scatter(-1, slot, switch.unsqueeze(-1))
        lg, changed = torch.where(hit, raised, lg), changed | hit
    return torch.where(changed, lg, logits) if bool(changed.any()) else logits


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
