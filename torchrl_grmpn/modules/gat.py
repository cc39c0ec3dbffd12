r"""GrMPN-GAT processing step: attention over out-neighbours with the heads as action channels.

For node :math:`i`, out-neighbour :math:`j` (slot :math:`k`) and head :math:`a = 1..A`:

.. math::
    b_j &= r_j + \gamma\, v^{(t-1)}_j, \qquad
    q^a_{ij} = W^a b_j + W^a_e \hat e_{ij} \\
    s^a_{ij} &= \mathrm{LeakyReLU}\big(\beta^{a\top}_{s} W^a b_i + \beta^{a\top}_{d} W^a b_j
                + \beta^{a\top}_{e} W^a_e \hat e_{ij}\big), \qquad
    \alpha^a_{ij} = \frac{\exp s^a_{ij}}{\sum_{j' \in \mathcal N(i)} \exp s^a_{ij'}} \\
    m_i &= \textstyle\bigoplus_a \sum_{j \in \mathcal N(i)} \alpha^a_{ij}\, q^a_{ij}, \qquad
    v^{(t)}_i = g^v\big([\,m_i,\; h_i\,]\big)

:math:`\bigoplus_a` is the sum over heads (the paper, :math:`V_i = \sum_a \ldots`) or the mean
(``head_reduce="mean"``, as the original code averaged separate cores). The softmax runs over the
``K`` padded slots with padding masked out.

With ``attention_scale="log_degree"`` the scores are multiplied by :math:`\log(1 + d_i)`, with
:math:`d_i` the out-degree of :math:`i`: :math:`\alpha^a_{ij} \propto \exp\big(\log(1 + d_i)\, s^a_{ij}\big)`.
A softmax over more neighbours spreads its mass wider, so an attention learnt on graphs of low
degree blurs the backup toward a mean on graphs of high degree; the factor keeps the weight of the
best-scored neighbour against the others of the same order as the degree grows (the log-n scaling
of attention, Chiang and Cholak, 2022).

The messages :math:`q^a_{ij}` are never materialised (``[B, N, K, A, H]`` would dominate time and
memory): since :math:`W^a` is linear,

.. math::
    \sum_j \alpha^a_{ij} q^a_{ij} = W^a \Big(\sum_j \alpha^a_{ij} b_j\Big)
        + W^a_e \Big(\sum_j \alpha^a_{ij} \hat e_{ij}\Big) + c^a \sum_j \alpha^a_{ij},

so a step gathers only :math:`b_j` (width ``H``) and the attention terms fold
:math:`\beta^{a\top} W^a` into one ``[H, A]`` projection. The edge attention terms do not depend on
the step and are computed once per forward (:meth:`GATStep.prepare_edges`).
"""
from __future__ import annotations

import torch
from torch import nn

from torchrl_grmpn.modules.mlp import MLP, unit_spectral_norm
from torchrl_grmpn.modules.ops import gather_nodes, masked_softmax

__all__ = ["GATStep", "ATTENTION_SCALES"]

#: how the attention scores are scaled before the softmax (see the module docstring)
ATTENTION_SCALES = ("none", "log_degree")

#: up to this many slots the per-head sums use a broadcast product (measured on the CPU: faster than
#: ``bmm`` over ``B*N`` tiny blocks for K <= 8, several times slower and memory-bound for K ~ 45)
_BROADCAST_MAX_SLOTS = 8


class GATStep(nn.Module):
    """One shared-weight GrMPN-GAT step.

    Args:
        hidden: latent width ``H`` (also the width of every head).
        heads: number of heads ``A`` (action channels).
        layers: layers of the node update MLP :math:`g^v`.
        activation: activation of the MLP.
        head_reduce: ``"sum"`` (paper) or ``"mean"`` (original code).
        negative_slope: slope of the attention LeakyReLU.
        attention_scale: ``"none"`` (paper) or ``"log_degree"`` (scores times :math:`\log(1 + d_i)`).
        layer_norm: LayerNorm inside :math:`g^v` (paper); ``False`` keeps it piecewise linear (``norm="none"``
            of :class:`~torchrl_grmpn.modules.GrMPN`).
        spectral_norm: the head projections and :math:`g^v`'s linear layers at spectral norm 1
            (``norm="spectral"``).

    Shapes:
        - **r**, **h**, **v**: ``[B, N, H]``; **edges**: the output of :meth:`prepare_edges`;
          **index**: ``[B * N * K]``; **mask**: ``[B, N, K]``; **gamma**: ``[]``
        - **output**: ``(v [B, N, H], e)`` (``e`` passed through)

    Examples:
        >>> from torchrl_grmpn.modules.ops import flat_index
        >>> step = GATStep(8, heads=2)
        >>> nbr = torch.tensor([[[1, 2], [0, 1], [2, 2]]])
        >>> mask = torch.tensor([[[True, True], [True, False], [False, False]]])
        >>> x = torch.randn(1, 3, 8)
        >>> edges = step.prepare_edges(torch.randn(1, 3, 2, 8))
        >>> v, _ = step(x, x, x, None, edges, flat_index(nbr), mask, torch.tensor(0.9))
        >>> v.shape
        torch.Size([1, 3, 8])
    """

    def __init__(
        self,
        hidden: int = 16,
        heads: int = 4,
        layers: int = 2,
        activation: str = "relu",
        head_reduce: str = "sum",
        negative_slope: float = 0.2,
        attention_scale: str = "none",
        layer_norm: bool = True,
        spectral_norm: bool = False,
    ) -> None:
        super().__init__()
        if heads < 1:
            raise ValueError(f"heads must be >= 1, got {heads}")
        if head_reduce not in ("sum", "mean"):
            raise ValueError(f"head_reduce must be 'sum' or 'mean', got {head_reduce!r}")
        if attention_scale not in ATTENTION_SCALES:
            raise ValueError(f"attention_scale must be one of {ATTENTION_SCALES}, got {attention_scale!r}")
        self.hidden, self.heads, self.head_reduce = hidden, heads, head_reduce
        self.attention_scale = attention_scale
        self.negative_slope = negative_slope
        self.lin = nn.Linear(hidden, heads * hidden)
        if spectral_norm:
            unit_spectral_norm(self.lin)
        self.lin_edge = nn.Linear(hidden, heads * hidden, bias=False)
        self.att_src = nn.Parameter(torch.empty(heads, hidden))
        self.att_dst = nn.Parameter(torch.empty(heads, hidden))
        self.att_edge = nn.Parameter(torch.empty(heads, hidden))
        self.node_update = MLP(2 * hidden, hidden, hidden, layers, activation, layer_norm=layer_norm,
                               spectral_norm=spectral_norm)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """Glorot-initialise the attention vectors."""
        for p in (self.att_src, self.att_dst, self.att_edge):
            nn.init.xavier_uniform_(p)

    def prepare_edges(self, e_hat: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Step-independent edge terms: ``(e_hat [B, N, K, H], beta_e . W_e e_hat [B, N, K, A])``."""
        A, H = self.heads, self.hidden
        proj = torch.einsum("aoi,ao->ia", self.lin_edge.weight.view(A, H, H), self.att_edge)
        return e_hat, e_hat @ proj

    def forward(self, r, h, v, e, edges, index, mask, gamma):
        e_hat, se = edges
        B, N, Kk = mask.shape
        A, H = self.heads, self.hidden
        W = self.lin.weight.view(A, H, H)  # [a, out, in]
        c = self.lin.bias.view(A, H)
        # attention terms beta^T (W^a b + c^a) folded into [H, A] projections
        proj = torch.cat([torch.einsum("aoi,ao->ia", W, self.att_src), torch.einsum("aoi,ao->ia", W, self.att_dst)], 1)
        bias = torch.cat([(c * self.att_src).sum(-1), (c * self.att_dst).sum(-1)])
        xb = r + gamma * v  # [B, N, H]
        sc = torch.addmm(bias, xb.reshape(B * N, H), proj).view(B, N, 2 * A)
        # the neighbours' backups and their attention terms, gathered apart (slicing one gathered tensor
        # would cost a full-size zero fill and copy per slice in the backward pass)
        nb = gather_nodes(xb, index, mask.shape)  # [B, N, K, H]
        s = sc[..., :A].unsqueeze(2) + gather_nodes(sc[..., A:].contiguous(), index, mask.shape) + se
        s = nn.functional.leaky_relu(s, self.negative_slope)
        if self.attention_scale == "log_degree":
            s = s * torch.log1p(mask.sum(-1, dtype=s.dtype)).view(B, N, 1, 1)
        alpha = masked_softmax(s, mask.unsqueeze(-1), dim=2)  # [B, N, K, A]
        # per-head attention-weighted sums of the backups and of the edge encodings: [B*N, A, H] each
        W_edge = self.lin_edge.weight.view(A, H, H)
        if Kk <= _BROADCAST_MAX_SLOTS:  # few slots (lattices): a broadcast product summed over K is fastest
            zb = (alpha.unsqueeze(-1) * nb.unsqueeze(3)).sum(2)  # [B, N, A, H]
            ze = (alpha.unsqueeze(-1) * e_hat.unsqueeze(3)).sum(2)
        else:  # many slots (roadmaps): contract K in batched matmuls, never building [B, N, K, A, H]
            at = alpha.reshape(B * N, Kk, A).transpose(1, 2)
            zb = torch.bmm(at, nb.reshape(B * N, Kk, H))
            ze = torch.bmm(at, e_hat.reshape(B * N, Kk, H))
        m = zb.reshape(B * N, A * H) @ W.permute(0, 2, 1).reshape(A * H, H)
        m = m + ze.reshape(B * N, A * H) @ W_edge.permute(0, 2, 1).reshape(A * H, H)
        m = m + alpha.sum(2).reshape(B * N, A) @ c  # bias c^a weighted by the attention mass
        m = m.view(B, N, H)
        if self.head_reduce == "mean":
            m = m / A
        v = self.node_update(torch.cat([m, h], -1))
        return v, e
