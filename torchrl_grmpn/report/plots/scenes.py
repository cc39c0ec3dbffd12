"""Figures of one graph of a dataset: a graph with the greedy and the optimal path (:func:`paths_figure`), and
the scene a dataset stores in its ``extra`` entries (:func:`scene_figure`: a 2D PRM roadmap with its
obstacles, or the Baxter arm in its scene), with the planner's greedy path beside Dijkstra's.
"""
from __future__ import annotations

import os
import pathlib

import matplotlib.pyplot as plt
import torch
from tensordict import TensorDictBase

from torchrl_grmpn.domains.baxter.scene import Scene
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.expert import shortest_path
from torchrl_grmpn.planning.graph import greedy_path
from torchrl_grmpn.report.plots.baxter_plot import plot_arm_motion
from torchrl_grmpn.report.plots.figures import plot_graph_paths
from torchrl_grmpn.report.plots.prm2d_plot import plot_prm2d

__all__ = ["start_node", "paths_figure", "scene_figure"]


def start_node(graph: TensorDictBase, start: int | None = None) -> int:
    """``start``, or (``None``) the reachable node of ``graph[0]`` farthest from the goal.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.with_expert(tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 1.0], goal=2))
        >>> start_node(g), start_node(g, 1)
        (0, 1)
    """
    if start is not None:
        return start
    dist = graph.get(K.EXPERT_DIST)[0]
    return int(torch.where(torch.isfinite(dist), dist, -1).argmax())  # the farthest reachable node


def paths_figure(net, graph: TensorDictBase, out: str | os.PathLike, *, start: int | None = None) -> pathlib.Path:
    """Draw ``graph[0]`` with ``net``'s greedy path and Dijkstra's optimal one from ``start`` into ``out``."""
    start = start_node(graph, start)
    with torch.no_grad():
        pred, _, _ = greedy_path(net(graph.copy()).get(K.LOGITS), graph, start)
    return plot_graph_paths(graph, {"optimal": shortest_path(graph, start), "greedy": pred}, out)


def scene_figure(graph: TensorDictBase, what: str, out: str | os.PathLike, *, net=None, start: int | None = None,
                 steps: int | None = None) -> str | os.PathLike:
    """Draw the scene stored in ``graph[0]``'s ``extra`` entries into ``out``: ``what="roadmap"`` (2D PRM) or
    ``"arm"`` (Baxter), with ``net``'s greedy path (and values) when a planner is given, else Dijkstra's."""
    if what not in ("roadmap", "arm"):
        raise ValueError(f"what must be 'roadmap' or 'arm', got {what!r}")
    start = start_node(graph, start)
    optimal = shortest_path(graph, start)
    predicted, values = None, None
    if net is not None:
        kwargs = {} if steps is None else {"steps": steps}
        with torch.no_grad():
            result = net(graph.copy(), **kwargs)
        predicted, _, _ = greedy_path(result.get(K.LOGITS), graph, start)
        values = result.get(K.VALUE)[0]
    extra = graph.get("extra")[0]
    if what == "roadmap":
        obstacles = (extra["obstacle_params"], extra["obstacle_kind"], extra["obstacle_mask"])
        ax = plot_prm2d(graph, 0, obstacles=obstacles, start=start, values=values, predicted_path=predicted)
    else:
        pos = graph.get(K.POS)[0]
        q_opt = None if optimal is None else pos[torch.as_tensor(optimal)].numpy()
        scene = Scene.from_extra({k: v.numpy() for k, v in extra.items()})
        if predicted is not None:
            ax = plot_arm_motion(scene, pos[torch.as_tensor(predicted)].numpy(), optimal=q_opt, kind="greedy")
        else:
            ax = plot_arm_motion(scene, q_opt, kind="optimal")
    ax.figure.savefig(out, dpi=120, bbox_inches="tight")
    plt.close(ax.figure)
    return out
