r"""Turn generated samples into one labelled graph batch (design §3 keys), vectorised over the batch.

The padding conventions are those of :func:`torchrl_grmpn.graphs.from_edge_list` (self-loops dropped,
duplicate edges merged with the minimum cost, out-neighbours in increasing node order, padding slots
pointing to their own node), applied to all samples at once with numpy. A sample's optional per-edge
arrays (``expert_cost`` -> ``("expert","cost")``, ``edge_attr`` -> ``("graph","edge_attr")``) follow
their edge to its slot; a merged duplicate keeps those of the edge it keeps (the one of minimum
``cost``, the first listed among equal costs). ``x`` becomes ``("graph","x")``. The batch is then
labelled by **one** :func:`torchrl_grmpn.graphs.with_expert` call, and the demonstration mask marks every node at
which a demonstration acts: from each start :math:`s_0` the expert is followed,

.. math::
    s_{t+1} = \mathrm{nbr}\big(s_t, a^*(s_t)\big) \quad \text{until } s_t = g,

and :math:`s_0, \dots, s_{T-1}` are marked (the goal has no action and is not marked; a start that
cannot reach the goal marks nothing).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from tensordict import TensorDict

from torchrl_grmpn.domains.registry import GraphSample
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.expert import with_expert

__all__ = ["collate", "demo_mask", "sizes", "extra_key", "DEMO_START"]

#: demonstration start nodes ``[B, S]`` (long, -1 padding)
DEMO_START = ("demo", "start")


def extra_key(name: str) -> tuple[str, str]:
    """Graph-batch key of a :attr:`GraphSample.extra` entry (``lattice_free`` -> ``("lattice","free")``)."""
    return K.LATTICE_FREE if name == "lattice_free" else ("extra", name)


def sizes(sample: GraphSample) -> tuple[int, int]:
    """Node count and largest out-degree of one sample (after dropping self-loops and duplicates).

    Examples:
        >>> s = GraphSample(np.array([[0, 1], [0, 1], [1, 1]]), np.ones(3), np.zeros((2, 1)), goal=1)
        >>> sizes(s)
        (2, 1)
    """
    n = len(sample.pos)
    e = np.asarray(sample.edges, dtype=np.int64).reshape(-1, 2)
    key = e[:, 0] * n + e[:, 1]
    key = key[e[:, 0] != e[:, 1]]
    if not len(key):
        return n, 0
    if len(key) > 1 and not (key[1:] > key[:-1]).all():
        key = np.unique(key)
    return n, int(np.bincount(key // n).max())


def _flatten(samples: Sequence[GraphSample], N: int):
    """The canonical edges of all samples: global source ``b * N + i``, target, cost, and ``row``, each
    kept edge's row in the concatenation of the samples' ``edges`` (per-edge arrays follow it)."""
    counts = np.array([len(np.asarray(s.edges).reshape(-1, 2)) for s in samples], dtype=np.int64)
    e = np.concatenate([np.asarray(s.edges, dtype=np.int64).reshape(-1, 2) for s in samples], 0)
    c = np.concatenate([np.asarray(s.cost, dtype=np.float64).reshape(-1) for s in samples], 0)
    if len(c) != len(e):
        raise ValueError("every sample must give one cost per edge")
    gid = np.repeat(np.arange(len(samples), dtype=np.int64), counts)
    n = np.array([len(s.pos) for s in samples], dtype=np.int64)
    if len(e) and ((e < 0).any() or (e >= n[gid, None]).any()):
        raise ValueError("a sample holds an edge with a node index outside [0, num_nodes)")
    if not np.isfinite(c).all() or (c < 0).any():
        raise ValueError("a sample holds a NaN, infinite or negative edge cost")
    row = np.arange(len(e), dtype=np.int64)
    keep = e[:, 0] != e[:, 1]
    e, c, gid, row = e[keep], c[keep], gid[keep], row[keep]
    src = gid * N + e[:, 0]
    key = src * N + e[:, 1]
    if len(key) > 1 and not (np.diff(key) > 0).all():  # not already sorted and unique
        order = np.lexsort((c, key))
        key, src, e, c, row = key[order], src[order], e[order], c[order], row[order]
        first = np.ones(len(key), dtype=bool)
        first[1:] = key[1:] != key[:-1]
        key, src, e, c, row = key[first], src[first], e[first], c[first], row[first]
    return src, e[:, 1], c, row


def _per_edge(samples: Sequence[GraphSample], name: str, width: bool) -> np.ndarray | None:
    """The concatenated ``[E_total]`` (or ``[E_total, F]`` when ``width``) array of an optional
    per-edge field, ``None`` when no sample gives it (a ValueError when only some do)."""
    arrays = [getattr(s, name) for s in samples]
    if all(a is None for a in arrays):
        return None
    if any(a is None for a in arrays):
        raise ValueError(f"every sample must give {name} or none may")
    out = []
    for i, (s, a) in enumerate(zip(samples, arrays)):
        a = np.asarray(a, dtype=np.float64)
        E = len(np.asarray(s.edges).reshape(-1, 2))
        if a.ndim == 1 and width:
            a = a[:, None]
        if a.shape[0] != E or a.ndim != (2 if width else 1):
            want = "[E, F']" if width else "[E]"
            raise ValueError(f"sample {i}: {name} must have shape {want} with E = {E} edges, got {list(a.shape)}")
        out.append(a)
    if width and len({a.shape[1] for a in out}) != 1:
        raise ValueError(f"samples give {name} of different widths {sorted({a.shape[1] for a in out})}")
    cat = np.concatenate(out, 0)
    if not np.isfinite(cat).all():
        raise ValueError(f"a sample's {name} holds NaN or inf")
    if name == "expert_cost" and (cat < 0).any():
        raise ValueError("a sample's expert_cost holds a negative cost; the expert's costs must be >= 0")
    return cat


def _node_x(samples: Sequence[GraphSample], node_mask: np.ndarray) -> np.ndarray | None:
    """``[B, N, F]`` node features (0 on padded nodes), ``None`` when no sample gives ``x``."""
    xs = [s.x for s in samples]
    if all(a is None for a in xs):
        return None
    if any(a is None for a in xs):
        raise ValueError("every sample must give x or none may")
    xs = [np.asarray(a, dtype=np.float64) for a in xs]
    xs = [a[:, None] if a.ndim == 1 else a for a in xs]
    for i, (s, a) in enumerate(zip(samples, xs)):
        if a.ndim != 2 or a.shape[0] != len(s.pos):
            raise ValueError(f"sample {i}: x must have shape [N, F] with N = {len(s.pos)} nodes, got {list(a.shape)}")
    if len({a.shape[1] for a in xs}) != 1:
        raise ValueError(f"samples give x of different widths {sorted({a.shape[1] for a in xs})}")
    cat = np.concatenate(xs, 0)
    if not np.isfinite(cat).all():
        raise ValueError("a sample's x holds NaN or inf")
    out = np.zeros(node_mask.shape + (cat.shape[1],), dtype=np.float64)
    out[node_mask] = cat
    return out


def collate(
    samples: Sequence[GraphSample],
    num_nodes: int | None = None,
    num_slots: int | None = None,
    *,
    dtype: torch.dtype = torch.float32,
    label: bool = True,
) -> TensorDict:
    """Pad ``samples`` to ``num_nodes``/``num_slots``, label them with the expert, mark the demonstrations.

    Shapes:
        - **output**: design §3 keys, ``[B, N, ...]`` / ``[B, N, K]``; ``("demo","start")`` ``[B, S]``
          (-1 padded); every ``extra`` entry ``[B, ...]``; when the samples give them,
          ``("graph","x")`` ``[B, N, F]``, ``("graph","edge_attr")`` ``[B, N, K, F']`` and
          ``("expert","cost")`` ``[B, N, K]`` (the labels are then in that cost).

    Examples:
        >>> from torchrl_grmpn.domains.maze import grid_to_graph
        >>> free = np.array([[1, 1, 1], [0, 0, 1]], dtype=bool)
        >>> td = collate([grid_to_graph(free, goal=(1, 2), demo_starts=[0])])
        >>> td["expert", "dist"].tolist(), td["demo", "mask"].tolist()
        ([[2.0, 1.0, 1.0, 0.0]], [[True, True, False, False]])
    """
    if not len(samples) or not all(isinstance(s, GraphSample) for s in samples):
        raise TypeError("samples must be a non-empty sequence of GraphSample")
    B = len(samples)
    n = np.array([len(s.pos) for s in samples], dtype=np.int64)
    N = int(n.max()) if num_nodes is None else int(num_nodes)
    if N < n.max():
        raise ValueError(f"num_nodes={N} is smaller than the largest sample ({n.max()} nodes)")
    src, dst, c, row = _flatten(samples, N)
    deg = np.bincount(src, minlength=B * N)
    kmax = int(deg.max()) if len(deg) else 0
    Kk = max(kmax, 1) if num_slots is None else int(num_slots)
    if Kk < kmax:
        raise ValueError(f"num_slots={Kk} is smaller than the largest out-degree {kmax}")
    start = np.concatenate([[0], np.cumsum(deg)[:-1]])
    slot = np.arange(len(src)) - start[src]
    nbr = np.tile(np.arange(N, dtype=np.int64)[None, :, None], (B, 1, Kk)).reshape(B * N, Kk)
    nbr_mask = np.zeros((B * N, Kk), dtype=bool)
    cost = np.zeros((B * N, Kk), dtype=np.float64)
    nbr[src, slot], nbr_mask[src, slot], cost[src, slot] = dst, True, c
    slot_fields = {}  # the optional per-edge fields, laid out on the slots of their kept edges
    for key, name, width in ((K.EXPERT_COST, "expert_cost", False), (K.EDGE_ATTR, "edge_attr", True)):
        values = _per_edge(samples, name, width)
        if values is not None:
            table = np.zeros((B * N, Kk) + values.shape[1:], dtype=np.float64)
            table[src, slot] = values[row]
            slot_fields[key] = torch.from_numpy(table.reshape((B, N, Kk) + values.shape[1:])).to(dtype)
    D = {np.asarray(s.pos).reshape(len(s.pos), -1).shape[1] for s in samples}
    if len(D) != 1:
        raise ValueError(f"samples have positions of different dimensions {sorted(D)}")
    pos = np.zeros((B, N, D.pop()), dtype=np.float64)
    node_mask = np.arange(N)[None, :] < n[:, None]
    pos[node_mask] = np.concatenate([np.asarray(s.pos, dtype=np.float64).reshape(len(s.pos), -1) for s in samples])
    x = _node_x(samples, node_mask)
    goal = np.array([int(s.goal) for s in samples], dtype=np.int64)
    if (goal < 0).any() or (goal >= n).any():
        raise ValueError("a sample's goal is outside [0, num_nodes)")
    S = max(len(s.demo_starts) for s in samples)
    starts = np.full((B, S), -1, dtype=np.int64)
    for i, s in enumerate(samples):
        starts[i, : len(s.demo_starts)] = s.demo_starts
    if ((starts >= n[:, None]) | (starts < -1)).any():
        raise ValueError("a sample's demo_starts holds a node index outside [0, num_nodes)")
    td = TensorDict(
        {
            K.GRAPH: {
                "pos": torch.from_numpy(pos).to(dtype),
                "node_mask": torch.from_numpy(node_mask),
                "nbr": torch.from_numpy(nbr.reshape(B, N, Kk)),
                "nbr_mask": torch.from_numpy(nbr_mask.reshape(B, N, Kk)),
                "edge_cost": torch.from_numpy(cost.reshape(B, N, Kk)).to(dtype),
            },
            K.GOAL: torch.from_numpy(goal),
            DEMO_START: torch.from_numpy(starts),
        },
        batch_size=[B],
    )
    if x is not None:
        td.set(K.NODE_X, torch.from_numpy(x).to(dtype))
    for key, value in slot_fields.items():
        td.set(key, value)
    names = set(samples[0].extra)
    for name in sorted(names):
        arrays = [np.asarray(s.extra.get(name)) if name in s.extra else None for s in samples]
        if any(a is None for a in arrays) or any(set(s.extra) != names for s in samples):
            raise ValueError("every sample must give the same extra keys")
        if len({a.shape for a in arrays}) != 1:
            raise ValueError(f"extra[{name!r}] has different shapes across samples")
        td.set(extra_key(name), torch.from_numpy(np.stack(arrays)))
    if label:
        with_expert(td)
        td.set(K.DEMO_MASK, demo_mask(td, td.get(DEMO_START)))
    return td


def demo_mask(td: TensorDict, starts: torch.Tensor) -> torch.Tensor:
    """Nodes ``[B, N]`` at which the expert acts on its way from ``starts`` ``[B, S]`` (-1 = none) to the goal.

    Needs the expert labels (:func:`~torchrl_grmpn.graphs.with_expert`).
    """
    nbr, action, dist = td.get(K.NBR), td.get(K.EXPERT_ACTION), td.get(K.EXPERT_DIST)
    B, N, _ = nbr.shape
    mask = torch.zeros(B, N, dtype=torch.bool)
    if starts.numel() == 0:
        return mask
    b = torch.arange(B).unsqueeze(1).expand_as(starts).reshape(-1)
    node = starts.reshape(-1).clamp(min=0)
    live = (starts.reshape(-1) >= 0) & torch.isfinite(dist[b, node])
    b, node = b[live], node[live]
    for _ in range(N):
        a = action[b, node]
        act = a >= 0
        if not act.any():
            break
        b, node, a = b[act], node[act], a[act]
        mask[b, node] = True
        node = nbr[b, node, a]
    return mask
