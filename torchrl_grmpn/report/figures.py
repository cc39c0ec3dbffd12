"""Figures: value maps per processing step (the paper's Figs 2-4), graphs with paths, learning curves."""
from __future__ import annotations

import csv
import os
import pathlib
from typing import Sequence

import numpy as np
import torch
from tensordict import TensorDictBase

from torchrl_grmpn.data.atomic import atomic_path
from torchrl_grmpn.graphs import keys as K

__all__ = ["value_maps", "plot_graph_paths", "learning_curves", "save_figure"]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str | os.PathLike) -> pathlib.Path:
    """Save ``fig`` atomically (temp file + rename) and close it."""
    path = pathlib.Path(path)
    with atomic_path(path) as tmp:  # creates the parent directory
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
    _plt().close(fig)
    return path


def _pick_steps(k: int, n: int) -> list[int]:
    return sorted({int(round(x)) for x in np.linspace(0, k - 1, min(n, k))})


@torch.no_grad()
def value_maps(net, graph: TensorDictBase, path: str | os.PathLike, *, steps: int | None = None,
               panels: int = 5, title: str = "") -> pathlib.Path:
    """Plot the planner's node values after several processing steps of one graph.

    On a lattice graph (``pos`` holds integer ``(row, col)``) each panel is an image with obstacle
    cells blank, as in the paper's Figs 2-3; on other graphs the nodes are scattered at their
    coordinates and coloured by value (Fig 4). The first panel shows the goal.

    Examples:
        >>> import tempfile, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2]], pos=[[0, 0], [0, 1], [1, 1]], goal=2, directed=False)
        >>> net = tg.modules.GrMPN(hidden=8, steps=4)
        >>> with tempfile.TemporaryDirectory() as d:
        ...     value_maps(net, g, f"{d}/v.png").exists()
        True
    """
    plt = _plt()
    g = graph[:1].copy()
    if hasattr(net, "eval"):
        net.eval()
    out = net(g, steps=steps) if steps is not None else net(g)
    values = out.get(K.VALUES, default=None)
    values = out.get(K.VALUE)[:, None] if values is None else values
    vals = values[0].float().numpy()  # [k, N]
    mask = g.get(K.NODE_MASK)[0].numpy()
    pos = g.get(K.POS)[0].numpy()
    goal = int(g.get(K.GOAL)[0])
    chosen = _pick_steps(vals.shape[0], panels - 1)
    fig, axes = plt.subplots(1, len(chosen) + 1, figsize=(3 * (len(chosen) + 1), 3))
    lattice = pos.shape[1] == 2 and np.allclose(pos[mask], np.round(pos[mask]))
    for ax, t in zip(axes, [None, *chosen]):
        if lattice:
            rc = pos[mask].astype(int)
            img = np.full(rc.max(0) + 1, np.nan)
            if t is None:
                img[rc[:, 0], rc[:, 1]] = 0.0
                img[int(pos[goal, 0]), int(pos[goal, 1])] = 1.0
            else:
                img[rc[:, 0], rc[:, 1]] = vals[t][mask]
            ax.imshow(img, cmap="viridis")
        else:
            c = (np.arange(len(mask))[mask] == goal).astype(float) if t is None else vals[t][mask]
            ax.scatter(pos[mask, 0], pos[mask, 1], c=c, s=12, cmap="viridis")
            ax.set_aspect("equal")
        ax.set_title("goal" if t is None else f"k = {t + 1}")
        ax.set_xticks([])
        ax.set_yticks([])
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


def plot_graph_paths(graph: TensorDictBase, paths: dict[str, Sequence[int]], path: str | os.PathLike,
                     title: str = "") -> pathlib.Path:
    """Draw one graph (edges grey) with named node paths (e.g. ``{"predicted": [...], "optimal": [...]}``)."""
    plt = _plt()
    pos = graph.get(K.POS)[0].numpy()
    nbr, m = graph.get(K.NBR)[0].numpy(), graph.get(K.NBR_MASK)[0].numpy()
    fig, ax = plt.subplots(figsize=(5, 5))
    for i, k in zip(*np.nonzero(m)):
        j = nbr[i, k]
        ax.plot(pos[[i, j], 0], pos[[i, j], 1], color="0.85", lw=0.5, zorder=0)
    nm = graph.get(K.NODE_MASK)[0].numpy()
    ax.scatter(pos[nm, 0], pos[nm, 1], s=6, color="0.5")
    for (name, p), style in zip(paths.items(), ("-", "--", ":")):
        p = list(p)
        ax.plot(pos[p, 0], pos[p, 1], style, lw=2, label=name)
    goal = int(graph.get(K.GOAL)[0])
    ax.scatter([pos[goal, 0]], [pos[goal, 1]], marker="*", s=150, color="red", label="goal", zorder=3)
    ax.legend()
    ax.set_aspect("equal")
    if title:
        ax.set_title(title)
    return save_figure(fig, path)


def learning_curves(log_dir: str | os.PathLike, path: str | os.PathLike,
                    keys: Sequence[str] = ("loss_imitation", "val/acc", "val/succ")) -> pathlib.Path:
    """Plot the CSV-logger scalars ``keys`` found under ``log_dir`` (``<exp>/scalars/<key>.csv``)."""
    plt = _plt()
    files = {k: sorted(pathlib.Path(log_dir).rglob(f"scalars/{k}.csv")) for k in keys}
    found = {k: f[0] for k, f in files.items() if f}
    if not found:
        raise FileNotFoundError(f"no CSV scalars {list(keys)} under {str(log_dir)!r}")
    fig, axes = plt.subplots(1, len(found), figsize=(4 * len(found), 3))
    axes = np.atleast_1d(axes)
    for ax, (k, f) in zip(axes, found.items()):
        with open(f) as fh:
            rows = [(float(a), float(b)) for a, b in csv.reader(fh)]
        ax.plot([r[0] for r in rows], [r[1] for r in rows])
        ax.set_title(k)
        ax.set_xlabel("graphs seen")
    return save_figure(fig, path)
