"""Build graph batches from edge lists, networkx graphs and scipy sparse matrices, and back.

Every builder funnels into :func:`from_edge_list`, which fixes the conventions once:

* self-loops are dropped (a planner never needs to stay put: the goal is terminal);
* duplicate edges ``(i, j)`` are merged into one edge with the **minimum** cost;
* out-neighbours of a node are stored in increasing node order, so the same graph always gives
  the same bytes;
* padding slots point to the node itself with ``nbr_mask=False`` and cost 0;
* duplicate points (two nodes at one position) and zero-cost edges are **accepted** and kept as they
  are: an edge between duplicate points has Euclidean length 0, and a given cost of 0 stays 0. Every
  planner and walk plans through them (the Dijkstra expert's ``action`` never circles,
  :func:`~torchrl_grmpn.graphs.with_expert`; GrMPN-BF keeps Bellman-Ford's predecessor,
  :mod:`~torchrl_grmpn.modules.bellman`; a greedy walk that circles says so,
  :func:`~torchrl_grmpn.graphs.greedy_walk`). Only self-loops are dropped, as above.
"""
from __future__ import annotations

from typing import Hashable, Sequence

import networkx as nx
import numpy as np
import scipy.sparse as sp
import torch
from tensordict import TensorDict, TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.validation import check_graph_batch

__all__ = ["from_edge_list", "from_networkx", "from_scipy", "to_networkx", "to_edge_list"]


def _as_int(value, name: str, *, low: int) -> int:
    """``value`` as a Python int ``>= low`` (ints, numpy ints, 0-d integer tensors), else a clear error."""
    if torch.is_tensor(value) and value.dim() == 0 and not value.is_floating_point() and value.dtype != torch.bool:
        value = int(value)
    if isinstance(value, np.ndarray) and value.ndim == 0 and np.issubdtype(value.dtype, np.integer):
        value = int(value)
    if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be an int, got {type(value).__name__} {value!r}")
    if value < low:
        raise ValueError(f"{name} must be >= {low}, got {int(value)}")
    return int(value)


def _as_float_array(value, name: str) -> np.ndarray:
    """``np.asarray(value, float64)`` with an error that names ``name`` (ragged rows, non-numbers)."""
    if isinstance(value, torch.Tensor):
        if value.is_complex():
            raise TypeError(f"{name} must hold real numbers, got dtype {value.dtype}")
        value = value.detach().cpu().numpy()
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (ValueError, TypeError) as err:
        raise ValueError(f"{name} must be a numeric array with rows of one length: {err}") from err
    return arr


def _as_rows(value, name: str, rows: int, what: str) -> np.ndarray | None:
    """An optional ``[rows, F]`` float array (``[rows]`` becomes ``[rows, 1]``), finite, or a clear error."""
    if value is None:
        return None
    arr = _as_float_array(value, name)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] != rows:
        raise ValueError(f"{name} must have shape [{what}, F] with {what} = {rows}, got {list(arr.shape)}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} holds NaN or inf; observed features must be finite")
    return arr


def _as_pos(pos, num_nodes: int | None) -> np.ndarray | None:
    if pos is None:
        return None
    arr = _as_float_array(pos, "pos")
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(f"pos must have shape [N, D], got {list(arr.shape)}")
    if num_nodes is not None and arr.shape[0] != num_nodes:
        raise ValueError(f"pos has {arr.shape[0]} rows but num_nodes is {num_nodes}")
    if not np.isfinite(arr).all():
        raise ValueError("pos holds NaN or inf")
    return arr


def from_edge_list(
    edges: Sequence[Sequence[int]] | np.ndarray | torch.Tensor,
    num_nodes: int | None = None,
    *,
    goal: int = 0,
    cost: Sequence[float] | np.ndarray | torch.Tensor | None = None,
    pos: np.ndarray | torch.Tensor | None = None,
    directed: bool = True,
    max_degree: int | None = None,
    dtype: torch.dtype = torch.float32,
    expert_cost: Sequence[float] | np.ndarray | torch.Tensor | None = None,
    x: np.ndarray | torch.Tensor | None = None,
    edge_attr: np.ndarray | torch.Tensor | None = None,
) -> TensorDictBase:
    """Build a one-graph batch (``batch_size=[1]``) from an edge list.

    Args:
        edges: ``[E, 2]`` integer pairs ``(source, target)``.
        num_nodes: number of nodes; default ``max(edges) + 1`` or ``len(pos)``.
        goal: goal node index.
        cost: ``[E]`` non-negative edge costs; default the Euclidean length ``||pos_j - pos_i||``.
        pos: ``[N, D]`` node coordinates; required when ``cost`` is not given.
        directed: when ``False`` every edge is also added in the reverse direction.
        max_degree: number of neighbour slots ``K``; a node with more out-neighbours is an error.
            Default: the largest out-degree (at least 1).
        dtype: float dtype of positions and costs.
        expert_cost: ``[E]`` non-negative costs the expert plans with (``("expert","cost")``, hidden
            from every planner); default none: the expert plans on ``cost``.
        x: ``[N, F]`` observed node features (``("graph","x")``).
        edge_attr: ``[E, F']`` observed edge features (``("graph","edge_attr")``).

    A duplicate edge keeps the ``expert_cost`` and ``edge_attr`` of the copy it keeps: the one of
    minimum ``cost`` (the first listed among equal costs), so that the given and the expert's cost
    always describe one and the same edge.

    Shapes:
        - **output**: ``("graph","pos")`` [1, N, D], ``("graph","nbr")`` [1, N, K], ...; ``("graph","x")``
          [1, N, F], ``("graph","edge_attr")`` [1, N, K, F'], ``("expert","cost")`` [1, N, K] when given.

    Examples:
        >>> g = from_edge_list([[0, 1], [1, 2], [1, 2]], cost=[1.0, 3.0, 2.0], goal=2)
        >>> g["graph", "nbr"][0].tolist()
        [[1], [2], [2]]
        >>> g["graph", "edge_cost"][0, 1].tolist()   # duplicate merged with the minimum cost
        [2.0]
        >>> twins = from_edge_list([[0, 1], [1, 2]], pos=[[0, 0], [1, 0], [1, 0]], goal=2)  # 1 and 2 at one point
        >>> twins["graph", "edge_cost"][0, :, 0].tolist()   # a zero-length edge, kept
        [1.0, 0.0, 0.0]
        >>> g["graph", "nbr_mask"][0, 2].tolist()    # node 2 has no out-edge: a padded slot
        [False]
        >>> h = from_edge_list([[0, 1], [0, 1]], cost=[2.0, 1.0], expert_cost=[5.0, 7.0], goal=1)
        >>> h["expert", "cost"][0, 0].tolist()       # the kept copy (cost 1.0) brings its expert cost
        [7.0]
    """
    if not isinstance(dtype, torch.dtype) or not dtype.is_floating_point:
        raise TypeError(f"dtype must be a torch float dtype (torch.float32, torch.float64, ...), got {dtype!r}")
    if num_nodes is not None:
        num_nodes = _as_int(num_nodes, "num_nodes", low=0)
    if max_degree is not None:
        max_degree = _as_int(max_degree, "max_degree", low=1)
    if isinstance(edges, torch.Tensor):
        e = edges.detach().cpu().numpy()
    else:
        try:
            e = np.asarray(edges)
        except ValueError as err:
            raise ValueError(f"edges must be [E, 2] pairs of node indices: {err}") from err
    if e.dtype == object:
        raise ValueError("edges must be [E, 2] pairs of node indices; got ragged or non-numeric entries")
    if e.size == 0:
        e = e.reshape(0, 2)
    if e.ndim != 2 or e.shape[1] != 2:
        raise ValueError(f"edges must have shape [E, 2], got {list(e.shape)}")
    if not np.issubdtype(e.dtype, np.integer):
        if np.issubdtype(e.dtype, np.floating) and np.isfinite(e).all() and np.all(np.mod(e, 1) == 0):
            e = e.astype(np.int64)
        else:
            raise TypeError(f"edges must hold integer node indices, got dtype {e.dtype}")
    e = e.astype(np.int64)
    p = _as_pos(pos, num_nodes)
    if num_nodes is None:
        num_nodes = p.shape[0] if p is not None else (int(e.max()) + 1 if len(e) else 0)
    if num_nodes <= 0:
        raise ValueError("the graph has no nodes: give num_nodes > 0, pos, or a non-empty edge list")
    if len(e) and (e.min() < 0 or e.max() >= num_nodes):
        bad = e[(e < 0) | (e >= num_nodes)][0]
        raise ValueError(f"edges hold a node index outside [0, {num_nodes}): {int(bad)} (num_nodes={num_nodes})")
    try:
        goal = _as_int(goal, "goal", low=0)
    except ValueError:
        raise ValueError(f"goal={goal} is outside [0, {num_nodes})") from None
    if not goal < num_nodes:
        raise ValueError(f"goal={goal} is outside [0, {num_nodes})")
    if not isinstance(directed, (bool, np.bool_)):
        raise TypeError(f"directed must be a bool, got {type(directed).__name__}")
    if cost is None:
        if p is None:
            raise ValueError("cost is required when pos is None (costs default to Euclidean edge lengths)")
        c = np.linalg.norm(p[e[:, 1]] - p[e[:, 0]], axis=-1)
    else:
        c = _as_edge_costs(cost, "cost", e)
    ec = None if expert_cost is None else _as_edge_costs(expert_cost, "expert_cost", e)
    feats = _as_rows(x, "x", num_nodes, "N")
    attr = _as_rows(edge_attr, "edge_attr", len(e), "E")
    row = np.arange(len(e))  # the input row of every edge, for the per-edge arrays
    if not directed:
        e = np.concatenate([e, e[:, ::-1]], 0)
        c = np.concatenate([c, c], 0)
        row = np.concatenate([row, row], 0)
    keep = e[:, 0] != e[:, 1]
    e, c, row = e[keep], c[keep], row[keep]
    # merge duplicates with the minimum cost; sort by (source, target, cost)
    order = np.lexsort((c, e[:, 1], e[:, 0]))
    e, c, row = e[order], c[order], row[order]
    first = np.ones(len(e), dtype=bool)
    first[1:] = (e[1:, 0] != e[:-1, 0]) | (e[1:, 1] != e[:-1, 1])
    e, c, row = e[first], c[first], row[first]
    deg = np.bincount(e[:, 0], minlength=num_nodes)
    kmax = max(int(deg.max()) if len(e) else 0, 1)
    if max_degree is not None:
        if max_degree < kmax:
            raise ValueError(
                f"max_degree={max_degree} but node {int(deg.argmax())} has {int(deg.max())} out-neighbours"
            )
        kmax = int(max_degree)
    start = np.concatenate([[0], np.cumsum(deg)[:-1]])
    slot = np.arange(len(e)) - start[e[:, 0]]
    nbr = np.tile(np.arange(num_nodes)[:, None], (1, kmax))
    nbr_mask = np.zeros((num_nodes, kmax), dtype=bool)
    edge_cost = np.zeros((num_nodes, kmax), dtype=np.float64)
    nbr[e[:, 0], slot] = e[:, 1]
    nbr_mask[e[:, 0], slot] = True
    edge_cost[e[:, 0], slot] = c
    if p is None:
        p = np.zeros((num_nodes, 0))
    td = TensorDict(
        {
            K.GRAPH: {
                "pos": torch.as_tensor(p, dtype=dtype)[None],
                "node_mask": torch.ones(1, num_nodes, dtype=torch.bool),
                "nbr": torch.as_tensor(nbr, dtype=torch.long)[None],
                "nbr_mask": torch.as_tensor(nbr_mask)[None],
                "edge_cost": torch.as_tensor(edge_cost, dtype=dtype)[None],
            },
            K.GOAL: torch.tensor([int(goal)], dtype=torch.long),
        },
        batch_size=[1],
    )
    slots = (e[:, 0], slot)
    if ec is not None:
        table = np.zeros((num_nodes, kmax))
        table[slots] = ec[row]
        td.set(K.EXPERT_COST, torch.as_tensor(table, dtype=dtype)[None])
    if attr is not None:
        table = np.zeros((num_nodes, kmax, attr.shape[1]))
        table[slots] = attr[row]
        td.set(K.EDGE_ATTR, torch.as_tensor(table, dtype=dtype)[None])
    if feats is not None:
        td.set(K.NODE_X, torch.as_tensor(feats, dtype=dtype)[None])
    return td


def _as_edge_costs(value, name: str, e: np.ndarray) -> np.ndarray:
    """``value`` as ``[E]`` float64 costs: one finite, non-negative cost per edge, or an error naming ``name``."""
    c = _as_float_array(value, name)
    if c.ndim > 1 and not (c.ndim == 2 and c.shape[1] == 1):
        raise ValueError(f"{name} must have shape [E] (one cost per edge), got {list(c.shape)}")
    c = c.reshape(-1)
    if c.shape[0] != e.shape[0]:
        raise ValueError(f"{name} must have one entry per edge ({e.shape[0]}), got {c.shape[0]}")
    if not np.isfinite(c).all():
        i = int(np.flatnonzero(~np.isfinite(c))[0])
        raise ValueError(f"{name} holds NaN or inf ({c[i]} at edge {i} {e[i].tolist()}); edge costs must be finite")
    if (c < 0).any():
        i = int(np.flatnonzero(c < 0)[0])
        raise ValueError(f"{name} holds a negative value {c[i]} at edge {i} {e[i].tolist()}; edge costs must be >= 0")
    return c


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


def from_scipy(
    adjacency: sp.spmatrix | sp.sparray,
    *,
    goal: int = 0,
    pos: np.ndarray | torch.Tensor | None = None,
    use_weights: bool = True,
    max_degree: int | None = None,
    dtype: torch.dtype = torch.float32,
) -> TensorDictBase:
    """Build a one-graph batch from a sparse adjacency matrix ``A[i, j] = cost(i -> j)``.

    Every stored entry is an edge, explicit zeros included (a zero-cost edge).
    With ``use_weights=False`` the costs are the Euclidean lengths of ``pos``.

    Examples:
        >>> import scipy.sparse as sp
        >>> A = sp.csr_matrix(([1.0, 2.0], ([0, 1], [1, 2])), shape=(3, 3))
        >>> from_scipy(A, goal=2)["graph", "nbr"][0].tolist()
        [[1], [2], [2]]
    """
    if not sp.issparse(adjacency):
        raise TypeError(f"adjacency must be a scipy sparse matrix, got {type(adjacency).__name__}")
    if adjacency.shape[0] != adjacency.shape[1]:
        raise ValueError(f"adjacency must be square, got shape {adjacency.shape}")
    if adjacency.shape[0] == 0:
        raise ValueError("adjacency has no nodes (shape (0, 0))")
    coo = sp.coo_matrix(adjacency)
    edges = np.stack([coo.row, coo.col], -1).astype(np.int64)
    if use_weights:
        if not np.issubdtype(coo.data.dtype, np.number) or np.issubdtype(coo.data.dtype, np.complexfloating):
            raise TypeError(f"adjacency must hold real edge costs, got dtype {coo.data.dtype}")
        bad = ~np.isfinite(coo.data.astype(np.float64)) | (coo.data < 0)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"adjacency[{int(coo.row[i])}, {int(coo.col[i])}] = {coo.data[i]}; edge costs must be finite and >= 0"
            )
    elif pos is None:
        raise ValueError("use_weights=False takes the costs from pos (Euclidean lengths): pass pos")
    return from_edge_list(
        edges,
        adjacency.shape[0],
        goal=goal,
        cost=coo.data.astype(np.float64) if use_weights else None,
        pos=pos,
        directed=True,
        max_degree=max_degree,
        dtype=dtype,
    )


def _single(td: TensorDictBase, name: str) -> TensorDictBase:
    if not isinstance(td, TensorDictBase):
        raise TypeError(f"{name} must be a TensorDict graph batch, got {type(td).__name__}")
    if td.batch_dims == 0:
        td = td.unsqueeze(0)
    if td.batch_size[0] != 1:
        raise ValueError(f"{name} must hold one graph (batch_size [] or [1]), got batch_size {list(td.batch_size)}")
    return check_graph_batch(td, name)


def to_edge_list(td: TensorDictBase) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Return ``(edges [E, 2], cost [E], pos [N, D], goal)`` of a one-graph batch, padding removed.

    Examples:
        >>> g = from_edge_list([[0, 1], [1, 2]], cost=[1.0, 2.0], goal=2)
        >>> to_edge_list(g)[0].tolist()
        [[0, 1], [1, 2]]
    """
    td = _single(td, "td")
    node_mask = td.get(K.NODE_MASK)[0].numpy()
    nbr, mask = td.get(K.NBR)[0].numpy(), td.get(K.NBR_MASK)[0].numpy()
    cost = td.get(K.EDGE_COST)[0].double().numpy()
    src = np.nonzero(mask)[0]
    edges = np.stack([src, nbr[mask]], -1)
    # renumber if padded nodes sit between real ones
    new = np.cumsum(node_mask) - 1
    return new[edges], cost[mask], td.get(K.POS)[0].double().numpy()[node_mask], int(new[int(td.get(K.GOAL)[0])])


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
    _write_attributes(G, _single(td, "td"), edges)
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
