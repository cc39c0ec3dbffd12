r"""Figures for the 2D navigation domain (paper Figs 6-8): obstacles, the roadmap, predicted and
optimal paths, and a value function over the nodes.

Every function takes numpy arrays or tensors and draws on a matplotlib ``Axes``; :func:`plot_prm2d`
assembles one panel from a single graph of a batch. A node's colour encodes its value :math:`V(i)`
(for a planner, the value after the last processing step; for the expert, :math:`-d(i)`).
"""
from __future__ import annotations

from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.patches import Circle, Rectangle
from matplotlib.transforms import Affine2D

from torchrl_grmpn.domains.prm2d.scene import DISC
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.expert import shortest_path
from torchrl_grmpn.report.plots.figures import draw_paths

__all__ = ["draw_obstacles", "draw_roadmap", "draw_path", "draw_values", "plot_prm2d"]


def _np(x) -> np.ndarray:
    return np.asarray(x.detach().cpu() if hasattr(x, "detach") else x)


def draw_obstacles(ax, params, kind, mask, robot_radius: float = 0.0, color: str = "0.35"):
    """Draw the boxes and discs of one scene (``params [M, 5]``, ``kind [M]``, ``mask [M]``).

    Examples:
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import matplotlib.pyplot as plt
        >>> fig, ax = plt.subplots()
        >>> draw_obstacles(ax, [[0.5, 0.5, 0.1, 0.2, 0.3], [0.2, 0.2, 0.1, 0.1, 0.0]], [0, 1], [True, True])
        2
        >>> plt.close(fig)
    """

    params, kind, mask = _np(params).reshape(-1, 5), _np(kind).reshape(-1), _np(mask).reshape(-1).astype(bool)
    drawn = 0
    for (cx, cy, hx, hy, th), k, real in zip(params, kind, mask):
        if not real:
            continue
        if k == DISC:
            patch = Circle((cx, cy), hx, color=color, zorder=1)
        else:
            patch = Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, color=color, zorder=1)
            patch.set_transform(Affine2D().rotate_around(cx, cy, th) + ax.transData)
        ax.add_patch(patch)
        drawn += 1
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_aspect("equal")
    return drawn


def draw_roadmap(ax, pos, edges, color: str = "0.75", linewidth: float = 0.4, node_size: float = 4.0):
    """Draw roadmap edges ``edges [E, 2]`` (each undirected edge once) and nodes ``pos [N, 2]``."""

    pos, e = _np(pos), _np(edges).reshape(-1, 2).astype(np.int64)
    e = np.unique(np.sort(e, 1), axis=0)
    ax.add_collection(LineCollection(pos[e], colors=color, linewidths=linewidth, zorder=2))
    ax.scatter(pos[:, 0], pos[:, 1], s=node_size, c="0.3", zorder=3)


def draw_path(ax, pos, path: Sequence[int] | None, label: str | None = None, **style):
    """Draw a node sequence as a polyline (nothing for ``None`` or an empty path)."""
    if path is None or len(path) == 0:
        return
    p = _np(pos)[np.asarray(path, dtype=np.int64)]
    ax.plot(p[:, 0], p[:, 1], zorder=5, label=label, **{"linewidth": 2.0, **style})


def draw_values(ax, pos, values, mask=None, cmap: str = "viridis", node_size: float = 16.0, colorbar: bool = True,
                label: str = "value V(i)"):
    """Colour nodes by ``values [N]`` (non-finite values drawn black, as unreached nodes in Fig. 7), with a
    colour bar."""
    pos, v = _np(pos), _np(values).astype(np.float64).reshape(-1)
    keep = np.ones(len(v), bool) if mask is None else _np(mask).astype(bool).reshape(-1)
    fin = keep & np.isfinite(v)
    ax.scatter(pos[keep & ~fin, 0], pos[keep & ~fin, 1], s=node_size, c="k", zorder=4)
    sc = ax.scatter(pos[fin, 0], pos[fin, 1], s=node_size, c=v[fin], cmap=cmap, zorder=4)
    if colorbar and fin.any():
        ax.figure.colorbar(sc, ax=ax, fraction=0.046, pad=0.04, label=label)
    return sc


def plot_prm2d(gb, index: int = 0, *, obstacles=None, start: int | None = None, values=None,
               predicted_path: Sequence[int] | None = None, ax=None, title: str | None = None):
    """One panel: obstacles, roadmap, node values, the optimal path from ``start`` and an optional greedy one.

    Drawn with the conventions of :data:`torchrl_grmpn.report.plots.figures.STYLE` (value colour bar, start, goal,
    greedy path beside the optimal one), as the value maps are.

    Args:
        gb: a graph batch (design §3 keys); the optimal path uses its expert labels.
        index: which graph of the batch.
        obstacles: ``(params, kind, mask)`` of that graph's scene (e.g. the dataset's ``extra`` arrays).
        start: start node (default: the first demonstration node, else none).
        values: ``[N]`` values to colour the nodes by (default: the expert's :math:`-d(i)` if present).
        predicted_path: a planner's node sequence.

    Examples:
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import numpy as np, torchrl_grmpn as tg
        >>> from torchrl_grmpn.domains.prm2d import prm2d
        >>> s = prm2d(np.random.default_rng(0), num_nodes=60)
        >>> gb = tg.graphs.with_expert(tg.graphs.from_edge_list(s.edges, pos=s.pos, cost=s.cost, goal=s.goal))
        >>> ax = plot_prm2d(gb, obstacles=(s.extra["obstacle_params"], s.extra["obstacle_kind"],
        ...                 s.extra["obstacle_mask"]), start=int(s.demo_starts[0]))
        >>> ax.get_title()
        'roadmap 0'
    """

    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    g = gb[index]
    node_mask = _np(g.get(K.NODE_MASK)).astype(bool)
    pos = _np(g.get(K.POS))[:, :2]
    nbr, nmask = _np(g.get(K.NBR)), _np(g.get(K.NBR_MASK)).astype(bool)
    i, k = np.nonzero(nmask)
    edges = np.stack([i, nbr[i, k]], 1)
    if obstacles is not None:
        draw_obstacles(ax, *obstacles)
    draw_roadmap(ax, pos[: node_mask.sum()] if node_mask.all() else pos, edges)
    keys = gb.keys(include_nested=True)
    label = "value V(i)"
    if values is None and K.EXPERT_DIST in keys:
        values, label = -_np(g.get(K.EXPERT_DIST)).astype(np.float64), "expert value -d(i)"
    if values is not None:
        draw_values(ax, pos, values, node_mask, label=label)
    if start is None and K.DEMO_MASK in keys and _np(g.get(K.DEMO_MASK)).any():
        demo = np.flatnonzero(_np(g.get(K.DEMO_MASK)))
        start = int(demo[0])
    optimal = None if start is None else shortest_path(gb, int(start), index=index)
    draw_paths(ax, pos, optimal=optimal, greedy=None if predicted_path is None else list(predicted_path),
               start=start, goal=int(_np(g.get(K.GOAL))))
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_aspect("equal")
    ax.set_title(f"roadmap {index}" if title is None else title)
    ax.legend(loc="upper right", fontsize=7)
    return ax
