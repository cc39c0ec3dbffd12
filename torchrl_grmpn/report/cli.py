"""``grmpn plot values|paths|curves|roadmap|arm``: the figures of the paper.

``values`` (value maps per processing step, Figs 2-4), ``paths`` (a graph with the predicted and the
optimal path), ``curves`` (learning curves of a CSV log), ``roadmap`` (a 2D PRM scene: obstacles,
roadmap, values and paths, Figs 6-8) and ``arm`` (a Baxter scene and the arm along a planned motion,
Fig 5).
"""
from __future__ import annotations

import argparse
from typing import Sequence

__all__ = ["main"]


def main(argv: Sequence[str]) -> int:
    p = argparse.ArgumentParser(prog="grmpn plot")
    sub = p.add_subparsers(dest="what", required=True)
    v = sub.add_parser("values", help="value maps per processing step (paper Figs 2-4)")
    v.add_argument("--checkpoint", required=True)
    v.add_argument("--data", required=True)
    v.add_argument("--split", default="test")
    v.add_argument("--index", type=int, default=0)
    v.add_argument("--steps", type=int, default=None)
    v.add_argument("--out", default="values.png")
    g = sub.add_parser("paths", help="a graph with the predicted and the optimal path")
    g.add_argument("--checkpoint", required=True)
    g.add_argument("--data", required=True)
    g.add_argument("--split", default="test")
    g.add_argument("--index", type=int, default=0)
    g.add_argument("--start", type=int, default=None)
    g.add_argument("--out", default="paths.png")
    for name, helptext in (("roadmap", "a 2D PRM roadmap: obstacles, values, predicted and optimal paths"),
                           ("arm", "a Baxter scene and the arm along the predicted (or optimal) motion")):
        r = sub.add_parser(name, help=helptext)
        r.add_argument("--checkpoint", default=None, help="a planner; without it the expert's path is drawn")
        r.add_argument("--data", required=True)
        r.add_argument("--split", default="test")
        r.add_argument("--index", type=int, default=0)
        r.add_argument("--start", type=int, default=None)
        r.add_argument("--steps", type=int, default=None)
        r.add_argument("--out", default=f"{name}.png")
    c = sub.add_parser("curves", help="learning curves from a CSV log directory")
    c.add_argument("--log-dir", required=True)
    c.add_argument("--out", default="curves.png")
    a = p.parse_args(list(argv))
    from torchrl_grmpn.report import figures

    if a.what == "curves":
        print(figures.learning_curves(a.log_dir, a.out))
        return 0
    from torchrl_grmpn import data
    from torchrl_grmpn.trainers.cli import _load_net

    graph = data.load(a.data).split(a.split)[a.index : a.index + 1]
    if a.what in ("roadmap", "arm"):
        return _plot_scene(a, graph)
    net = _load_net(a.checkpoint)
    if a.what == "values":
        print(figures.value_maps(net, graph, a.out, steps=a.steps))
        return 0
    import torch

    from torchrl_grmpn.graphs import keys as K
    from torchrl_grmpn.graphs.expert import shortest_path
    from torchrl_grmpn.trainers.planning import greedy_path

    dist = graph.get(K.EXPERT_DIST)[0]
    start = a.start if a.start is not None else int(torch.where(torch.isfinite(dist), dist, -1).argmax())
    with torch.no_grad():
        pred, _, _ = greedy_path(net(graph.copy()).get(K.LOGITS), graph, start)
    print(figures.plot_graph_paths(graph, {"predicted": pred, "optimal": shortest_path(graph, start)}, a.out))
    return 0


def _start_node(graph, start):
    import torch

    from torchrl_grmpn.graphs import keys as K

    if start is not None:
        return start
    dist = graph.get(K.EXPERT_DIST)[0]
    return int(torch.where(torch.isfinite(dist), dist, -1).argmax())  # the farthest reachable node


def _plot_scene(a, graph) -> int:
    """``roadmap`` / ``arm``: the scene stored in the dataset's ``extra`` entries, with paths."""
    import matplotlib.pyplot as plt
    import torch

    from torchrl_grmpn.graphs import keys as K
    from torchrl_grmpn.graphs.expert import shortest_path

    start = _start_node(graph, a.start)
    optimal = shortest_path(graph, start)
    predicted, values = None, None
    if a.checkpoint is not None:
        from torchrl_grmpn.trainers.cli import _load_net
        from torchrl_grmpn.trainers.planning import greedy_path

        net = _load_net(a.checkpoint)
        kwargs = {} if a.steps is None else {"steps": a.steps}
        with torch.no_grad():
            out = net(graph.copy(), **kwargs)
        predicted, _, _ = greedy_path(out.get(K.LOGITS), graph, start)
        values = out.get(K.VALUE)[0]
    extra = graph.get("extra")[0]
    if a.what == "roadmap":
        from torchrl_grmpn.report.prm2d_plot import plot_prm2d

        obstacles = (extra["obstacle_params"], extra["obstacle_kind"], extra["obstacle_mask"])
        ax = plot_prm2d(graph, 0, obstacles=obstacles, start=start, values=values, predicted_path=predicted)
    else:
        from torchrl_grmpn.domains.baxter.scene import Scene
        from torchrl_grmpn.report.baxter_plot import plot_arm_motion

        path = predicted if predicted is not None else optimal
        q = graph.get(K.POS)[0, torch.as_tensor(path)].numpy()
        ax = plot_arm_motion(Scene.from_extra({k: v.numpy() for k, v in extra.items()}), q)
    ax.figure.savefig(a.out, dpi=120, bbox_inches="tight")
    plt.close(ax.figure)
    print(a.out)
    return 0
