"""Exact collision checking of Baxter's right arm with python-fcl.

The arm's URDF collision geometry (cylinders, boxes) is checked against

* the scene obstacles (boxes, upright cylinders) through a dynamic-AABB-tree broad phase
  (``arm manager`` against ``obstacle manager``) with a first-hit callback;
* the static body (torso and pedestal meshes as BVH models, head spheres, the fixed left arm), each
  arm geometry against a manager holding only the body parts the SRDF leaves enabled for its link;
* itself, on the SRDF-enabled pairs whose bounding spheres overlap.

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
from typing import List, Sequence

import fcl
import numpy as np

from torchrl_grmpn.domains.baxter.robot import BaxterArm, Geom
from torchrl_grmpn.domains.baxter.scene import Scene

__all__ = ["FCLChecker"]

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
        self.arm = arm if arm is not None else _default_arm()
        self.self_collision = bool(self_collision)
        geoms = self.arm.arm_geoms
        self._arm_objs = [fcl.CollisionObject(_fcl_geometry(g)) for g in geoms]
        self._arm_mgr = fcl.DynamicAABBTreeCollisionManager()
        self._arm_mgr.registerObjects(self._arm_objs)
        self._arm_mgr.setup()
        # body managers, one per distinct set of enabled body parts
        body_objs = [fcl.CollisionObject(_fcl_geometry(g), _transform(g.offset)) for g in self.arm.body_geoms]
        self._body_objs = body_objs
        enabled: List[List[int]] = [[] for _ in geoms]
        for i, j in self.arm.arm_body_pairs:
            enabled[i].append(int(j))
        cache: dict = {}
        self._body_mgr: List = []
        for i in range(len(geoms)):
            key = tuple(enabled[i])
            if not key:
                self._body_mgr.append(None)
                continue
            if key not in cache:
                mgr = fcl.DynamicAABBTreeCollisionManager()
                mgr.registerObjects([body_objs[j] for j in key])
                mgr.setup()
                cache[key] = mgr
            self._body_mgr.append(cache[key])
        pairs = self.arm.arm_arm_pairs
        self._pairs = pairs
        rad = np.array([_bounding_radius(g) for g in geoms])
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

    # ------------------------------------------------------------------ checks
    def _collides(self, poses: np.ndarray, self_cands: np.ndarray) -> bool:
        for obj, T in zip(self._arm_objs, poses):
            obj.setTransform(_transform(T))
        cb = _FirstHit()
        if self._obs_mgr is not None:
            self._arm_mgr.update()
            self._arm_mgr.collide(self._obs_mgr, None, cb.callback)
            if cb.hit:
                return True
        if not self.self_collision:
            return False
        for obj, mgr in zip(self._arm_objs, self._body_mgr):
            if mgr is not None:
                mgr.collide(obj, None, cb.callback)
                if cb.hit:
                    return True
        req = self._req
        for k in self_cands:
            i, j = self._pairs[k]
            if fcl.collide(self._arm_objs[i], self._arm_objs[j], req, fcl.CollisionResult()):
                return True
        return False

    def check(self, q: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """Collision flags ``[B]`` (``True`` = colliding) of configurations ``q [B, 7]``."""
        q = np.asarray(q, dtype=np.float64)
        if q.ndim != 2 or q.shape[1] != 7:
            raise ValueError(f"q must have shape [B, 7], got {list(q.shape)}")
        poses = self.arm.geom_poses_numpy(q)
        if len(self._pairs):
            ctr = poses[:, :, :3, 3]
            d = np.linalg.norm(ctr[:, self._pairs[:, 0]] - ctr[:, self._pairs[:, 1]], axis=-1)
            near = d <= self._pair_reach
        else:
            near = np.zeros((len(q), 0), dtype=bool)
        out = np.empty(len(q), dtype=bool)
        for b in range(len(q)):
            out[b] = self._collides(poses[b], np.flatnonzero(near[b]))
        return out

    def is_valid(self, q) -> bool:
        """``True`` when the single configuration ``q`` (7 numbers or an OMPL state) is collision-free."""
        qa = np.fromiter((q[i] for i in range(7)), dtype=np.float64, count=7)[None]
        return not bool(self.check(qa)[0])


_ARM: BaxterArm | None = None


def _default_arm() -> BaxterArm:
    global _ARM
    if _ARM is None:
        _ARM = BaxterArm()
    return _ARM
