r"""The ``"prm2d_clearance"`` generator: PRM roadmaps whose expert keeps clear of obstacles.

The roadmap, scene, start and goal are those of :func:`~torchrl_grmpn.domains.prm2d.generator.prm2d`
(same parameters, same draws). The planner is given each edge's length :math:`L` and, at every node,
``num_rays`` range readings :math:`x_{ij} = \min(\rho_j(p_i), r_{\max})`: the distance from the robot's
centre along the direction :math:`\theta_j = 2\pi j / R` to the first obstacle (boxes and discs,
computed exactly), capped at ``max_range``; never the clearance itself. The expert plans on

.. math::
    c_{uv} = \int_0^{L} \Big(1 + \lambda \exp\!\big(-\operatorname{clr}(p(s)) / \sigma\big)\Big)\, ds ,
    \qquad \operatorname{clr}(p) = \max\big(\operatorname{sd}(p) - r, 0\big),

with :math:`\operatorname{sd}` the exact signed distance to the nearest obstacle
(:func:`~torchrl_grmpn.domains.prm2d.collision.clearance`), :math:`r` the robot radius and
:math:`p(s)` the point at arc length :math:`s` of the straight edge. The integral is the trapezoid rule
on :math:`\lceil L / h \rceil + 1` evenly spaced points (``cost_resolution`` :math:`h`), computed once
per undirected edge so that :math:`c_{uv} = c_{vu}`. Hence :math:`L \le c_{uv} \le (1 + \lambda) L`,
and :math:`c_{uv} \to L` far from every obstacle.

Defaults: :math:`\lambda = 4` (an edge along an obstacle costs 5x its length), :math:`\sigma = 0.05`
(a twentieth of the workspace: the penalty is 37% of :math:`\lambda` at :math:`\sigma` and under 3%
beyond :math:`5\sigma`), 8 rays of range :math:`r_{\max} = 0.25 = 5\sigma`. (The Baxter arm has no such
generator yet.)
"""
# not prm2d/clearance.py: importing a submodule of that name would replace the package's clearance()
from __future__ import annotations

import numpy as np
import torch

from torchrl_grmpn.domains.prm2d.collision import clearance, single_threaded
from torchrl_grmpn.domains.prm2d.generator import prm2d
from torchrl_grmpn.domains.prm2d.scene import DISC, Scene
from torchrl_grmpn.domains.registry import GraphSample, register_generator
from torchrl_grmpn.domains.validation import check_number

__all__ = ["range_readings", "clearance_cost", "prm2d_clearance"]


def range_readings(pos: np.ndarray, scene: Scene, num_rays: int = 8, max_range: float = 0.25) -> np.ndarray:
    r"""Exact range-sensor distances ``[N, R]`` from each ``pos [N, 2]`` to the scene's obstacles, capped.

    Ray :math:`j` leaves :math:`p` along :math:`(\cos\theta_j, \sin\theta_j)`, :math:`\theta_j = 2\pi j/R`;
    a disc is hit at the smaller root :math:`t \ge 0` of :math:`\lVert p + t u - c\rVert = \rho`, a box
    (in its own frame) by the slab test. A point inside an obstacle reads 0.

    Examples:
        >>> s = Scene(np.array([[0.5, 0.5, 0.1, 0.1, 0.0]]), np.array([1]), np.array([True]))   # a disc
        >>> np.round(range_readings(np.array([[0.2, 0.5]]), s, num_rays=4, max_range=0.5), 6).tolist()
        [[0.2, 0.5, 0.5, 0.5]]
    """
    if isinstance(num_rays, bool) or not isinstance(num_rays, (int, np.integer)) or num_rays < 1:
        raise ValueError(f"num_rays must be an int >= 1, got {num_rays!r}")
    cap = check_number(max_range, "max_range", 0.0, strict=True)
    p = np.asarray(pos, dtype=np.float64).reshape(-1, 1, 1, 2)
    theta = 2.0 * np.pi * np.arange(num_rays) / num_rays
    u = np.stack([np.cos(theta), np.sin(theta)], -1)[None, :, None, :]  # [1, R, 1, 2]
    prm, kind = scene.params[scene.mask], scene.kind[scene.mask]
    c, h, th = prm[:, :2], prm[:, 2:4], prm[:, 4]
    # disc: |d + t u|^2 = rho^2 with d = p - c
    d = p - c
    b = (d * u).sum(-1)
    disc_c = (d * d).sum(-1) - h[:, 0] ** 2
    disc_ok = b * b - disc_c >= 0
    root = -b - np.sqrt(np.clip(b * b - disc_c, 0.0, None))
    t_disc = np.where(disc_c <= 0, 0.0, np.where(disc_ok & (root >= 0), root, np.inf))
    # box: slab test in the box frame
    cos, sin = np.cos(th), np.sin(th)
    q = np.stack([cos * d[..., 0] + sin * d[..., 1], -sin * d[..., 0] + cos * d[..., 1]], -1)
    v = np.stack([cos * u[..., 0] + sin * u[..., 1], -sin * u[..., 0] + cos * u[..., 1]], -1)
    flat = np.abs(v) < 1e-15
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (-h - q) / np.where(flat, 1.0, v), (h - q) / np.where(flat, 1.0, v)
    inside = np.abs(q) <= h
    lo = np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2)).max(-1)
    hi = np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2)).min(-1)
    t_box = np.where((lo <= hi) & (hi >= 0), np.maximum(lo, 0.0), np.inf)
    t = np.where(kind == DISC, t_disc, t_box)  # [N, R, M]
    return np.minimum(t.min(-1) if t.shape[-1] else np.full(t.shape[:2], np.inf), cap)


def clearance_cost(
    pos: np.ndarray, edges: np.ndarray, scene: Scene, weight: float = 4.0, scale: float = 0.05,
    robot_radius: float = 0.0, cost_resolution: float = 0.005,
) -> np.ndarray:
    r"""The expert's cost :math:`\int (1 + \lambda e^{-\operatorname{clr}/\sigma}) ds` of every edge, ``[E]``.

    ``weight`` is :math:`\lambda \ge 0`, ``scale`` :math:`\sigma > 0` (module docstring for the rule).

    Examples:
        >>> empty = Scene(np.zeros((1, 5)), np.zeros(1, dtype=np.int64), np.zeros(1, dtype=bool))
        >>> clearance_cost(np.array([[0.0, 0.0], [0.3, 0.4]]), np.array([[0, 1]]), empty).tolist()
        [0.5]
        >>> wall = Scene(np.array([[0.5, 0.0, 0.5, 0.01, 0.0]]), np.array([0]), np.array([True]))
        >>> c = clearance_cost(np.array([[0.0, 0.02], [1.0, 0.02]]), np.array([[0, 1]]), wall)
        >>> round(float(c[0]), 3)   # 0.01 from the wall all along: 1 + 4 exp(-0.2)
        4.275
    """
    lam = check_number(weight, "weight", 0.0, strict=False)
    sigma = check_number(scale, "scale", 0.0, strict=True)
    r = check_number(robot_radius, "robot_radius", 0.0, strict=False)
    h = check_number(cost_resolution, "cost_resolution", 0.0, strict=True)
    pos = np.asarray(pos, dtype=np.float64)
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    und, back = np.unique(np.sort(e, 1), axis=0, return_inverse=True)
    a, b = pos[und[:, 0]], pos[und[:, 1]]
    length = np.linalg.norm(b - a, axis=1)
    count = np.ceil(length / h).astype(np.int64).clip(min=1) + 1
    seg = np.repeat(np.arange(len(und)), count)
    j = np.arange(seg.size) - np.repeat(np.cumsum(count) - count, count)
    t = (j / (count[seg] - 1))[:, None]
    pts = a[seg] + t * (b[seg] - a[seg])
    with single_threaded():
        sd = clearance(torch.from_numpy(pts)[None], *(torch.from_numpy(v)[None] for v in
                                                      (scene.params, scene.kind, scene.mask)))[0].numpy()
    f = 1.0 + lam * np.exp(-np.clip(sd - r, 0.0, None) / sigma)
    ends = (j == 0) | (j == count[seg] - 1)
    wsum = np.bincount(seg, weights=np.where(ends, 0.5, 1.0) * f, minlength=len(und))
    mean = wsum / (count - 1)
    return (length * mean)[back.reshape(-1)]


@register_generator("prm2d_clearance")
def prm2d_clearance(
    rng: np.random.Generator,
    num_nodes: int = 200,
    *,
    weight: float = 4.0,
    scale: float = 0.05,
    cost_resolution: float = 0.005,
    num_rays: int = 8,
    max_range: float = 0.25,
    **roadmap,
) -> GraphSample:
    r"""One :func:`~torchrl_grmpn.domains.prm2d.generator.prm2d` problem with the clearance expert and range readings.

    Args:
        rng: the only random source (same state, same bytes).
        num_nodes: milestones.
        weight, scale: :math:`\lambda` and :math:`\sigma` of the cost (module docstring).
        cost_resolution: spacing of the points that integrate the cost along an edge.
        num_rays, max_range: the range sensor (``x`` ``[N, num_rays]``, capped at ``max_range``).
        **roadmap: the workspace and roadmap parameters of :func:`~.generator.prm2d` (``min_obstacles``,
            ``max_obstacles``, ``box_half_extent``, ``disc_radius``, ``kinds``, ``robot_radius``,
            ``resolution``, ``k``, ``connection``, ``planner``, ``start_in_goal_component``), with its defaults.

    Shapes:
        - **output**: ``pos`` ``[N, 2]``; ``x`` ``[N, num_rays]``; ``cost`` (length) and ``expert_cost``
          ``[E]``; ``edge_attr`` ``[E, 1]`` (the length, in workspace units); ``extra`` as for ``prm2d``

    Examples:
        >>> s = prm2d_clearance(np.random.default_rng(0), num_nodes=40)
        >>> s.x.shape, bool((s.expert_cost >= s.cost).all()), bool((s.x <= 0.25).all())
        ((40, 8), True, True)
    """
    s = prm2d(rng, num_nodes, **roadmap)
    scene = Scene.from_extra(s.extra)
    s.expert_cost = clearance_cost(s.pos, s.edges, scene, weight, scale, float(s.extra["robot_radius"][0]),
                                   cost_resolution)
    s.x = range_readings(s.pos, scene, num_rays, max_range)
    # the edge's length in workspace units, as observed: a planner that measures costs in units of each
    # roadmap's mean edge (GrMPN-BF) still knows how far an edge reaches beside the sensors' fixed range
    s.edge_attr = np.asarray(s.cost, dtype=np.float64)[:, None].copy()
    return s
