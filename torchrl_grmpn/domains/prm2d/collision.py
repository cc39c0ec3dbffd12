r"""Vectorised collision checks of a point or disc robot against a :class:`~.scene.Scene`, in torch.

Every function is batched over scenes: obstacles are ``params [B, M, 5]``, ``kind [B, M]``,
``mask [B, M]`` (see :mod:`.scene`) and queries are ``[B, P, 2]``. A robot of radius :math:`r`
(``r = 0``: a point) at :math:`p` collides when its clearance is at most :math:`r`:

.. math::
    \operatorname{clr}(p) = \min_{o} \operatorname{sd}_o(p), \qquad
    \operatorname{sd}_{\text{disc}}(p) = \lVert p - c \rVert - \rho, \qquad
    \operatorname{sd}_{\text{box}}(p) = \lVert \max(q, 0) \rVert + \min(\max(q_x, q_y), 0),

with :math:`q = |R(-\theta)(p - c)| - h` the box-frame excess. A motion from :math:`a` to :math:`b`
is checked either at a fixed resolution :math:`\delta` (the PRM local planner: the
:math:`\lceil \lVert b - a \rVert / \delta \rceil + 1` evenly spaced points, end points included) or
exactly, through the distance between the segment and each obstacle (the swept disc). Padded
obstacles have clearance :math:`+\infty`. The checks agree with python-fcl on the same geometry
(see the tests).
"""
from __future__ import annotations

import contextlib
import math
from typing import Iterator

import torch

from torchrl_grmpn.domains.prm2d.scene import BOX, DISC

__all__ = ["clearance", "points_in_collision", "segment_clearance", "segments_in_collision", "motions_in_collision",
           "as_obstacles", "single_threaded"]

_CHUNK = 1 << 16  # sample points per chunk in the fixed-resolution check


@contextlib.contextmanager
def single_threaded() -> Iterator[None]:
    """Run torch on one intra-op thread inside the block (restored after).

    The checks run many small ops; extra intra-op threads only add spin-waits (badly so on a loaded
    machine) and oversubscribe the cores of a pool of generator workers.
    """
    before = torch.get_num_threads()
    if before != 1:
        torch.set_num_threads(1)
    try:
        yield
    finally:
        if before != 1:
            torch.set_num_threads(before)


def as_obstacles(params, kind, mask, dtype: torch.dtype = torch.float64):
    """Obstacle arrays as tensors with a leading batch dimension (``[M, 5]`` becomes ``[1, M, 5]``).

    Examples:
        >>> import numpy as np
        >>> p, k, m = as_obstacles(np.zeros((3, 5)), np.zeros(3, dtype=np.int64), np.ones(3, dtype=bool))
        >>> p.shape, k.dtype, m.dtype
        (torch.Size([1, 3, 5]), torch.int64, torch.bool)
    """
    p = torch.as_tensor(params, dtype=dtype)
    k = torch.as_tensor(kind, dtype=torch.long)
    m = torch.as_tensor(mask, dtype=torch.bool)
    if p.dim() == 2:
        p, k, m = p.unsqueeze(0), k.unsqueeze(0), m.unsqueeze(0)
    if p.dim() != 3 or p.shape[-1] != 5:
        raise ValueError(f"params must have shape [B, M, 5] or [M, 5], got {list(p.shape)}")
    if k.shape != p.shape[:2] or m.shape != p.shape[:2]:
        raise ValueError(f"kind and mask must have shape {list(p.shape[:2])}, got {list(k.shape)}, {list(m.shape)}")
    if ((k != BOX) & (k != DISC) & m).any():
        raise ValueError(f"kind holds a value other than BOX={BOX} or DISC={DISC}")
    return p, k, m


def _to_frame(x: torch.Tensor, params: torch.Tensor) -> torch.Tensor:
    # x [..., M, 2] in the world -> box frame of each obstacle
    cos, sin = torch.cos(params[..., 4]), torch.sin(params[..., 4])
    d = x - params[..., :2]
    return torch.stack((cos * d[..., 0] + sin * d[..., 1], -sin * d[..., 0] + cos * d[..., 1]), -1)


def _signed_distance(p: torch.Tensor, params: torch.Tensor, kind: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """``p [..., 2]``, obstacles ``[..., M, *]`` (broadcast) -> signed distance ``[..., M]``."""
    q = _to_frame(p.unsqueeze(-2), params)
    excess = q.abs() - params[..., 2:4]
    box = excess.clamp(min=0).norm(dim=-1) + excess.amax(-1).clamp(max=0)
    disc = q.norm(dim=-1) - params[..., 2]
    sd = torch.where(kind == DISC, disc, box)
    return sd.masked_fill(~mask, math.inf)


def clearance(points: torch.Tensor, params: torch.Tensor, kind: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Signed distance from each point to the nearest obstacle (negative inside), ``[B, P]``.

    Shapes:
        - **points**: ``[B, P, 2]``; **params** ``[B, M, 5]``; **kind**, **mask** ``[B, M]``
        - **output**: ``[B, P]`` (``inf`` when the scene has no obstacle)

    Examples:
        >>> params = torch.tensor([[[0.5, 0.5, 0.1, 0.1, 0.0]]], dtype=torch.float64)
        >>> kind, mask = torch.tensor([[0]]), torch.tensor([[True]])
        >>> clearance(torch.tensor([[[0.8, 0.5], [0.5, 0.5]]], dtype=torch.float64), params, kind, mask)
        tensor([[ 0.2000, -0.1000]], dtype=torch.float64)
    """
    sd = _signed_distance(points, params.unsqueeze(1), kind.unsqueeze(1), mask.unsqueeze(1))
    return sd.amin(-1) if sd.shape[-1] else torch.full(sd.shape[:-1], math.inf, dtype=sd.dtype)


def points_in_collision(points, params, kind, mask, robot_radius: float = 0.0) -> torch.Tensor:
    """Whether a robot of radius ``robot_radius`` at each point touches an obstacle, ``[B, P]`` bool.

    Examples:
        >>> params = torch.tensor([[[0.5, 0.5, 0.1, 0.1, 0.0]]], dtype=torch.float64)
        >>> pts = torch.tensor([[[0.65, 0.5], [0.5, 0.5]]], dtype=torch.float64)
        >>> points_in_collision(pts, params, torch.tensor([[0]]), torch.tensor([[True]])).tolist()
        [[False, True]]
        >>> points_in_collision(pts, params, torch.tensor([[0]]), torch.tensor([[True]]), 0.06).tolist()
        [[True, True]]
    """
    if robot_radius < 0:
        raise ValueError(f"robot_radius must be >= 0, got {robot_radius}")
    return clearance(points, params, kind, mask) <= robot_radius


def _point_segment_distance(p: torch.Tensor, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    ab = b - a
    t = ((p - a) * ab).sum(-1) / (ab * ab).sum(-1).clamp(min=1e-300)
    closest = a + t.clamp(0.0, 1.0).unsqueeze(-1) * ab
    return (p - closest).norm(dim=-1)


def segment_clearance(a: torch.Tensor, b: torch.Tensor, params, kind, mask) -> torch.Tensor:
    """Exact distance from each segment ``a -> b`` to the nearest obstacle, ``[B, S]``.

    Zero when the segment touches or crosses an obstacle (negative when an end point lies inside it,
    as for :func:`clearance`). For a box it is the smaller of the end points' distances and of the
    box corners' distances to the segment, unless a slab test finds that the segment crosses the box.

    Examples:
        >>> params = torch.tensor([[[0.5, 0.5, 0.1, 0.1, 0.0]]], dtype=torch.float64)
        >>> k, m = torch.tensor([[0]]), torch.tensor([[True]])
        >>> a = torch.tensor([[[0.0, 0.5], [0.0, 0.7]]], dtype=torch.float64)
        >>> b = torch.tensor([[[1.0, 0.5], [1.0, 0.7]]], dtype=torch.float64)
        >>> segment_clearance(a, b, params, k, m)
        tensor([[0.0000, 0.1000]], dtype=torch.float64)
    """
    P, Kd, Mk = params.unsqueeze(1), kind.unsqueeze(1), mask.unsqueeze(1)  # [B, 1, M, *]
    A, Bp = a.unsqueeze(-2), b.unsqueeze(-2)  # [B, S, 1, 2]
    qa, qb = _to_frame(A, P), _to_frame(Bp, P)  # [B, S, M, 2] in box frames
    h = P[..., 2:4].expand_as(qa)
    # end points
    ends = torch.minimum(_signed_distance(a, P, Kd, Mk), _signed_distance(b, P, Kd, Mk))
    # discs: centre (the frame origin) to segment
    disc = _point_segment_distance(torch.zeros_like(qa), qa, qb) - P[..., 2]
    # boxes: corners to segment, and a slab test for a crossing
    signs = torch.tensor([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]], dtype=qa.dtype)
    corners = h.unsqueeze(-2) * signs  # [B, S, M, 4, 2]
    corner = _point_segment_distance(corners, qa.unsqueeze(-2), qb.unsqueeze(-2)).amin(-1)
    d = qb - qa
    flat = d.abs() < 1e-15
    safe = torch.where(flat, torch.ones_like(d), d)
    t1, t2 = (-h - qa) / safe, (h - qa) / safe
    inside = qa.abs() <= h
    lo = torch.where(flat, torch.where(inside, -math.inf, math.inf), torch.minimum(t1, t2))
    hi = torch.where(flat, torch.where(inside, math.inf, -math.inf), torch.maximum(t1, t2))
    crosses = lo.amax(-1).clamp(min=0.0) <= hi.amin(-1).clamp(max=1.0)
    box = torch.where(crosses, torch.zeros_like(corner), corner)
    sd = torch.minimum(ends, torch.where(Kd == DISC, disc, box).masked_fill(~Mk, math.inf))
    return sd.amin(-1) if sd.shape[-1] else torch.full(sd.shape[:-1], math.inf, dtype=sd.dtype)


def motions_in_collision(
    a: torch.Tensor,
    b: torch.Tensor,
    scene: torch.Tensor,
    params: torch.Tensor,
    kind: torch.Tensor,
    mask: torch.Tensor,
    robot_radius: float = 0.0,
    resolution: float | None = 0.005,
) -> torch.Tensor:
    """Flat form of :func:`segments_in_collision`: motion ``s`` runs ``a[s] -> b[s]`` in scene ``scene[s]``.

    Shapes:
        - **a**, **b**: ``[S, 2]``; **scene**: ``[S]`` (long, index into the ``B`` scenes)
        - **output**: ``[S]`` bool

    Examples:
        >>> params = torch.tensor([[[0.5, 0.5, 0.1, 0.1, 0.0]], [[0.0, 0.0, 0.1, 0.1, 0.0]]], dtype=torch.float64)
        >>> k, m = torch.zeros(2, 1, dtype=torch.long), torch.ones(2, 1, dtype=torch.bool)
        >>> a = torch.tensor([[0.0, 0.5], [0.0, 0.5]], dtype=torch.float64)
        >>> b = torch.tensor([[1.0, 0.5], [1.0, 0.5]], dtype=torch.float64)
        >>> motions_in_collision(a, b, torch.tensor([0, 1]), params, k, m).tolist()
        [True, False]
    """
    if robot_radius < 0:
        raise ValueError(f"robot_radius must be >= 0, got {robot_radius}")
    if resolution is not None and not resolution > 0:
        raise ValueError(f"resolution must be > 0 or None, got {resolution}")
    S = a.shape[0]
    hit = torch.zeros(S, dtype=torch.bool)
    if S == 0:
        return hit
    order = torch.argsort(scene, stable=True)
    counts = torch.bincount(scene, minlength=params.shape[0]).tolist()
    lo = 0
    for sc, cnt in enumerate(counts):
        if cnt == 0:
            continue
        idx = order[lo : lo + cnt]
        lo += cnt
        obstacles = params[sc : sc + 1], kind[sc : sc + 1], mask[sc : sc + 1]
        for c in range(0, cnt, _CHUNK // 16):
            part = idx[c : c + _CHUNK // 16]
            # the exact swept check first: a motion clear of every obstacle is clear at any resolution
            clr = segment_clearance(a[part].unsqueeze(0), b[part].unsqueeze(0), *obstacles)[0]
            touch = clr <= robot_radius
            if resolution is None:
                hit[part] = touch
            else:
                part = part[touch]
                hit[part] = _sampled_hit(a[part], b[part], obstacles, robot_radius, resolution)
    return hit


def _sampled_hit(a, b, obstacles, robot_radius: float, resolution: float) -> torch.Tensor:
    # motions of one scene checked at evenly spaced points (end points included)
    S = a.shape[0]
    hit = torch.zeros(S, dtype=torch.bool)
    if S == 0:
        return hit
    count = ((b - a).norm(dim=-1) / resolution).ceil().long().clamp(min=1) + 1
    seg = torch.repeat_interleave(torch.arange(S), count)
    start = torch.cumsum(count, 0) - count
    t = ((torch.arange(seg.numel()) - start[seg]).to(a.dtype) / (count[seg] - 1).to(a.dtype)).unsqueeze(-1)
    for lo in range(0, seg.numel(), _CHUNK):
        s = seg[lo : lo + _CHUNK]
        pts = a[s] + t[lo : lo + _CHUNK] * (b[s] - a[s])
        bad = clearance(pts.unsqueeze(0), *obstacles)[0] <= robot_radius
        hit.index_put_((s[bad],), torch.ones((), dtype=torch.bool))
    return hit


def segments_in_collision(
    a: torch.Tensor,
    b: torch.Tensor,
    params: torch.Tensor,
    kind: torch.Tensor,
    mask: torch.Tensor,
    robot_radius: float = 0.0,
    resolution: float | None = 0.005,
) -> torch.Tensor:
    """Whether the motion ``a -> b`` of a robot of radius ``robot_radius`` collides, ``[B, S]`` bool.

    Args:
        a, b: ``[B, S, 2]`` end points.
        params, kind, mask: the obstacles of each scene (``[B, M, *]``).
        robot_radius: robot radius (0: a point robot).
        resolution: largest spacing between checked points (the PRM local planner); ``None`` checks
            the swept disc exactly with :func:`segment_clearance`.

    Examples:
        >>> params = torch.tensor([[[0.5, 0.5, 0.1, 0.0001, 0.0]]], dtype=torch.float64)  # a thin wall
        >>> k, m = torch.tensor([[0]]), torch.tensor([[True]])
        >>> a, b = torch.tensor([[[0.5, 0.0]]], dtype=torch.float64), torch.tensor([[[0.5, 1.0]]], dtype=torch.float64)
        >>> segments_in_collision(a, b, params, k, m, resolution=0.4).tolist()   # steps over the wall
        [[False]]
        >>> segments_in_collision(a, b, params, k, m, resolution=None).tolist()
        [[True]]
    """
    B, S, _ = a.shape
    scene = torch.arange(B).repeat_interleave(S)
    hit = motions_in_collision(a.reshape(-1, 2), b.reshape(-1, 2), scene, params, kind, mask, robot_radius, resolution)
    return hit.view(B, S)
