"""Exact collision checking of Baxter's right arm with python-fcl.

The arm's URDF collision geometry (cylinders, boxes) is checked against

* the scene obstacles (boxes, upright cylinders) through a dynamic-AABB-tree broad phase
  (``arm manager`` against ``obstacle manager``) with a first-hit callback;
* the static body (torso and pedestal meshes as BVH models, head spheres, the fixed left arm), each
  arm geometry against the body parts the SRDF leaves enabled for its link whose boxes it may touch;
* itself, on the SRDF-enabled pairs whose bounding spheres overlap.

A vectorised numpy broad phase over the whole batch (world AABBs of the arm geometries against the
obstacles' and body parts' AABBs, bounding spheres for the self pairs) first decides which geometries of
which configurations FCL needs to look at; only those get a transform and a manager query, and
configurations with no candidate are free.

A configuration :math:`q` is in collision iff

.. math::

    \\exists (a, b) \\in \\mathcal{P}:\\; A_a(q) \\cap B_b \\neq \\emptyset,

with :math:`\\mathcal{P}` the enabled pairs. Forward kinematics is float64 numpy (no torch), so the
checker runs in worker processes and as an OMPL validity checker.

Shapes:
    - :meth:`FCLChecker.check`: ``q [B, 7] -> [B]`` bool, ``True`` = collision.

Examples:
    >>> import numpy as np
    >>> from torchrl_grmpn.domains.baxter.scene import random_scene
    >>> chk = FCLChecker(random_scene(np.random.default_rng(0)))
    >>> chk.check(np.zeros((2, 7))).tolist()   # the arm stretched forward hits nothing here
    [False, False]
    >>> chk.is_valid(np.zeros(7))
    True
"""
from __future__ import annotations

import logging
from typing import Sequence

import fcl
import numpy as np

from torchrl_grmpn.domains.baxter.robot import BaxterArm, Geom
from torchrl_grmpn.domains.baxter.scene import Scene

__all__ = ["FCLChecker", "default_arm"]

log = logging.getLogger(__name__)


def _fcl_geometry(g: Geom):
    if g.kind == "cylinder":
        return fcl.Cylinder(float(g.params[0]), float(g.params[1]))
    if g.kind == "box":
        return fcl.Box(*map(float, g.params))
    if g.kind == "sphere":
        return fcl.Sphere(float(g.params[0]))
    if g.kind == "mesh":
        m = fcl.BVHModel()
        m.beginModel(len(g.vertices), len(g.faces))
        m.addSubModel(g.vertices.astype(np.float64), g.faces.astype(np.int64))
        m.endModel()
        return m
    raise ValueError(f"unsupported geometry kind {g.kind!r}")


def _transform(T: np.ndarray) -> fcl.Transform:
    return fcl.Transform(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def _yaw(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _aabb(g: Geom) -> np.ndarray:
    """``[2, 3]`` (min, max) axis-aligned box of a static geometry in the base frame."""
    R, t = g.offset[:3, :3], g.offset[:3, 3]
    if g.kind == "mesh":
        v = g.vertices @ R.T + t
        return np.stack([v.min(0), v.max(0)])
    if g.kind == "box":
        e = np.abs(R) @ (np.asarray(g.params, dtype=np.float64) / 2)
    else:
        e = np.full(3, _bounding_radius(g))
    return np.stack([t - e, t + e])


def _bounding_radius(g: Geom) -> float:
    if g.kind == "cylinder":
        return float(np.hypot(g.params[0], g.params[1] / 2))
    if g.kind == "box":
        return float(np.linalg.norm(g.params) / 2)
    return float(g.params[0])


class _FirstHit:
    """Broad-phase callback: narrow phase on each AABB-overlapping pair, stop at the first contact."""

    __slots__ = ("hit", "request")

    def __init__(self) -> None:
        self.hit = False
        self.request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=False)

    def callback(self, o1, o2, _data) -> bool:  # a bound method: fcl wants a routine
        if fcl.collide(o1, o2, self.request, fcl.CollisionResult()):
            self.hit = True
        return self.hit


class FCLChecker:
    """Exact (FCL) collision checker of the right arm in a scene.

    Args:
        scene: the obstacles (:class:`~torchrl_grmpn.domains.baxter.scene.Scene`), or ``None`` for
            self/body collisions only; see :meth:`set_scene`.
        arm: a :class:`BaxterArm` (built once and shared if not given).
        self_collision: also check the SRDF-enabled self and body pairs.
    """

    def __init__(self, scene: Scene | None = None, arm: BaxterArm | None = None, self_collision: bool = True):
        self.arm = arm if arm is not None else default_arm()
        self.self_collision = bool(self_collision)
        geoms = self.arm.arm_geoms
        self._arm_objs = [fcl.CollisionObject(_fcl_geometry(g)) for g in geoms]
        self._arm_mgr = fcl.DynamicAABBTreeCollisionManager()
        self._arm_mgr.registerObjects(self._arm_objs)
        self._arm_mgr.setup()
        body_objs = [fcl.CollisionObject(_fcl_geometry(g), _transform(g.offset)) for g in self.arm.body_geoms]
        self._body_objs = body_objs
        self._body_enabled = np.zeros((len(geoms), len(body_objs)), dtype=bool)  # SRDF-enabled (arm, body) pairs
        if len(self.arm.arm_body_pairs):
            self._body_enabled[self.arm.arm_body_pairs[:, 0], self.arm.arm_body_pairs[:, 1]] = True
        pairs = self.arm.arm_arm_pairs
        self._pairs = pairs
        rad = np.array([_bounding_radius(g) for g in geoms])
        self._rad = rad
        # per geometry: cylinders (radius, half length) and boxes (half sizes) for exact world AABBs
        self._cyl = np.array([[g.params[0], g.params[1] / 2] if g.kind == "cylinder" else [0.0, 0.0] for g in geoms])
        self._is_cyl = np.array([g.kind == "cylinder" for g in geoms])
        self._half = np.array([g.params / 2 if g.kind == "box"
                               else np.full(3, g.params[0] if g.kind == "sphere" else 0.0) for g in geoms])
        # vectorised pre-filter: arm bounding spheres against each body part's AABB
        boxes = np.stack([_aabb(g) for g in self.arm.body_geoms]) if body_objs else np.zeros((0, 2, 3))
        self._body_lo, self._body_hi = boxes[:, 0], boxes[:, 1]  # [Nb, 3]
        # spherical body parts (head): a tighter point-to-capsule test, the capsule holding the arm geometry
        sph = [j for j, g in enumerate(self.arm.body_geoms) if g.kind == "sphere"]
        self._bsph = np.asarray(sph, dtype=np.int64)
        self._bsph_c = np.array([self.arm.body_geoms[j].offset[:3, 3] for j in sph]).reshape(-1, 3)
        self._bsph_r = np.array([float(self.arm.body_geoms[j].params[0]) for j in sph])
        self._cap_r = np.where(self._is_cyl, self._cyl[:, 0], rad)  # capsule radius (segment: cylinder axis)
        self._pair_reach = rad[pairs[:, 0]] + rad[pairs[:, 1]] if len(pairs) else np.zeros(0)
        self._req = fcl.CollisionRequest(num_max_contacts=1, enable_contact=False)
        self._obs_mgr = None
        self.scene = None
        if scene is not None:
            self.set_scene(scene)

    def set_scene(self, scene: Scene) -> None:
        """Replace the obstacles."""
        if not isinstance(scene, Scene):
            raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
        objs = []
        for c, h, y in zip(scene.box_center, scene.box_half, scene.box_yaw):
            objs.append(fcl.CollisionObject(fcl.Box(*(2 * h)), fcl.Transform(_yaw(y), c)))
        for c, r, h in zip(scene.cyl_center, scene.cyl_radius, scene.cyl_half):
            objs.append(fcl.CollisionObject(fcl.Cylinder(float(r), float(2 * h)), fcl.Transform(np.eye(3), c)))
        mgr = fcl.DynamicAABBTreeCollisionManager()
        mgr.registerObjects(objs)
        mgr.setup()
        self._obs_objs, self._obs_mgr, self.scene = objs, mgr, scene
        c, sn = np.abs(np.cos(scene.box_yaw)), np.abs(np.sin(scene.box_yaw))
        h = np.asarray(scene.box_half, dtype=np.float64).reshape(-1, 3)
        box_ext = np.stack([c * h[:, 0] + sn * h[:, 1], sn * h[:, 0] + c * h[:, 1], h[:, 2]], -1)
        cyl_ext = np.stack([scene.cyl_radius, scene.cyl_radius, scene.cyl_half], -1).reshape(-1, 3)
        ctr = np.concatenate([np.reshape(scene.box_center, (-1, 3)), np.reshape(scene.cyl_center, (-1, 3))])
        ext = np.concatenate([box_ext, cyl_ext])
        self._obs_lo, self._obs_hi = ctr - ext, ctr + ext  # [M, 3] obstacle AABBs

    # ------------------------------------------------------------------ checks
    def _extents(self, poses: np.ndarray) -> np.ndarray:
        """Half extents ``[B, G, 3]`` of every arm geometry's world AABB.

        A cylinder (radius :math:`r`, half length :math:`h`, axis :math:`a`) has
        :math:`e_k = r \\sqrt{1 - a_k^2} + h |a_k|`; a box (half sizes :math:`s`, rotation :math:`R`)
        :math:`e = |R| s`; a sphere :math:`e_k = r`.
        """
        R = poses[:, :, :3, :3]
        e = np.einsum("bgkj,gj->bgk", np.abs(R), self._half)
        a = np.abs(R[:, :, :, 2])  # [B, G, 3]
        cyl = self._cyl[:, 0, None] * np.sqrt(np.clip(1 - a * a, 0, None)) + self._cyl[:, 1, None] * a
        return np.where(self._is_cyl[None, :, None], cyl, e)

    def _candidates(self, poses: np.ndarray):
        """Vectorised broad phase: which arm geometries may touch an obstacle / a body part, which pairs may touch.

        World AABBs of the arm geometries (:meth:`_extents`) are tested against the obstacles' and the
        body parts' AABBs; a miss proves the pair free, so FCL only sees the overlapping ones.
        """
        ctr = poses[:, :, :3, 3]  # [B, G, 3]
        ext = self._extents(poses)
        lo, hi = (ctr - ext)[:, :, None], (ctr + ext)[:, :, None]
        if self._obs_mgr is not None and len(self._obs_lo):
            obs = ((lo <= self._obs_hi) & (hi >= self._obs_lo)).all(-1).any(-1)  # [B, G]
        else:
            obs = np.zeros(ctr.shape[:2], dtype=bool)
        if self.self_collision:
            body = ((lo <= self._body_hi) & (hi >= self._body_lo)).all(-1) & self._body_enabled  # [B, G, Nb]
            if len(self._bsph):
                axis = poses[:, :, :3, 2] * self._cyl[None, :, 1, None]  # half axis (0 for non-cylinders)
                w = self._bsph_c - ctr[:, :, None]  # [B, G, Ns, 3]
                s = np.clip((w * axis[:, :, None]).sum(-1) / np.maximum((axis * axis).sum(-1), 1e-12)[:, :, None],
                            -1, 1)
                d = np.linalg.norm(w - s[..., None] * axis[:, :, None], axis=-1)
                body[:, :, self._bsph] &= d <= self._bsph_r + self._cap_r[:, None]
            if len(self._pairs):
                d = np.linalg.norm(ctr[:, self._pairs[:, 0]] - ctr[:, self._pairs[:, 1]], axis=-1)
                near = d <= self._pair_reach
            else:
                near = np.zeros((len(ctr), 0), dtype=bool)
        else:
            body = np.zeros((*ctr.shape[:2], len(self._body_objs)), dtype=bool)
            near = np.zeros((len(ctr), len(self._pairs)), dtype=bool)
        return obs, body, near

    def _collides(self, R: np.ndarray, t: np.ndarray, obs: np.ndarray, body: np.ndarray, near: np.ndarray) -> bool:
        objs, pairs = self._arm_objs, self._pairs
        cands = np.flatnonzero(near)
        bg, bj = np.nonzero(body)
        need = obs.copy()
        need[bg] = True
        need[pairs[cands].reshape(-1)] = True
        for g in np.flatnonzero(need):  # only the geometries some test will look at get a transform
            objs[g].setTransform(fcl.Transform(R[g], t[g]))
        cb = _FirstHit()
        for g in np.flatnonzero(obs):
            self._obs_mgr.collide(objs[g], None, cb.callback)
            if cb.hit:
                return True
        req, bobjs = self._req, self._body_objs
        for g, j in zip(bg, bj):
            if fcl.collide(objs[g], bobjs[j], req, fcl.CollisionResult()):
                return True
        for k in cands:
            i, j = pairs[k]
            if fcl.collide(objs[i], objs[j], req, fcl.CollisionResult()):
                return True
        return False

    def check(self, q: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """Collision flags ``[B]`` (``True`` = colliding) of configurations ``q [B, 7]``."""
        q = np.asarray(q, dtype=np.float64)
        if q.ndim != 2 or q.shape[1] != 7:
            raise ValueError(f"q must have shape [B, 7], got {list(q.shape)}")
        poses = self.arm.geom_poses_numpy(q)
        obs, body, near = self._candidates(poses)
        R = np.ascontiguousarray(poses[:, :, :3, :3])
        t = np.ascontiguousarray(poses[:, :, :3, 3])
        out = np.zeros(len(q), dtype=bool)
        for b in np.flatnonzero(obs.any(1) | body.any((1, 2)) | near.any(1)):
            out[b] = self._collides(R[b], t[b], obs[b], body[b], near[b])
        return out

    def is_valid(self, q) -> bool:
        """``True`` when the single configuration ``q`` (7 numbers or an OMPL state) is collision-free."""
        qa = np.fromiter((q[i] for i in range(7)), dtype=np.float64, count=7)[None]
        return not bool(self.check(qa)[0])


_ARM: BaxterArm | None = None


def default_arm() -> BaxterArm:
    """The process's one :class:`~torchrl_grmpn.domains.baxter.robot.BaxterArm` (built on first use)."""
    global _ARM
    if _ARM is None:
        _ARM = BaxterArm()
    return _ARM
