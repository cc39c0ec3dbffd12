"""Conservative covers of collision geometry and the exact distances the torch checker needs.

* :func:`cover_spheres`: spheres whose union contains a cylinder / box / sphere. A cylinder of radius
  :math:`r` and length :math:`L` gets :math:`n = \\lceil L / s \\rceil + 1` spheres on its axis,
  spacing :math:`d = L/(n-1)`, radius

  .. math:: \\rho = \\sqrt{r^2 + (d/2)^2};

  a box gets spheres along its longest axis whose radius also covers the cross-section's half diagonal.
* :func:`cover_mesh_boxes`: axis-aligned boxes covering every triangle of a mesh (one per horizontal slab).
* :func:`capsule`: a segment and radius whose capsule contains a primitive.
* :func:`segment_distance`: exact segment-segment distance (batched).
* :func:`obstacle_sq_excess`: squared distances from points to yawed boxes and upright cylinders.

Shapes:
    - :func:`segment_distance`: ``p1, q1, p2, q2 [..., 3] -> [...]``.
    - :func:`obstacle_sq_excess`: ``p [n, 3] -> [n, M]``.

Examples:
    >>> import torch
    >>> p = torch.tensor([[0.0, 0, 0]]); q = torch.tensor([[1.0, 0, 0]])
    >>> segment_distance(p, q, p + torch.tensor([0.5, 0, 2.0]), q + torch.tensor([0.5, 0, 2.0])).tolist()
    [2.0]
"""
from __future__ import annotations

import math
from typing import Tuple

import numpy as np
import torch

from torchrl_grmpn.domains.baxter.robot import Geom

__all__ = ["cover_spheres", "cover_mesh_boxes", "capsule", "segment_distance", "obstacle_sq_excess"]


def cover_spheres(g: Geom, spacing: float) -> Tuple[np.ndarray, np.ndarray]:
    """Spheres ``(centres [n, 3] in the geometry's frame, radii [n])`` whose union contains ``g``."""
    if g.kind == "sphere":
        return np.zeros((1, 3)), np.array([float(g.params[0])])
    if g.kind == "cylinder":
        r, length = float(g.params[0]), float(g.params[1])
        axis, cross = 2, r
    elif g.kind == "box":
        half = np.asarray(g.params, dtype=np.float64) / 2
        axis = int(np.argmax(half))
        length = 2 * half[axis]
        cross = float(np.linalg.norm(np.delete(half, axis)))
    else:
        raise ValueError(f"cover_spheres does not cover {g.kind!r} geometry")
    n = max(int(math.ceil(length / spacing)) + 1, 2) if length > 0 else 1
    t = np.linspace(-length / 2, length / 2, n) if n > 1 else np.zeros(1)
    d = length / (n - 1) if n > 1 else 0.0
    ctr = np.zeros((n, 3))
    ctr[:, axis] = t
    return ctr, np.full(n, math.sqrt(cross**2 + (d / 2) ** 2))


def cover_mesh_boxes(vertices: np.ndarray, faces: np.ndarray, slabs: int = 12) -> Tuple[np.ndarray, np.ndarray]:
    """Axis-aligned boxes ``(centres [m, 3], half sizes [m, 3])`` covering every triangle of a mesh."""
    tri = vertices[faces]  # [T, 3, 3]
    lo, hi = tri.min(1), tri.max(1)
    z = np.linspace(lo[:, 2].min(), hi[:, 2].max(), slabs + 1)
    centres, halves = [], []
    for z0, z1 in zip(z[:-1], z[1:]):
        sel = (lo[:, 2] <= z1) & (hi[:, 2] >= z0)
        if not sel.any():
            continue
        bmin, bmax = lo[sel].min(0), hi[sel].max(0)
        bmin[2], bmax[2] = max(bmin[2], z0), min(bmax[2], z1)
        centres.append((bmin + bmax) / 2)
        halves.append((bmax - bmin) / 2)
    return np.asarray(centres), np.asarray(halves)


def capsule(g: Geom) -> Tuple[np.ndarray, np.ndarray, float]:
    """Segment end points (in the geometry's chain frame) and radius of a capsule containing ``g``."""
    if g.kind == "cylinder":
        axis, half, rad = 2, float(g.params[1]) / 2, float(g.params[0])
    elif g.kind == "box":
        h = np.asarray(g.params, dtype=np.float64) / 2
        axis = int(np.argmax(h))
        half, rad = float(h[axis]), float(np.linalg.norm(np.delete(h, axis)))
    elif g.kind == "sphere":
        axis, half, rad = 2, 0.0, float(g.params[0])
    else:
        raise ValueError(f"no capsule for {g.kind!r} geometry")
    e = np.zeros(3)
    e[axis] = half
    R, t = g.offset[:3, :3], g.offset[:3, 3]
    return R @ -e + t, R @ e + t, rad


def segment_distance(p1: torch.Tensor, q1: torch.Tensor, p2: torch.Tensor, q2: torch.Tensor) -> torch.Tensor:
    """Exact distance between segments ``[p1, q1]`` and ``[p2, q2]`` (batched over leading dims).

    Closest points :math:`p_1 + s d_1`, :math:`p_2 + t d_2` with :math:`s, t \\in [0, 1]` from the
    clamped stationarity conditions (Ericson, *Real-Time Collision Detection*, 5.1.9).
    """
    eps = 1e-12
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e = (d1 * d1).sum(-1), (d2 * d2).sum(-1)
    b, c, f = (d1 * d2).sum(-1), (d1 * r).sum(-1), (d2 * r).sum(-1)
    a_s, e_s = a.clamp_min(eps), e.clamp_min(eps)
    denom = a * e - b * b
    s = torch.where(denom > eps, ((b * f - c * e) / denom.clamp_min(eps)).clamp(0, 1), torch.zeros_like(a))
    t = (b * s + f) / e_s
    s = torch.where(t < 0, (-c / a_s).clamp(0, 1), torch.where(t > 1, ((b - c) / a_s).clamp(0, 1), s))
    t = t.clamp(0, 1)
    s = torch.where(a > eps, s, torch.zeros_like(s))
    t = torch.where(e > eps, t, torch.zeros_like(t))
    s = torch.where((e <= eps) & (a > eps), (-c / a_s).clamp(0, 1), s)
    t = torch.where((a <= eps) & (e > eps), (f / e_s).clamp(0, 1), t)
    return torch.linalg.vector_norm(p1 + s[..., None] * d1 - p2 - t[..., None] * d2, dim=-1)


def obstacle_sq_excess(
    p: torch.Tensor,
    box_c: torch.Tensor,
    box_h: torch.Tensor,
    box_cos: torch.Tensor,
    box_sin: torch.Tensor,
    cyl_c: torch.Tensor,
    cyl_r: torch.Tensor,
    cyl_h: torch.Tensor,
) -> torch.Tensor:
    """Squared distances ``[n, Mb + Mc]`` from points ``p [n, 3]`` to every obstacle (0 inside).

    A box (centre :math:`c`, half sizes :math:`h`, yaw :math:`\\psi`) gives
    :math:`\\|\\max(|R_\\psi^T (p - c)| - h, 0)\\|^2`; an upright cylinder (radius :math:`\\rho`, half height
    :math:`h_z`) gives :math:`\\max(\\|(p - c)_{xy}\\| - \\rho, 0)^2 + \\max(|(p - c)_z| - h_z, 0)^2`.
    """
    cols = []
    if box_c.shape[0]:
        d = p[:, None, :] - box_c  # [n, Mb, 3]
        lx = box_cos * d[..., 0] + box_sin * d[..., 1]
        ly = -box_sin * d[..., 0] + box_cos * d[..., 1]
        ex = (torch.stack([lx, ly, d[..., 2]], -1).abs() - box_h).clamp_min(0)
        cols.append((ex * ex).sum(-1))
    if cyl_c.shape[0]:
        d = p[:, None, :] - cyl_c  # [n, Mc, 3]
        dr = (torch.linalg.vector_norm(d[..., :2], dim=-1) - cyl_r).clamp_min(0)
        dz = (d[..., 2].abs() - cyl_h).clamp_min(0)
        cols.append(dr * dr + dz * dz)
    if not cols:
        return p.new_full((p.shape[0], 0), float("inf"))
    return torch.cat(cols, 1)
