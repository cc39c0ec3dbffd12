"""``grmpn plan --checkpoint m.pt --graph g.graphml --start 0 --goal 7``: a planner's path beside Dijkstra's."""
from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from typing import Sequence

import networkx as nx

from torchrl_grmpn.cli.common import command_error, command_parser, load_net, steps_arg
from torchrl_grmpn.planning.graph import node_label, optimal_cost, plan, read_graph_file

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


def main(argv: Sequence[str]) -> int:
    """``grmpn plan --checkpoint m.pt --graph g.graphml --start 0 --goal 7``: path and cost beside Dijkstra's."""
    p = command_parser("grmpn plan", "Plan from --start to --goal on a graph file with a trained planner; print its path "
                "and cost beside Dijkstra's. Exit status 0: goal reached, 1: the planner missed it, 2: an error "
                "(no path from start to goal, unknown node, unreadable file or checkpoint).",
                ["grmpn plan --checkpoint grmpn-gat-irregular-dense --graph g.graphml --start 0 --goal 7",
                 "grmpn plan --checkpoint runs/table1/t1_grmpn_gat_200_maze16/best.pt --graph maze.npz "
                 "--start 3 --goal 40 --json"])
    p.add_argument("--checkpoint", required=True, help="a model file or a pretrained name")
    p.add_argument("--graph", required=True, help="GraphML, GML, NPZ or edge-list file")
    p.add_argument("--start", required=True, help="start node (its label in the file)")
    p.add_argument("--goal", required=True, help="goal node (its label in the file)")
    p.add_argument("--steps", type=steps_arg, default=None,
                   help="processing steps: an int, or auto (chosen from the graph); default: the model's")
    p.add_argument("--anytime", action="store_true",
                   help="keep at every node the best move any step found (more steps never hurt)")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(list(argv))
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
