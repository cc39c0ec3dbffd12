"""Evaluate a planner on a graph batch: Acc / Succ / Diff through :mod:`torchrl_grmpn.metrics`."""
from __future__ import annotations

import importlib.util
from typing import Any

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from torchrl_grmpn.graphs import keys as K

__all__ = ["planner_logits", "evaluate_planner"]


@torch.no_grad()
def planner_logits(
    net: TensorDictModuleBase, graphs: TensorDictBase, *, batch_size: int = 64, steps: int | None = None
) -> torch.Tensor:
    """Final slot logits ``[B, N, K]`` of ``net`` on ``graphs``, computed ``batch_size`` graphs at a time.

    Args:
        net: a planner writing ``"logits"``.
        graphs: a padded graph batch ``[B]``.
        batch_size: graphs per forward pass.
        steps: processing steps at test time (passed as ``net(td, steps=steps)``), default the
            model's own.

    Examples:
        >>> import torch
        >>> from tensordict.nn import TensorDictModule
        >>> import torchrl_grmpn as tg
        >>> gb = tg.graphs.stack([tg.graphs.from_edge_list([[0, 1], [1, 0]], cost=[1.0, 1.0])] * 3)
        >>> net = TensorDictModule(lambda m: torch.zeros(m.shape).masked_fill(~m, float("-inf")),
        ...                        in_keys=[("graph", "nbr_mask")], out_keys=["logits"])
        >>> planner_logits(net, gb, batch_size=2).shape
        torch.Size([3, 2, 1])
    """
    if batch_size <= 0:
        raise ValueError(f"batch_size must be > 0, got {batch_size}")
    was_training = getattr(net, "training", False)
    if hasattr(net, "eval"):
        net.eval()
    try:
        outs = []
        for start in range(0, graphs.batch_size[0], batch_size):
            chunk = graphs[start : start + batch_size].copy()
            td = net(chunk, steps=steps) if steps is not None else net(chunk)
            outs.append(td.get(K.LOGITS))
        return torch.cat(outs, 0)
    finally:
        if was_training and hasattr(net, "train"):
            net.train()


def _accuracy(logits: torch.Tensor, graphs: TensorDictBase, nodes: str) -> float:
    action = graphs.get(K.EXPERT_ACTION)
    mask = graphs.get(K.NODE_MASK) & (action >= 0)
    if nodes == "demo":
        mask = mask & graphs.get(K.DEMO_MASK)
    pred = logits.argmax(-1)
    optimal = graphs.get(K.EXPERT_OPTIMAL, default=None)
    hit = optimal.gather(-1, pred.unsqueeze(-1)).squeeze(-1) if optimal is not None else pred == action
    return float((hit & mask).sum()) / max(int(mask.sum()), 1)


def evaluate_planner(
    net: TensorDictModuleBase,
    graphs: TensorDictBase,
    *,
    batch_size: int = 64,
    steps: int | None = None,
    convention: str = "grmpn",
    threshold: float = 3.0,
    nodes: str = "all",
) -> dict[str, float]:
    """Metrics of ``net`` on ``graphs``, pooled over every node of the batch.

    Uses :func:`torchrl_grmpn.metrics.evaluate` (Acc, Succ, Diff under both conventions, ...)
    when that module is installed; otherwise reports Acc alone (fraction of supervised nodes whose
    arg-max slot is optimal, ties included). Rates are fractions in ``[0, 1]``.

    Examples:
        >>> import torch
        >>> from tensordict.nn import TensorDictModule
        >>> import torchrl_grmpn as tg
        >>> gb = tg.graphs.with_expert(tg.graphs.from_edge_list([[0, 1], [1, 0]], cost=[1.0, 1.0], goal=1))
        >>> net = TensorDictModule(lambda m: torch.zeros(m.shape).masked_fill(~m, float("-inf")),
        ...                        in_keys=[("graph", "nbr_mask")], out_keys=["logits"])
        >>> evaluate_planner(net, gb)["acc"]
        1.0
    """
    if nodes not in ("all", "demo"):
        raise ValueError(f"nodes must be 'all' or 'demo', got {nodes!r}")
    logits = planner_logits(net, graphs, batch_size=batch_size, steps=steps)
    if importlib.util.find_spec("torchrl_grmpn.metrics") is not None:
        from torchrl_grmpn import metrics

        out: dict[str, Any] = metrics.evaluate(logits, graphs, convention=convention, threshold=threshold, nodes=nodes)
        return {k: float(v) for k, v in out.items() if isinstance(v, (int, float)) or torch.is_tensor(v) and v.numel() == 1}
    return {"acc": _accuracy(logits, graphs, nodes)}
