r"""Gated Path Planning Network (Lee et al., 2018): the VI update replaced by an LSTM cell per cell.

.. math::
    \eta &= \text{conv}_{3\times3}([\text{free}, \text{goal}]), \quad
        \bar R = \text{conv}_{1\times1}(\eta), \quad h^{(0)} = \text{conv}_{1\times1}(\eta),\;
        c^{(0)} = \text{conv}_{1\times1}(\eta) \\
    h^{(t)}, c^{(t)} &= \mathrm{LSTM}\big(W * [\bar R, h^{(t-1)}],\; (h^{(t-1)}, c^{(t-1)})\big) \\
    \pi^{(t)}_b(s) &= W^\pi_b\, h^{(t)}(s), \qquad V^{(t)}(s) = \max_b \pi^{(t)}_b(s)

(``W *`` a ``kernel x kernel`` convolution; the LSTM cell is shared by all cells and steps.)
"""
from __future__ import annotations

import torch
from torch import nn

from torchrl_grmpn.modules.base import PlannerModule
from torchrl_grmpn.modules.image_base import LATTICE_IN_KEYS, ImagePlannerCore

__all__ = ["GPPNCore", "GPPN"]


class GPPNCore(ImagePlannerCore):
    """GPPN on ``[B, 2, H, W]`` images (see :class:`GPPN`)."""

    def __init__(self, steps: int = 20, l_h: int = 150, kernel: int = 7, l_i: int = 1) -> None:
        super().__init__(steps, kernel)
        self.l_h = l_h
        self.eta = nn.Conv2d(2, l_h, 3, padding=1)
        self.r = nn.Conv2d(l_h, 1, 1)
        self.h0 = nn.Conv2d(l_h, l_h, 1)
        self.c0 = nn.Conv2d(l_h, l_h, 1)
        self.inp = nn.Conv2d(1 + l_h, l_i, kernel, padding=kernel // 2)
        self.lstm = nn.LSTMCell(l_i, l_h)
        self.policy = nn.Conv2d(l_h, 8, 1)

    def _image_plan(self, x: torch.Tensor, steps: int):
        B, _, H, W = x.shape
        eta = self.eta(x)
        r = self.r(eta)
        h, c = self.h0(eta), self.c0(eta)
        to_cells = lambda t: t.permute(0, 2, 3, 1).reshape(B * H * W, -1)  # noqa: E731
        to_map = lambda t: t.view(B, H, W, -1).permute(0, 3, 1, 2)  # noqa: E731
        hc, cc = to_cells(h), to_cells(c)
        qs, vs = [], []
        for _ in range(steps):
            i = self.inp(torch.cat([r, h], 1))
            hc, cc = self.lstm(to_cells(i), (hc, cc))
            h = to_map(hc)
            q = self.policy(h)
            qs.append(q)
            vs.append(q.amax(1))
        return torch.stack(qs, 1), torch.stack(vs, 1)


class GPPN(PlannerModule):
    """GPPN as a graph-batch :class:`~tensordict.nn.TensorDictModule` (lattice domains).

    Args:
        steps: recurrent iterations ``k``; overridable per call.
        l_h: LSTM hidden channels (GPPN: 150).
        kernel: size of the recurrent convolution (GPPN: 7 to 11).
        l_i: LSTM input channels.

    Shapes:
        - **input**: graph batch with ``("lattice", "free")`` ``[B, H, W]``, ``pos`` = (row, col)
        - **output**: ``value [B, N]``, ``values [B, k, N]``, ``logits [B, N, K]``, ``step_logits [B, k, N, K]``

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1]], pos=[[0.0, 0.0], [0.0, 1.0]], goal=1, directed=False)
        >>> g["lattice", "free"] = torch.ones(1, 1, 2, dtype=torch.bool)
        >>> GPPN(steps=3, l_h=8, kernel=3)(g)["step_logits"].shape
        torch.Size([1, 3, 2, 1])
    """

    def __init__(self, steps: int = 20, l_h: int = 150, kernel: int = 7, l_i: int = 1) -> None:
        super().__init__(GPPNCore(steps, l_h, kernel, l_i), in_keys=LATTICE_IN_KEYS)
