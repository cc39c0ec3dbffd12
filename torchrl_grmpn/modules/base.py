r"""The shared shell of every planner: a :class:`~tensordict.nn.TensorDictModule` over a graph batch.

A planner's *core* is a plain :class:`torch.nn.Module` whose ``forward`` takes the graph tensors
(``pos, node_mask, nbr, nbr_mask, edge_cost, goal`` and, for lattice models, ``free``) and a
``steps`` keyword, and returns ``(value, values, logits, step_logits)``. :class:`PlannerModule` reads
those tensors from the graph batch (design.md §3), forwards call-time keywords (``net(gb, steps=30)``)
and writes the outputs under the keys of :mod:`torchrl_grmpn.graphs.keys`.

Leading batch dimensions are flattened, so a planner also runs on a ``[T, B]`` rollout or a ``[]``
single graph.
"""
from __future__ import annotations

from typing import Sequence

import torch
from tensordict.nn import TensorDictModule
from torch import nn

from torchrl_grmpn.graphs import keys as K

__all__ = ["PlannerCore", "PlannerModule", "GRAPH_IN_KEYS", "PLANNER_OUT_KEYS"]

#: graph tensors a core reads, in the order of its ``forward`` arguments
GRAPH_IN_KEYS = [K.POS, K.NODE_MASK, K.NBR, K.NBR_MASK, K.EDGE_COST, K.GOAL]
#: what every planner writes
PLANNER_OUT_KEYS = [K.VALUE, K.VALUES, K.LOGITS, K.STEP_LOGITS]


class PlannerCore(nn.Module):
    """Base of planner cores: ``steps`` handling and flattening of leading batch dimensions.

    Subclasses implement ``_plan(*tensors, steps)`` on ``[B, ...]`` tensors. ``_trailing`` gives, for
    every input, how many trailing (non-batch) dimensions it has.
    """

    _trailing: tuple[int, ...] = (2, 1, 2, 2, 2, 0)

    def __init__(self, steps: int) -> None:
        super().__init__()
        self.steps = steps

    @property
    def steps(self) -> int:
        """Default number of processing steps ``k`` (overridable per call)."""
        return self._steps

    @steps.setter
    def steps(self, value: int) -> None:
        self._steps = self._check_steps(value)

    @staticmethod
    def _check_steps(value) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"steps must be an int, got {type(value).__name__}")
        if value < 1:
            raise ValueError(f"steps must be >= 1, got {value}")
        return value

    def forward(self, *tensors: torch.Tensor, steps: int | None = None):
        steps = self.steps if steps is None else self._check_steps(steps)
        if len(tensors) != len(self._trailing):
            raise TypeError(f"{type(self).__name__} takes {len(self._trailing)} graph tensors, got {len(tensors)}")
        for i, t in enumerate(tensors):
            if t is None:
                raise KeyError(f"{type(self).__name__}: input {i} of the graph batch is missing")
        lead = tensors[5].shape  # the goal: one per graph
        flat = [t.reshape(-1, *t.shape[t.dim() - n :]) for t, n in zip(tensors, self._trailing)]
        outs = self._plan(*flat, steps=steps)
        if len(lead) == 1:
            return outs
        return tuple(o.reshape(*lead, *o.shape[1:]) for o in outs)

    def _plan(self, *tensors: torch.Tensor, steps: int):  # pragma: no cover - abstract
        raise NotImplementedError


class PlannerModule(TensorDictModule):
    """A :class:`~tensordict.nn.TensorDictModule` around a :class:`PlannerCore`.

    ``steps`` is an attribute (the core's default) and a call-time keyword: ``net(gb, steps=30)``.
    """

    def __init__(self, core: PlannerCore, in_keys: Sequence = GRAPH_IN_KEYS, out_keys: Sequence = PLANNER_OUT_KEYS):
        super().__init__(core, in_keys=list(in_keys), out_keys=list(out_keys))

    @property
    def steps(self) -> int:
        """Default number of processing steps ``k``; set it to change ``k`` for later calls."""
        return self.module.steps

    @steps.setter
    def steps(self, value: int) -> None:
        self.module.steps = value
