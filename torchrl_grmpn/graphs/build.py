"""Build graph batches from edge lists and scipy sparse matrices, and back
(networkx: :mod:`~torchrl_grmpn.graphs.networkx_conversion`).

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

from typing import Sequence

import numpy as np
import scipy.sparse as sp
import torch
from tensordict import TensorDict, TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.validation import check_graph_batch

__all__ = ["from_edge_list", "from_scipy", "to_edge_list", "one_graph"]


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


def one_graph(td: TensorDictBase, name: str) -> TensorDictBase:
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
    td = one_graph(td, "td")
    node_mask = td.get(K.NODE_MASK)[0].numpy()
    nbr, mask = td.get(K.NBR)[0].numpy(), td.get(K.NBR_MASK)[0].numpy()
    cost = td.get(K.EDGE_COST)[0].double().numpy()
    src = np.nonzero(mask)[0]
    edges = np.stack([src, nbr[mask]], -1)
    # renumber if padded nodes sit between real ones
    new = np.cumsum(node_mask) - 1
    return new[edges], cost[mask], td.get(K.POS)[0].double().numpy()[node_mask], int(new[int(td.get(K.GOAL)[0])])
