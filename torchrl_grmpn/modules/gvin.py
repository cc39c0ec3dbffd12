r"""Generalized Value Iteration Network (Niu et al., 2018) with the embedding kernel, on any graph.

For every edge :math:`i \to j` and channel :math:`a = 1..A`, with positions :math:`x` and the
kernel score :math:`s^a_{ij} = \mathrm{MLP}^a\big([x_i, x_j, x_i - x_j, x_g]\big)`:

.. math::
    P^a_{ij} &= \frac{m_{ij} \exp s^a_{ij}}{\sum_{l} m_{il} \exp s^a_{il}}
        \quad (\texttt{kernel_norm="softmax"}), \qquad
    P^a_{ij} = \frac{m_{ij} \exp s^a_{ij}}{1 + \sum_{l} m_{il} \exp s^a_{il}}
        \quad (\texttt{"discounted"}), \\
    P^a_{ij} &= \frac{m_{ij}}{\max(\deg_i, 1)}\, s^a_{ij} \quad (\texttt{"degree"}) \\
    Q^{a,(t)}_i &= \sum_j P^a_{ij}\big(\bar R_j + \gamma V^{(t-1)}_j\big), \qquad
    V^{(t)}_i = \max_a Q^{a,(t)}_i, \qquad V^{(0)} = 0 \\
    \ell^{(t)}_{ik} &= \bar R_j + \gamma V^{(t)}_j \quad (\texttt{readout="value"}), \qquad
    \ell^{(t)}_{ik} = \max_a P^a_{ij}\big(\bar R_j + \gamma V^{(t)}_j\big) \quad (\texttt{"q"})

with :math:`j = \mathrm{nbr}(i, k)`, :math:`\bar R_i = w\, \mathbb 1_g(i) + b` (GVIN's reward is the goal
indicator) and :math:`m_{ij}` the real-edge mask. With ``"softmax"`` (the default) each channel's kernel
is a transition distribution over the out-neighbours, so the backup is a :math:`\gamma`-contraction and
:math:`|V| \le |\bar R| / (1 - \gamma)` whatever the positions' scale. A distribution cannot discount one
edge more than another, so its values count hops, not lengths. ``"discounted"`` keeps the bound (each
row sums to less than one) and lets the kernel discount each edge by what it learns from the positions,
as the unbounded kernel of GVIN's code can: :math:`P_{ij} \approx e^{-c\, d_{ij}}` on the best neighbour
(:math:`d_{ij}` the edge's length) makes :math:`V` fall with the path length. The ``"q"`` readout then
scores a move by the edge's share of the backup, so that its own discount counts; with the neighbour's
value alone even the exact cost-to-go picks an optimal move on under half of the Dense test nodes
(docs/results.md, "The Q readout"). The ``"degree"`` kernel (an unbounded score on the
degree-normalised adjacency) lets :math:`V` grow geometrically over the k = 40 steps: on maze
coordinates its first losses reach 7e9 (12x12) to 2e21 (20x20), and on 20x20 mazes it never recovers
(docs/design.md).
"""
from __future__ import annotations

import torch
from torch import nn

from torchrl_grmpn.modules.base import PlannerCore, PlannerModule
from torchrl_grmpn.modules.discount import Discount
from torchrl_grmpn.modules.mlp import MLP
from torchrl_grmpn.modules.ops import flat_index, gather_goal, gather_nodes, goal_flag, masked_softmax, slot_logits

__all__ = ["GVINCore", "GVIN", "KERNEL_NORMS", "READOUTS"]

#: how the embedding kernel's scores become transition weights (see the module docstring)
KERNEL_NORMS = ("softmax", "discounted", "degree")
#: how a move is scored: the neighbour's backed-up value, or the edge's share of the backup
READOUTS = ("value", "q")


class GVINCore(PlannerCore):
    """GVIN on graph tensors (see :class:`GVIN`)."""

    def __init__(
        self, steps: int = 20, channels: int = 8, hidden: int = 32, pos_dim: int = 2, gamma: float = 0.99,
        learn_gamma: bool = False, activation: str = "relu", kernel_norm: str = "softmax", readout: str = "value",
    ) -> None:
        super().__init__(steps)
        if channels < 1:
            raise ValueError(f"channels must be >= 1, got {channels}")
        if kernel_norm not in KERNEL_NORMS:
            raise ValueError(f"kernel_norm must be one of {KERNEL_NORMS}, got {kernel_norm!r}")
        if readout not in READOUTS:
            raise ValueError(f"readout must be one of {READOUTS}, got {readout!r}")
        self.kernel_norm = kernel_norm
        self.readout = readout
        self.pos_dim = pos_dim
        self.kernel = MLP(4 * pos_dim, channels, hidden, 2, activation, layer_norm=False)
        self.reward = nn.Linear(1, 1)
        with torch.no_grad():
            self.reward.weight.fill_(1.0)
            self.reward.bias.zero_()
        self.gamma = Discount(gamma, learn_gamma)

    def _iterate(self, pos, node_mask, nbr, nbr_mask, edge_cost, goal):
        if pos.shape[-1] != self.pos_dim:
            raise ValueError(f"('graph', 'pos') has {pos.shape[-1]} coordinates but GVIN was built with "
                             f"pos_dim={self.pos_dim}")
        B, N, Kk = nbr.shape
        pos = pos if pos.is_floating_point() else pos.float()
        index = flat_index(nbr)
        xi = pos.unsqueeze(2).expand(B, N, Kk, -1)
        xj = gather_nodes(pos, index, nbr.shape)
        xg = gather_goal(pos, goal).unsqueeze(2).expand(B, N, Kk, -1)
        score = self.kernel(torch.cat([xi, xj, xi - xj, xg], -1))  # [B, N, K, A]
        if self.kernel_norm in ("softmax", "discounted"):
            P = masked_softmax(score, nbr_mask.unsqueeze(-1), dim=2, sink=self.kernel_norm == "discounted")
        else:
            m = nbr_mask.to(pos.dtype)
            P = score * (m / m.sum(-1, keepdim=True).clamp(min=1.0)).unsqueeze(-1)
        r = self.reward(goal_flag(goal, N, pos.dtype).unsqueeze(-1)).squeeze(-1)  # [B, N]
        gamma = self.gamma()
        node = node_mask.to(pos.dtype)

        def backup(v):  # each edge's share of every channel's backup, [B, N, K, A]
            return P * gather_nodes(r + gamma * v, index, nbr.shape).unsqueeze(-1)

        def iterate():
            share = backup(torch.zeros_like(r))
            while True:
                v = share.sum(2).amax(-1) * node
                share = backup(v)
                if self.readout == "q":
                    yield v, share.amax(-1).masked_fill(~nbr_mask, float("-inf"))
                else:
                    yield v, slot_logits(r + gamma * v, nbr, nbr_mask)

        return iterate()


class GVIN(PlannerModule):
    """GVIN as a graph-batch :class:`~tensordict.nn.TensorDictModule`.

    Args:
        steps: VI iterations ``k``; overridable per call.
        channels: kernel channels ``A`` (GVIN's discretised directions).
        hidden: width of the embedding-kernel MLP.
        pos_dim: width of ``("graph", "pos")``.
        gamma: discount; ``learn_gamma=True`` learns it.
        activation: the kernel MLP's activation.
        kernel_norm: ``"softmax"`` (a transition distribution per channel, bounded values),
            ``"discounted"`` (the same with a dropped entry of score 0, so each edge can be discounted)
            or ``"degree"`` (the unbounded score on the degree-normalised adjacency).
        readout: ``"value"`` (a move scores its neighbour's backed-up value) or ``"q"`` (the edge's
            largest share of a channel's backup).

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
        learn_gamma: bool = False, activation: str = "relu", kernel_norm: str = "softmax", readout: str = "value",
    ) -> None:
        super().__init__(GVINCore(steps, channels, hidden, pos_dim, gamma, learn_gamma, activation, kernel_norm,
                                  readout))
