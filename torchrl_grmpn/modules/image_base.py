r"""Shared shell of the image planners (VIN, GPPN): graph batch -> image -> per-cell action values -> slots.

A subclass implements ``_image_steps(x [B, 2, H, W])``, which yields ``(q [B, 8, H, W], v [B, H, W])``
after each step; this base turns them into the planner outputs with :mod:`~torchrl_grmpn.modules.lattice`.
"""
from __future__ import annotations

import itertools
from typing import Iterator

import torch

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules import lattice
from torchrl_grmpn.modules.base import GRAPH_IN_KEYS, PlannerCore

__all__ = ["ImagePlannerCore", "LATTICE_IN_KEYS"]

#: graph tensors an image planner reads: the graph keys and the free-cell map
LATTICE_IN_KEYS = [*GRAPH_IN_KEYS, K.LATTICE_FREE]


class ImagePlannerCore(PlannerCore):
    """Base of VIN/GPPN cores: reads ``(..., goal, free)`` and maps image outputs back to slots."""

    _trailing = (2, 1, 2, 2, 2, 0, 2)

    def __init__(self, steps: int, kernel: int) -> None:
        super().__init__(steps)
        if isinstance(kernel, bool) or not isinstance(kernel, int) or kernel < 1 or kernel % 2 != 1:
            raise ValueError(f"kernel must be a positive odd int, got {kernel!r}")

    def _image_steps(self, x: torch.Tensor) -> Iterator[tuple[torch.Tensor, torch.Tensor]]:  # pragma: no cover
        """Encode ``x`` now; return an iterator of ``(q [B, 8, H, W], v [B, H, W])`` after each step, without end."""
        raise NotImplementedError

    def _image_plan(self, x: torch.Tensor, steps: int) -> tuple[torch.Tensor, torch.Tensor]:
        """``steps`` steps of :meth:`_image_steps`, stacked: ``(q [B, k, 8, H, W], v [B, k, H, W])``."""
        qs, vs = zip(*itertools.islice(self._image_steps(x), steps))
        return torch.stack(qs, 1), torch.stack(vs, 1)

    def _iterate(self, pos, node_mask, nbr, nbr_mask, edge_cost, goal, free):
        if free.dim() != 3:
            raise ValueError(f"('lattice', 'free') must be [B, H, W], got {list(free.shape)}")
        pos = pos if pos.is_floating_point() else pos.float()
        cell = lattice.cell_index(pos, node_mask, free.shape[-1])
        actions = lattice.slot_actions(pos, nbr, nbr_mask)
        steps = self._image_steps(lattice.images(free, pos, node_mask, goal))
        return ((lattice.node_values(v, cell, node_mask), lattice.slot_logits_from_q(q, cell, actions)) for q, v in steps)
