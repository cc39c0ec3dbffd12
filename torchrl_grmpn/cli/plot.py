"""``grmpn plot values|paths|curves|roadmap|arm``: the figures of the paper.

``values`` (value maps per processing step and the plan, Figs 2-4), ``paths`` (a graph with the greedy and
the optimal path), ``curves`` (learning curves of a CSV log), ``roadmap`` (a 2D PRM scene: obstacles,
roadmap, values and paths, Figs 6-8) and ``arm`` (a Baxter scene and the arm along a planned motion,
Fig 5).
"""
from __future__ import annotations

import argparse
from typing import Sequence

from torchrl_grmpn import data
from torchrl_grmpn.cli.common import command_error, command_parser, load_net
from torchrl_grmpn.report.plots import figures
from torchrl_grmpn.report.plots.scenes import paths_figure, scene_figure

__all__ = ["main"]


def main(argv: Sequence[str]) -> int:
    p = command_parser("grmpn plot", "Draw the figures of the paper from a checkpoint and a dataset, or from a "
                       "training log. Every figure shares one convention: a value colour bar, the start, the goal, "
                       "the planner's greedy path (red, dashed) beside Dijkstra's optimal one (orange).",
                       ["grmpn plot values --checkpoint grmpn-gat-maze16 --data data/maze16 --out values.png",
                        "grmpn plot roadmap --checkpoint grmpn-gat-prm2d --data data/prm2d_200",
                        "grmpn plot curves --log-dir runs/table1/logs --out curves.png",
                        "grmpn plot values --help"])
    sub = p.add_subparsers(dest="what", required=True, metavar="{values,paths,roadmap,arm,curves}")

    def figure(name: str, helptext: str, example: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=helptext, description=helptext[0].upper() + helptext[1:] + ".",
                              epilog=f"example:\n  {example}", formatter_class=argparse.RawDescriptionHelpFormatter)

    v = figure("values", "value maps per processing step, with the greedy and the optimal path (paper Figs 2-4)",
               "grmpn plot values --checkpoint grmpn-gat-maze16 --data data/maze16 --index 3 --out values.png")
    v.add_argument("--checkpoint", required=True, help="a model file or a pretrained name")
    v.add_argument("--data", required=True, help="dataset directory")
    v.add_argument("--split", default="test")
    v.add_argument("--index", type=int, default=0, help="which graph of the split")
    v.add_argument("--start", type=int, default=None, help="start node (default: the farthest reachable one)")
    v.add_argument("--steps", type=int, default=None, help="processing steps (default: the model's)")
    v.add_argument("--out", default="values.png")
    g = figure("paths", "a graph with the greedy and the optimal path",
               "grmpn plot paths --checkpoint grmpn-gat-irregular-dense --data data/dense10 --out paths.png")
    g.add_argument("--checkpoint", required=True, help="a model file or a pretrained name")
    g.add_argument("--data", required=True, help="dataset directory")
    g.add_argument("--split", default="test")
    g.add_argument("--index", type=int, default=0, help="which graph of the split")
    g.add_argument("--start", type=int, default=None, help="start node (default: the farthest reachable one)")
    g.add_argument("--out", default="paths.png")
    for name, helptext, example in (
            ("roadmap", "a 2D PRM roadmap: obstacles, values, greedy and optimal paths (paper Figs 6-8)",
             "grmpn plot roadmap --checkpoint grmpn-gat-prm2d --data data/prm2d_200 --out roadmap.png"),
            ("arm", "a Baxter scene and the arm along the greedy (or optimal) motion (paper Fig 5)",
             "grmpn plot arm --data data/baxter --out arm.png")):
        r = figure(name, helptext, example)
        r.add_argument("--checkpoint", default=None, help="a planner; without it the expert's path is drawn")
        r.add_argument("--data", required=True, help="dataset directory")
        r.add_argument("--split", default="test")
        r.add_argument("--index", type=int, default=0, help="which graph of the split")
        r.add_argument("--start", type=int, default=None, help="start node (default: the farthest reachable one)")
        r.add_argument("--steps", type=int, default=None, help="processing steps (default: the model's)")
        r.add_argument("--out", default=f"{name}.png")
    c = figure("curves", "learning curves (loss, validation Acc and Succ) from a CSV log directory",
               "grmpn plot curves --log-dir demo_out/logs --out curves.png")
    c.add_argument("--log-dir", required=True)
    c.add_argument("--out", default="curves.png")
    a = p.parse_args(list(argv))
    if a.what == "curves":
        print(figures.learning_curves(a.log_dir, a.out))
        return 0
    try:
        split = data.load(a.data).split(a.split)
    except (OSError, ValueError, KeyError) as err:
        raise ValueError(f"--data {a.data!r} / --split {a.split!r}: {command_error(err)}") from err
    if not 0 <= a.index < len(split):
        raise ValueError(f"--index {a.index}: split {a.split!r} has {len(split)} graphs")
    graph = split[a.index : a.index + 1]
    if a.what in ("roadmap", "arm"):
        return _plot_scene(a, graph)
    net = load_net(a.checkpoint)
    if a.what == "values":
        print(figures.value_maps(net, graph, a.out, steps=a.steps, start=a.start))
        return 0
    print(paths_figure(net, graph, a.out, start=a.start))
    return 0


def _plot_scene(a, graph) -> int:
    """``roadmap`` / ``arm``: the scene stored in the dataset's ``extra`` entries, with paths."""
    net = None if a.checkpoint is None else load_net(a.checkpoint)
    print(scene_figure(graph, a.what, a.out, net=net, start=a.start, steps=a.steps))
    return 0
