"""Graph batches from networkx graphs and back: node and edge attributes as positions, costs, features.

:func:`from_networkx` reads the attributes a graph holds (a position, a given cost, the expert's hidden cost, node
and edge features) and builds the batch through :func:`~torchrl_grmpn.graphs.build.from_edge_list`, which fixes
the conventions (self-loops dropped, duplicates merged at the minimum given cost, canonical neighbour order);
:func:`to_networkx` writes the same entries back as attributes.
"""
from __future__ import annotations

from typing import Hashable, Sequence

import networkx as nx
import numpy as np
import torch
from tensordict import TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.build import from_edge_list, one_graph, to_edge_list

__all__ = ["from_networkx", "to_networkx"]


def from_networkx(
    G: nx.Graph,
    goal: Hashable,
    *,
    pos: str | dict | None = "pos",
    weight: str | None = "weight",
    max_degree: int | None = None,
    dtype: torch.dtype = torch.float32,
    expert_cost: str | None = None,
    x: str | Sequence[str] | None = None,
    edge_attr: str | Sequence[str] | None = None,
) -> TensorDictBase:
    """Build a one-graph batch from a networkx graph.

    Nodes are numbered in ``G.nodes`` order. An undirected graph gives edges in both directions.

    Args:
        G: a ``networkx`` graph (``Graph``, ``DiGraph``; multigraph edges are merged with the minimum
            cost).
        goal: the goal, a node of ``G``.
        pos: name of the node attribute holding coordinates, or a ``{node: coords}`` mapping, or
            ``None`` for a graph without positions (then every edge needs ``weight``).
        weight: name of the edge attribute holding the cost; an edge without it costs the Euclidean
            length between its endpoints. ``None`` always uses Euclidean lengths.
        expert_cost: name of the edge attribute holding the cost the expert plans with
            (``("expert","cost")``, hidden from every planner), e.g. an osmnx graph's ``"travel_time"``
            beside ``weight="length"``; every edge needs it. A merged multigraph edge keeps the expert
            cost of the copy of minimum ``weight``.
        x: node attribute(s) of the observed node features ``("graph","x")``: one name (a number or a
            sequence of numbers per node) or a sequence of names (one number each); every node needs them.
        edge_attr: edge attribute(s) of the observed edge features ``("graph","edge_attr")``, as ``x``.

    Examples:
        >>> import networkx as nx
        >>> G = nx.path_graph(3)
        >>> nx.set_node_attributes(G, {0: (0.0, 0.0), 1: (1.0, 0.0), 2: (1.0, 2.0)}, "pos")
        >>> g = from_networkx(G, goal=2)
        >>> g["graph", "edge_cost"][0].tolist()
        [[1.0, 0.0], [1.0, 2.0], [2.0, 0.0]]
        >>> nx.set_edge_attributes(G, {(0, 1): 10.0, (1, 2): 30.0}, "travel_time")
        >>> from_networkx(G, goal=2, expert_cost="travel_time")["expert", "cost"][0].tolist()
        [[10.0, 0.0], [10.0, 30.0], [30.0, 0.0]]
    """
    if not isinstance(G, nx.Graph):
        raise TypeError(f"G must be a networkx graph, got {type(G).__name__}")
    nodes = list(G.nodes)
    if not nodes:
        raise ValueError("G has no nodes")
    index = {n: i for i, n in enumerate(nodes)}
    try:
        known = goal in index
    except TypeError:
        raise TypeError(f"goal must be a node of G (hashable), got {type(goal).__name__}") from None
    if not known:
        raise ValueError(f"goal={goal!r} is not a node of G")
    if pos is not None and not isinstance(pos, (str, dict)):
        raise TypeError(f"pos must be a node attribute name, a {{node: coords}} dict or None, got {type(pos).__name__}")
    if weight is not None and not isinstance(weight, str):
        raise TypeError(f"weight must be an edge attribute name or None, got {type(weight).__name__}")
    coords = None
    if pos is not None:
        mapping = pos if isinstance(pos, dict) else nx.get_node_attributes(G, pos)
        if mapping:
            missing = [n for n in nodes if n not in mapping]
            if missing:
                raise ValueError(f"pos is missing for nodes {missing[:5]}")
            rows = []
            for n in nodes:
                try:
                    row = np.asarray(mapping[n], dtype=np.float64).reshape(-1)
                except (TypeError, ValueError) as err:
                    raise ValueError(f"pos of node {n!r} must be a sequence of numbers, got {mapping[n]!r}") from err
                if rows and row.shape != rows[0].shape:
                    raise ValueError(
                        f"pos of node {n!r} has {row.size} coordinates but pos of node {nodes[0]!r} has "
                        f"{rows[0].size}; every node needs coordinates of one length"
                    )
                if not np.isfinite(row).all():
                    raise ValueError(f"pos of node {n!r} holds NaN or inf: {mapping[n]!r}")
                rows.append(row)
            coords = np.stack(rows)
    if expert_cost is not None and not isinstance(expert_cost, str):
        raise TypeError(f"expert_cost must be an edge attribute name or None, got {type(expert_cost).__name__}")
    src, dst, cost, hidden, attrs = [], [], [], [], []
    for u, v, data in G.edges(data=True):
        if expert_cost is not None:
            hidden.append(_attribute_number(data, expert_cost, f"edge ({u!r}, {v!r})", "expert_cost"))
        if edge_attr is not None:
            attrs.append(_attribute_row(data, edge_attr, f"edge ({u!r}, {v!r})", "edge_attr"))
        w = data.get(weight) if weight is not None else None
        if w is None:
            if coords is None:
                raise ValueError(
                    f"edge ({u!r}, {v!r}) has no {weight!r} attribute and G has no positions for a Euclidean cost"
                )
            w = float(np.linalg.norm(coords[index[v]] - coords[index[u]]))
        else:
            try:
                w = float(w)
            except (TypeError, ValueError):
                raise ValueError(f"edge ({u!r}, {v!r}) has {weight}={w!r}; expected a number") from None
            if not np.isfinite(w) or w < 0:
                raise ValueError(f"edge ({u!r}, {v!r}) has {weight}={w!r}; edge costs must be finite and >= 0")
        src.append(index[u])
        dst.append(index[v])
        cost.append(float(w))
    edges = np.stack([np.asarray(src, dtype=np.int64), np.asarray(dst, dtype=np.int64)], -1)
    feats = None if x is None else [_attribute_row(G.nodes[n], x, f"node {n!r}", "x") for n in nodes]
    return from_edge_list(
        edges,
        len(nodes),
        goal=index[goal],
        cost=np.asarray(cost, dtype=np.float64),
        pos=coords,
        directed=G.is_directed(),
        max_degree=max_degree,
        dtype=dtype,
        expert_cost=None if expert_cost is None else np.asarray(hidden, dtype=np.float64).reshape(-1),
        x=None if feats is None else _stack_rows(feats, "x"),
        edge_attr=None if edge_attr is None else _stack_rows(attrs, "edge_attr", len(edges)),
    )


def _attribute_number(data: dict, name: str, where: str, arg: str) -> float:
    """The number ``data[name]``, or a ValueError naming the element, the attribute and ``arg``."""
    if name not in data:
        raise ValueError(f"{where} has no {name!r} attribute ({arg}={name!r}); every one needs it")
    try:
        return float(data[name])
    except (TypeError, ValueError):
        raise ValueError(f"{where} has {name}={data[name]!r} ({arg}); expected a number") from None


def _attribute_row(data: dict, names: str | Sequence[str], where: str, arg: str) -> np.ndarray:
    """One feature row from the attribute ``names`` (one name: a number or a sequence; several: a number each)."""
    if isinstance(names, str):
        if names not in data:
            raise ValueError(f"{where} has no {names!r} attribute ({arg}={names!r}); every one needs it")
        try:
            return np.asarray(data[names], dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"{where} has {names}={data[names]!r} ({arg}); expected numbers") from None
    if not isinstance(names, Sequence) or not names or not all(isinstance(n, str) for n in names):
        raise TypeError(f"{arg} must be an attribute name or a non-empty sequence of names, got {names!r}")
    return np.asarray([_attribute_number(data, n, where, arg) for n in names], dtype=np.float64)


def _stack_rows(rows: list[np.ndarray], arg: str, count: int | None = None) -> np.ndarray:
    """``[len(rows), F]`` from rows that must share one length (a ValueError naming ``arg`` otherwise)."""
    if not rows:
        return np.zeros((0 if count is None else count, 1))
    widths = sorted({len(r) for r in rows})
    if len(widths) != 1:
        raise ValueError(f"{arg} rows have different lengths {widths}; every element needs features of one length")
    return np.stack(rows)


def to_networkx(td: TensorDictBase) -> nx.DiGraph:
    """Return the graph of a one-graph batch as a ``networkx.DiGraph``.

    Nodes are ``0..N-1`` (real nodes only) with a ``pos`` attribute, edges carry ``weight``, and
    ``G.graph["goal"]`` is the goal. The optional entries become attributes too: ``("graph","x")``
    the node attribute ``x``, ``("graph","edge_attr")`` the edge attribute ``edge_attr`` (tuples),
    ``("expert","cost")`` the edge attribute ``expert_cost`` and ``("demo","next")`` the node
    attribute ``demo_next`` (where it is set), so that ``from_networkx(G, goal, weight="weight",
    expert_cost="expert_cost", x="x", edge_attr="edge_attr")`` rebuilds the batch.

    Examples:
        >>> g = from_edge_list([[0, 1], [1, 2]], cost=[1.0, 2.0], goal=2, directed=False)
        >>> G = to_networkx(g)
        >>> sorted(G.edges(data="weight"))
        [(0, 1, 1.0), (1, 0, 1.0), (1, 2, 2.0), (2, 1, 2.0)]
    """
    edges, cost, pos, goal = to_edge_list(td)
    G = nx.DiGraph(goal=goal)
    for i in range(pos.shape[0]):
        G.add_node(i, pos=tuple(pos[i].tolist()))
    G.add_weighted_edges_from((int(u), int(v), float(w)) for (u, v), w in zip(edges, cost))
    _write_attributes(G, one_graph(td, "td"), edges)
    return G


def _write_attributes(G: nx.DiGraph, td: TensorDictBase, edges: np.ndarray) -> None:
    """The optional node / edge entries of a one-graph batch as attributes of ``G`` (real nodes renumbered)."""
    present = td.keys(include_nested=True)
    node_mask, mask = td.get(K.NODE_MASK)[0].numpy(), td.get(K.NBR_MASK)[0].numpy()
    new = np.cumsum(node_mask) - 1
    pairs = [(int(u), int(v)) for u, v in edges]
    if K.NODE_X in present:
        feats = td.get(K.NODE_X)[0].double().numpy()[node_mask]
        nx.set_node_attributes(G, {i: tuple(r.tolist()) for i, r in enumerate(feats)}, "x")
    if K.EDGE_ATTR in present:
        rows = td.get(K.EDGE_ATTR)[0].double().numpy()[mask]
        nx.set_edge_attributes(G, {p: tuple(r.tolist()) for p, r in zip(pairs, rows)}, "edge_attr")
    if K.EXPERT_COST in present:
        hidden = td.get(K.EXPERT_COST)[0].double().numpy()[mask]
        nx.set_edge_attributes(G, {p: float(c) for p, c in zip(pairs, hidden)}, "expert_cost")
    if K.DEMO_NEXT in present:
        nxt = td.get(K.DEMO_NEXT)[0].numpy()
        on = node_mask & (nxt >= 0)
        nx.set_node_attributes(G, {int(new[i]): int(new[nxt[i]]) for i in np.flatnonzero(on)}, "demo_next")
