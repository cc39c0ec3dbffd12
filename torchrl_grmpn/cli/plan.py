"""``grmpn plan --checkpoint m.pt --graph g.graphml --start 0 --goal 7``: a planner's path beside Dijkstra's;
``grmpn plan --checkpoint grmpn-bf-terrain --elevation dem.npy --start r,c --goal r,c``: a hike over a map."""
from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from typing import Sequence

import matplotlib.pyplot as plt
import networkx as nx
import numpy as np

from torchrl_grmpn.cli.common import command_error, command_parser, load_net, steps_arg
from torchrl_grmpn.planning.graph import node_label, optimal_cost, plan, read_graph_file
from torchrl_grmpn.planning.terrain import format_terrain_plan, plan_terrain
from torchrl_grmpn.report.plots.hidden_plot import plot_terrain

__all__ = ["main"]


def _graph_node(graph, text: str, arg: str):
    """:func:`~torchrl_grmpn.planning.graph.node_label`, a ``ValueError`` naming ``arg`` and a few nodes."""
    try:
        return node_label(graph, text)
    except ValueError:
        nodes = list(graph.nodes)
        shown = ", ".join(map(str, nodes[:5])) + (", ..." if len(nodes) > 5 else "")
        raise ValueError(f"{arg} {text}: not a node of the graph ({len(nodes)} nodes: {shown})") from None


def _read_graph(path: str):
    """:func:`~torchrl_grmpn.planning.graph.read_graph_file`, any failure as a ``ValueError`` naming ``--graph``."""
    try:
        graph = read_graph_file(path)
    except (OSError, ValueError, TypeError, KeyError, IndexError, ET.ParseError, nx.NetworkXError) as err:
        raise ValueError(f"--graph {path!r}: cannot read it ({command_error(err)})") from err
    if graph.number_of_nodes() == 0:
        raise ValueError(f"--graph {path!r}: the graph has no nodes")
    return graph


def _cell(text: str, arg: str) -> tuple[int, int]:
    try:
        r, c = (int(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"{arg} {text!r}: expected a cell 'row,col' of the --elevation map") from None
    return r, c


def _read_elevation(path: str) -> np.ndarray:
    """A 2-D elevation array from a ``.npy`` file or a whitespace/comma-separated text grid."""
    try:
        z = (np.load(path, allow_pickle=False) if path.endswith(".npy")
             else np.loadtxt(path, delimiter=None if not path.endswith(".csv") else ","))
    except (OSError, ValueError) as err:
        raise ValueError(f"--elevation {path!r}: cannot read it ({command_error(err)})") from err
    return np.asarray(z, dtype=np.float64)


def _plan_terrain(a) -> int:
    net = load_net(a.checkpoint)
    z = _read_elevation(a.elevation)
    hike = plan_terrain(net, z, _cell(a.start, "--start"), _cell(a.goal, "--goal"), cell_size=a.cell_size,
                        steps=a.steps or "auto")
    if a.json:
        print(json.dumps({k: v for k, v in vars(hike).items() if k != "graph"} | {"excess": hike.excess}, default=str))
    else:
        print(format_terrain_plan(hike))
    if a.figure:
        W = z.shape[1]
        ax = plot_terrain(hike.graph, start=hike.path[0][0] * W + hike.path[0][1],
                          learned=[r * W + c for r, c in hike.path])
        ax.figure.savefig(a.figure, dpi=120, bbox_inches="tight")
        plt.close(ax.figure)
        print(f"figure: {a.figure}")
    return 0 if hike.reached else 1


def main(argv: Sequence[str]) -> int:
    """``grmpn plan --checkpoint m.pt --graph g.graphml --start 0 --goal 7``: path and cost beside Dijkstra's."""
    p = command_parser("grmpn plan", "Plan from --start to --goal on a graph file with a trained planner; "
                "print its path and cost beside Dijkstra's. Exit status 0: goal reached, 1: the planner missed it, "
                "2: an error (no path from start to goal, unknown node, unreadable file or checkpoint).",
                ["grmpn plan --checkpoint grmpn-gat-irregular-dense --graph g.graphml --start 0 --goal 7",
                 "grmpn plan --checkpoint grmpn-bf-terrain --elevation dem.npy --cell-size 30 --start 0,0 --goal 99,80 "
                 "--figure hike.png",
                 "grmpn plan --checkpoint runs/table1/t1_grmpn_gat_200_maze16/best.pt --graph maze.npz "
                 "--start 3 --goal 40 --json"])
    p.add_argument("--checkpoint", required=True, help="a model file or a pretrained name")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--graph", help="GraphML, GML, NPZ or edge-list file")
    where.add_argument("--elevation", help="an elevation map (.npy, or a text/CSV grid) in metres: plan a hike")
    p.add_argument("--start", required=True, help="start node (its label in the file), or cell row,col on --elevation")
    p.add_argument("--goal", required=True, help="goal node (its label in the file), or cell row,col on --elevation")
    p.add_argument("--cell-size", type=float, default=1.0, help="--elevation: side of a cell in metres")
    p.add_argument("--figure", help="--elevation: write the map with the three routes to this image file")
    p.add_argument("--steps", type=steps_arg, default=None,
                   help="processing steps: an int, or auto (chosen from the graph); default: the model's")
    p.add_argument("--anytime", action="store_true",
                   help="keep at every node the best move any step found (more steps never hurt)")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(list(argv))
    if a.elevation:
        return _plan_terrain(a)
    net = load_net(a.checkpoint)
    graph = _read_graph(a.graph)
    start, goal = _graph_node(graph, a.start, "--start"), _graph_node(graph, a.goal, "--goal")
    if not math.isfinite(optimal_cost(graph, start, goal)):
        raise ValueError(f"no path from {a.start} to {a.goal} (--goal cannot be reached from --start)")
    res = plan(net, graph, start, goal, steps=a.steps, anytime=a.anytime or None)
    if a.json:
        print(json.dumps(res, default=str))
    else:
        print(f"planner : {' -> '.join(map(str, res['path']))}  cost {res['cost']:.4f}"
              f"{'' if res['reached'] else '  (goal not reached)'}")
        print(f"dijkstra: {' -> '.join(map(str, res['optimal_path'] or []))}  cost {res['optimal_cost']:.4f}")
    return 0 if res["reached"] else 1
