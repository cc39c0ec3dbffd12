r"""Generalized Value Iteration Network (Niu et al., 2018) with the embedding kernel, on any graph.

For every edge :math:`i \to j` and channel :math:`a = 1..A`, with positions :math:`x`:

.. math::
    P^a_{ij} &= \frac{m_{ij}}{\max(\deg_i, 1)}\; \mathrm{MLP}^a\big([x_i, x_j, x_i - x_j, x_g]\big) \\
    Q^{a,(t)}_i &= \sum_j P^a_{ij}\big(\bar R_j + \gamma V^{(t-1)}_j\big), \qquad
    V^{(t)}_i = \max_a Q^{a,(t)}_i, \qquad V^{(0)} = 0 \\
    \ell^{(t)}_{ik} &= \bar R_j + \gamma V^{(t)}_j \quad (j = \mathrm{nbr}(i, k))

with :math:`\bar R_i = w\, \mathbb 1_g(i) + b` (GVIN's reward is the goal indicator) and
:math:`m_{ij}` the real-edge mask (the normalised adjacency masks the kernel).
"""
from __future__ import annotations

import torch
from torch import nn

from torchrl_grmpn.modules.base import PlannerCore, PlannerModule
from torchrl_grmpn.modules.discount import Discount
from torchrl_grmpn.modules.mlp import MLP
from torchrl_grmpn.modules.ops import flat_index, gather_goal, gather_nodes, goal_flag, slot_logits

__all__ = ["GVINCore", "GVIN"]


class GVINCore(PlannerCore):
    """GVIN on graph tensors (see :class:`GVIN`)."""

    def __init__(
        self, steps: int = 20, channels: int = 8, hidden: int = 32, pos_dim: int = 2, gamma: float = 0.99,
        learn_gamma: bool = False, activation: str = "relu",
    ) -> None:
        super().__init__(steps)
        if channels < 1:
            raise ValueError(f"channels must be >= 1, got {channels}")
        self.pos_dim = pos_dim
        self.kernel = MLP(4 * pos_dim, channels, hidden, 2, activation, layer_norm=False)
        self.reward = nn.Linear(1, 1)
        with torch.no_grad():
            self.reward.weight.fill_(1.0)
            self.reward.bias.zero_()
        self.gamma = Discount(gamma, learn_gamma)

    def _plan(self, pos, node_mask, nbr, nbr_mask, edge_cost, goal, *, steps: int):
        if pos.shape[-1] != self.pos_dim:
            raise ValueError(f"('graph', 'pos') has {pos.shape[-1]} coordinates but GVIN was built with pos_dim={self.pos_dim}")
        B, N, Kk = nbr.shape
        pos = pos if pos.is_floating_point() else pos.float()
        index = flat_index(nbr)
        xi = pos.unsqueeze(2).expand(B, N, Kk, -1)
        xj = gather_nodes(pos, index, nbr.shape)
        xg = gather_goal(pos, goal).unsqueeze(2).expand(B, N, Kk, -1)
        m = nbr_mask.to(pos.dtype)
        deg = m.sum(-1, keepdim=True).clamp(min=1.0)
        P = self.kernel(torch.cat([xi, xj, xi - xj, xg], -1)) * (m / deg).unsqueeze(-1)  # [B, N, K, A]
        r = self.reward(goal_flag(goal, N, pos.dtype).unsqueeze(-1)).squeeze(-1)  # [B, N]
        gamma = self.gamma()
        node = node_mask.to(pos.dtype)
        v = torch.zeros_like(r)
        values, backups = [], []
        for _ in range(steps):
            backup = r + gamma * v
            q = (P * gather_nodes(backup, index, nbr.shape).unsqueeze(-1)).sum(2)  # [B, N, A]
            v = q.amax(-1) * node
            values.append(v)
            backups.append(r + gamma * v)
        values, backups = torch.stack(values, 1), torch.stack(backups, 1)
        step_logits = slot_logits(backups, nbr, nbr_mask)
        return values[:, -1], values, step_logits[:, -1], step_logits


class GVIN(PlannerModule):
    """GVIN as a graph-batch :class:`~tensordict.nn.TensorDictModule`.

    Args:
        steps: VI iterations ``k``; overridable per call.
        channels: kernel channels ``A`` (GVIN's discretised directions).
        hidden: width of the embedding-kernel MLP.
        pos_dim: width of ``("graph", "pos")``.
        gamma: discount; ``learn_gamma=True`` learns it.

    Shapes:
        - **input**: graph batch (design.md §3)
        - **output**: ``value [B, N]``, ``values [B, k, N]``, ``logits [B, N, K]``, ``step_logits [B, k, N, K]``

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2]], pos=[[0, 0], [1, 0], [1, 1]], goal=2, directed=False)
        >>> out = GVIN(steps=6)(g)
        >>> out["logits"].shape, out["values"].shape
        (torch.Size([1, 3, 2]), torch.Size([1, 6, 3]))
    """

    def __init__(
        self, steps: int = 20, channels: int = 8, hidden: int = 32, pos_dim: int = 2, gamma: float = 0.99,
        learn_gamma: bool = False, activation: str = "relu",
    ) -> None:
        super().__init__(GVINCore(steps, channels, hidden, pos_dim, gamma, learn_gamma, activation))
