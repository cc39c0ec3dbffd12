"""``grmpn plot values|paths|curves|roadmap|arm``: the figures of the paper.

``values`` (value maps per processing step and the plan, Figs 2-4), ``paths`` (a graph with the greedy and
the optimal path), ``curves`` (learning curves of a CSV log), ``roadmap`` (a 2D PRM scene: obstacles,
roadmap, values and paths, Figs 6-8) and ``arm`` (a Baxter scene and the arm along a planned motion,
Fig 5).
"""
from __future__ import annotations

import argparse
from typing import Sequence

__all__ = ["main"]


def main(argv: Sequence[str]) -> int:
    from torchrl_grmpn.cli import command_parser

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
    from torchrl_grmpn.report import figures

    if a.what == "curves":
        print(figures.learning_curves(a.log_dir, a.out))
        return 0
    from torchrl_grmpn import data
    from torchrl_grmpn.trainers.cli import _load_net

    try:
        split = data.load(a.data).split(a.split)
    except (OSError, ValueError, KeyError) as err:
        from torchrl_grmpn.cli import command_error

        raise ValueError(f"--data {a.data!r} / --split {a.split!r}: {command_error(err)}") from err
    if not 0 <= a.index < len(split):
        raise ValueError(f"--index {a.index}: split {a.split!r} has {len(split)} graphs")
    graph = split[a.index : a.index + 1]
    if a.what in ("roadmap", "arm"):
        return _plot_scene(a, graph)
    net = _load_net(a.checkpoint)
    if a.what == "values":
        print(figures.value_maps(net, graph, a.out, steps=a.steps, start=a.start))
        return 0
    import torch

    from torchrl_grmpn.graphs import keys as K
    from torchrl_grmpn.graphs.expert import shortest_path
    from torchrl_grmpn.planning import greedy_path

    start = _start_node(graph, a.start)
    with torch.no_grad():
        pred, _, _ = greedy_path(net(graph.copy()).get(K.LOGITS), graph, start)
    print(figures.plot_graph_paths(graph, {"optimal": shortest_path(graph, start), "greedy": pred}, a.out))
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
        from torchrl_grmpn.planning import greedy_path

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

        pos = graph.get(K.POS)[0]
        q_opt = None if optimal is None else pos[torch.as_tensor(optimal)].numpy()
        scene = Scene.from_extra({k: v.numpy() for k, v in extra.items()})
        if predicted is not None:
            ax = plot_arm_motion(scene, pos[torch.as_tensor(predicted)].numpy(), optimal=q_opt, kind="greedy")
        else:
            ax = plot_arm_motion(scene, q_opt, kind="optimal")
    ax.figure.savefig(a.out, dpi=120, bbox_inches="tight")
    plt.close(ax.figure)
    print(a.out)
    return 0
