"""Conversion to and from PyTorch Geometric ``Data``/``Batch`` (optional: ``pip install torchrl_grmpn[pyg]``).

A graph becomes a ``Data`` with ``pos`` [n, D], ``edge_index`` [2, e] (local indices), ``edge_attr``
[e, 1] (the edge cost) and ``goal`` [1]; expert labels ride along as ``dist`` [n], ``expert_action``
[n] and ``optimal`` [e] when the batch holds them. The observed features follow PyG's names: ``x``
[n, F] from ``("graph","x")``; a batch with edge features ``("graph","edge_attr")`` gives them as
``edge_attr`` [e, F'] and its cost as ``edge_weight`` [e] (PyG's name for a scalar edge weight). The
expert's hidden cost ``("expert","cost")`` becomes ``expert_cost`` [e], and recorded routes
``("demo","next")`` ``demo_next`` [n] (in the ``Data``'s node numbering, -1 off the routes). Padded
nodes are dropped, so a ``Data`` holds only real nodes; :func:`from_pyg` pads again with
:func:`~torchrl_grmpn.graphs.stack`.
"""
from __future__ import annotations

import importlib.util
from typing import Any

import torch
from tensordict import TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.batching import stack
from torchrl_grmpn.graphs.build import from_edge_list
from torchrl_grmpn.graphs.expert import with_expert as label_with_expert
from torchrl_grmpn.graphs.flat import to_flat
from torchrl_grmpn.graphs.validation import check_graph_batch

__all__ = ["to_pyg", "from_pyg", "HAS_PYG"]

#: whether torch_geometric is importable
HAS_PYG = importlib.util.find_spec("torch_geometric") is not None


def _require_pyg():
    if not HAS_PYG:
        raise ImportError("PyG conversion needs torch_geometric: pip install 'torchrl_grmpn[pyg]'")
    from torch_geometric.data import Batch, Data

    return Batch, Data


def to_pyg(td: TensorDictBase) -> Any:
    """Convert a graph batch to a ``torch_geometric.data.Batch`` (one ``Data`` per graph).

    Node indices are renumbered to the real nodes of each graph (padding dropped); ``goal`` is the
    renumbered goal.

    Shapes:
        - **td**: ``("graph","nbr")`` [B, N, K], ...
        - **output**: ``pos`` [V, D], ``edge_index`` [2, E] (global, PyG convention), ``edge_attr``
          [E, 1] (or [E, F'] with ``edge_weight`` [E]), ``goal`` [B], ``batch`` [V], ``ptr`` [B + 1];
          ``x`` [V, F] and ``expert_cost`` [E] when the batch holds them.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[2.0, 3.0], goal=2, directed=False)
        >>> data = to_pyg(tg.graphs.stack([g, g]))
        >>> data.num_graphs, data.edge_index.shape, data.goal.tolist()
        (2, torch.Size([2, 8]), [2, 2])
    """
    Batch, Data = _require_pyg()
    td = check_graph_batch(td, "td")
    flat = to_flat(td)
    ptr = flat.get("ptr")
    edge_index = flat.get("edge_index")
    nodes, edges, graphs = flat.get("nodes"), flat.get("edges"), flat.get("graphs")
    eptr = torch.zeros_like(ptr)
    eptr[1:] = torch.cumsum(graphs.get("num_edges"), 0)
    node_keys = nodes.keys(include_nested=True, leaves_only=True)
    edge_keys = edges.keys(include_nested=True, leaves_only=True)
    data_list = []
    for b in range(td.batch_size[0]):
        n0, n1, e0, e1 = int(ptr[b]), int(ptr[b + 1]), int(eptr[b]), int(eptr[b + 1])
        goal_local = int(td.get(K.GOAL)[b])
        # renumber the goal to the real-node numbering
        goal = int(td.get(K.NODE_MASK)[b, :goal_local].sum())
        fields = {
            "pos": nodes.get("pos")[n0:n1],
            "edge_index": edge_index[:, e0:e1] - n0,
            "edge_attr": edges.get("cost")[e0:e1].unsqueeze(-1),
            "goal": torch.tensor([goal]),
            "num_nodes": n1 - n0,
        }
        if K.NODE_X in node_keys:
            fields["x"] = nodes.get(K.NODE_X)[n0:n1]
        if K.EDGE_ATTR in edge_keys:
            fields["edge_attr"] = edges.get(K.EDGE_ATTR)[e0:e1]
            fields["edge_weight"] = edges.get("cost")[e0:e1]
        if K.EXPERT_COST in edge_keys:
            fields["expert_cost"] = edges.get(K.EXPERT_COST)[e0:e1]
        if K.DEMO_NEXT in node_keys:  # padded-layout node indices -> the Data's own numbering
            local = torch.cumsum(td.get(K.NODE_MASK)[b].long(), 0) - 1
            nxt = nodes.get(K.DEMO_NEXT)[n0:n1]
            fields["demo_next"] = torch.where(nxt >= 0, local[nxt.clamp(min=0)], nxt)
        if K.EXPERT_DIST in node_keys:
            fields["dist"] = nodes.get(K.EXPERT_DIST)[n0:n1]
        if K.EXPERT_ACTION in node_keys:
            fields["expert_action"] = nodes.get(K.EXPERT_ACTION)[n0:n1]
        if K.EXPERT_OPTIMAL in edge_keys:
            fields["optimal"] = edges.get(K.EXPERT_OPTIMAL)[e0:e1]
        if K.DEMO_MASK in node_keys:
            fields["demo_mask"] = nodes.get(K.DEMO_MASK)[n0:n1]
        data_list.append(Data(**fields))
    return Batch.from_data_list(data_list)


def from_pyg(data: Any, goal: int | None = None, *, with_expert: bool = False) -> TensorDictBase:
    """Convert a PyG ``Data`` or ``Batch`` to a graph batch (padded to a common ``N`` and ``K``).

    Edge costs come from ``edge_weight`` when the ``Data`` has it (``edge_attr`` [E, F'] is then the
    observed edge features ``("graph","edge_attr")``), else from ``edge_attr`` (``[E]`` or ``[E, 1]``),
    and default to Euclidean lengths of ``pos``; ``x`` [n, F] becomes ``("graph","x")`` and
    ``expert_cost`` [E] the expert's hidden cost ``("expert","cost")`` and ``demo_next`` [n] the
    recorded routes ``("demo","next")`` (with ``("demo","mask")``). Duplicate edges are merged
    with the minimum cost (keeping that copy's features and expert cost) and self-loops are dropped,
    as in :func:`~torchrl_grmpn.graphs.from_edge_list`; duplicate points and zero-cost edges are kept and
    planned through, as there. The goal comes from ``data.goal`` or ``goal``.

    Args:
        data: a ``torch_geometric.data.Data`` or ``Batch``.
        goal: goal node (local index) used when ``data`` has no ``goal`` attribute.
        with_expert: also label the result with :func:`~torchrl_grmpn.graphs.with_expert`.

    Examples:
        >>> import torch
        >>> from torch_geometric.data import Data
        >>> d = Data(pos=torch.tensor([[0.0, 0.0], [3.0, 4.0]]), edge_index=torch.tensor([[0], [1]]))
        >>> from_pyg(d, goal=1)["graph", "edge_cost"][0].tolist()
        [[5.0], [0.0]]
    """
    Batch, Data = _require_pyg()
    if isinstance(data, Batch):
        items = data.to_data_list()
    elif isinstance(data, Data):
        items = [data]
    else:
        raise TypeError(f"data must be a torch_geometric Data or Batch, got {type(data).__name__}")
    if not items:
        raise ValueError("data holds no graphs")
    graphs = []
    for idx, d in enumerate(items):
        g = getattr(d, "goal", None)
        if g is None:
            if goal is None:
                raise ValueError(f"data[{idx}] has no 'goal' attribute: pass goal=")
            g = goal
        g = torch.as_tensor(g).reshape(-1)
        if g.numel() != 1 or g.is_floating_point() or g.dtype == torch.bool:
            raise ValueError(f"data[{idx}].goal must be one integer node index, got {g.tolist()}")
        g = int(g[0])
        ei = getattr(d, "edge_index", None)
        if ei is None:
            ei = torch.zeros(2, 0, dtype=torch.long)
        if (not torch.is_tensor(ei) or ei.dim() != 2 or ei.shape[0] != 2 or ei.is_floating_point()
                or ei.dtype == torch.bool):
            raise ValueError(
                f"data[{idx}].edge_index must be an integer tensor [2, E], got "
                f"{getattr(ei, 'dtype', type(ei).__name__)} {list(getattr(ei, 'shape', []))}"
            )
        if d.num_nodes is None:
            raise ValueError(f"data[{idx}] has no nodes to count: give it pos or num_nodes")
        cost, attr = getattr(d, "edge_attr", None), None
        if getattr(d, "edge_weight", None) is not None:
            cost, attr = torch.as_tensor(d.edge_weight).reshape(-1), cost
        if cost is not None:
            cost = torch.as_tensor(cost)
            if cost.dim() == 2 and cost.shape[1] == 1:
                cost = cost[:, 0]
            if cost.dim() != 1:
                raise ValueError(f"data[{idx}].edge_attr must be [E] or [E, 1] edge costs, got {list(cost.shape)}")
        pos = getattr(d, "pos", None)
        dtype = pos.dtype if pos is not None and pos.is_floating_point() else torch.float32
        try:
            one = from_edge_list(ei.t(), d.num_nodes, goal=g, cost=cost, pos=pos, dtype=dtype,
                                 x=getattr(d, "x", None), edge_attr=attr, expert_cost=getattr(d, "expert_cost", None))
            if getattr(d, "demo_next", None) is not None:
                nxt = torch.as_tensor(d.demo_next, dtype=torch.long).reshape(1, -1)
                one.set(K.DEMO_NEXT, nxt)
                one.set(K.DEMO_MASK, nxt >= 0)
                check_graph_batch(one, "data")
            graphs.append(one)
        except (TypeError, ValueError) as err:  # name the Data object (edges = edge_index.t(), cost = edge_attr)
            raise type(err)(f"data[{idx}]: {err}") from err
    out = stack(graphs)
    if with_expert:
        out = label_with_expert(out)
    return out
