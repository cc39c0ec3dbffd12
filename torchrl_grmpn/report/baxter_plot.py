"""Matplotlib 3D rendering of a Baxter scene and an arm motion along a path of configurations.

Obstacles are drawn as wireframe boxes and cylinders; the arm is drawn, for each configuration on
the path, as the polyline through its chain frames (shoulder to hand), fading from the first to the
last configuration.

Examples:
    >>> import numpy as np, matplotlib
    >>> matplotlib.use("Agg")
    >>> from torchrl_grmpn.domains.baxter.scene import random_scene
    >>> ax = plot_arm_motion(random_scene(np.random.default_rng(0)), np.zeros((2, 7)))
    >>> ax.name
    '3d'
"""
from __future__ import annotations

from typing import Optional

import numpy as np

__all__ = ["plot_arm_motion"]


def _box_edges(c, h, yaw):
    s = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
    R = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    v = s @ R.T + c
    return [(v[i], v[j]) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]


def plot_arm_motion(scene, path: np.ndarray, ax=None, arm=None, title: Optional[str] = None,
                    optimal: Optional[np.ndarray] = None, kind: str = "greedy"):
    """Draw ``scene`` and the arm at every configuration of ``path [T, 7]``; returns the 3D axes.

    The arm fades from the first to the last configuration (a colour bar gives the position along the
    path). The hand's trajectory is drawn with the conventions of
    :data:`torchrl_grmpn.report.figures.STYLE`: ``path`` as ``kind`` (``"greedy"``, a planner's motion, or
    ``"optimal"``, Dijkstra's), ``optimal [T', 7]`` (when given) beside it, the start and the goal marked.
    """
    import matplotlib.pyplot as plt
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    from torchrl_grmpn.domains.baxter.robot import BaxterArm
    from torchrl_grmpn.report.figures import STYLE

    path = np.asarray(path, dtype=np.float64).reshape(-1, 7)
    arm = arm if arm is not None else BaxterArm()
    if ax is None:
        ax = plt.figure(figsize=(6.5, 6)).add_subplot(projection="3d")
    for c, h, y in zip(scene.box_center, scene.box_half, scene.box_yaw):
        for a, b in _box_edges(c, h, y):
            ax.plot(*zip(a, b), color="tab:brown", lw=0.8)
    th = np.linspace(0, 2 * np.pi, 24)
    for c, r, h in zip(scene.cyl_center, scene.cyl_radius, scene.cyl_half):
        for z in (c[2] - h, c[2] + h):
            ax.plot(c[0] + r * np.cos(th), c[1] + r * np.sin(th), np.full_like(th, z), color="tab:blue", lw=0.8)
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
