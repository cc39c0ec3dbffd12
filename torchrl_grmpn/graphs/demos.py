r"""Demonstrations: recorded routes as ``("demo", "next")`` labels, supervision without any cost.

A route is a node sequence :math:`(r_0, r_1, \dots, r_T)` that ends at the goal, :math:`r_T = g`,
and moves along edges, :math:`(r_t, r_{t+1}) \in E`. Every move is a vote for the next node of its
node; the label of node :math:`i` is its most voted next node,

.. math::
    \mathrm{next}(i) = \arg\max_j \; \#\{(r, t) : r_t = i,\ r_{t+1} = j\},

ties between equally voted next nodes going to the one recorded **last** (later routes, and later
moves of a route, win). Nodes no route leaves get :math:`-1`, and so does the goal. ``("demo",
"mask")`` marks the labelled nodes, :math:`\mathrm{next}(i) \ge 0`.
"""
from __future__ import annotations

import operator
from typing import Any, Hashable, Sequence

import networkx as nx
import torch
from tensordict import TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.networkx_conversion import from_networkx
from torchrl_grmpn.graphs.validation import check_graph_batch

__all__ = ["from_paths", "demo_slots"]


def _routes(paths: Any, name: str) -> list[list]:
    if isinstance(paths, (str, bytes)) or not isinstance(paths, Sequence):
        raise TypeError(f"{name} must be a sequence of routes (each a sequence of nodes), got {type(paths).__name__}")
    out = []
    for r, route in enumerate(paths):
        if torch.is_tensor(route):
            route = route.tolist()
        if isinstance(route, (str, bytes)) or not isinstance(route, Sequence):
            raise TypeError(f"{name}[{r}] must be a sequence of nodes, got {type(route).__name__}")
        if not len(route):
            raise ValueError(f"{name}[{r}] is empty; a route holds at least the goal")
        out.append(list(route))
    return out


def _labels(td: TensorDictBase, b: int, routes: list[list], index, name: str) -> list[int]:
    """The next-node labels ``[N]`` of graph ``b`` from its routes (node ids mapped by ``index``)."""
    nbr, mask = td.get(K.NBR)[b], td.get(K.NBR_MASK)[b]
    node_mask, goal = td.get(K.NODE_MASK)[b], int(td.get(K.GOAL)[b])
    N = nbr.shape[0]
    edges = {(i, int(j)) for i, row in enumerate(nbr.tolist()) for j, m in zip(row, mask[i].tolist()) if m}
    votes: dict[int, dict[int, tuple[int, int]]] = {}  # node -> next -> (count, last time recorded)
    clock = 0
    for r, route in enumerate(routes):
        ids = []
        for t, node in enumerate(route):
            i = index(node)
            if i is None or not (0 <= i < N) or not bool(node_mask[i]):
                raise ValueError(f"{name}[{r}][{t}] = {node!r} is not a node of the graph")
            ids.append(i)
        if ids[-1] != goal:
            raise ValueError(f"{name}[{r}] ends at {route[-1]!r}, not at the goal (node index {goal}); "
                             "a route must end at the goal")
        if goal in ids[:-1]:
            raise ValueError(f"{name}[{r}] passes the goal at position {ids.index(goal)} before its end")
        for t, (i, j) in enumerate(zip(ids[:-1], ids[1:])):
            if (i, j) not in edges:
                raise ValueError(
                    f"{name}[{r}] leaves the graph: {route[t]!r} -> {route[t + 1]!r} (positions {t}, {t + 1}) "
                    "is not an edge"
                )
            count, _ = votes.setdefault(i, {}).get(j, (0, 0))
            clock += 1
            votes[i][j] = (count + 1, clock)
    nxt = [-1] * N
    for i, cand in votes.items():
        nxt[i] = max(cand, key=lambda j: cand[j])  # most votes, then the latest
    return nxt


def from_paths(
    graph: nx.Graph | TensorDictBase,
    paths: Sequence[Sequence[Hashable]] | Sequence[Sequence[Sequence[int]]],
    *,
    goal: Hashable | None = None,
    **from_networkx_kwargs: Any,
) -> TensorDictBase:
    """Label a graph with recorded routes: ``("demo", "next")`` ``[B, N]`` and ``("demo", "mask")``.

    Args:
        graph: a networkx graph (converted with :func:`~torchrl_grmpn.graphs.from_networkx`, routes
            given as its node ids) or a graph batch (routes given as node indices).
        paths: the routes, each a sequence of nodes ending at the goal. For a batch of ``B > 1``
            graphs, a sequence of ``B`` lists of routes, one list per graph.
        goal: the goal of a networkx graph; default the last node of the routes (which must agree).
        **from_networkx_kwargs: passed to :func:`~torchrl_grmpn.graphs.from_networkx` (``pos``,
            ``weight``, ``expert_cost``, ``x``, ...).

    Returns:
        the graph batch (a copy when ``graph`` is a batch) with ``("demo", "next")`` (the most
        frequent recorded next node, ties to the latest; -1 elsewhere and at the goal) and
        ``("demo", "mask")`` (``next >= 0``), replacing any it held.

    Raises:
        ValueError: a route that is empty, holds a node the graph lacks, steps along a pair that no
            edge joins, passes the goal before its end or does not end at the goal.

    Shapes:
        - **output**: ``("demo", "next")`` [B, N] long, ``("demo", "mask")`` [B, N] bool.

    Examples:
        >>> import networkx as nx
        >>> G = nx.cycle_graph(["a", "b", "c", "d"])
        >>> nx.set_edge_attributes(G, 1.0, "weight")
        >>> g = from_paths(G, [["a", "b", "c"], ["d", "c"], ["a", "d", "c"]], pos=None)
        >>> g["demo", "next"].tolist()          # node order a, b, c, d; a: b and d once each, d recorded last
        [[3, 2, -1, 2]]
        >>> g["demo", "mask"].tolist()
        [[True, True, False, True]]
    """
    if isinstance(graph, nx.Graph):
        routes = _routes(paths, "paths")
        if goal is None:
            ends = {r[-1] for r in routes}
            if len(ends) != 1:
                raise ValueError(f"paths end at different nodes {sorted(map(repr, ends))}; give goal=")
            goal = ends.pop()
        td = from_networkx(graph, goal, **from_networkx_kwargs)
        order = {n: i for i, n in enumerate(graph.nodes)}

        def index(node):
            try:
                return order.get(node)
            except TypeError:  # unhashable
                return None

        per_graph = [routes]
    elif isinstance(graph, TensorDictBase):
        if from_networkx_kwargs or goal is not None:
            raise TypeError("goal= and conversion keywords apply to a networkx graph; a graph batch has its goal")
        td = check_graph_batch(graph.unsqueeze(0) if graph.batch_dims == 0 else graph, "graph").clone()
        B = td.batch_size[0]
        if B == 1:
            per_graph = [_routes(paths, "paths")]
        else:
            per_graph = [_routes(p, f"paths[{b}]") for b, p in enumerate(_routes(paths, "paths"))]
            if len(per_graph) != B:
                raise ValueError(f"paths must hold one list of routes per graph ({B}), got {len(per_graph)}")

        def index(node):
            if isinstance(node, bool):
                return None
            try:
                return operator.index(node)
            except TypeError:
                return None

    else:
        raise TypeError(f"graph must be a networkx graph or a graph batch TensorDict, got {type(graph).__name__}")
    rows = [_labels(td, b, p, index, "paths" if len(per_graph) == 1 else f"paths[{b}]")
            for b, p in enumerate(per_graph)]
    nxt = torch.tensor(rows, dtype=torch.long)
    td.set(K.DEMO_NEXT, nxt)
    td.set(K.DEMO_MASK, nxt >= 0)
    return td


def demo_slots(td: TensorDictBase) -> torch.Tensor:
    """The slot ``[B, N]`` (long) leading to each node's demonstrated next node, -1 where there is none.

    The lowest such slot when a node lists the same neighbour twice.

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [0, 2], [1, 2]], cost=[1.0, 1.0, 1.0], goal=2)
        >>> g = from_paths(g, [[0, 2], [1, 2]])
        >>> demo_slots(g).tolist()
        [[1, 0, -1]]
    """
    nxt, nbr, mask = td.get(K.DEMO_NEXT), td.get(K.NBR), td.get(K.NBR_MASK)
    hit = mask & (nbr == nxt.unsqueeze(-1)) & (nxt >= 0).unsqueeze(-1)
    return torch.where(hit.any(-1), hit.to(torch.uint8).argmax(-1), torch.full_like(nxt, -1))
