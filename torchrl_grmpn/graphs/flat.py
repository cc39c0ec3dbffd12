r"""A flat (PyG-style) view of a graph batch and back.

The padded layout stores node :math:`i` of graph :math:`b` at ``[b, i]`` and its ``k``-th out-edge at
``[b, i, k]``. The flat view drops the padding and numbers the real nodes of all graphs
consecutively: node ``(b, i)`` gets the global index

.. math::
    g(b, i) = \mathrm{ptr}_b + \#\{ i' < i : \text{node } (b, i') \text{ is real} \},

and every real slot ``(b, i, k)`` becomes one edge ``g(b, i) \to g(b, \mathrm{nbr}_{b,i,k})``.
Edges are listed in ``(b, i, k)`` order, so the flat view of a batch is deterministic.

Layout of the returned TensorDict (``batch_size=[]``):

============================  ===========  ===================================================
key                           shape        meaning
============================  ===========  ===================================================
``"edge_index"``              [2, E]       global ``(source, target)`` of every edge
``"ptr"``                     [B + 1]      first global node of each graph
``("nodes", "pos")``          [V, D]       positions (``V`` real nodes in all)
``("nodes", "batch")``        [V]          graph of each node
``("nodes", "index")``        [V]          the node's index ``i`` in the padded layout
``("nodes", ...)``            [V, ...]     every other per-node entry (expert labels, demo mask)
``("edges", "cost")``         [E]          edge cost
``("edges", "slot")``         [E]          the edge's slot ``k`` in the padded layout
``("edges", "batch")``        [E]          graph of each edge
``("edges", ...)``            [E, ...]     every other per-slot entry (``("expert","optimal")``)
``("graphs", "goal")``        [B]          goal (local index, padded layout)
``("graphs", "num_nodes")``   [B]          real nodes per graph
``("graphs", "num_edges")``   [B]          real edges per graph
``("graphs", ...)``           [B, ...]     every per-graph entry (e.g. ``("lattice","free")``)
============================  ===========  ===================================================

Per-node and per-slot entries are those of :data:`~torchrl_grmpn.graphs.keys.NODE_KEYS_PAD` and
:data:`~torchrl_grmpn.graphs.keys.SLOT_KEYS_PAD` plus the ``node_keys``/``slot_keys`` given;
everything else is per-graph.
"""
from __future__ import annotations

from typing import Sequence

import torch
from tensordict import NestedKey, TensorDict, TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.validation import check_graph_batch

__all__ = ["to_flat", "from_flat"]

_STRUCT_NODE = {K.NODE_MASK}
_STRUCT_SLOT = {K.NBR, K.NBR_MASK, K.EDGE_COST}


def _as_key(key: NestedKey) -> NestedKey:
    return key if isinstance(key, str) or len(key) > 1 else key[0]


def _kinds(td: TensorDictBase, node_keys: Sequence[NestedKey], slot_keys: Sequence[NestedKey]):
    node_set = set(K.NODE_KEYS_PAD) | {_as_key(k) for k in node_keys}
    slot_set = set(K.SLOT_KEYS_PAD) | {_as_key(k) for k in slot_keys}
    nodes, slots, graphs = [], [], []
    for key in td.keys(include_nested=True, leaves_only=True):
        if key in slot_set:
            slots.append(key)
        elif key in node_set:
            nodes.append(key)
        elif key != K.GOAL:
            graphs.append(key)
    return nodes, slots, graphs


def to_flat(
    td: TensorDictBase,
    *,
    node_keys: Sequence[NestedKey] = (),
    slot_keys: Sequence[NestedKey] = (),
) -> TensorDictBase:
    """Return the flat (nodes / edges / graphs) view of a padded graph batch.

    Args:
        td: a graph batch (design §3 keys), ``batch_size=[B]``.
        node_keys: extra ``[B, N, ...]`` entries to treat as per-node (e.g. ``("graph", "x")``).
        slot_keys: extra ``[B, N, K, ...]`` entries to treat as per-edge.

    Shapes:
        - **td**: ``("graph","nbr")`` [B, N, K], ...
        - **output**: ``"edge_index"`` [2, E], ``"ptr"`` [B + 1], ``"nodes"`` [V], ``"edges"`` [E],
          ``"graphs"`` [B] (see the module docstring).

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g1 = tg.graphs.from_edge_list([[0, 1]], cost=[1.0], goal=1)
        >>> g2 = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[2.0, 3.0], goal=2)
        >>> flat = to_flat(tg.graphs.stack([g1, g2]))
        >>> flat["edge_index"].tolist()
        [[0, 2, 3], [1, 3, 4]]
        >>> flat["ptr"].tolist(), flat["nodes", "batch"].tolist()
        ([0, 2, 5], [0, 0, 1, 1, 1])
    """
    td = check_graph_batch(td, "td")
    node_mask, nbr, nbr_mask = td.get(K.NODE_MASK), td.get(K.NBR), td.get(K.NBR_MASK)
    B, N, _ = nbr.shape
    counts = node_mask.sum(1)
    ptr = torch.zeros(B + 1, dtype=torch.long)
    ptr[1:] = torch.cumsum(counts, 0)
    # global index of every padded position (meaningless at padded nodes)
    glob = ptr[:-1, None] + torch.cumsum(node_mask.long(), 1) - 1
    b, i = node_mask.nonzero(as_tuple=True)
    eb, ei, ek = nbr_mask.nonzero(as_tuple=True)
    src = glob[eb, ei]
    dst = glob[eb, nbr[eb, ei, ek]]
    node_entries, slot_entries, graph_entries = _kinds(td, node_keys, slot_keys)
    V, E = int(b.numel()), int(eb.numel())
    nodes = TensorDict({"batch": b, "index": i}, batch_size=[V])
    for key in node_entries:
        if key not in _STRUCT_NODE:
            nodes.set(key[-1] if key == K.POS else key, td.get(key)[b, i])
    edges = TensorDict({"cost": td.get(K.EDGE_COST)[eb, ei, ek], "slot": ek, "batch": eb}, batch_size=[E])
    for key in slot_entries:
        if key not in _STRUCT_SLOT:
            edges.set(key, td.get(key)[eb, ei, ek])
    graphs = TensorDict(
        {"goal": td.get(K.GOAL), "num_nodes": counts, "num_edges": nbr_mask.flatten(1).sum(1)}, batch_size=[B]
    )
    for key in graph_entries:
        graphs.set(key, td.get(key))
    return TensorDict(
        {"edge_index": torch.stack([src, dst]), "ptr": ptr, "nodes": nodes, "edges": edges, "graphs": graphs},
        batch_size=[],
    )


def from_flat(
    flat: TensorDictBase,
    *,
    num_nodes: int | None = None,
    num_slots: int | None = None,
) -> TensorDictBase:
    """Rebuild the padded graph batch from its flat view (the inverse of :func:`to_flat`).

    Nodes go back to ``("nodes","index")`` and edges to ``("edges","slot")`` when present (so
    ``from_flat(to_flat(gb))`` equals ``gb``); otherwise nodes are numbered in order and each node's
    edges fill its slots in the order they are listed. Padded slots point to their node.

    Args:
        flat: a TensorDict laid out as :func:`to_flat` returns.
        num_nodes: padded ``N`` (default: the smallest that holds every node).
        num_slots: padded ``K`` (default: the smallest that holds every edge, at least 1).

    Shapes:
        - **output**: ``("graph","nbr")`` [B, N, K], ``("graph","pos")`` [B, N, D], ...

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.with_expert(tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[2.0, 3.0], goal=2))
        >>> back = from_flat(to_flat(g))
        >>> bool((back == g).all())
        True
    """
    if not isinstance(flat, TensorDictBase):
        raise TypeError(f"flat must be a TensorDict (see to_flat), got {type(flat).__name__}")
    for key in ("edge_index", "ptr", ("nodes", "pos"), ("edges", "cost"), ("graphs", "goal")):
        if key not in flat.keys(include_nested=True):
            raise ValueError(f"flat is missing the key {key!r}; expected the layout of to_flat")
    edge_index, ptr = flat.get("edge_index"), flat.get("ptr")
    nodes, edges, graphs = flat.get("nodes"), flat.get("edges"), flat.get("graphs")
    for name, sub in (("nodes", nodes), ("edges", edges), ("graphs", graphs)):
        if not isinstance(sub, TensorDictBase) or sub.batch_dims != 1:
            raise ValueError(f"flat[{name!r}] must be a TensorDict with one batch dimension (see to_flat)")
    if ptr.dtype != torch.long or edge_index.dtype != torch.long:
        raise TypeError(f"flat['ptr'] and flat['edge_index'] must be long tensors, got {ptr.dtype}, {edge_index.dtype}")
    for key, sub, name in (("index", nodes, "nodes"), ("slot", edges, "edges"), ("goal", graphs, "graphs")):
        if key in sub.keys():
            v = sub.get(key)
            if v.dtype != torch.long or v.dim() != 1:
                raise TypeError(f"flat[({name!r}, {key!r})] must be a long tensor [{name[0].upper()}], "
                                f"got {v.dtype} {list(v.shape)}")
            if v.numel() and int(v.min()) < 0:
                raise ValueError(f"flat[({name!r}, {key!r})] holds a negative index {int(v.min())}")
    pos = nodes.get("pos")
    if not pos.is_floating_point() or pos.dim() != 2:
        raise ValueError(f"flat[('nodes','pos')] must be a float tensor [V, D], got {pos.dtype} {list(pos.shape)}")
    if not edges.get("cost").is_floating_point():
        raise TypeError(f"flat[('edges','cost')] must be a float tensor, got {edges.get('cost').dtype}")
    if edge_index.dim() != 2 or edge_index.shape[0] != 2 or edge_index.dtype != torch.long:
        raise ValueError("flat['edge_index'] must be a long tensor [2, E], "
                         f"got {edge_index.dtype} {list(edge_index.shape)}")
    B = graphs.batch_size[0]
    V, E = nodes.batch_size[0], edges.batch_size[0]
    if ptr.shape != (B + 1,) or int(ptr[0]) != 0 or int(ptr[-1]) != V or (ptr[1:] < ptr[:-1]).any():
        raise ValueError(f"flat['ptr'] must be non-decreasing [B + 1] from 0 to the node count {V}")
    if edge_index.shape[1] != E:
        raise ValueError(f"flat['edge_index'] has {edge_index.shape[1]} edges but flat['edges'] has {E}")
    if E and (edge_index.min() < 0 or edge_index.max() >= V):
        raise ValueError(f"flat['edge_index'] holds a node index outside [0, {V})")
    counts = ptr[1:] - ptr[:-1]
    nb = torch.repeat_interleave(torch.arange(B), counts)
    local = torch.arange(V) - ptr[nb]
    ni = nodes.get("index") if "index" in nodes.keys() else local
    src, dst = edge_index
    eb = nb[src]
    if (nb[dst] != eb).any():
        raise ValueError("flat['edge_index'] holds an edge between two different graphs")
    if V and ni.shape != (V,):
        raise ValueError(f"flat[('nodes','index')] must have shape [{V}], got {list(ni.shape)}")
    if V:
        # two nodes of one graph must not share a padded position
        key = nb * (int(ni.max()) + 1) + ni
        if torch.unique(key).numel() != V:
            raise ValueError("flat[('nodes','index')] gives two nodes of one graph the same index")
    N = int(ni.max()) + 1 if V else 1
    goal = graphs.get("goal")
    N = max(N, int(goal.max()) + 1) if B else N
    if num_nodes is not None:
        if num_nodes < N:
            raise ValueError(f"num_nodes={num_nodes} is smaller than the {N} nodes the graphs need")
        N = int(num_nodes)
    if "slot" in edges.keys():
        ek = edges.get("slot")
    else:
        # rank of each edge among the edges of its source node, in listed order
        order = torch.sort(src, stable=True).indices
        srt = src[order]
        first = torch.ones_like(srt, dtype=torch.bool)
        first[1:] = srt[1:] != srt[:-1]
        start = torch.cummax(torch.where(first, torch.arange(E), torch.zeros_like(srt)), 0).values
        ek = torch.empty_like(src)
        ek[order] = torch.arange(E) - start
    if E:
        pair = (src * (int(ek.max()) + 1) + ek)
        if torch.unique(pair).numel() != E:
            raise ValueError("flat[('edges','slot')] gives two edges of one node the same slot")
    Kk = max(int(ek.max()) + 1 if E else 1, 1)
    if num_slots is not None:
        if num_slots < Kk:
            raise ValueError(f"num_slots={num_slots} but a node has {Kk} out-edges")
        Kk = int(num_slots)
    ei, ej = ni[src], ni[dst]
    pos = nodes.get("pos")
    out_pos = torch.zeros((B, N) + tuple(pos.shape[1:]), dtype=pos.dtype)
    out_pos[nb, ni] = pos
    node_mask = torch.zeros(B, N, dtype=torch.bool)
    node_mask[nb, ni] = True
    nbr = torch.arange(N).view(1, N, 1).expand(B, N, Kk).clone()
    nbr[eb, ei, ek] = ej
    nbr_mask = torch.zeros(B, N, Kk, dtype=torch.bool)
    nbr_mask[eb, ei, ek] = True
    cost_in = edges.get("cost")
    cost = torch.zeros(B, N, Kk, dtype=cost_in.dtype)
    cost[eb, ei, ek] = cost_in
    out = TensorDict(
        {K.GRAPH: {"pos": out_pos, "node_mask": node_mask, "nbr": nbr, "nbr_mask": nbr_mask, "edge_cost": cost},
         K.GOAL: goal.clone()},
        batch_size=[B],
    )
    for key, value in nodes.items(include_nested=True, leaves_only=True):
        if key in ("pos", "batch", "index"):
            continue
        fill = K.NODE_KEYS_PAD.get(key, 0)
        new = torch.full((B, N) + tuple(value.shape[1:]), fill, dtype=value.dtype)
        new[nb, ni] = value
        out.set(key, new)
    for key, value in edges.items(include_nested=True, leaves_only=True):
        if key in ("cost", "slot", "batch"):
            continue
        fill = K.SLOT_KEYS_PAD.get(key, 0)
        new = torch.full((B, N, Kk) + tuple(value.shape[1:]), fill, dtype=value.dtype)
        new[eb, ei, ek] = value
        out.set(key, new)
    for key, value in graphs.items(include_nested=True, leaves_only=True):
        if key in ("goal", "num_nodes", "num_edges"):
            continue
        out.set(key, value.clone())
    return check_graph_batch(out, "from_flat(flat)")
