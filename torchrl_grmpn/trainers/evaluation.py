"""Evaluate a planner on a graph batch: Acc / Succ / Diff through :mod:`torchrl_grmpn.metrics`."""
from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from torchrl_grmpn import metrics
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules.base import PlannerModule
from torchrl_grmpn.progress import progress_bar

__all__ = ["planner_logits", "evaluate_planner"]


@torch.no_grad()
def planner_logits(
    net: TensorDictModuleBase, graphs: TensorDictBase, *, batch_size: int = 64, steps: int | str | None = None,
    anytime: bool | None = None, progress: str | None = None, anytime_cost: torch.Tensor | None = None,
) -> torch.Tensor:
    """Final slot logits ``[B, N, K]`` of ``net`` on ``graphs``, computed ``batch_size`` graphs at a time.

    Args:
        net: a planner writing ``"logits"``.
        graphs: a padded graph batch ``[B]``.
        batch_size: graphs per forward pass.
        steps: processing steps at test time (passed as ``net(td, steps=steps)``; an int or
            ``"auto"``, chosen per chunk), default the model's own.
        anytime: keep the best move any step found at every node (:mod:`~torchrl_grmpn.modules.anytime`);
            ``None``: the planner's default.
        anytime_cost: ``[B, N, K]`` costs anytime scores each step's policy on instead of the given ones
            (it turns anytime on; a hidden-cost task scores on a learned cost), sliced with the chunks.
        progress: the label of a progress bar over the graphs (:func:`~torchrl_grmpn.progress.progress_bar`:
            on a terminal only), or ``None`` for none.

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
    call = {} if steps is None else {"steps": steps}
    if isinstance(net, PlannerModule):
        call["history"] = False  # only the last step is read: no [B, k, N, K] stack
        if anytime is not None:
            call["anytime"] = anytime
    elif anytime or anytime_cost is not None:
        raise ValueError(f"anytime needs a planner of this package, got {type(net).__name__}")
    if anytime_cost is not None and (not isinstance(anytime_cost, torch.Tensor)
                                     or anytime_cost.shape != graphs.get(K.NBR).shape):
        raise ValueError("anytime_cost must be a tensor shaped like ('graph', 'nbr') "
                         f"{tuple(graphs.get(K.NBR).shape)}, "
                         f"got {getattr(anytime_cost, 'shape', type(anytime_cost).__name__)}")
    was_training = getattr(net, "training", False)
    if hasattr(net, "eval"):
        net.eval()
    n = graphs.batch_size[0]
    try:
        with progress_bar(total=n, desc=progress, unit="graph", enabled=progress is not None) as bar:
            outs = []
            for start in range(0, n, batch_size):
                chunk = graphs[start : start + batch_size].copy()
                extra = {} if anytime_cost is None else {"anytime_cost": anytime_cost[start : start + batch_size]}
                td = net(chunk, **call, **extra)
                outs.append(td.get(K.LOGITS))
                bar.update(chunk.batch_size[0])
        return torch.cat(outs, 0)
    finally:
        if was_training and hasattr(net, "train"):
            net.train()


def evaluate_planner(
    net: TensorDictModuleBase,
    graphs: TensorDictBase,
    *,
    batch_size: int = 64,
    steps: int | str | None = None,
    anytime: bool | None = None,
    convention: str = "grmpn",
    threshold: float | str = 3.0,
    nodes: str = "all",
    starts: str = "all",
    progress: str | None = None,
) -> dict[str, float]:
    """Metrics of ``net`` on ``graphs``, pooled over every node of the batch.

    The logits come from :func:`planner_logits`, the numbers from :func:`torchrl_grmpn.metrics.evaluate`
    (Acc on ``nodes``, Succ / Diff under both conventions / %Opt from ``starts``). Rates are fractions
    in ``[0, 1]``. ``progress`` labels a bar over the forward passes (on a terminal only).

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
    for name, value in (("nodes", nodes), ("starts", starts)):
        if value not in ("all", "demo"):
            raise ValueError(f"{name} must be 'all' or 'demo', got {value!r}")
    logits = planner_logits(net, graphs, batch_size=batch_size, steps=steps, anytime=anytime, progress=progress)
    out = metrics.evaluate(logits, graphs, convention=convention, threshold=threshold, nodes=nodes, starts=starts)
    return {k: float(v) for k, v in out.items()}
