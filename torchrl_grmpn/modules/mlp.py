r"""The small MLP used for every GrMPN component (encoders, edge/node updates, decoder).

The paper uses two-layer MLPs with ReLU and 16 hidden units; LayerNorm after each hidden layer keeps
the recurrent processing steps stable:

.. math::
    \mathrm{MLP}(x) = W_L\,\sigma(\mathrm{LN}(\cdots \sigma(\mathrm{LN}(W_1 x + b_1)) \cdots)) + b_L
"""
from __future__ import annotations

from typing import Callable

import torch
from torch import nn

__all__ = ["MLP", "UnitSpectralNorm", "unit_spectral_norm", "resolve_activation"]

_ACTIVATIONS: dict[str, type[nn.Module]] = {
    "relu": nn.ReLU,
    "elu": nn.ELU,
    "gelu": nn.GELU,
    "tanh": nn.Tanh,
    "silu": nn.SiLU,
    "leaky_relu": nn.LeakyReLU,
}


def resolve_activation(activation: str | type[nn.Module] | Callable[[], nn.Module]) -> Callable[[], nn.Module]:
    """Return a factory of activation modules from a name (``"relu"``, ``"elu"``, ...) or a class.

    Examples:
        >>> resolve_activation("relu")()
        ReLU()
    """
    if isinstance(activation, str):
        if activation.lower() not in _ACTIVATIONS:
            raise ValueError(f"activation must be one of {sorted(_ACTIVATIONS)} or an nn.Module class, "
                             f"got {activation!r}")
        return _ACTIVATIONS[activation.lower()]
    if callable(activation):
        return activation
    raise TypeError(f"activation must be a name or an nn.Module class, got {type(activation).__name__}")


class UnitSpectralNorm(nn.Module):
    r"""A weight of spectral norm 1: :math:`W \mapsto W / \sigma_{\max}(W)`.

    Exact (one SVD of the small weight per use) and stateless, unlike
    :func:`torch.nn.utils.parametrizations.spectral_norm`, whose power iteration moves its estimate at
    every training-mode forward, so that two calls on the same input would differ. A norm of exactly 1,
    not at most 1: a layer that starts below 1 damps what it passes on, and a planner's values then fade
    with the distance until training lifts it (measured: docs/probes.md).

    Examples:
        >>> w = UnitSpectralNorm()(torch.tensor([[3.0, 0.0], [0.0, 0.5]]))
        >>> w.tolist()
        [[1.0, 0.0], [0.0, 0.1666666716337204]]
    """

    def forward(self, weight: torch.Tensor) -> torch.Tensor:
        return weight / torch.linalg.matrix_norm(weight, ord=2).clamp_min(torch.finfo(weight.dtype).tiny)


def unit_spectral_norm(linear: nn.Linear) -> nn.Linear:
    """Register :class:`UnitSpectralNorm` on ``linear.weight`` (in place); returns ``linear``.

    Examples:
        >>> lin = unit_spectral_norm(nn.Linear(4, 3))
        >>> round(float(torch.linalg.matrix_norm(lin.weight.detach(), ord=2)), 5)
        1.0
    """
    nn.utils.parametrize.register_parametrization(linear, "weight", UnitSpectralNorm())
    return linear


class MLP(nn.Sequential):
    r"""``layers`` linear layers with LayerNorm and an activation between them.

    Args:
        in_features: input width.
        out_features: output width.
        hidden: hidden width (paper: 16; 32 for 20x20 mazes and Baxter).
        layers: number of linear layers (paper: 2).
        activation: activation name or class.
        layer_norm: LayerNorm after every hidden linear layer.
        final_activation: also normalise and activate the output (for latent encoders).
        spectral_norm: every linear layer's weight at spectral norm 1 (:class:`UnitSpectralNorm`), so that
            with a 1-Lipschitz activation the MLP is 1-Lipschitz:
            :math:`\lVert f(x) - f(y) \rVert_2 \le \lVert x - y \rVert_2`.

    Shapes:
        - **input**: ``[..., in_features]``
        - **output**: ``[..., out_features]``

    Examples:
        >>> mlp = MLP(3, 5, hidden=16)
        >>> mlp(torch.zeros(2, 7, 3)).shape
        torch.Size([2, 7, 5])
    """

    def __init__(
        self,
        in_features: int,
        out_features: int,
        hidden: int = 16,
        layers: int = 2,
        activation: str | type[nn.Module] = "relu",
        layer_norm: bool = True,
        final_activation: bool = False,
        spectral_norm: bool = False,
    ) -> None:
        if layers < 1:
            raise ValueError(f"layers must be >= 1, got {layers}")
        if hidden < 1 or in_features < 1 or out_features < 1:
            raise ValueError(f"widths must be >= 1, got in={in_features}, hidden={hidden}, out={out_features}")
        act = resolve_activation(activation)
        mods: list[nn.Module] = []
        width = in_features
        for i in range(layers):
            last = i == layers - 1
            out = out_features if last else hidden
            linear = nn.Linear(width, out)
            mods.append(unit_spectral_norm(linear) if spectral_norm else linear)
            if not last or final_activation:
                if layer_norm:
                    mods.append(nn.LayerNorm(out))
                mods.append(act())
            width = out
        super().__init__(*mods)
