r"""Shared shell of the image planners (VIN, GPPN): graph batch -> image -> per-cell action values -> slots.

A subclass implements ``_image_steps(x [B, C, H, W])``, which yields ``(q [B, 8, H, W], v [B, H, W])``
after each step; this base turns them into the planner outputs with :mod:`~torchrl_grmpn.modules.lattice`.

The image has :math:`C = 2 + F` channels: the free map, the one-hot goal and, for a planner built with
``node_features=F``, the observed node features ``("graph", "x")`` laid on their cells (the map as an image,
as in VIN's and GPPN's papers), after ``feature_scale``:

.. math::
    \text{none:}\ \tilde x_i = x_i, \qquad
    \text{spacing:}\ \tilde x_i = \frac{x_i - \bar x}{s}, \qquad
    \text{standard:}\ \tilde x_i = \frac{x_i - \bar x}{\max(\sigma_x, 10^{-6})}

with :math:`\bar x`, :math:`\sigma_x` the mean and standard deviation of each channel over the graph's nodes
and :math:`s` its cell side (:func:`~torchrl_grmpn.modules.lattice.lattice_spacing`). ``"spacing"`` suits
an elevation in the units of ``pos`` (metres): it keeps what the expert's cost depends on, the slope
(a neighbour's difference of :math:`\tilde x` is :math:`\Delta z / s`), and drops what it does not (the
height above sea level, the unit, the cell size). ``"standard"`` also drops the relief, which a hiking
time needs; ``"none"`` suits features that mean the same on every map (a colour). Measured on the 16x16
terrains (validation Acc / Succ, same seed and batches): VIN after 1,000 updates 54.6 / 39.5 with
``"spacing"``, 53.4 / 38.2 with ``"standard"``, 44.1 / 26.0 with ``"none"`` (elevations in metres); GPPN
(32 channels) after 300 updates 37.4 / 7.1, 35.7 / 3.2 and 27.7 / 1.9.
"""
from __future__ import annotations

import itertools
from typing import Iterator

import torch

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules import lattice
from torchrl_grmpn.modules.base import GRAPH_IN_KEYS, PlannerCore
from torchrl_grmpn.modules.features import feature_count, split_observed

__all__ = ["ImagePlannerCore", "LATTICE_IN_KEYS", "FEATURE_SCALES", "image_in_keys", "scale_features"]

#: graph tensors an image planner reads: the graph keys and the free-cell map
LATTICE_IN_KEYS = [*GRAPH_IN_KEYS, K.LATTICE_FREE]

#: how node features are scaled before they enter the image (module docstring)
FEATURE_SCALES = ("none", "spacing", "standard")

_STD_FLOOR = 1e-6


def image_in_keys(node_features: int) -> list:
    """The keys an image planner with ``node_features`` reads: :data:`LATTICE_IN_KEYS`, then ``("graph", "x")``.

    Examples:
        >>> image_in_keys(1)[-2:]
        [('lattice', 'free'), ('graph', 'x')]
    """
    return LATTICE_IN_KEYS + [K.NODE_X] * bool(node_features)


def scale_features(x: torch.Tensor, node_mask: torch.Tensor, spacing: torch.Tensor, mode: str) -> torch.Tensor:
    """``x [B, N, F]`` scaled per graph and channel as ``mode`` says (module docstring); 0 on padded nodes.

    Examples:
        >>> x = torch.tensor([[[100.0], [110.0], [500.0]]]); m = torch.tensor([[True, True, False]])  # node 2: padding
        >>> scale_features(x, m, torch.tensor([10.0]), "spacing").flatten().tolist()
        [-0.5, 0.5, 0.0]
    """
    w = node_mask.unsqueeze(-1).to(x.dtype)
    if mode == "none":
        return x * w
    count = w.sum(1, keepdim=True).clamp_min(1.0)
    centred = (x - (x * w).sum(1, keepdim=True) / count) * w
    if mode == "spacing":
        return centred / spacing.view(-1, 1, 1).to(x.dtype)
    std = (centred.square().sum(1, keepdim=True) / count).sqrt()
    return centred / std.clamp_min(_STD_FLOOR)


class ImagePlannerCore(PlannerCore):
    """Base of VIN/GPPN cores: reads ``(..., goal, free[, x])`` and maps image outputs back to slots.

    :attr:`in_channels` (``2 + node_features``) is the width of the image :meth:`_image_steps` gets.
    """

    _trailing = (2, 1, 2, 2, 2, 0, 2)

    def __init__(self, steps: int, kernel: int, node_features: int = 0, feature_scale: str = "none") -> None:
        super().__init__(steps)
        if isinstance(kernel, bool) or not isinstance(kernel, int) or kernel < 1 or kernel % 2 != 1:
            raise ValueError(f"kernel must be a positive odd int, got {kernel!r}")
        self.node_features = feature_count("node_features", node_features)
        if feature_scale not in FEATURE_SCALES:
            raise ValueError(f"feature_scale must be one of {FEATURE_SCALES}, got {feature_scale!r}")
        self.feature_scale = feature_scale
        self.in_channels = 2 + self.node_features
        if self.node_features:
            self._trailing = ImagePlannerCore._trailing + (2,)

    def forward(self, *tensors: torch.Tensor, **kwargs):
        if len(tensors) > 6 and tensors[6] is None:
            raise KeyError("the graph batch has no ('lattice', 'free') map: image planners need a lattice domain "
                           "(a terrain dataset written before its generator kept the map: generate it again)")
        if self.node_features and (len(tensors) != len(self._trailing) or tensors[-1] is None):
            raise ValueError(f"{type(self).__name__} was built with node_features={self.node_features}: the graph "
                             f"batch must hold ('graph', 'x') [B, N, {self.node_features}], and it has none")
        return super().forward(*tensors, **kwargs)

    def _image_steps(self, x: torch.Tensor) -> Iterator[tuple[torch.Tensor, torch.Tensor]]:  # pragma: no cover
        """Encode ``x`` now; return an iterator of ``(q [B, 8, H, W], v [B, H, W])`` after each step, without end."""
        raise NotImplementedError

    def _image_plan(self, x: torch.Tensor, steps: int) -> tuple[torch.Tensor, torch.Tensor]:
        """``steps`` steps of :meth:`_image_steps`, stacked: ``(q [B, k, 8, H, W], v [B, k, H, W])``."""
        qs, vs = zip(*itertools.islice(self._image_steps(x), steps))
        return torch.stack(qs, 1), torch.stack(vs, 1)

    def _iterate(self, pos, node_mask, nbr, nbr_mask, edge_cost, goal, free, *observed):
        if free.dim() != 3:
            raise ValueError(f"('lattice', 'free') must be [B, H, W], got {list(free.shape)}")
        x, _ = split_observed(observed, self.node_features, 0, nbr.shape)
        pos = pos if pos.is_floating_point() else pos.float()
        spacing = lattice.lattice_spacing(pos, nbr, nbr_mask)
        pos = pos / spacing.view(-1, 1, 1)
        cell = lattice.cell_index(pos, node_mask, free.shape[-1])
        actions = lattice.slot_actions(pos, nbr, nbr_mask)
        if x is not None:
            x = scale_features(x.to(pos.dtype), node_mask, spacing, self.feature_scale)
        steps = self._image_steps(lattice.images(free, pos, node_mask, goal, x))
        return ((lattice.node_values(v, cell, node_mask), lattice.slot_logits_from_q(q, cell, actions))
                for q, v in steps)
