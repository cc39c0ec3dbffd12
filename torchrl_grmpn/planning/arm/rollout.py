r"""The learned plan on a roadmap: one forward pass of the planner, then its greedy policy from node 0,

.. math:: v_{t+1} = \mathcal N(v_t)\bigl[\arg\max_k \ell_{v_t k}\bigr], \qquad v_0 = 0,

until the goal, a dead end or a revisit (:func:`~torchrl_grmpn.graphs.greedy_walk`: the walk stops before
the repeat, so it never circles, and says that it looped).

Shapes:
    - the graph batch ``batch_size=[1]`` with ``N`` nodes; the planner's ``"logits"`` ``[1, N, K]``.
"""
from __future__ import annotations

import logging
import time
from typing import Any, Callable

import torch
from tensordict import TensorDictBase

from torchrl_grmpn import graphs as G
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules.base import PlannerModule
from torchrl_grmpn.planning.arm.inputs import _net_device

__all__ = ["learned_rollout"]

log = logging.getLogger(__name__)


def learned_rollout(net: Callable, td: TensorDictBase, *, steps: int | str | None,
                    anytime: bool | None) -> tuple[list[int], bool, float, int | None, bool]:
    """The planner's greedy path from node 0 of ``td``: (nodes, reached, wall time of pass and rollout, steps run,
    whether the walk looped)."""
    call: dict[str, Any] = {}
    if isinstance(net, PlannerModule):
        call["history"] = False
        if steps is not None:
            call["steps"] = steps
        if anytime is not None:
            call["anytime"] = bool(anytime)
    dev = _net_device(net)
    inp = td.clone().to(dev)
    t0 = time.perf_counter()
    with torch.no_grad():
        out = net(inp, **call)
        if not isinstance(out, TensorDictBase) or K.LOGITS not in out.keys():
            raise TypeError(f"net must return the graph batch with {K.LOGITS!r} [1, N, K] written into it, "
                            f"got {type(out).__name__}" + (" without it" if isinstance(out, TensorDictBase) else ""))
        logits = out.get(K.LOGITS).to("cpu")
    if logits.shape != td.get(K.NBR).shape:
        raise ValueError(f"net's {K.LOGITS!r} have shape {list(logits.shape)}, the roadmap's slots "
                         f"{list(td.get(K.NBR).shape)}")
    nodes, _, reached, looped = G.greedy_walk(logits, td, 0)
    plan_time = time.perf_counter() - t0
    ran = net.last_steps if isinstance(net, PlannerModule) else None
    log.info("planner: %s in %.3f s (%s steps)", "reached" if reached else "loops" if looped else "missed",
             plan_time, ran)
    return nodes, reached, plan_time, ran, looped
