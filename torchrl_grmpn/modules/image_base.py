r"""Shared shell of the image planners (VIN, GPPN): graph batch -> image -> per-cell action values -> slots.

A subclass implements ``_image_plan(x [B, 2, H, W], steps) -> (q [B, k, 8, H, W], v [B, k, H, W])``;
this base turns them into the planner outputs with :mod:`~torchrl_grmpn.modules.lattice`.
"""
from __future__ import annotations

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

    def _image_plan(self, x: torch.Tensor, steps: int):  # pragma: no cover - abstract
        raise NotImplementedError

    def _plan(self, pos, node_mask, nbr, nbr_mask, edge_cost, goal, free, *, steps: int):
        if free.dim() != 3:
            raise ValueError(f"('lattice', 'free') must be [B, H, W], got {list(free.shape)}")
        pos = pos if pos.is_floating_point() else pos.float()
        x = lattice.images(free, pos, node_mask, goal)
        q, v = self._image_plan(x, steps)
        cell = lattice.cell_index(pos, node_mask, free.shape[-1])
        actions = lattice.slot_actions(pos, nbr, nbr_mask)
        values = lattice.node_values(v, cell, node_mask)
        step_logits = lattice.slot_logits_from_q(q, cell, actions)
        return values[:, -1], values, step_logits[:, -1], step_logits
