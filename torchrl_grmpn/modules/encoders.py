r"""Node encoders :math:`f_v` for arm configurations (paper §4.3, Baxter's 7-joint right arm).

A configuration :math:`q \in \mathbb R^J` is embedded into :math:`\mathbb R^H`. Besides a plain MLP,
the joints can be seen as a chain graph :math:`1 - 2 - \cdots - J` (the serial kinematic chain) with
joint features :math:`x_a = [q_a, \sin q_a, \cos q_a]` plus a learned embedding of the joint index:

.. math::
    \text{GCN:}\quad H^{(l+1)} &= \sigma\big(\hat A H^{(l)} W^{(l)}\big), \qquad
        \hat A = D^{-1/2}(A + I) D^{-1/2} \\
    \text{GN:}\quad e_{ab} &= g^e([h_a, h_b]), \qquad h_a \leftarrow g^v([h_a, \textstyle\sum_{b \sim a} e_{ab}])

and the joint embeddings are read out in chain order: :math:`f_v(q) = W_o\,[h_1, \ldots, h_J]`.
"""
from __future__ import annotations

import torch
from torch import nn

from torchrl_grmpn.modules.mlp import MLP, resolve_activation

__all__ = ["MLPChainEncoder", "GCNChainEncoder", "GNChainEncoder", "make_chain_encoder", "CHAIN_ENCODERS"]


class _ChainBase(nn.Module):
    def __init__(self, joints: int, hidden: int) -> None:
        super().__init__()
        if joints < 2:
            raise ValueError(f"joints must be >= 2 for a chain, got {joints}")
        self.joints, self.hidden = joints, hidden
        self.inp = nn.Linear(3, hidden)
        self.joint_embedding = nn.Parameter(torch.randn(joints, hidden) * 0.1)
        self.readout = nn.Linear(joints * hidden, hidden)

    def _check(self, q: torch.Tensor) -> None:
        if q.shape[-1] != self.joints:
            raise ValueError(f"configurations must have {self.joints} joints in the last dimension, got {q.shape[-1]}")

    def _embed(self, q: torch.Tensor) -> torch.Tensor:
        self._check(q)
        x = torch.stack([q, torch.sin(q), torch.cos(q)], -1)  # [..., J, 3]
        return self.inp(x) + self.joint_embedding

    def _read(self, h: torch.Tensor) -> torch.Tensor:
        return self.readout(h.flatten(-2))


class MLPChainEncoder(nn.Module):
    """:math:`f_v(q) = \\mathrm{MLP}(q)` (paper: MLP-GrMPN).

    Shapes:
        - **q**: ``[..., J]``; **output**: ``[..., H]``

    Examples:
        >>> MLPChainEncoder(7, 16)(torch.zeros(2, 5, 7)).shape
        torch.Size([2, 5, 16])
    """

    def __init__(self, joints: int = 7, hidden: int = 32, layers: int = 2, activation: str = "relu") -> None:
        super().__init__()
        self.joints = joints
        self.mlp = MLP(joints, hidden, hidden, layers, activation)

    def forward(self, q: torch.Tensor) -> torch.Tensor:
        if q.shape[-1] != self.joints:
            raise ValueError(f"configurations must have {self.joints} joints in the last dimension, got {q.shape[-1]}")
        return self.mlp(q)


class GCNChainEncoder(_ChainBase):
    """Graph convolutions over the joint chain (paper: GCN-GrMPN).

    Shapes:
        - **q**: ``[..., J]``; **output**: ``[..., H]``

    Examples:
        >>> GCNChainEncoder(7, 16)(torch.zeros(3, 7)).shape
        torch.Size([3, 16])
    """

    def __init__(self, joints: int = 7, hidden: int = 32, layers: int = 2, activation: str = "relu") -> None:
        super().__init__(joints, hidden)
        adj = torch.eye(joints) + torch.diag(torch.ones(joints - 1), 1) + torch.diag(torch.ones(joints - 1), -1)
        d = adj.sum(1).rsqrt()
        self.register_buffer("adj", d[:, None] * adj * d[None, :])
        self.convs = nn.ModuleList(nn.Linear(hidden, hidden) for _ in range(layers))
        self.act = resolve_activation(activation)()

    def forward(self, q: torch.Tensor) -> torch.Tensor:
        h = self._embed(q)
        for lin in self.convs:
            h = self.act(self.adj @ lin(h))
        return self._read(h)


class GNChainEncoder(_ChainBase):
    """Graph-network blocks (edge then node update, sum aggregation) over the joint chain (paper: GN-GrMPN).

    Shapes:
        - **q**: ``[..., J]``; **output**: ``[..., H]``

    Examples:
        >>> GNChainEncoder(7, 16)(torch.zeros(3, 7)).shape
        torch.Size([3, 16])
    """

    def __init__(self, joints: int = 7, hidden: int = 32, layers: int = 2, activation: str = "relu") -> None:
        super().__init__(joints, hidden)
        self.edge_mlps = nn.ModuleList(MLP(2 * hidden, hidden, hidden, 2, activation) for _ in range(layers))
        self.node_mlps = nn.ModuleList(MLP(2 * hidden, hidden, hidden, 2, activation) for _ in range(layers))

    def forward(self, q: torch.Tensor) -> torch.Tensor:
        h = self._embed(q)
        pad = nn.functional.pad
        for edge_mlp, node_mlp in zip(self.edge_mlps, self.node_mlps):
            lo, hi = h[..., :-1, :], h[..., 1:, :]
            to_lo = edge_mlp(torch.cat([lo, hi], -1))  # message a+1 -> a
            to_hi = edge_mlp(torch.cat([hi, lo], -1))  # message a -> a+1
            m = pad(to_lo, (0, 0, 0, 1)) + pad(to_hi, (0, 0, 1, 0))
            h = h + node_mlp(torch.cat([h, m], -1))
        return self._read(h)


CHAIN_ENCODERS = {"mlp": MLPChainEncoder, "gcn": GCNChainEncoder, "gn": GNChainEncoder}


def make_chain_encoder(
    kind: str, joints: int = 7, hidden: int = 32, layers: int = 2, activation: str = "relu"
) -> nn.Module:
    """Build the node encoder ``"mlp"``, ``"gcn"`` or ``"gn"`` over a ``joints``-joint chain.

    Examples:
        >>> make_chain_encoder("gcn", joints=7, hidden=8)(torch.zeros(7)).shape
        torch.Size([8])
    """
    if kind not in CHAIN_ENCODERS:
        raise ValueError(f"node encoder must be one of {sorted(CHAIN_ENCODERS)}, got {kind!r}")
    return CHAIN_ENCODERS[kind](joints, hidden, layers, activation)
