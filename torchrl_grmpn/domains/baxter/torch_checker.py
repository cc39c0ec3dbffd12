"""A vectorised, device-agnostic torch collision checker, conservative with respect to FCL.

Every moving collision geometry is covered by spheres (:func:`~.geometry.cover_spheres`: their union
contains the geometry) and, for self-collision, by a capsule (:func:`~.geometry.capsule`). A
configuration collides when

.. math::

    \\exists\\, (i, o):\\; \\operatorname{dist}(c_i(q), O_o) < \\rho_i + \\epsilon,

over arm spheres :math:`i` (centre :math:`c_i(q)`, radius :math:`\\rho_i`) and obstacles / enabled body
parts, or when two SRDF-enabled arm capsules are closer than the sum of their radii. Each test
over-approximates the exact one, so the checker never calls an FCL-colliding configuration free (it
may call a free one colliding). One pass over a batch:

1. forward kinematics (:meth:`BaxterArm.fk_stacked`) and all sphere centres and capsule end points as
   one GEMM of the ``[3B, 4F]`` stacked poses with a block matrix of homogeneous local points;
2. static body: one gather per sphere in the body's lower-bound distance fields
   (:mod:`~.body_field`);
3. obstacles: broad phase with a per-scene :class:`~.distance_grid.DistanceGrid` of the exact obstacle
   distance; only spheres whose lower bound is below their radius get the exact sphere-box /
   sphere-cylinder test, so the result equals the exact sphere test;
4. self: capsule pairs whose bounding spheres overlap get the exact segment distance.

Steps 3 and 4 only look at configurations not already found colliding.

Shapes:
    - :meth:`TorchChecker.check`: ``q [B, 7] -> [B]`` bool (``True`` = collision), on the checker's device.

Examples:
    >>> import numpy as np, torch
    >>> from torchrl_grmpn.domains.baxter.scene import random_scene
    >>> chk = TorchChecker(random_scene(np.random.default_rng(0)))
    >>> chk.check(torch.zeros(3, 7)).tolist()
    [False, False, False]
"""
from __future__ import annotations

from typing import List

import numpy as np
import torch

from torchrl_grmpn.domains.baxter.body_field import body_fields
from torchrl_grmpn.domains.baxter.distance_grid import DistanceGrid
from torchrl_grmpn.domains.baxter.geometry import (capsule, cover_mesh_boxes, cover_spheres, obstacle_sq_excess,
                                                   segment_distance)
from torchrl_grmpn.domains.baxter.robot import BaxterArm
from torchrl_grmpn.domains.baxter.scene import Scene

__all__ = ["TorchChecker", "cover_spheres", "cover_mesh_boxes"]

_TOL = 1e-5  # broad-phase slack for float32 round-off between the grid and the exact test


class TorchChecker:
    """Batched sphere-based collision checker of the right arm.

    Args:
        scene: obstacles (see :meth:`set_scene`), or ``None``.
        arm: a :class:`BaxterArm`; built on ``device`` if not given.
        spacing: sphere spacing along each link (metres).
        margin: added to every sphere and capsule radius (absorbs float32 round-off).
        self_collision: also check the SRDF-enabled self and body pairs.
        device: where the checker runs (``"cpu"``, ``"cuda"``, ...).
        chunk: configurations per vectorised pass (bounds memory; a few thousand keeps CPU caches warm).
        field_res: grid step (metres) of the static body's distance fields.
        scene_res: grid step (metres) of the obstacles' broad-phase distance grid.
    """

    def __init__(
        self,
        scene: Scene | None = None,
        arm: BaxterArm | None = None,
        spacing: float = 0.05,
        margin: float = 1e-3,
        self_collision: bool = True,
        device: str | torch.device = "cpu",
        chunk: int = 4096,
        field_res: float = 0.02,
        scene_res: float = 0.04,
    ) -> None:
        if spacing <= 0:
            raise ValueError(f"spacing must be > 0, got {spacing}")
        if chunk < 1:
            raise ValueError(f"chunk must be >= 1, got {chunk}")
        if scene_res <= 0:
            raise ValueError(f"scene_res must be > 0, got {scene_res}")
        self.device = torch.device(device)
        self.arm = arm if arm is not None else BaxterArm(device=self.device)
        self.self_collision = bool(self_collision)
        self.chunk = int(chunk)
        self.scene_res = float(scene_res)
        geoms, F = self.arm.arm_geoms, len(self.arm.frames)
        # local points per geometry (chain frame): covering spheres, then capsule end points
        ctr, rad, sph_geom = [], [], []
        for gi, g in enumerate(geoms):
            c, r = cover_spheres(g, spacing)
            ctr.append(c @ g.offset[:3, :3].T + g.offset[:3, 3])
            rad.append(r)
            sph_geom += [gi] * len(r)
        caps = [capsule(g) for g in geoms]
        pairs = self.arm.arm_arm_pairs
        pts = np.concatenate(ctr + [np.stack([c[0] for c in caps]), np.stack([c[1] for c in caps])])
        frame = np.concatenate([self.arm.geom_frame[np.asarray(sph_geom)], self.arm.geom_frame, self.arm.geom_frame])
        # block matrix: column s holds [x, y, z, 1] in frame(s)'s rows; then one column per self pair:
        # the difference of the two capsule mid points (linear in the local points)
        L = np.zeros((4 * F, len(pts) + len(pairs)))
        for s, (p, f) in enumerate(zip(pts, frame)):
            L[4 * f : 4 * f + 3, s], L[4 * f + 3, s] = p, 1.0
        nS, nG = len(sph_geom), len(geoms)
        mid = (L[:, nS : nS + nG] + L[:, nS + nG : nS + 2 * nG]) / 2
        for k, (i, j) in enumerate(pairs):
            L[:, len(pts) + k] = mid[:, i] - mid[:, j]
        dt, dev = torch.float32, self.device
        self._L = torch.as_tensor(L, dtype=dt, device=dev)
        self.num_spheres = S = len(sph_geom)
        self._G = len(geoms)
        self._sph_r = torch.as_tensor(np.concatenate(rad) + margin, dtype=dt, device=dev)
        self._sph_r_tol = self._sph_r + _TOL
        self._sph_r2 = self._sph_r**2
        # static body: one lower-bound field per distinct SRDF-enabled set of body parts
        enabled = [tuple(sorted(int(j) for i, j in self.arm.arm_body_pairs if i == gi)) for gi in range(len(geoms))]
        sets: dict = {}
        set_of_geom = [sets.setdefault(key, len(sets)) for key in enabled]
        self._body = body_fields(self.arm, list(sets), spacing, field_res, dev)
        self._sph_set = torch.as_tensor(np.asarray(set_of_geom)[np.asarray(sph_geom)], device=dev)
        self._sph_zero = torch.zeros_like(self._sph_set)  # the obstacle grid has one field
        # arm self pairs: capsules, bounding-sphere broad phase
        cap_r = torch.as_tensor([c[2] + margin for c in caps], dtype=dt, device=dev)
        half = torch.as_tensor([np.linalg.norm(c[1] - c[0]) / 2 for c in caps], dtype=dt, device=dev)
        self._aa_i = torch.as_tensor(pairs[:, 0], device=dev)
        self._aa_j = torch.as_tensor(pairs[:, 1], device=dev)
        self._aa_r = cap_r[self._aa_i] + cap_r[self._aa_j]
        reach = self._aa_r + half[self._aa_i] + half[self._aa_j] + _TOL
        self._aa_reach2 = reach**2
        self._S = S
        self._obs = None
        self.scene = None
        if scene is not None:
            self.set_scene(scene)

    # ------------------------------------------------------------------ scene
    def set_scene(self, scene: Scene) -> None:
        """Replace the obstacles (and rebuild their broad-phase distance grid)."""
        if not isinstance(scene, Scene):
            raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
        f = lambda a: torch.as_tensor(np.asarray(a), dtype=torch.float32, device=self.device)  # noqa: E731
        box_c, box_h = f(scene.box_center).reshape(-1, 3), f(scene.box_half).reshape(-1, 3)
        yaw = f(scene.box_yaw).reshape(-1)
        cyl_c, cyl_r, cyl_h = (f(scene.cyl_center).reshape(-1, 3), f(scene.cyl_radius).reshape(-1),
                               f(scene.cyl_half).reshape(-1))
        self._obs_args = (box_c, box_h, torch.cos(yaw), torch.sin(yaw), cyl_c, cyl_r, cyl_h)
        self.scene = scene
        self._obs = None
        if box_c.shape[0] + cyl_c.shape[0] == 0:
            return
        c, s = self._obs_args[2].abs(), self._obs_args[3].abs()
        box_ext = torch.stack([c * box_h[:, 0] + s * box_h[:, 1], s * box_h[:, 0] + c * box_h[:, 1], box_h[:, 2]], -1)
        cyl_ext = torch.stack([cyl_r, cyl_r, cyl_h], -1)
        lo = torch.cat([box_c - box_ext, cyl_c - cyl_ext]).amin(0)
        hi = torch.cat([box_c + box_ext, cyl_c + cyl_ext]).amax(0)
        pad = float(self._sph_r.max()) + 2 * self.scene_res
        args = self._obs_args
        dist = lambda x: obstacle_sq_excess(x, *args).amin(1, keepdim=True).sqrt()  # noqa: E731
        self._obs = DistanceGrid.build(dist, lo - pad, hi + pad, self.scene_res)

    # ------------------------------------------------------------------ checks
    def _points(self, q: torch.Tensor) -> torch.Tensor:
        """Sphere centres, capsule end points, capsule-pair mid-point offsets: ``[B, 3, S + 2G + P]``."""
        M = self.arm.fk_stacked(q)  # [4F, 3B]
        return (M.t() @ self._L).view(q.shape[0], 3, -1)

    def sphere_centres(self, q: torch.Tensor) -> torch.Tensor:
        """World centres of the arm's covering spheres, in the order of :attr:`sphere_radii`.

        Shapes:
            - **q**: ``[B, 7]`` joint angles (any float dtype and device; computed in float32 on the checker's).
            - **output**: ``[B, S, 3]``, ``S`` = :attr:`num_spheres`.

        Examples:
            >>> import torch
            >>> chk = TorchChecker()
            >>> chk.sphere_centres(torch.zeros(2, 7)).shape == (2, chk.num_spheres, 3)
            True
        """
        return self._points(q.to(self.device, torch.float32))[:, :, : self._S].transpose(1, 2)

    @property
    def sphere_radii(self) -> torch.Tensor:
        """Radii of the arm's covering spheres (metres, ``margin`` included), a copy on the checker's device.

        Shapes:
            - **output**: ``[S]`` float32, ``S`` = :attr:`num_spheres`, in the order of :meth:`sphere_centres`.

        Examples:
            >>> chk = TorchChecker()
            >>> r = chk.sphere_radii
            >>> r.shape == (chk.num_spheres,), bool((r > 0).all())
            (True, True)
        """
        return self._sph_r.clone()

    def capsule_midpoints(self, q: torch.Tensor) -> torch.Tensor:
        """World mid points of the arm's collision capsules, one per geometry of ``arm.arm_geoms``.

        Shapes:
            - **q**: ``[B, 7]`` joint angles (computed in float32 on the checker's device).
            - **output**: ``[B, G, 3]``, ``G = len(arm.arm_geoms)``.

        Examples:
            >>> import torch
            >>> chk = TorchChecker()
            >>> chk.capsule_midpoints(torch.zeros(2, 7)).shape == (2, len(chk.arm.arm_geoms), 3)
            True
        """
        X = self._points(q.to(self.device, torch.float32))
        S, G = self._S, self._G
        return ((X[:, :, S : S + G] + X[:, :, S + G : S + 2 * G]) / 2).transpose(1, 2)

    def obstacle_distance(self, points: torch.Tensor) -> torch.Tensor:
        """Exact distance from each point to the nearest obstacle (box or cylinder) of the scene.

        ``inf`` everywhere in a scene without obstacles; 0 inside an obstacle.

        Shapes:
            - **points**: ``[n, 3]`` world points (float32, on the checker's device).
            - **output**: ``[n]``.

        Raises:
            ValueError: when the checker has no scene (:meth:`set_scene`).

        Examples:
            >>> import numpy as np, torch
            >>> from torchrl_grmpn.domains.baxter.scene import random_scene
            >>> chk = TorchChecker(random_scene(np.random.default_rng(0)))
            >>> d = chk.obstacle_distance(torch.zeros(4, 3))
            >>> d.shape, bool((d >= 0).all())
            (torch.Size([4]), True)
        """
        if self.scene is None:
            raise ValueError("the checker has no scene: call set_scene first")
        sq = obstacle_sq_excess(points, *self._obs_args)
        if sq.shape[1] == 0:
            return torch.full(points.shape[:1], float("inf"), dtype=points.dtype, device=points.device)
        return sq.amin(1).sqrt()

    def _check_chunk(self, q: torch.Tensor) -> torch.Tensor:
        X = self._points(q)
        S, G = self._S, self._G
        P = X[:, :, :S]
        B = X.shape[0]
        hit = torch.zeros(B, dtype=torch.bool, device=X.device)
        if self.self_collision:
            lb = self._body.lower_bound(P, self._sph_set)  # an empty set's field is +inf
            hit = (lb < self._sph_r).any(1)
        if self._obs is not None:
            unc = (self._obs.lower_bound(P, self._sph_zero) < self._sph_r_tol) & ~hit[:, None]
            b, s = unc.nonzero(as_tuple=True)
            if b.numel():
                sq = obstacle_sq_excess(P[b, :, s], *self._obs_args)
                bad = (sq < self._sph_r2[s, None]).any(1)
                hit[b[bad]] = True
        if self.self_collision and self._aa_i.numel():
            A, E, D = X[:, :, S : S + G], X[:, :, S + G : S + 2 * G], X[:, :, S + 2 * G :]
            dx, dy, dz = D.unbind(1)
            near = (dx * dx).addcmul_(dy, dy).addcmul_(dz, dz) < self._aa_reach2
            near &= ~hit[:, None]
            b, k = near.nonzero(as_tuple=True)
            if b.numel():
                i, j = self._aa_i[k], self._aa_j[k]
                d = segment_distance(A[b, :, i], E[b, :, i], A[b, :, j], E[b, :, j])
                hit[b[d < self._aa_r[k]]] = True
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
