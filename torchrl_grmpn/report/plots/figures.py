"""Figures: value maps per processing step (the paper's Figs 2-4), graphs with paths, learning curves."""
from __future__ import annotations

import csv
import logging
import os
import pathlib
from typing import Sequence

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import torch
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from tensordict import TensorDictBase

from torchrl_grmpn.data.atomic import atomic_path
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.expert import shortest_path
from torchrl_grmpn.graphs.expert import with_expert
from torchrl_grmpn.planning import greedy_path

__all__ = ["value_maps", "plot_graph_paths", "learning_curves", "rows_learning_curves", "save_figure", "draw_paths",
           "farthest_start", "STYLE", "write_learning_curves", "write_run_curves"]

log = logging.getLogger(__name__)


def save_figure(fig, path: str | os.PathLike) -> pathlib.Path:
    """Save ``fig`` atomically (temp file + rename) and close it."""
    path = pathlib.Path(path)
    with atomic_path(path) as tmp:  # creates the parent directory
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def _pick_steps(k: int, n: int) -> list[int]:
    return sorted({int(round(x)) for x in np.linspace(0, k - 1, min(n, k))})


#: the drawing conventions every figure of the package shares
STYLE = {
    "optimal": {"color": "tab:orange", "linestyle": "-", "linewidth": 2.2, "label": "optimal (Dijkstra)"},
    "greedy": {"color": "tab:red", "linestyle": "--", "linewidth": 2.0, "label": "greedy (planner)"},
    "start": {"marker": "o", "s": 70, "c": "tab:green", "edgecolors": "k", "label": "start", "zorder": 6},
    "goal": {"marker": "*", "s": 180, "c": "tab:red", "edgecolors": "k", "label": "goal", "zorder": 6},
    "cmap": "viridis",
}


def farthest_start(graph: TensorDictBase, index: int = 0) -> int | None:
    """The reachable node farthest from the goal (by the expert's cost-to-go), or ``None`` if none is.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> farthest_start(tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 1.0], goal=2))
        0
    """

    g = graph[index : index + 1]
    if K.EXPERT_DIST not in g.keys(include_nested=True):
        g = with_expert(g.clone())
    dist = g.get(K.EXPERT_DIST)[0].double()
    dist = torch.where(torch.isfinite(dist) & g.get(K.NODE_MASK)[0], dist, torch.full_like(dist, -1.0))
    return int(dist.argmax()) if float(dist.max()) > 0 else None


def _xy(pos: np.ndarray, lattice: bool) -> np.ndarray:
    """Plot coordinates of node positions: ``(col, row)`` on a lattice (drawn as an image), else ``pos[:, :2]``."""
    return pos[:, [1, 0]].astype(float) if lattice else pos[:, :2].astype(float)


def draw_paths(ax, xy: np.ndarray, *, optimal=None, greedy=None, start: int | None = None, goal: int | None = None,
               reached: bool | None = None) -> None:
    """Draw the optimal and the greedy path, the start and the goal with the package's :data:`STYLE`."""
    for name, p in (("optimal", optimal), ("greedy", greedy)):
        if p is not None and len(p) > 1:
            style = dict(STYLE[name])
            if name == "greedy" and reached is False:
                style["label"] += ", goal not reached"
            ax.plot(xy[p, 0], xy[p, 1], zorder=5, **style)
    if start is not None:
        ax.scatter([xy[start, 0]], [xy[start, 1]], **STYLE["start"])
    if goal is not None:
        ax.scatter([xy[goal, 0]], [xy[goal, 1]], **STYLE["goal"])


@torch.no_grad()
def value_maps(net, graph: TensorDictBase, path: str | os.PathLike | None, *, steps: int | None = None,
               panels: int = 5, title: str = "", start: int | None = None):
    """Plot the planner's node values after several processing steps of one graph, and its plan.

    The first panels show the values :math:`V(i)` after a few processing steps (the paper's Figs 2-4),
    on one colour scale with one colour bar; the last one shows the final values with the greedy
    path of the planner beside Dijkstra's optimal path from ``start`` (default: the reachable node
    farthest from the goal) to the goal. On a lattice graph (``pos`` holds integer ``(row, col)``)
    each panel is an image with obstacle cells blank; on other graphs the nodes are scattered at
    their coordinates over the graph's edges. Returns ``path`` once written, or the open figure when
    ``path`` is ``None`` (as the tutorials show it).

    Examples:
        >>> import tempfile, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2]], pos=[[0, 0], [0, 1], [1, 1]], goal=2, directed=False)
        >>> net = tg.modules.GrMPN(hidden=8, steps=4)
        >>> with tempfile.TemporaryDirectory() as d:
        ...     value_maps(net, g, f"{d}/v.png").exists()
        True
    """

    g = graph[:1].copy()
    if hasattr(net, "eval"):
        net.eval()
    out = net(g.copy(), steps=steps) if steps is not None else net(g.copy())
    values = out.get(K.VALUES, default=None)
    values = out.get(K.VALUE)[:, None] if values is None else values
    vals = values[0].float().numpy()  # [k, N]
    mask = g.get(K.NODE_MASK)[0].numpy().astype(bool)
    pos = g.get(K.POS)[0].numpy()
    goal = int(g.get(K.GOAL)[0])
    start = farthest_start(g) if start is None else int(start)
    optimal = greedy = reached = None
    if start is not None:
        optimal = shortest_path(g, start)
        greedy, _, reached = greedy_path(out.get(K.LOGITS), g, start)
    chosen = _pick_steps(vals.shape[0], max(panels - 1, 1))
    # the colour scale of the final values, earlier panels clipped to it: where a planner's value has not
    # arrived yet (GrMPN-BF's "no path found yet" floor) a node shows the lowest colour
    shown = vals[chosen[-1]][mask]
    shown = shown[np.isfinite(shown)]
    norm = Normalize(*(np.percentile(shown, [1, 99]) if shown.size else (0.0, 1.0)), clip=True)
    lattice = pos.shape[1] == 2 and np.allclose(pos[mask], np.round(pos[mask]))
    xy = _xy(pos, lattice)
    fig, axes = plt.subplots(1, len(chosen) + 1, figsize=(3 * (len(chosen) + 1) + 0.6, 3.3), squeeze=False)
    axes = axes[0]
    if not lattice:
        nbr, nm = g.get(K.NBR)[0].numpy(), g.get(K.NBR_MASK)[0].numpy().astype(bool)
        i, k = np.nonzero(nm)
        segments = np.stack([xy[i], xy[nbr[i, k]]], 1)
    for n, (ax, t) in enumerate(zip(axes, [*chosen, chosen[-1]])):
        last = n == len(chosen)
        if lattice:
            rc = pos[mask].astype(int)
            img = np.full(rc.max(0) + 1, np.nan)
            img[rc[:, 0], rc[:, 1]] = vals[t][mask]
            ax.imshow(img, cmap=STYLE["cmap"], norm=norm, alpha=0.45 if last else 1.0)
        else:
            ax.add_collection(LineCollection(segments, colors="0.85", linewidths=0.5, zorder=0))
            ax.scatter(xy[mask, 0], xy[mask, 1], c=vals[t][mask], s=14, cmap=STYLE["cmap"], norm=norm,
                                  zorder=2, alpha=0.45 if last else 1.0)
            ax.set_aspect("equal")
        if last:
            draw_paths(ax, xy, optimal=optimal, greedy=greedy, start=start, goal=goal, reached=reached)
            ax.set_title(f"plan after k = {t + 1}")
        else:
            draw_paths(ax, xy, goal=goal)
            ax.set_title(f"V after k = {t + 1}")
        ax.set_xticks([])
        ax.set_yticks([])

    fig.colorbar(ScalarMappable(norm=norm, cmap=STYLE["cmap"]), ax=list(axes), fraction=0.02, pad=0.01,
                 label="value V(i)")
    handles, labels = axes[-1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False,
               bbox_to_anchor=(0.45, -0.02))
    if title:
        fig.suptitle(title)
    return fig if path is None else save_figure(fig, path)


def plot_graph_paths(graph: TensorDictBase, paths: dict[str, Sequence[int]], path: str | os.PathLike,
                     title: str = "") -> pathlib.Path:
    """Draw one graph (edges grey) with its optimal and greedy paths, the start and the goal.

    ``paths`` maps ``"optimal"`` and ``"greedy"`` (or ``"predicted"``) to node sequences, drawn with
    :data:`STYLE`; any other name is drawn dotted under its own label. The start is the first node of
    the first path.
    """
    pos = graph.get(K.POS)[0].numpy()
    xy = _xy(pos, False)
    nbr, m = graph.get(K.NBR)[0].numpy(), graph.get(K.NBR_MASK)[0].numpy()
    fig, ax = plt.subplots(figsize=(5, 5))

    i, k = np.nonzero(m)
    ax.add_collection(LineCollection(np.stack([xy[i], xy[nbr[i, k]]], 1), colors="0.85", linewidths=0.5, zorder=0))
    nm = graph.get(K.NODE_MASK)[0].numpy().astype(bool)
    ax.scatter(xy[nm, 0], xy[nm, 1], s=6, color="0.5")
    named = {("greedy" if name == "predicted" else name): list(p) for name, p in paths.items() if p is not None}
    for name, p in named.items():
        if name not in ("optimal", "greedy") and len(p) > 1:
            ax.plot(xy[p, 0], xy[p, 1], ":", lw=2, label=name, zorder=4)
    first = next((p for p in named.values() if p), None)
    draw_paths(ax, xy, optimal=named.get("optimal"), greedy=named.get("greedy"),
               start=None if first is None else first[0], goal=int(graph.get(K.GOAL)[0]))
    ax.legend(fontsize=8)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title)
    return save_figure(fig, path)


_CURVE_TITLES = {"loss_imitation": "training loss", "val/acc": "validation Acc", "val/succ": "validation Succ"}


def learning_curves(log_dir: str | os.PathLike, path: str | os.PathLike,
                    keys: Sequence[str] = ("loss_imitation", "val/acc", "val/succ")) -> pathlib.Path:
    """Plot the CSV-logger scalars ``keys`` found under ``log_dir`` (``<exp>/scalars/<key>.csv``).

    ``grmpn train`` and ``grmpn demo`` write this figure into the run directory (``curves.png``).

    Examples:
        >>> import tempfile, pathlib
        >>> with tempfile.TemporaryDirectory() as d:
        ...     f = pathlib.Path(d, "run", "scalars", "val", "acc.csv")
        ...     f.parent.mkdir(parents=True)
        ...     _ = f.write_text("10,0.5\\n20,0.7\\n")
        ...     learning_curves(d, f"{d}/curves.png").exists()
        True
    """
    found = {k: series for k in keys if (series := _scalars(pathlib.Path(log_dir), k)) is not None}
    if not found:
        raise FileNotFoundError(f"no CSV scalars {list(keys)} under {str(log_dir)!r}")
    fig, axes = plt.subplots(1, len(found), figsize=(4 * len(found), 3))
    axes = np.atleast_1d(axes)
    for ax, (k, series) in zip(axes, found.items()):
        ax.plot(list(series), list(series.values()), marker="o" if len(series) < 30 else None, ms=3)
        ax.set_title(_CURVE_TITLES.get(k, k))
        ax.set_xlabel("training graphs seen")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)


def _scalars(log_dir: pathlib.Path, key: str) -> dict[float, float] | None:
    """``{x: value}`` of the last CSV-logger file of scalar ``key`` under ``log_dir``, or ``None``."""
    files = sorted(pathlib.Path(log_dir).rglob(f"scalars/{key}.csv"))
    if not files:
        return None
    with open(files[-1]) as fh:
        return {float(a): float(b) for a, b in csv.reader(fh)}


def rows_learning_curves(runs: dict[str, str | os.PathLike], path: str | os.PathLike,
                         keys: Sequence[str] = ("val/acc", "loss_imitation")) -> pathlib.Path:
    """One panel per scalar of ``keys``, one line per run, against the optimizer updates made so far.

    ``runs`` maps a row label to its CSV-logger directory. The x axis comes from each run's
    ``optim_steps`` scalar (logged with every record), so rows trained at different batch sizes compare
    by updates; a run without it is drawn against training graphs seen.

    Examples:
        >>> import tempfile, pathlib
        >>> with tempfile.TemporaryDirectory() as d:
        ...     for key, rows in {"val/acc": "8,0.5\\n16,0.7\\n", "loss_imitation": "8,2.0\\n16,1.0\\n",
        ...                       "optim_steps": "8,1\\n16,2\\n"}.items():
        ...         f = pathlib.Path(d, "run", "scalars", f"{key}.csv")
        ...         f.parent.mkdir(parents=True, exist_ok=True)
        ...         _ = f.write_text(rows)
        ...     rows_learning_curves({"a row": d}, f"{d}/curves.png").exists()
        True
    """
    series = {label: {k: _scalars(pathlib.Path(d), k) for k in (*keys, "optim_steps")} for label, d in runs.items()}
    series = {label: s for label, s in series.items() if any(s[k] for k in keys)}
    if not series:
        raise FileNotFoundError(f"no CSV scalars {list(keys)} in the runs {list(runs)}")
    fig, axes = plt.subplots(1, len(keys), figsize=(5 * len(keys), 3.4))
    axes = np.atleast_1d(axes)
    by_updates = all(s["optim_steps"] for s in series.values())
    for ax, key in zip(axes, keys):
        for label, s in series.items():
            if not s[key]:
                continue
            xs = sorted(s[key])
            x = [s["optim_steps"].get(v, np.nan) for v in xs] if by_updates else xs
            y = [100 * s[key][v] if key in ("val/acc", "val/succ") else s[key][v] for v in xs]
            ax.plot(x, y, label=label, lw=1.4)
        ax.set_title(_CURVE_TITLES.get(key, key) + (" (%)" if key in ("val/acc", "val/succ") else ""))
        ax.set_xlabel("optimizer updates" if by_updates else "training graphs seen")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return save_figure(fig, path)


def write_learning_curves(trainer_cfg, path: str | os.PathLike) -> pathlib.Path | None:
    """Draw a run's learning curves (loss, validation Acc and Succ) from its CSV log into ``path``.

    The log is ``<trainer_cfg.log_dir>/<trainer_cfg.exp_name>``. Returns the figure's path, or ``None``
    (with a log line) when the run logged no CSV scalars (another logger, or ``logger=none``).
    """
    log_dir = pathlib.Path(str(trainer_cfg.log_dir)) / str(trainer_cfg.exp_name)
    try:
        out = learning_curves(log_dir, path)
    except FileNotFoundError:
        log.info("no CSV log under %s: no learning curves", log_dir)
        return None
    log.info("learning curves: %s", out)
    return out


def write_run_curves(cfg, run_dir: str | os.PathLike) -> pathlib.Path | None:
    """``<run_dir>/curves.png`` of a finished run of config ``cfg``
    (``run_training(cfg, on_written=write_run_curves)``, as ``grmpn train`` and ``grmpn reproduce`` call it)."""
    return write_learning_curves(cfg.trainer, pathlib.Path(run_dir) / "curves.png")
