"""Plan on one graph with a trained planner: read a graph file, roll the greedy policy out."""
from __future__ import annotations

import logging
import pathlib
from typing import Any

import networkx as nx
import numpy as np
import torch
from tensordict import TensorDictBase

from torchrl_grmpn import graphs as G
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules.base import PlannerModule

__all__ = ["read_graph_file", "greedy_path", "plan", "node_label", "graph_batch", "optimal_cost"]

log = logging.getLogger(__name__)


def node_label(G_: nx.Graph, node: str | int):
    """The node of ``G_`` named ``node`` (matching int labels, then string labels).

    Examples:
        >>> node_label(nx.relabel_nodes(nx.path_graph(2), str), 1)
        '1'
    """
    for cand in (node, str(node)):
        if cand in G_:
            return cand
    try:
        if int(node) in G_:
            return int(node)
    except (TypeError, ValueError):
        pass
    raise ValueError(f"node {node!r} is not in the graph")


def read_graph_file(path: str | pathlib.Path) -> nx.Graph:
    """Read a GraphML (``.graphml``), GML (``.gml``), NPZ (``edges`` [E,2], optional ``cost`` [E],
    ``pos`` [N,D], ``directed``) or whitespace edge-list file (``u v [cost]`` per line) into networkx.

    Node coordinates come from a ``pos`` attribute or from ``x``/``y`` (/``z``) attributes; edge costs
    from ``weight``.

    Examples:
        >>> import tempfile, networkx as nx
        >>> G0 = nx.path_graph(3)
        >>> with tempfile.TemporaryDirectory() as d:
        ...     nx.write_edgelist(G0, f"{d}/g.txt", data=False)
        ...     sorted(read_graph_file(f"{d}/g.txt").edges())
        [('0', '1'), ('1', '2')]
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"graph file {str(path)!r} does not exist")
    suffix = path.suffix.lower()
    if suffix == ".graphml":
        g = nx.read_graphml(path)
    elif suffix == ".gml":
        g = nx.read_gml(path)
    elif suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            edges = z["edges"]
            cost = z["cost"] if "cost" in z else None
            pos = z["pos"] if "pos" in z else None
            directed = bool(z["directed"]) if "directed" in z else False
        g = nx.DiGraph() if directed else nx.Graph()
        n = int(pos.shape[0]) if pos is not None else int(edges.max()) + 1
        g.add_nodes_from(range(n))
        if pos is not None:
            nx.set_node_attributes(g, {i: tuple(map(float, pos[i])) for i in range(n)}, "pos")
        for i, (u, v) in enumerate(edges.tolist()):
            g.add_edge(u, v, **({"weight": float(cost[i])} if cost is not None else {}))
    else:
        g = nx.read_edgelist(path, data=(("weight", float),)) if _has_third_column(path) else nx.read_edgelist(path)
    if not nx.get_node_attributes(g, "pos"):
        xs = nx.get_node_attributes(g, "x")
        if xs:
            ys, zs = nx.get_node_attributes(g, "y"), nx.get_node_attributes(g, "z")
            nx.set_node_attributes(
                g, {n: (float(xs[n]), float(ys[n])) + ((float(zs[n]),) if zs else ()) for n in g}, "pos"
            )
    return g


def _has_third_column(path: pathlib.Path) -> bool:
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].split()
            if line:
                return len(line) >= 3
    return False


def graph_batch(graph: nx.Graph, goal: Any) -> TensorDictBase:
    """The labelled one-graph batch :func:`plan` plans on: ``graph`` with goal node ``goal`` (a node of it).

    Costs are the ``weight`` attributes, or Euclidean lengths of ``pos``; a graph with neither gets unit costs.

    Examples:
        >>> graph_batch(nx.path_graph(3), 2).get(("expert", "dist")).tolist()
        [[2.0, 1.0, 0.0]]
    """
    has_pos = bool(nx.get_node_attributes(graph, "pos"))
    if not has_pos and not all("weight" in d for *_, d in graph.edges(data=True)):
        graph = graph.copy()
        for *_, d in graph.edges(data=True):
            d.setdefault("weight", 1.0)
    return G.with_expert(G.from_networkx(graph, goal=goal, pos="pos" if has_pos else None, weight="weight"))


def optimal_cost(graph: nx.Graph, start: Any, goal: Any) -> float:
    """Dijkstra's cost from ``start`` to ``goal`` (nodes of ``graph``; ``inf``: unreachable), as :func:`plan` sees it.

    Examples:
        >>> optimal_cost(nx.path_graph(3), 0, 2)
        2.0
    """
    td = graph_batch(graph, goal)
    return float(td.get(K.EXPERT_DIST)[0, list(graph.nodes).index(start)])


def greedy_path(logits: torch.Tensor, td: TensorDictBase, start: int) -> tuple[list[int], float, bool]:
    """Follow the arg-max slot of ``logits`` ``[1, N, K]`` from ``start``; returns (path, cost, reached).

    Stops at the goal, at a node without real slots, or before revisiting a node
    (:func:`torchrl_grmpn.graphs.greedy_walk`, which also says whether the walk circled).
    """
    walk = G.greedy_walk(logits, td, start)
    return walk.path, walk.cost, walk.reached


def plan(net, graph: nx.Graph, start: Any, goal: Any, *, steps: int | str | None = None,
         anytime: bool | None = None, fallback: str | None = None) -> dict[str, Any]:
    """Plan from ``start`` to ``goal`` on ``graph`` with ``net``, beside Dijkstra's optimum.

    ``steps`` (an int, ``"auto"``, or ``None`` for the planner's default) and ``anytime`` (keep the best
    move found at every node, :mod:`~torchrl_grmpn.modules.anytime`) are passed to a planner of this
    package, which keeps only its last step. The walk never circles (:func:`torchrl_grmpn.graphs.greedy_walk`):
    where the planner's policy loops it stops before the repeat, says so in one log line and in
    ``"looped"``, and, with ``fallback="dijkstra"``, returns Dijkstra's path instead of any walk that misses
    the goal (``"fallback": "dijkstra"``).

    Returns ``{"path", "cost", "reached", "looped", "fallback", "optimal_path", "optimal_cost", "excess",
    "steps"}`` with node labels of ``graph`` (``"steps"``: the processing steps the planner ran, ``None`` for
    other modules; ``"looped"``, ``"fallback"``: of the planner's own walk).
    """
    if fallback not in (None, "dijkstra"):
        raise ValueError(f"fallback must be None or 'dijkstra', got {fallback!r}")
    nodes = list(graph.nodes)
    s, g = node_label(graph, start), node_label(graph, goal)
    td = graph_batch(graph, g)
    si = nodes.index(s)
    call = {} if steps is None else {"steps": steps}
    if isinstance(net, PlannerModule):
        call["history"] = False
        if anytime is not None:
            call["anytime"] = anytime
    out = net(td.copy(), **call)
    path, cost, reached, looped = G.greedy_walk(out.get(K.LOGITS), td, si)
    opt = G.shortest_path(td, si)
    opt_cost = float(td.get(K.EXPERT_DIST)[0, si])
    used = None
    if looped:
        log.warning("plan: the planner's policy loops at node %r after %d moves%s", nodes[path[-1]], len(path) - 1,
                    "; returning Dijkstra's path" if fallback and opt is not None else "")
    if fallback == "dijkstra" and not reached and opt is not None:
        path, cost, reached, used = opt, opt_cost, True, "dijkstra"
    return {
        "path": [nodes[i] for i in path],
        "cost": cost,
        "reached": reached,
        "looped": looped,
        "fallback": used,
        "optimal_path": None if opt is None else [nodes[i] for i in opt],
        "optimal_cost": opt_cost,
        "excess": cost - opt_cost if reached else float("inf"),
        "steps": net.last_steps if isinstance(net, PlannerModule) else None,
    }
