"""Matplotlib 3D rendering of a Baxter scene and an arm motion along a path of configurations.

Obstacles are drawn as wireframe boxes and cylinders; the arm is drawn, for each configuration on
the path, as the polyline through its chain frames (shoulder to hand), fading from the first to the
last configuration. :func:`write_arm_gif` animates the arm along a path instead: frames at equal
joint-space arc length along the path,

.. math::

    q(s) = q_t + \\frac{s - S_t}{S_{t+1} - S_t}\\,(q_{t+1} - q_t), \\qquad
    S_t = \\sum_{u < t} \\lVert q_{u+1} - q_u \\rVert_2, \\quad S_t \\le s \\le S_{t+1},

for ``frames`` values of :math:`s` evenly spaced in :math:`[0, S_{T-1}]` (a path of any length renders
in the same time).

Examples:
    >>> import numpy as np, matplotlib
    >>> matplotlib.use("Agg")
    >>> from torchrl_grmpn.domains.baxter.scene import random_scene
    >>> ax = plot_arm_motion(random_scene(np.random.default_rng(0)), np.zeros((2, 7)))
    >>> ax.name
    '3d'
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as d:
    ...     out = write_arm_gif(random_scene(np.random.default_rng(0)), np.array([[0.0] * 7, [0.5] * 7]),
    ...                         f"{d}/arm.gif", frames=3, dpi=40)
    ...     pathlib.Path(out).read_bytes()[:6]
    b'GIF89a'
"""
from __future__ import annotations

import os
import pathlib
from typing import Optional

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from torchrl_grmpn.data.atomic import atomic_path
from torchrl_grmpn.domains.baxter.fcl_checker import default_arm
from torchrl_grmpn.report.plots.figures import STYLE

__all__ = ["plot_arm_motion", "write_arm_gif", "resample_path"]


def _box_edges(c, h, yaw):
    s = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
    R = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    v = s @ R.T + c
    return [(v[i], v[j]) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]


def _draw_scene(ax, scene) -> None:
    """The obstacles of ``scene`` as wireframes on the 3D axes ``ax`` (two line collections)."""

    boxes = [np.stack(e) for c, h, y in zip(scene.box_center, scene.box_half, scene.box_yaw)
             for e in _box_edges(c, h, y)]
    th = np.linspace(0, 2 * np.pi, 24)
    rims = [np.stack([c[0] + r * np.cos(th), c[1] + r * np.sin(th), np.full_like(th, z)], -1)
            for c, r, h in zip(scene.cyl_center, scene.cyl_radius, scene.cyl_half) for z in (c[2] - h, c[2] + h)]
    for segs, color in ((boxes, "tab:brown"), (rims, "tab:blue")):
        if segs:
            ax.add_collection3d(Line3DCollection(segs, colors=color, linewidths=0.8))


def plot_arm_motion(scene, path: np.ndarray, ax=None, arm=None, title: Optional[str] = None,
                    optimal: Optional[np.ndarray] = None, kind: str = "greedy"):
    """Draw ``scene`` and the arm at every configuration of ``path [T, 7]``; returns the 3D axes.

    The arm fades from the first to the last configuration (a colour bar gives the position along the
    path). The hand's trajectory is drawn with the conventions of
    :data:`torchrl_grmpn.report.plots.figures.STYLE`: ``path`` as ``kind`` (``"greedy"``, a planner's motion, or
    ``"optimal"``, Dijkstra's), ``optimal [T', 7]`` (when given) beside it, the start and the goal marked.
    """

    path = np.asarray(path, dtype=np.float64).reshape(-1, 7)
    arm = arm if arm is not None else default_arm()  # built once per process
    if ax is None:
        ax = plt.figure(figsize=(6.5, 6)).add_subplot(projection="3d")
    _draw_scene(ax, scene)
    T = arm.fk_numpy(path)[:, :, :3, 3]  # [T, F, 3]
    cmap = plt.get_cmap(STYLE["cmap"])
    for i, pts in enumerate(T):
        ax.plot(*pts.T, "-o", color=cmap(i / max(len(T) - 1, 1)), ms=2, lw=2, alpha=0.8)
    hands = {kind: T[:, -1]}
    if optimal is not None and kind != "optimal":
        hands["optimal"] = arm.fk_numpy(np.asarray(optimal, dtype=np.float64).reshape(-1, 7))[:, -1, :3, 3]
    for name, h in hands.items():
        ax.plot(*h.T, **STYLE[name])
    goal = hands.get("optimal", T[:, -1])[-1]
    ax.scatter(*T[0, -1], **{k: v for k, v in STYLE["start"].items() if k != "zorder"})
    ax.scatter(*goal, **{k: v for k, v in STYLE["goal"].items() if k != "zorder"})
    ax.figure.colorbar(ScalarMappable(norm=Normalize(0, max(len(T) - 1, 1)), cmap=cmap), ax=ax, shrink=0.6,
                       pad=0.1, label="configuration along the path")
    ax.legend(loc="upper left", fontsize=7)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_box_aspect((1, 1, 1))
    if title:
        ax.set_title(title)
    return ax


def resample_path(path: np.ndarray, frames: int) -> np.ndarray:
    """``frames`` configurations at equal joint-space arc length along ``path [T, 7]`` (ends included).

    Examples:
        >>> resample_path(np.array([[0.0] * 7, [1.0] + [0.0] * 6, [1.0, 1.0] + [0.0] * 5]), 5)[:, :2].tolist()
        [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [1.0, 0.5], [1.0, 1.0]]
    """
    path = np.asarray(path, dtype=np.float64).reshape(-1, 7)
    if len(path) == 0:
        raise ValueError("path is empty")
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 1:
        raise ValueError(f"frames must be a positive int, got {frames!r}")
    S = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=-1))])
    if len(path) == 1 or S[-1] == 0:
        return np.repeat(path[:1], frames, axis=0)
    s = np.linspace(0.0, S[-1], frames)
    t = np.clip(np.searchsorted(S, s, side="right") - 1, 0, len(path) - 2)
    w = np.where(S[t + 1] > S[t], (s - S[t]) / np.maximum(S[t + 1] - S[t], 1e-300), 0.0)[:, None]
    return path[t] + w * (path[t + 1] - path[t])


def write_arm_gif(scene, path: np.ndarray, out: str | os.PathLike, *, frames: int = 40, fps: int = 10,
                  dpi: int = 72, arm=None, title: Optional[str] = None,
                  optimal: Optional[np.ndarray] = None) -> pathlib.Path:
    """Write an animated GIF of the arm moving along ``path [T, 7]`` among the obstacles of ``scene``.

    ``frames`` configurations at equal joint-space arc length along the path (:func:`resample_path`)
    are drawn one per frame: the arm as the polyline through its chain frames, the hand's trace so
    far, the start and goal hand positions, and (``optimal [T', 7]``, when given) Dijkstra's hand
    trajectory for comparison. Written with matplotlib's ``PillowWriter`` to a temporary file beside
    ``out``, then renamed onto it.

    Returns:
        The path of the GIF.
    """


    if isinstance(fps, bool) or not isinstance(fps, (int, np.integer)) or fps < 1:
        raise ValueError(f"fps must be a positive int, got {fps!r}")
    arm = arm if arm is not None else default_arm()  # built once per process
    q = resample_path(path, frames)
    pts = arm.fk_numpy(q)[:, :, :3, 3]  # [frames, F, 3]
    fig = plt.figure(figsize=(5.5, 5))
    try:
        ax = fig.add_subplot(projection="3d")
        _draw_scene(ax, scene)
        if optimal is not None:
            hand = arm.fk_numpy(np.asarray(optimal, dtype=np.float64).reshape(-1, 7))[:, -1, :3, 3]
            ax.plot(*hand.T, **STYLE["optimal"])
        ax.scatter(*pts[0, -1], **{k: v for k, v in STYLE["start"].items() if k != "zorder"})
        ax.scatter(*pts[-1, -1], **{k: v for k, v in STYLE["goal"].items() if k != "zorder"})
        (link,) = ax.plot(*pts[0].T, "-o", color="tab:purple", ms=3, lw=2.5, label="arm")
        (trace,) = ax.plot(*pts[:1, -1].T, color=STYLE["greedy"]["color"], lw=1.5, label="hand")
        seen = [pts.reshape(-1, 3)]  # the arm's reach and the obstacles' extents fix the axes once
        for c, e in ((scene.box_center, np.linalg.norm(scene.box_half[:, :2], axis=-1, keepdims=True)),
                     (scene.cyl_center, np.asarray(scene.cyl_radius)[:, None])):
            if len(c):
                seen += [c - e, c + e]
        seen = np.concatenate(seen)
        lo, hi = seen.min(0) - 0.05, seen.max(0) + 0.05
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(tuple(np.maximum(hi - lo, 1e-3)))
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.legend(loc="upper left", fontsize=7)
        if title:
            ax.set_title(title, fontsize=9)

        out = pathlib.Path(out)
        writer = PillowWriter(fps=fps)
        with atomic_path(out) as tmp:
            with writer.saving(fig, str(tmp), dpi):
                for i in range(len(q)):  # one draw per frame (an Animation would draw each twice)
                    link.set_data_3d(*pts[i].T)
                    trace.set_data_3d(*pts[: i + 1, -1].T)
                    writer.grab_frame()
    finally:
        plt.close(fig)
    return out
