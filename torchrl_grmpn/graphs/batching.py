"""Padding, stacking and trimming of graph batches."""
from __future__ import annotations

from typing import Sequence

import torch
from tensordict import TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.validation import check_graph_batch

__all__ = ["pad", "stack", "trim"]


def _fill(value, like: torch.Tensor):
    return torch.full((), value, dtype=like.dtype) if value is not None else None


def pad(td: TensorDictBase, num_nodes: int, num_slots: int) -> TensorDictBase:
    """Pad a graph batch to ``num_nodes`` nodes and ``num_slots`` neighbour slots.

    Padded nodes are masked out and have only self-pointing, masked slots; padded slots point to
    their node. Expert and demonstration entries are padded with "unreachable"/"not a demo".
    Entries not listed in :mod:`~torchrl_grmpn.graphs.keys` (``NODE_KEYS_PAD``/``SLOT_KEYS_PAD``) are
    per-graph and are kept as they are.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1]], cost=[1.0], goal=1)
        >>> pad(g, 3, 2)["graph", "nbr"][0].tolist()
        [[1, 0], [1, 1], [2, 2]]
    """
    td = check_graph_batch(td, "td")
    B, N, Kk = td.get(K.NBR).shape
    if num_nodes < N or num_slots < Kk:
        raise ValueError(f"cannot pad a batch of N={N}, K={Kk} down to num_nodes={num_nodes}, num_slots={num_slots}")
    if num_nodes == N and num_slots == Kk:
        return td
    out = td.empty(recurse=True)
    for key, value in td.items(include_nested=True, leaves_only=True):
        if key in K.SLOT_KEYS_PAD:
            shape = (B, num_nodes, num_slots) + tuple(value.shape[3:])
            if key == K.NBR:
                new = torch.arange(num_nodes).view(1, -1, 1).expand(shape).clone()
            else:
                new = torch.full(shape, K.SLOT_KEYS_PAD[key], dtype=value.dtype)
            new[:, :N, :Kk] = value
        elif key in K.NODE_KEYS_PAD:
            shape = (B, num_nodes) + tuple(value.shape[2:])
            new = torch.full(shape, K.NODE_KEYS_PAD[key], dtype=value.dtype)
            new[:, :N] = value
        else:
            new = value
        out.set(key, new)
    return out


def stack(graphs: Sequence[TensorDictBase]) -> TensorDictBase:
    """Concatenate graph batches along the batch dimension, padding to a common ``N`` and ``K``.

    Each element may be a batch (``batch_size=[b]``) or a single graph (``batch_size=[]``).

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g1 = tg.graphs.from_edge_list([[0, 1]], cost=[1.0], goal=1)
        >>> g2 = tg.graphs.from_edge_list([[0, 1], [0, 2]], cost=[1.0, 1.0], goal=2)
        >>> gb = stack([g1, g2])
        >>> gb.batch_size, gb["graph", "nbr"].shape
        (torch.Size([2]), torch.Size([2, 3, 2]))
    """
    if isinstance(graphs, TensorDictBase) or not isinstance(graphs, Sequence) or not len(graphs):
        raise TypeError("graphs must be a non-empty sequence of graph batches")
    items = [g.unsqueeze(0) if isinstance(g, TensorDictBase) and g.batch_dims == 0 else g for g in graphs]
    for i, g in enumerate(items):
        check_graph_batch(g, f"graphs[{i}]")
    keysets = [set(g.keys(include_nested=True, leaves_only=True)) for g in items]
    if any(ks != keysets[0] for ks in keysets):
        raise ValueError("graphs must all hold the same keys (label all or none with the expert)")
    N = max(g.get(K.NBR).shape[1] for g in items)
    Kk = max(g.get(K.NBR).shape[2] for g in items)
    return torch.cat([pad(g, N, Kk) for g in items], 0)


def trim(td: TensorDictBase) -> TensorDictBase:
    """Drop trailing padding: the smallest ``N`` and ``K`` that still hold every real node and edge.

    Useful after slicing a large padded dataset.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = pad(tg.graphs.from_edge_list([[0, 1]], cost=[1.0], goal=1), 5, 4)
        >>> trim(g)["graph", "nbr"].shape
        torch.Size([1, 2, 1])
    """
    td = check_graph_batch(td, "td")
    node_mask, nbr_mask = td.get(K.NODE_MASK), td.get(K.NBR_MASK)
    real_nodes = node_mask.any(0).nonzero()
    n = int(real_nodes.max()) + 1 if len(real_nodes) else 1
    n = max(n, int(td.get(K.GOAL).max()) + 1)
    real_slots = nbr_mask.any(0).any(0).nonzero()
    k = int(real_slots.max()) + 1 if len(real_slots) else 1
    out = td.empty(recurse=True)
    for key, value in td.items(include_nested=True, leaves_only=True):
        if key in K.SLOT_KEYS_PAD:
            value = value[:, :n, :k]
        elif key in K.NODE_KEYS_PAD:
            value = value[:, :n]
        out.set(key, value.contiguous())
    return out
