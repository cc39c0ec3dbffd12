"""Lower-bound distance fields of Baxter's static body (torso, pedestal, head, the fixed left arm).

The body's meshes are covered by axis-aligned boxes (:func:`~.geometry.cover_mesh_boxes`), its
primitives by spheres (:func:`~.geometry.cover_spheres`); the covers contain the body, so the distance
to a cover is a lower bound of the distance to the real geometry:

.. math:: f_k(x) = \\min_{c \\in \\mathcal{C}_k} d(x, c) \\;\\le\\; d(x, \\mathrm{body}_k),

one field per distinct set :math:`k` of body parts the SRDF leaves enabled for some arm link, sampled on
one :class:`~.distance_grid.DistanceGrid` (computed once per process and left-arm pose, then cached).

Shapes:
    - :func:`body_fields`: ``sets`` (tuples of body geometry indices) -> a grid with ``len(sets)`` fields.

Examples:
    >>> from torchrl_grmpn.domains.baxter.robot import BaxterArm
    >>> g = body_fields(BaxterArm(), [(0,)], 0.05, 0.05)     # the torso alone, coarse grid
    >>> g.values.numel() == g.shape[0] * g.shape[1] * g.shape[2]
    True
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import torch

from torchrl_grmpn.domains.baxter.distance_grid import DistanceGrid
from torchrl_grmpn.domains.baxter.geometry import cover_mesh_boxes, cover_spheres
from torchrl_grmpn.domains.baxter.robot import BaxterArm

__all__ = ["body_fields"]


_CACHE: dict = {}  # (left-arm pose, sets, spacing, res) -> CPU grid; the pose fixes the body


def body_fields(arm: BaxterArm, sets: Sequence[tuple], spacing: float, res: float, device="cpu") -> DistanceGrid:
    """The static body's lower-bound distance fields, one per entry of ``sets``, on ``device``."""
    key = (tuple(arm.left_arm_q), tuple(tuple(int(j) for j in s) for s in sets), float(spacing), float(res))
    if key not in _CACHE:
        if len(_CACHE) >= 4:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = _compute(arm, key[1], key[2], key[3])
    return _CACHE[key].to(device)


def _compute(arm: BaxterArm, sets, spacing: float, res: float) -> DistanceGrid:
    box_c, box_h, box_R, box_owner, sph_c, sph_r, sph_owner = [], [], [], [], [], [], []
    for bj, g in enumerate(arm.body_geoms):
        if g.kind == "mesh":
            R, t = g.offset[:3, :3], g.offset[:3, 3]
            for ci, hi in zip(*cover_mesh_boxes(g.vertices, g.faces)):
                box_c.append(R @ ci + t), box_h.append(hi), box_R.append(R), box_owner.append(bj)
        else:
            c, r = cover_spheres(g, spacing)
            for ci, ri in zip(c @ g.offset[:3, :3].T + g.offset[:3, 3], r):
                sph_c.append(ci), sph_r.append(ri), sph_owner.append(bj)
    ext = [np.abs(R) @ h for R, h in zip(box_R, box_h)]
    lo = np.min([c - e for c, e in zip(box_c, ext)] + [c - r for c, r in zip(sph_c, sph_r)], 0)
    hi = np.max([c + e for c, e in zip(box_c, ext)] + [c + r for c, r in zip(sph_c, sph_r)], 0)
    f = lambda a: torch.as_tensor(np.asarray(a), dtype=torch.float32)  # noqa: E731
    bc, bh, bR, sc, sr = (f(box_c).reshape(-1, 3), f(box_h).reshape(-1, 3), f(box_R).reshape(-1, 3, 3),
                          f(sph_c).reshape(-1, 3), f(sph_r))
    owner = np.asarray(box_owner + sph_owner, dtype=np.int64)
    member = [torch.as_tensor(np.flatnonzero(np.isin(owner, np.asarray(s, dtype=np.int64)))) for s in sets]

    def dist(x: torch.Tensor) -> torch.Tensor:
        cols = []
        if len(bc):
            loc = torch.einsum("nmj,mjk->nmk", x[:, None] - bc, bR)  # R^T (x - c)
            cols.append(torch.linalg.vector_norm((loc.abs() - bh).clamp_min(0), dim=-1))
        if len(sc):
            cols.append(torch.cdist(x, sc) - sr)
        d = torch.cat(cols, 1)  # [n, P]
        inf = d.new_full((len(d),), float("inf"))
        return torch.stack([d[:, m].amin(1) if len(m) else inf for m in member], 1)  # [n, n_sets]

    lo_t, hi_t = torch.as_tensor(lo, dtype=torch.float32), torch.as_tensor(hi, dtype=torch.float32)
    return DistanceGrid.build(dist, lo_t - 0.1, hi_t + 0.1, res, block=16384)
