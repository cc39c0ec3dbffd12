"""Checks of a graph batch at the public boundary, with errors that name the argument."""
from __future__ import annotations

import torch
from tensordict import TensorDictBase

from torchrl_grmpn.graphs import keys as K


def check_graph_batch(td: object, name: str = "graphs") -> TensorDictBase:
    """Validate a graph batch and return it.

    Raises:
        TypeError: when ``td`` is not a TensorDict or an entry has the wrong dtype.
        ValueError: when a key is missing, shapes disagree, an index is out of range, or a
            position or cost is NaN, infinite or negative.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 2.0], goal=2)
        >>> check_graph_batch(g) is g
        True
    """
    if not isinstance(td, TensorDictBase):
        raise TypeError(f"{name} must be a TensorDict graph batch, got {type(td).__name__}")
    if td.batch_dims != 1:
        raise ValueError(
            f"{name} must have batch_size [B] (one batch dimension), got batch_size {list(td.batch_size)}"
        )
    missing = [k for k in K.REQUIRED_KEYS if k not in td.keys(include_nested=True)]
    if missing:
        raise ValueError(f"{name} is missing the keys {missing}; expected {list(K.REQUIRED_KEYS)}")
    pos, node_mask, nbr = td.get(K.POS), td.get(K.NODE_MASK), td.get(K.NBR)
    nbr_mask, cost, goal = td.get(K.NBR_MASK), td.get(K.EDGE_COST), td.get(K.GOAL)
    B = td.batch_size[0]
    if pos.dim() != 3:
        raise ValueError(f"{name}[('graph','pos')] must have shape [B, N, D], got {list(pos.shape)}")
    N = pos.shape[1]
    if N == 0:
        raise ValueError(f"{name} has no nodes (N == 0)")
    if not pos.is_floating_point():
        raise TypeError(f"{name}[('graph','pos')] must be a float tensor, got {pos.dtype}")
    if node_mask.dtype != torch.bool or node_mask.shape != (B, N):
        raise ValueError(
            f"{name}[('graph','node_mask')] must be a bool tensor of shape {[B, N]}, "
            f"got {node_mask.dtype} {list(node_mask.shape)}"
        )
    if nbr.dim() != 3 or nbr.shape[:2] != (B, N):
        raise ValueError(f"{name}[('graph','nbr')] must have shape [B, N, K] = [{B}, {N}, K], got {list(nbr.shape)}")
    if nbr.dtype != torch.long:
        raise TypeError(f"{name}[('graph','nbr')] must be a long tensor, got {nbr.dtype}")
    slots = nbr.shape
    if nbr_mask.dtype != torch.bool or nbr_mask.shape != slots:
        raise ValueError(
            f"{name}[('graph','nbr_mask')] must be a bool tensor of shape {list(slots)}, "
            f"got {nbr_mask.dtype} {list(nbr_mask.shape)}"
        )
    if not cost.is_floating_point() or cost.shape != slots:
        raise ValueError(
            f"{name}[('graph','edge_cost')] must be a float tensor of shape {list(slots)}, "
            f"got {cost.dtype} {list(cost.shape)}"
        )
    if goal.shape != (B,) or goal.dtype != torch.long:
        raise ValueError(f"{name}['goal'] must be a long tensor of shape [{B}], got {goal.dtype} {list(goal.shape)}")
    if cost.dtype != pos.dtype:
        raise TypeError(
            f"{name}[('graph','edge_cost')] has dtype {cost.dtype} but ('graph','pos') has {pos.dtype}; "
            "expected the same float dtype"
        )
    _check_labels(td, name, B, N, slots)
    if not torch.isfinite(pos[node_mask]).all():
        raise ValueError(f"{name}[('graph','pos')] holds NaN or inf at a real node")
    if ((nbr < 0) | (nbr >= N)).any():
        raise ValueError(f"{name}[('graph','nbr')] holds a node index outside [0, {N})")
    real_cost = cost[nbr_mask]
    if not torch.isfinite(real_cost).all():
        raise ValueError(f"{name}[('graph','edge_cost')] holds NaN or inf on a real edge")
    if (real_cost < 0).any():
        raise ValueError(f"{name}[('graph','edge_cost')] holds a negative cost; costs must be >= 0")
    if (nbr_mask & ~node_mask.unsqueeze(-1)).any():
        raise ValueError(f"{name}[('graph','nbr_mask')] marks an edge leaving a padded node")
    dst_real = torch.gather(node_mask, 1, nbr.flatten(1)).view_as(nbr)
    if (nbr_mask & ~dst_real).any():
        raise ValueError(f"{name}[('graph','nbr_mask')] marks an edge into a padded node")
    if ((goal < 0) | (goal >= N)).any():
        raise ValueError(f"{name}['goal'] holds a node index outside [0, {N})")
    if not node_mask.gather(1, goal.unsqueeze(1)).all():
        raise ValueError(f"{name}['goal'] points to a padded node")
    present = td.keys(include_nested=True)
    if K.EXPERT_COST in present:
        _check_expert_cost(td.get(K.EXPERT_COST), cost, nbr_mask, name)
    for key, where in ((K.NODE_X, node_mask), (K.EDGE_ATTR, nbr_mask)):
        if key in present:
            _check_features(td.get(key), key, where, pos.dtype, name)
    if K.DEMO_NEXT in present:
        _check_demo_next(td.get(K.DEMO_NEXT), nbr, nbr_mask, goal, name)
    return td


def _check_expert_cost(value: torch.Tensor, cost: torch.Tensor, nbr_mask: torch.Tensor, name: str) -> None:
    """``("expert","cost")``: the shape and dtype of ``edge_cost``, finite and >= 0 on real slots, 0 on padded ones."""
    key = K.EXPERT_COST
    if value.shape != cost.shape or not value.is_floating_point():
        raise ValueError(
            f"{name}[{key!r}] must be a float tensor of shape {list(cost.shape)} (the slots of "
            f"('graph','edge_cost')), got {value.dtype} {list(value.shape)}"
        )
    if value.dtype != cost.dtype:
        raise TypeError(f"{name}[{key!r}] has dtype {value.dtype} but ('graph','edge_cost') has {cost.dtype}")
    real = value[nbr_mask]
    if not torch.isfinite(real).all():
        raise ValueError(f"{name}[{key!r}] holds NaN or inf on a real edge; the expert's costs must be finite")
    if (real < 0).any():
        raise ValueError(f"{name}[{key!r}] holds a negative cost on a real edge; the expert's costs must be >= 0")
    if (value[~nbr_mask] != 0).any():
        raise ValueError(
            f"{name}[{key!r}] holds a nonzero cost on a padded slot: it must follow ('graph','nbr_mask') "
            "(0 where nbr_mask is False)"
        )


def _check_features(value: torch.Tensor, key, where: torch.Tensor, dtype: torch.dtype, name: str) -> None:
    """Observed features: ``where``'s shape plus one feature dimension, the float dtype of ``pos``, finite."""
    shape = list(where.shape) + ["F"]
    if value.dim() != where.dim() + 1 or value.shape[:-1] != where.shape:
        raise ValueError(f"{name}[{key!r}] must have shape {shape}, got {list(value.shape)}")
    if value.dtype != dtype:
        raise TypeError(f"{name}[{key!r}] must have the float dtype of ('graph','pos') ({dtype}), got {value.dtype}")
    if not torch.isfinite(value[where]).all():
        raise ValueError(f"{name}[{key!r}] holds NaN or inf at a real {'node' if where.dim() == 2 else 'edge'}")


def _check_demo_next(value: torch.Tensor, nbr: torch.Tensor, nbr_mask: torch.Tensor, goal: torch.Tensor,
                     name: str) -> None:
    """``("demo","next")``: -1, or an out-neighbour joined by a real edge; -1 at the goal."""
    key = K.DEMO_NEXT
    if value.shape != nbr.shape[:2] or value.dtype != torch.long:
        raise ValueError(f"{name}[{key!r}] must be a long tensor of shape {list(nbr.shape[:2])}, "
                         f"got {value.dtype} {list(value.shape)}")
    on = value >= 0
    joined = (nbr_mask & (nbr == value.unsqueeze(-1))).any(-1)
    if (value < -1).any() or (on & ~joined).any():
        b, i = (((value < -1) | (on & ~joined)).nonzero()[0]).tolist()
        raise ValueError(
            f"{name}[{key!r}] gives node {i} of graph {b} the next node {int(value[b, i])}, which no edge joins "
            "to it (expected -1 or an out-neighbour)"
        )
    if (value.gather(1, goal.unsqueeze(1)) >= 0).any():
        raise ValueError(f"{name}[{key!r}] gives the goal a next node; the goal must hold -1")


_LABEL_SPECS = {
    K.EXPERT_DIST: ("node", None),
    K.EXPERT_ACTION: ("node", torch.long),
    K.EXPERT_OPTIMAL: ("slot", torch.bool),
    K.DEMO_MASK: ("node", torch.bool),
}


def _check_labels(td: TensorDictBase, name: str, B: int, N: int, slots: torch.Size) -> None:
    """Shapes and dtypes of the optional expert / demonstration entries, when present."""
    present = td.keys(include_nested=True)
    for key, (kind, dtype) in _LABEL_SPECS.items():
        if key not in present:
            continue
        value = td.get(key)
        shape = [B, N] if kind == "node" else list(slots)
        if list(value.shape) != shape:
            raise ValueError(f"{name}[{key!r}] must have shape {shape}, got {list(value.shape)}")
        if dtype is None and not value.is_floating_point():
            raise TypeError(f"{name}[{key!r}] must be a float tensor, got {value.dtype}")
        if dtype is not None and value.dtype != dtype:
            raise TypeError(f"{name}[{key!r}] must have dtype {dtype}, got {value.dtype}")
