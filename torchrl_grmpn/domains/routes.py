r"""Routes on a hidden-cost problem: planned on the given cost (naive) and on the expert's cost (optimal).

A :class:`~torchrl_grmpn.domains.GraphSample` with an ``expert_cost`` holds two costs per edge: the one a
planner is given (``cost``, e.g. horizontal length) and the one the expert plans with (``expert_cost``,
e.g. hiking time). For a start :math:`s` and the sample's goal :math:`g`, the *naive* route is the
shortest path for ``cost`` and the *optimal* route the shortest path for ``expert_cost``; both are
scored in the expert's cost,

.. math::
    T(\pi) = \sum_{(u, v) \in \pi} c^{\mathrm{expert}}_{uv}, \qquad
    T(\pi_{\mathrm{naive}}) \ge T(\pi_{\mathrm{optimal}}) .

Shortest paths come from :func:`scipy.sparse.csgraph.dijkstra` (numpy only, no torch).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from torchrl_grmpn.domains.registry import GraphSample

__all__ = ["shortest_route", "route_cost", "naive_and_optimal_routes"]


def _matrix(edges: np.ndarray, weight: np.ndarray, n: int) -> sp.csr_matrix:
    # duplicate edges keep their smallest weight; a zero weight is stored as a tiny one (csgraph drops zeros)
    w = np.where(weight > 0, weight, np.finfo(np.float64).tiny)
    order = np.lexsort((w, edges[:, 1], edges[:, 0]))
    e, w = edges[order], w[order]
    first = np.ones(len(e), dtype=bool)
    first[1:] = (e[1:, 0] != e[:-1, 0]) | (e[1:, 1] != e[:-1, 1])
    return sp.csr_matrix((w[first], (e[first, 0], e[first, 1])), shape=(n, n))


def shortest_route(edges: np.ndarray, weight: np.ndarray, num_nodes: int, start: int, goal: int) -> list[int] | None:
    """The node sequence of a shortest ``start -> goal`` path for ``weight`` (``None`` if unreachable).

    Shapes:
        - **edges**: ``[E, 2]`` directed ``(source, target)``; **weight**: ``[E]`` (>= 0)

    Examples:
        >>> e = np.array([[0, 1], [1, 2], [0, 2]])
        >>> shortest_route(e, np.array([1.0, 1.0, 3.0]), 3, 0, 2), shortest_route(e, np.ones(3), 3, 0, 2)
        ([0, 1, 2], [0, 2])
    """
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    weight = np.asarray(weight, dtype=np.float64).reshape(-1)
    if len(weight) != len(edges):
        raise ValueError(f"weight must have one entry per edge ({len(edges)}), got {len(weight)}")
    for name, v in (("start", start), ("goal", goal)):
        if not 0 <= int(v) < num_nodes:
            raise ValueError(f"{name}={v} is outside [0, {num_nodes})")
    _, pred = dijkstra(_matrix(edges, weight, num_nodes), indices=int(start), return_predecessors=True)
    if start != goal and pred[goal] < 0:
        return None
    path = [int(goal)]
    while path[-1] != start:
        path.append(int(pred[path[-1]]))
    return path[::-1]


def route_cost(edges: np.ndarray, weight: np.ndarray, path: Sequence[int]) -> float:
    """Sum of ``weight`` along ``path`` (the cheapest edge where ``edges`` repeats a pair).

    Examples:
        >>> route_cost(np.array([[0, 1], [1, 2]]), np.array([2.0, 5.0]), [0, 1, 2])
        7.0
    """
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    weight = np.asarray(weight, dtype=np.float64).reshape(-1)
    lookup: dict[tuple[int, int], float] = {}
    for (u, v), w in zip(edges.tolist(), weight.tolist()):
        lookup[(u, v)] = min(w, lookup.get((u, v), np.inf))
    total = 0.0
    for u, v in zip(path[:-1], path[1:]):
        if (int(u), int(v)) not in lookup:
            raise ValueError(f"path uses ({u}, {v}), which is not an edge of the graph")
        total += lookup[(int(u), int(v))]
    return float(total)


#: the share of the expert's cost (in given-cost units) that breaks ties between naive routes
_NAIVE_TIE_SHARE = 1e-7


def naive_and_optimal_routes(sample: GraphSample, start: int) -> dict:
    """The naive (given-cost) and optimal (expert-cost) routes from ``start`` to ``sample.goal``.

    The naive route is a shortest route in the given cost, and among those the fastest in the expert's cost
    (ties of the given cost are broken by :math:`10^{-7}` of the expert's cost), so it does not depend on
    the order of the edges.

    Returns a dict with ``"naive"`` and ``"optimal"`` (node lists, ``None`` if unreachable) and
    ``"naive_cost"``, ``"optimal_cost"`` (both in the expert's cost; ``inf`` if unreachable).

    Examples:
        >>> s = GraphSample(np.array([[0, 1], [1, 2], [0, 2]]), np.array([1.0, 1.0, 1.5]), np.zeros((3, 1)),
        ...                 goal=2, expert_cost=np.array([1.0, 1.0, 5.0]))
        >>> r = naive_and_optimal_routes(s, 0)
        >>> r["naive"], r["optimal"], r["naive_cost"], r["optimal_cost"]
        ([0, 2], [0, 1, 2], 5.0, 2.0)
    """
    if sample.expert_cost is None:
        raise ValueError("sample has no expert_cost: its naive and optimal routes are the same")
    n = len(sample.pos)
    out: dict = {}
    cost, expert = np.asarray(sample.cost, dtype=np.float64), np.asarray(sample.expert_cost, dtype=np.float64)
    # among the many routes of equal given cost (a grid has plenty), the naive route is the one the expert
    # likes best: a tiny share of the expert's cost breaks the ties, so the route is unique and the naive
    # baseline is as good as a planner on the given cost can be
    scale = cost.mean() / max(expert.mean(), np.finfo(np.float64).tiny) if len(cost) else 1.0
    naive = cost + _NAIVE_TIE_SHARE * scale * expert
    for name, w in (("naive", naive), ("optimal", expert)):
        path = shortest_route(sample.edges, w, n, start, sample.goal)
        out[name] = path
        out[f"{name}_cost"] = np.inf if path is None else route_cost(sample.edges, sample.expert_cost, path)
    return out
