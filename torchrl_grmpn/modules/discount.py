r"""The discount :math:`\gamma` of the processing steps, fixed or learnable.

A learnable discount is kept in :math:`(0, 1)` through a logistic parametrisation:

.. math::
    \gamma = \sigma(\theta), \qquad \theta_0 = \log\frac{\gamma_0}{1 - \gamma_0}
"""
from __future__ import annotations

import math

import torch
from torch import nn

__all__ = ["Discount"]


class Discount(nn.Module):
    """A scalar discount factor.

    Args:
        gamma: initial (or fixed) value, in ``(0, 1]`` (``1`` only when fixed).
        learnable: learn it (kept in ``(0, 1)``).

    Shapes:
        - **output**: ``[]`` (a 0-d tensor)

    Examples:
        >>> round(float(Discount(0.9, learnable=True)().detach()), 6)
        0.9
        >>> Discount(1.0)()
        tensor(1.)
    """

    def __init__(self, gamma: float = 0.99, learnable: bool = False) -> None:
        super().__init__()
        gamma = float(gamma)
        if not 0.0 < gamma <= 1.0 or (learnable and gamma >= 1.0):
            raise ValueError(f"gamma must be in (0, 1] (in (0, 1) when learnable), got {gamma}")
        self.learnable = bool(learnable)
        if self.learnable:
            self.theta = nn.Parameter(torch.tensor(math.log(gamma / (1.0 - gamma))))
        else:
            self.register_buffer("gamma", torch.tensor(gamma))

    def forward(self) -> torch.Tensor:
        return torch.sigmoid(self.theta) if self.learnable else self.gamma

    def extra_repr(self) -> str:
        return f"learnable={self.learnable}"
