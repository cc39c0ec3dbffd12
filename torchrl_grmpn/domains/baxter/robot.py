"""The Baxter right arm: URDF/SRDF lookup, kinematic chain, collision geometry and pair filters.

The model is read from the real Baxter description shipped in the ``example-robot-data`` wheel:

* :mod:`pytorch_kinematics` builds the serial chain ``base -> right_hand_link`` (joints
  ``right_s0 ... right_w2``) and gives the joint limits and batched forward kinematics;
* :mod:`yourdfpy` gives the collision geometry of every link and the fixed offsets of the links that
  hang off the chain through fixed joints (the ``*_visual`` upper-arm/forearm cylinders, the gripper);
* the SRDF's ``disable_collisions`` entries decide which link pairs are checked for self-collision.

A collision geometry of a *moving* link is stored with the chain frame it is rigidly attached to and
the constant transform from that frame, so its world pose is

.. math::

    T^{base}_{geom}(q) = T^{base}_{frame}(q)\\, T^{frame}_{geom}.

The rest of the robot (torso, pedestal, head spheres and the left arm, held at ``left_arm_q``,
Baxter's "tucked" pose by default) is static *body* geometry given in the base frame.

Examples:
    >>> arm = BaxterArm()
    >>> arm.joint_names[:2], arm.lower.shape
    (['right_s0', 'right_s1'], (7,))
    >>> import torch
    >>> arm.fk(torch.zeros(2, 7)).shape   # [B, F, 4, 4], one pose per chain frame with geometry
    torch.Size([2, 8, 4, 4])
"""
from __future__ import annotations

import contextlib
import functools
import importlib.metadata
import io
import logging
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import List, Sequence, Tuple

import numpy as np
import torch

__all__ = ["baxter_urdf_path", "baxter_srdf_path", "srdf_disabled_pairs", "Geom", "BaxterArm", "TUCKED_LEFT"]

log = logging.getLogger(__name__)

_PKG_PREFIX = "package://example-robot-data/"
#: Baxter's tucked pose (baxter_tools ``tuck_arms.py``), left arm ``s0 s1 e0 e1 w0 w1 w2``
TUCKED_LEFT = (-1.0, -2.07, 3.0, 2.55, 0.0, 0.01, 0.0)
_RIGHT_JOINTS = ("right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2")
_LEFT_JOINTS = tuple(j.replace("right_", "left_") for j in _RIGHT_JOINTS)


@functools.lru_cache(maxsize=1)
def _share_root() -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    for f in dist.files or ():
        s = str(f).replace("\\", "/")
        if s.endswith("robots/baxter_description/urdf/baxter.urdf"):
            urdf = Path(dist.locate_file(f))
            return urdf.parents[3]  # .../share/example-robot-data
    raise FileNotFoundError("the example-robot-data wheel holds no baxter_description/urdf/baxter.urdf")


def baxter_urdf_path() -> Path:
    """Path of ``baxter.urdf`` inside the installed ``example-robot-data`` wheel."""
    return _share_root() / "robots" / "baxter_description" / "urdf" / "baxter.urdf"


def baxter_srdf_path() -> Path:
    """Path of ``baxter_manipulation.srdf`` beside the URDF."""
    return _share_root() / "robots" / "baxter_description" / "srdf" / "baxter_manipulation.srdf"


def _resolve(fname: str) -> str:
    if fname.startswith(_PKG_PREFIX):
        return str(_share_root() / fname[len(_PKG_PREFIX):])
    return fname


def srdf_disabled_pairs(path: str | os.PathLike | None = None) -> frozenset:
    """The SRDF's ``disable_collisions`` link pairs, as a set of ``frozenset({link1, link2})``.

    Examples:
        >>> frozenset({"right_upper_shoulder", "right_lower_shoulder"}) in srdf_disabled_pairs()
        True
    """
    text = Path(path or baxter_srdf_path()).read_text()
    pairs = re.findall(r'<disable_collisions\s+link1="([^"]+)"\s+link2="([^"]+)"', text)
    return frozenset(frozenset(p) for p in pairs)


@dataclass
class Geom:
    """One collision geometry.

    Attributes:
        link: URDF link it belongs to.
        kind: ``"cylinder"`` (``params = [radius, length]``, axis = local z), ``"box"`` (``params`` =
            full sizes), ``"sphere"`` (``params = [radius]``) or ``"mesh"`` (``vertices``/``faces``).
        frame: chain frame it is attached to (moving geometry) or ``None`` (static body).
        offset: ``[4, 4]`` pose in ``frame`` (moving) or in the base frame (static).
    """

    link: str
    kind: str
    params: np.ndarray
    offset: np.ndarray
    frame: str | None = None
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    group: str = ""  # moving geometries with the same group are rigidly attached to each other


@functools.lru_cache(maxsize=2)
def _load_urdf_cached(left_q: tuple):
    import yourdfpy

    urdf = yourdfpy.URDF.load(
        str(baxter_urdf_path()),
        build_scene_graph=True,
        load_meshes=False,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
        filename_handler=_resolve,
    )
    cfg = dict(zip(_LEFT_JOINTS, left_q))
    urdf.update_cfg(cfg)
    return urdf


@functools.lru_cache(maxsize=1)
def _load_chain_bytes() -> bytes:
    return baxter_urdf_path().read_bytes()


def _build_chain(dtype: torch.dtype, device: torch.device):
    import pytorch_kinematics as pk

    # pytorch_kinematics prints notes about unknown URDF tags (transmissions): keep them off stdout
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        chain = pk.build_serial_chain_from_urdf(_load_chain_bytes(), "right_hand_link", "base")
    return chain.to(dtype=dtype, device=device)


def _load_mesh(fname: str, scale) -> Tuple[np.ndarray, np.ndarray]:
    import trimesh

    m = trimesh.load(_resolve(fname), force="mesh")
    v = np.asarray(m.vertices, dtype=np.float64)
    if scale is not None:
        v = v * np.asarray(scale, dtype=np.float64)
    return v, np.asarray(m.faces, dtype=np.int64)


class BaxterArm:
    """Kinematics and collision geometry of Baxter's right arm.

    Args:
        left_arm_q: the fixed configuration of the left arm (static body geometry).
        dtype: float dtype of the torch kinematic chain.
        device: device of the torch kinematic chain.

    Attributes:
        joint_names: the 7 joint names, in the order of a configuration vector.
        lower, upper: ``[7]`` joint limits (float64 numpy).
        frames: chain frames that carry geometry, the order of :meth:`fk`'s output.
        arm_geoms, body_geoms: moving and static :class:`Geom` lists.
        arm_arm_pairs: ``[P, 2]`` index pairs of ``arm_geoms`` checked for self-collision.
        arm_body_pairs: ``[Q, 2]`` (arm geom, body geom) index pairs checked.

    Shapes:
        - :meth:`fk`: ``q [B, 7] -> [B, F, 4, 4]``.
    """

    def __init__(
        self,
        left_arm_q: Sequence[float] = TUCKED_LEFT,
        dtype: torch.dtype = torch.float32,
        device: str | torch.device = "cpu",
    ) -> None:
        left_q = tuple(float(x) for x in left_arm_q)
        if len(left_q) != 7:
            raise ValueError(f"left_arm_q must hold 7 joint angles, got {len(left_q)}")
        self.left_arm_q = left_q
        self.urdf = _load_urdf_cached(left_q)
        self.device = torch.device(device)
        self.dtype = dtype
        self.chain = _build_chain(dtype, self.device)
        self.joint_names: List[str] = list(self.chain.get_joint_parameter_names())
        if tuple(self.joint_names) != _RIGHT_JOINTS:
            raise RuntimeError(f"unexpected joint order {self.joint_names}")
        lo, hi = self.chain.get_joint_limits()
        self.lower = np.asarray(lo, dtype=np.float64)
        self.upper = np.asarray(hi, dtype=np.float64)
        chain_frames = list(self.chain.get_frame_names(exclude_fixed=False))
        self._chain_frames = chain_frames
        self.arm_geoms: List[Geom] = []
        self.body_geoms: List[Geom] = []
        self._collect(chain_frames)
        self.frames: List[str] = sorted({g.frame for g in self.arm_geoms}, key=chain_frames.index)
        self._frame_idx = torch.tensor([chain_frames.index(f) for f in self.frames], device=self.device)
        self.geom_frame = np.array([self.frames.index(g.frame) for g in self.arm_geoms], dtype=np.int64)
        self._pairs(srdf_disabled_pairs())

    # ------------------------------------------------------------------ geometry
    def _attach_frame(self, link: str, chain_frames: List[str]) -> str | None:
        """The chain frame ``link`` is rigidly attached to (``None``: not on the right arm)."""
        urdf = self.urdf
        cur = link
        while True:
            if cur in chain_frames and cur not in ("base", "torso", "right_arm_mount"):
                return cur
            parent_joint = [j for j in urdf.robot.joints if j.child == cur]
            if not parent_joint:
                return None
            j = parent_joint[0]
            if j.type not in ("fixed", "prismatic") and cur not in chain_frames:
                return None  # an actuated joint off the right arm (head, left arm)
            cur = j.parent

    def _rigid_root(self, frame: str) -> str:
        """The first frame at or above ``frame`` whose joint moves (frames between are rigid)."""
        while True:
            fr = self.chain.find_frame(frame)
            if fr.joint.joint_type != "fixed":
                return frame
            parents = [f for f in self._chain_frames if any(c.name == frame for c in self.chain.find_frame(f).children)]
            if not parents:
                return frame
            frame = parents[0]

    def _collect(self, chain_frames: List[str]) -> None:
        urdf = self.urdf
        zero = {n: 0.0 for n in urdf.actuated_joint_names}
        zero.update(dict(zip(_LEFT_JOINTS, self.left_arm_q)))
        urdf.update_cfg(zero)
        for link in urdf.robot.links:
            if not link.collisions:
                continue
            frame = self._attach_frame(link.name, chain_frames)
            T_link = urdf.get_transform(link.name, "base")
            T_frame = urdf.get_transform(frame, "base") if frame is not None else np.eye(4)
            for c in link.collisions:
                origin = c.origin if c.origin is not None else np.eye(4)
                pose = T_link @ origin
                g = c.geometry
                verts = faces = None
                if g.cylinder is not None:
                    kind, params = "cylinder", np.array([g.cylinder.radius, g.cylinder.length])
                elif g.box is not None:
                    kind, params = "box", np.asarray(g.box.size, dtype=np.float64)
                elif g.sphere is not None:
                    kind, params = "sphere", np.array([g.sphere.radius])
                elif g.mesh is not None:
                    kind, params = "mesh", np.zeros(0)
                    verts, faces = _load_mesh(g.mesh.filename, g.mesh.scale)
                else:  # pragma: no cover - the Baxter URDF has no other geometry
                    raise ValueError(f"unsupported collision geometry on link {link.name}")
                if frame is None:
                    self.body_geoms.append(Geom(link.name, kind, params, pose, None, verts, faces))
                else:
                    off = np.linalg.solve(T_frame, pose)
                    group = self._rigid_root(frame)
                    self.arm_geoms.append(Geom(link.name, kind, params, off, frame, verts, faces, group))

    def _pairs(self, disabled: frozenset) -> None:
        aa, ab = [], []
        for i, gi in enumerate(self.arm_geoms):
            for j in range(i + 1, len(self.arm_geoms)):
                gj = self.arm_geoms[j]
                # same rigid group: a constant relative pose, nothing to check
                if gi.group == gj.group or frozenset((gi.link, gj.link)) in disabled:
                    continue
                aa.append((i, j))
            for j, gb in enumerate(self.body_geoms):
                if frozenset((gi.link, gb.link)) not in disabled:
                    ab.append((i, j))
        self.arm_arm_pairs = np.asarray(aa, dtype=np.int64).reshape(-1, 2)
        self.arm_body_pairs = np.asarray(ab, dtype=np.int64).reshape(-1, 2)

    # ------------------------------------------------------------------ kinematics
    def _check_q(self, q) -> None:
        if not isinstance(q, torch.Tensor):
            raise TypeError(f"q must be a torch.Tensor, got {type(q).__name__}")
        if q.ndim != 2 or q.shape[-1] != 7:
            raise ValueError(f"q must have shape [B, 7], got {list(q.shape)}")

    def fk_pk(self, q: torch.Tensor) -> torch.Tensor:
        """:meth:`fk` through ``pytorch_kinematics``' own ``forward_kinematics_tensor`` (reference)."""
        self._check_q(q)
        T = self.chain.forward_kinematics_tensor(q.to(self.dtype))  # [num_frames, B, 4, 4]
        return T.index_select(0, self._frame_idx.to(T.device)).transpose(0, 1)

    def _torch_chain(self, device: torch.device, dtype: torch.dtype):
        """Per chain frame: ``W^T``, ``W = [t_o | R_o | R_o K | R_o K^2]`` (``[3, 10]``), and the joint index."""
        key = (device, dtype)
        cache = self.__dict__.setdefault("_tchain", {})
        if key not in cache:
            steps = []
            for off, qi, axis in self._numpy_chain():
                x, y, z = axis
                K = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
                Ro, to = off[:3, :3], off[:3, 3:]
                W = np.concatenate([to, Ro, Ro @ K, Ro @ K @ K], 1) if qi >= 0 else np.concatenate([to, Ro], 1)
                steps.append((torch.as_tensor(W.T.copy(), dtype=dtype, device=device), qi))
            cache[key] = steps
        return cache[key]

    def fk_stacked(self, q: torch.Tensor) -> torch.Tensor:
        """World poses of :attr:`frames` in a GEMM-friendly layout ``[4F, 3B]``.

        Entry ``[4f + c, 3b + i]`` is :math:`[R \\,|\\, t]_{b,f}[i, c]`, so the world coordinates of local
        homogeneous points stacked in a block matrix ``L [4F, n]`` are ``fk_stacked(q).T @ L`` (``[3B, n]``).
        Each chain step :math:`T_i = T_{i-1} O_i \\mathrm{Rot}(a_i, q_i)` with Rodrigues'
        :math:`\\mathrm{Rot}(a, q) = I + \\sin q\\, K_a + (1 - \\cos q) K_a^2` is one GEMM of the constant
        ``[t_o | R_o | R_o K | R_o K^2]^T`` with the stacked columns of :math:`R_{i-1}`, then
        :math:`R_i = A + \\sin q_i B + (1 - \\cos q_i) C` on contiguous rows (the offsets are the ones
        pytorch-kinematics parsed from the URDF).
        """
        self._check_q(q)
        q = q.to(self.dtype)
        B = q.shape[0]
        Rt = torch.eye(3, dtype=q.dtype, device=q.device).repeat(1, B)  # [3 (col c), 3B (b, row i)]
        t = torch.zeros(3 * B, dtype=q.dtype, device=q.device)
        sq = torch.sin(q).t().repeat_interleave(3, 1)  # [7, 3B]
        vq = (1 - torch.cos(q)).t().repeat_interleave(3, 1)
        out = {}
        want = set(self.frames)
        for name, (Wt, qi) in zip(self._chain_frames, self._torch_chain(q.device, q.dtype)):
            Y = Wt @ Rt  # [10 or 4, 3B]
            t = t + Y[0]
            if qi >= 0:
                Rt = Y[1:4] + sq[qi] * Y[4:7] + vq[qi] * Y[7:10]
            else:
                Rt = Y[1:4]
            if name in want:
                out[name] = torch.cat([Rt, t[None]])
        return torch.cat([out[f] for f in self.frames])

    def fk_rt(self, q: torch.Tensor) -> torch.Tensor:
        """World poses of :attr:`frames` as ``[B, F, 3, 4]`` blocks ``[R | t]`` (see :meth:`fk_stacked`)."""
        M = self.fk_stacked(q)  # [4F, 3B]
        F, B = M.shape[0] // 4, M.shape[1] // 3
        return M.view(F, 4, B, 3).permute(2, 0, 3, 1)

    def fk(self, q: torch.Tensor) -> torch.Tensor:
        """World (base-frame) poses ``[B, F, 4, 4]`` of :attr:`frames` for configurations ``q [B, 7]``.

        Built on :meth:`fk_rt` (a fused GEMM per chain step), several times faster on CPU than
        ``forward_kinematics_tensor`` (:meth:`fk_pk`, equal to 1e-6).
        """
        M = self.fk_rt(q)
        bottom = torch.tensor([0.0, 0.0, 0.0, 1.0], dtype=M.dtype, device=M.device).expand(*M.shape[:2], 1, 4)
        return torch.cat([M, bottom], -2)

    def _numpy_chain(self):
        if getattr(self, "_np_chain", None) is None:
            steps = []
            for name in self._chain_frames:
                fr = self.chain.find_frame(name)
                j = fr.joint
                off = np.eye(4) if j.offset is None else j.offset.get_matrix()[0].double().cpu().numpy()
                qi = self.joint_names.index(j.name) if j.joint_type == "revolute" else -1
                steps.append((off, qi, j.axis.double().cpu().numpy()))
            self._np_chain = steps
        return self._np_chain

    def fk_numpy(self, q: np.ndarray) -> np.ndarray:
        """Float64 numpy forward kinematics ``q [B, 7] -> [B, F, 4, 4]`` (poses of :attr:`frames`).

        Uses the joint offsets and axes parsed by pytorch-kinematics, composed as
        :math:`T_{i} = T_{i-1}\\, O_i\\, \\mathrm{Rot}(a_i, q_i)` (Rodrigues' formula), so worker
        processes can check collisions without torch.
        """
        q = np.asarray(q, dtype=np.float64)
        if q.ndim != 2 or q.shape[-1] != 7:
            raise ValueError(f"q must have shape [B, 7], got {list(q.shape)}")
        B = q.shape[0]
        T = np.broadcast_to(np.eye(4), (B, 4, 4)).copy()
        out = {}
        for name, (off, qi, axis) in zip(self._chain_frames, self._numpy_chain()):
            T = T @ off
            if qi >= 0:
                c, s = np.cos(q[:, qi]), np.sin(q[:, qi])
                x, y, z = axis
                K = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
                R = np.eye(3) + s[:, None, None] * K + (1 - c)[:, None, None] * (K @ K)
                M = np.broadcast_to(np.eye(4), (B, 4, 4)).copy()
                M[:, :3, :3] = R
                T = T @ M
            out[name] = T
        return np.stack([out[f] for f in self.frames], 1)

    def geom_poses_numpy(self, q: np.ndarray) -> np.ndarray:
        """Float64 world poses ``[B, G, 4, 4]`` of every moving geometry (numpy, no torch)."""
        T = self.fk_numpy(q)
        off = np.stack([g.offset for g in self.arm_geoms])
        return T[:, self.geom_frame] @ off

    def geom_poses(self, q: torch.Tensor) -> torch.Tensor:
        """World poses ``[B, G, 4, 4]`` of every moving geometry."""
        T = self.fk(q)
        off = torch.as_tensor(np.stack([g.offset for g in self.arm_geoms]), dtype=T.dtype, device=T.device)
        idx = torch.as_tensor(self.geom_frame, device=T.device)
        return T[:, idx] @ off

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` configurations uniform within the joint limits (float64 ``[n, 7]``)."""
        return self.lower + rng.random((n, 7)) * (self.upper - self.lower)

    @property
    def joint_range(self) -> np.ndarray:
        """``upper - lower`` for each joint."""
        return self.upper - self.lower
