"""A vectorised, device-agnostic torch collision checker, conservative with respect to FCL.

Every moving collision geometry is covered by spheres (a cylinder of radius :math:`r` and length
:math:`L` by :math:`n = \\lceil L / s \\rceil + 1` spheres on its axis, spacing :math:`d = L/(n-1)`,
radius :math:`\\sqrt{r^2 + (d/2)^2}`; a box by spheres along its longest axis whose radius also covers
the cross-section's half diagonal), so the spheres' union contains the geometry. The static body's
meshes are covered by axis-aligned boxes (one per horizontal slab: the bounding box of the triangles
that cross the slab, clipped to it), its primitives by spheres. A configuration collides when

.. math::

    \\exists\\, (i, o):\\; \\operatorname{dist}(c_i(q), O_o) < \\rho_i + \\epsilon,

over arm spheres :math:`i` (centre :math:`c_i(q)`, radius :math:`\\rho_i`) and obstacles / enabled body
parts / enabled arm spheres :math:`o`, with the exact point-to-box and point-to-upright-cylinder
distances and a margin :math:`\\epsilon`. Each test over-approximates the exact one, so the checker never
calls an FCL-colliding configuration free (it may call a free one colliding).

Shapes:
    - :meth:`TorchChecker.check`: ``q [B, 7] -> [B]`` bool (``True`` = collision), on ``q``'s device.

Examples:
    >>> import numpy as np, torch
    >>> from torchrl_grmpn.domains.baxter.scene import random_scene
    >>> chk = TorchChecker(random_scene(np.random.default_rng(0)))
    >>> chk.check(torch.zeros(3, 7)).tolist()
    [False, False, False]
"""
from __future__ import annotations

import functools
import math
from typing import List, Tuple

import numpy as np
import torch

from torchrl_grmpn.domains.baxter.robot import BaxterArm, Geom
from torchrl_grmpn.domains.baxter.scene import Scene

__all__ = ["TorchChecker", "cover_spheres", "cover_mesh_boxes"]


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


def _capsule(g: Geom) -> Tuple[np.ndarray, np.ndarray, float]:
    """Segment end points (in the chain frame) and radius of a capsule containing ``g``."""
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


def _segment_distance(p1: torch.Tensor, q1: torch.Tensor, p2: torch.Tensor, q2: torch.Tensor) -> torch.Tensor:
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


@functools.lru_cache(maxsize=4)
def _body_fields_np(left_q: tuple, sets: tuple, spacing: float, res: float):
    from torchrl_grmpn.domains.baxter.fcl_checker import _default_arm

    arm = _default_arm() if left_q == _default_arm().left_arm_q else BaxterArm(left_arm_q=left_q)
    return _compute_fields(arm, sets, spacing, res)


def _body_fields(arm: BaxterArm, sets, spacing: float, res: float, device):
    """Distance fields of the static body (cached per process); see :func:`_compute_fields`."""
    f, lo, shape, b_lo, b_hi = _body_fields_np(arm.left_arm_q, tuple(sets), float(spacing), float(res))
    t = lambda a: torch.as_tensor(a, dtype=torch.float32, device=device)  # noqa: E731
    return t(f), t(lo), float(res), torch.as_tensor(shape, device=device), t(b_lo), t(b_hi)


def _compute_fields(arm: BaxterArm, sets, spacing: float, res: float):
    """Distance fields ``[n_sets * X * Y * Z]`` to the covers of the static body parts in each set.

    The covers (boxes around mesh triangles, spheres around primitives) contain the body, so a field
    value is a lower bound of the distance to the real geometry.
    """
    prims = []  # (body index, kind, data)
    for bj, g in enumerate(arm.body_geoms):
        if g.kind == "mesh":
            c, h = cover_mesh_boxes(g.vertices, g.faces)
            R = g.offset[:3, :3]
            for ci, hi in zip(c, h):
                prims.append((bj, "box", (R @ ci + g.offset[:3, 3], hi, R)))
        else:
            c, r = cover_spheres(g, spacing)
            for ci, ri in zip(c @ g.offset[:3, :3].T + g.offset[:3, 3], r):
                prims.append((bj, "sphere", (ci, ri)))
    ext = [np.abs(p[2][2]) @ p[2][1] if p[1] == "box" else np.full(3, p[2][1]) for p in prims]
    b_lo = np.min([p[2][0] - e for p, e in zip(prims, ext)], 0)
    b_hi = np.max([p[2][0] + e for p, e in zip(prims, ext)], 0)
    pts_lo, pts_hi = b_lo - 0.1, b_hi + 0.1
    shape = np.ceil((pts_hi - pts_lo) / res).astype(np.int64) + 1
    axes = [pts_lo[k] + res * np.arange(shape[k]) for k in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    box = [(i, p) for i, p in enumerate(prims) if p[1] == "box"]
    sph = [(i, p) for i, p in enumerate(prims) if p[1] == "sphere"]
    tt = lambda a: torch.as_tensor(np.asarray(a), dtype=torch.float32)  # noqa: E731
    cols = []
    gt = tt(grid)
    if box:
        bc, bh = tt([p[2][0] for _, p in box]), tt([p[2][1] for _, p in box])
        bR = tt([p[2][2] for _, p in box])
        loc = torch.einsum("nmj,mjk->nmk", gt[:, None] - bc, bR)  # R^T (p - c)
        cols.append(torch.linalg.vector_norm((loc.abs() - bh).clamp_min(0), dim=-1))
    if sph:
        sc, sr = tt([p[2][0] for _, p in sph]), tt([p[2][1] for _, p in sph])
        cols.append(torch.cdist(gt, sc) - sr)
    order = [i for i, _ in box] + [i for i, _ in sph]
    dist = torch.cat(cols, 1).numpy()
    prims = [prims[i] for i in order]
    owner = np.array([p[0] for p in prims])
    fields = []
    for key in sets:
        cols = np.isin(owner, np.asarray(key, dtype=np.int64))
        fields.append(dist[:, cols].min(1) if cols.any() else np.full(len(grid), np.inf, dtype=np.float32))
    return np.concatenate(fields), pts_lo, shape, b_lo, b_hi


class TorchChecker:
    """Batched sphere-based collision checker of the right arm.

    Args:
        scene: obstacles (see :meth:`set_scene`), or ``None``.
        arm: a :class:`BaxterArm`; built on ``device`` if not given.
        spacing: sphere spacing along each link (metres).
        margin: added to every sphere radius (absorbs float32 round-off).
        self_collision: also check the SRDF-enabled self and body pairs.
        device: where the checker runs (``"cpu"``, ``"cuda"``, ...).
        chunk: configurations per vectorised pass (bounds memory).
        field_res: grid step (metres) of the static body's distance fields.
    """

    def __init__(
        self,
        scene: Scene | None = None,
        arm: BaxterArm | None = None,
        spacing: float = 0.05,
        margin: float = 1e-3,
        self_collision: bool = True,
        device: str | torch.device = "cpu",
        chunk: int = 32768,
        field_res: float = 0.02,
    ) -> None:
        if spacing <= 0:
            raise ValueError(f"spacing must be > 0, got {spacing}")
        self.device = torch.device(device)
        self.arm = arm if arm is not None else BaxterArm(device=self.device)
        self.self_collision = bool(self_collision)
        self.chunk = int(chunk)
        dt = torch.float32
        ctr, rad, frame, geom = [], [], [], []
        for gi, g in enumerate(self.arm.arm_geoms):
            c, r = cover_spheres(g, spacing)
            c = c @ g.offset[:3, :3].T + g.offset[:3, 3]  # into the chain frame
            ctr.append(c)
            rad.append(r)
            frame += [int(self.arm.geom_frame[gi])] * len(r)
            geom += [gi] * len(r)
        geom = np.asarray(geom)
        self._sph_local = torch.tensor(np.concatenate(ctr), dtype=dt, device=self.device)
        self._sph_r = torch.tensor(np.concatenate(rad) + margin, dtype=dt, device=self.device)
        self._sph_frame = torch.tensor(frame, dtype=torch.long, device=self.device)
        geom_t = torch.as_tensor(geom, device=self.device)
        # static body -> lower-bound distance fields, one per distinct SRDF-enabled set of body parts
        sets: dict = {}
        set_of_geom = []
        enabled = [tuple(sorted(int(j) for i, j in self.arm.arm_body_pairs if i == gi)) for gi in range(len(self.arm.arm_geoms))]
        for key in enabled:
            set_of_geom.append(sets.setdefault(key, len(sets)))
        self._field, self._f_lo, self._f_h, self._f_shape, self._b_lo, self._b_hi = _body_fields(self.arm, list(sets), spacing, field_res, self.device)
        self._sph_set = torch.as_tensor(np.asarray(set_of_geom)[geom], device=self.device)
        # arm self pairs as capsules
        cap_a, cap_b, cap_r = [], [], []
        for g in self.arm.arm_geoms:
            a_, b_, r_ = _capsule(g)
            cap_a.append(a_)
            cap_b.append(b_)
            cap_r.append(r_ + margin)
        self._cap_a = torch.tensor(np.stack(cap_a), dtype=dt, device=self.device)
        self._cap_b = torch.tensor(np.stack(cap_b), dtype=dt, device=self.device)
        self._cap_frame = torch.as_tensor(self.arm.geom_frame, device=self.device)
        pairs = self.arm.arm_arm_pairs
        self._aa_i = torch.as_tensor(pairs[:, 0], device=self.device)
        self._aa_j = torch.as_tensor(pairs[:, 1], device=self.device)
        cr = torch.tensor(cap_r, dtype=dt, device=self.device)
        self._aa_r = cr[self._aa_i] + cr[self._aa_j]
        self._sph_geom = geom_t
        self.num_spheres = int(self._sph_r.numel())
        self.scene = None
        if scene is not None:
            self.set_scene(scene)

    def set_scene(self, scene: Scene) -> None:
        """Replace the obstacles."""
        if not isinstance(scene, Scene):
            raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
        f = lambda a: torch.as_tensor(np.asarray(a), dtype=torch.float32, device=self.device)  # noqa: E731
        self._box_c, self._box_h = f(scene.box_center).reshape(-1, 3), f(scene.box_half).reshape(-1, 3)
        yaw = f(scene.box_yaw).reshape(-1)
        self._box_cos, self._box_sin = torch.cos(yaw), torch.sin(yaw)
        self._cyl_c = f(scene.cyl_center).reshape(-1, 3)
        self._cyl_r, self._cyl_h = f(scene.cyl_radius).reshape(-1), f(scene.cyl_half).reshape(-1)
        self.scene = scene

    def sphere_centres(self, q: torch.Tensor) -> torch.Tensor:
        """World centres ``[B, S, 3]`` of the arm's covering spheres."""
        T = self.arm.fk(q.to(self.device))  # [B, F, 4, 4]
        self._last_T = T
        T = T[:, self._sph_frame]  # [B, S, 4, 4]
        return (T[..., :3, :3] @ self._sph_local[..., None]).squeeze(-1) + T[..., :3, 3]

    def _check_chunk(self, q: torch.Tensor) -> torch.Tensor:
        p = self.sphere_centres(q)  # [B, S, 3]
        r = self._sph_r
        hit = torch.zeros(p.shape[0], dtype=torch.bool, device=p.device)
        if self.scene is not None:
            if self._box_c.shape[0]:
                d = p[:, :, None, :] - self._box_c  # [B, S, Mb, 3]
                lx = self._box_cos * d[..., 0] + self._box_sin * d[..., 1]
                ly = -self._box_sin * d[..., 0] + self._box_cos * d[..., 1]
                loc = torch.stack([lx, ly, d[..., 2]], -1)
                ex = (loc.abs() - self._box_h).clamp_min(0)
                hit |= ((ex * ex).sum(-1) < (r * r)[:, None]).flatten(1).any(1)
            if self._cyl_c.shape[0]:
                d = p[:, :, None, :] - self._cyl_c  # [B, S, Mc, 3]
                dr = (torch.linalg.vector_norm(d[..., :2], dim=-1) - self._cyl_r).clamp_min(0)
                dz = (d[..., 2].abs() - self._cyl_h).clamp_min(0)
                hit |= ((dr * dr + dz * dz) < (r * r)[:, None]).flatten(1).any(1)
        if self.self_collision:
            # body: d(p) >= field[node] - |p - node| (the field is 1-Lipschitz), node = nearest grid node
            idx = ((p - self._f_lo) / self._f_h).round().long()
            idx = torch.minimum(idx.clamp_min(0), self._f_shape - 1)
            node = self._f_lo + idx.to(p.dtype) * self._f_h
            X, Y, Z = (int(v) for v in self._f_shape.tolist())
            flat = ((self._sph_set * X + idx[..., 0]) * Y + idx[..., 1]) * Z + idx[..., 2]
            lb = self._field[flat] - torch.linalg.vector_norm(p - node, dim=-1)
            # outside the grid, the distance to the body's bounding box is the tighter bound
            out = torch.linalg.vector_norm(torch.maximum(self._b_lo - p, p - self._b_hi).clamp_min(0), dim=-1)
            lb = torch.maximum(lb, out)
            hit |= (lb < r).any(1)
            if self._aa_i.numel():
                T = self._last_T
                R, t = T[:, self._cap_frame, :3, :3], T[:, self._cap_frame, :3, 3]
                A = (R @ self._cap_a[..., None]).squeeze(-1) + t
                Bp = (R @ self._cap_b[..., None]).squeeze(-1) + t
                d = _segment_distance(A[:, self._aa_i], Bp[:, self._aa_i], A[:, self._aa_j], Bp[:, self._aa_j])
                hit |= (d < self._aa_r).any(1)
        return hit

    @torch.no_grad()
    def check(self, q: torch.Tensor | np.ndarray) -> torch.Tensor:
        """Collision flags ``[B]`` for configurations ``q [B, 7]`` (``True`` = may collide)."""
        if isinstance(q, np.ndarray):
            q = torch.from_numpy(q)
        if not isinstance(q, torch.Tensor):
            raise TypeError(f"q must be a torch.Tensor or numpy array, got {type(q).__name__}")
        if q.ndim != 2 or q.shape[-1] != 7:
            raise ValueError(f"q must have shape [B, 7], got {list(q.shape)}")
        q = q.to(device=self.device, dtype=torch.float32)
        outs: List[torch.Tensor] = [self._check_chunk(q[i : i + self.chunk]) for i in range(0, q.shape[0], self.chunk)]
        return torch.cat(outs) if outs else torch.zeros(0, dtype=torch.bool, device=self.device)
