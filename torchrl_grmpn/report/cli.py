"""``grmpn plot values|paths|curves``: the figures of :mod:`torchrl_grmpn.report.figures`."""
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

    net = _load_net(a.checkpoint)
    graph = data.load(a.data).split(a.split)[a.index : a.index + 1]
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
