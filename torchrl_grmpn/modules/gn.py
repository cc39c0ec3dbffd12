r"""GrMPN-GN processing step: the paper's Algorithm 1 on padded neighbour lists.

For every edge :math:`i \to j` (slot :math:`k` of node :math:`i`) and every node :math:`i`:

.. math::
    e^{(t)}_{ij} &= g^e\big(\,[\,r_j + \gamma\, v^{(t-1)}_j,\; e^{(t-1)}_{ij},\; \hat e_{ij}\,]\big) \\
    m_i &= \bigoplus_{j \in \mathcal N(i)} e^{(t)}_{ij} \\
    v^{(t)}_i &= g^v\big([\,m_i,\; h_i\,]\big)

:math:`r` is the reward embedding, :math:`h` the node encoding and :math:`\hat e` the edge encoding,
re-injected at every step (encode-process-decode). The edge state carries the Q-like message of
moving from :math:`i` to :math:`j`: the Bellman backup :math:`r_j + \gamma v_j` of the paper's
:math:`g^e(r_j + \gamma e_{ij})`, together with its previous value. :math:`\mathcal N(i)` are the
out-neighbours of :math:`i`: values flow from :math:`j` back to :math:`i`.

:math:`\bigoplus` is the paper's sum (``aggregate="sum"``, a sum over actions as in GPPN) or an
element-wise max over the real slots (``aggregate="max"``, the max over actions of value iteration).
"""
from __future__ import annotations

import torch
from torch import nn

from torchrl_grmpn.modules.mlp import MLP
from torchrl_grmpn.modules.ops import gather_nodes

__all__ = ["GNStep", "AGGREGATES"]

#: GrMPN-GN's aggregations over out-neighbours
AGGREGATES = ("sum", "max")


class GNStep(nn.Module):
    """One shared-weight GrMPN-GN step.

    Args:
        hidden: latent width ``H``.
        layers: layers of the update MLPs :math:`g^e`, :math:`g^v`.
        activation: activation of the MLPs.
        aggregate: ``"sum"`` (paper) or ``"max"`` over the out-neighbours.
        layer_norm: LayerNorm inside :math:`g^e`, :math:`g^v` (paper); ``False`` keeps them piecewise linear,
            so a message can grow with the value it carries (``norm="none"`` of
            :class:`~torchrl_grmpn.modules.GrMPN`).
        spectral_norm: every linear layer of :math:`g^e`, :math:`g^v` at spectral norm 1 (``norm="spectral"``).
        edge_state: the edge update reads its previous state :math:`e^{(t-1)}_{ij}` (paper). ``False`` drops it,
            :math:`e^{(t)}_{ij} = g^e([r_j + \gamma v^{(t-1)}_j, \hat e_{ij}])`: the node states are then the
            whole recurrent state, and with ``spectral_norm`` a step cannot amplify a change of them by more
            than the max over slots does.

    Shapes:
        - **r**, **h**, **v**: ``[B, N, H]``; **e**: ``[B, N, K, H]``; **edge_term**: ``[B, N, K, H]``
          (:meth:`prepare_edges` of the edge encodings :math:`\\hat e`);
          **index**: ``[B * N * K]`` (:func:`~torchrl_grmpn.modules.ops.flat_index`); **mask**: ``[B, N, K]``;
          **gamma**: ``[]``
        - **output**: ``(v [B, N, H], e [B, N, K, H])``

    Examples:
        >>> from torchrl_grmpn.modules.ops import flat_index
        >>> step = GNStep(8)
        >>> nbr = torch.tensor([[[1], [0], [2]]]); mask = torch.tensor([[[True], [True], [False]]])
        >>> x = torch.randn(1, 3, 8); e = torch.zeros(1, 3, 1, 8)
        >>> v, e = step(x, x, x, e, step.prepare_edges(e), flat_index(nbr), mask, torch.tensor(0.9))
        >>> v.shape, e.shape
        (torch.Size([1, 3, 8]), torch.Size([1, 3, 1, 8]))
    """

    def __init__(self, hidden: int = 16, layers: int = 2, activation: str = "relu", aggregate: str = "sum",
                 layer_norm: bool = True, spectral_norm: bool = False, edge_state: bool = True) -> None:
        super().__init__()
        if aggregate not in AGGREGATES:
            raise ValueError(f"aggregate must be one of {AGGREGATES}, got {aggregate!r}")
        self.aggregate, self.edge_state = aggregate, edge_state
        kw = {"layer_norm": layer_norm, "spectral_norm": spectral_norm}
        self.edge_update = MLP(3 * hidden, hidden, hidden, layers, activation, **kw)
        self.node_update = MLP(2 * hidden, hidden, hidden, layers, activation, **kw)

    def prepare_edges(self, e_hat: torch.Tensor) -> torch.Tensor:
        """Step-independent edge terms: the ``e_hat`` part of :math:`g^e`'s first layer, with its bias.

        The first layer of :math:`g^e` is linear in the concatenation, :math:`W [b, e, \\hat e] + c
        = W_b b + W_e e + (W_{\\hat e} \\hat e + c)`: the last term is the same at every step, and
        :math:`W_b b_j` is computed per node before the gather (``N`` rows instead of ``N K``).
        """
        first = self.edge_update[0]
        H = e_hat.shape[-1]
        return nn.functional.linear(e_hat, first.weight[:, 2 * H:], first.bias)

    def forward(self, r, h, v, e, edge_term, index, mask, gamma):
        first = self.edge_update[0]
        H = v.shape[-1]
        weight = first.weight  # read once: with norm="spectral" each read runs its parametrization (an SVD)
        backup = gather_nodes(nn.functional.linear(r + gamma * v, weight[:, :H]), index, mask.shape)
        pre = backup + edge_term
        if self.edge_state:
            pre = pre + nn.functional.linear(e, weight[:, H:2 * H])
        for layer in list(self.edge_update)[1:]:  # the rest of g^e ([LayerNorm,] activation, linear)
            pre = layer(pre)
        real = mask.unsqueeze(-1)
        e = pre * real.to(v.dtype)
        if self.aggregate == "max":  # a node without out-neighbours aggregates zeros
            m = e.masked_fill(~real, float("-inf")).amax(2).masked_fill(~real.any(2), 0.0)
        else:
            m = e.sum(2)
        v = self.node_update(torch.cat([m, h], -1))
        return v, e
