r"""The shared shell of every planner: a :class:`~tensordict.nn.TensorDictModule` over a graph batch.

A planner's *core* is a plain :class:`torch.nn.Module` that encodes the graph tensors
(``pos, node_mask, nbr, nbr_mask, edge_cost, goal`` and, for lattice models, ``free``) once and then
gives, one processing step at a time, the step's node values :math:`V^{(t)}` ``[B, N]`` and slot
logits :math:`\ell^{(t)}` ``[B, N, K]`` (:meth:`PlannerCore._iterate`). :class:`PlannerCore` drives
that iteration and decides, per call, how many steps run and what is kept:

- ``steps=k`` runs :math:`k` steps; ``steps="auto"`` lets the planner choose from the graph
  (:class:`~torchrl_grmpn.modules.steps.AutoSteps`: at least the goal's hop eccentricity, then until
  the greedy policy settles, with a cap);
- ``history=False`` keeps only the last step (``values [B, 1, N]``, ``step_logits [B, 1, N, K]``), so
  inference on thousands of nodes for hundreds of steps never builds the ``[B, k, N, K]`` stack;
  ``history=(t_1, t_2, ...)`` keeps just those steps (numbered from 1), to read several step counts
  off one run;
- ``warmup=n`` first runs :math:`n` steps without gradient and returns the :math:`k` steps after
  them (progressive training: the update learns to improve a state that iteration reached, not a
  step index);
- a core that converges and can solve its fixed point at once (:meth:`PlannerCore._solve`) does so where
  only the fixed point is wanted (``steps="auto"``, ``history=False``, no gradient): GrMPN-BF then costs one
  Dijkstra on its learned costs instead of one sweep over every edge per hop of the longest path;
- ``anytime=True`` keeps, at every node, the move of the step whose policy reaches the goal at the
  lowest exact cost so far (:mod:`~torchrl_grmpn.modules.anytime`): more steps never make the greedy
  walk costlier, and ``steps="auto"`` then stops once that cost has stopped falling. It scores on the
  given ``edge_cost``; ``anytime_cost=`` (a ``[B, N, K]`` tensor, which turns anytime on) scores on other
  costs instead: where the expert's cost is hidden (``("expert", "cost")``), the given cost is the one a
  planner was taught to distrust, and a cost the planner learned is the one to score on;
- ``repair_loops`` sends every greedy walk that circles (or gets stuck) but could reach the goal there
  (:func:`~torchrl_grmpn.modules.anytime.repair_loops`; the moves of the walks that arrive are untouched):
  off by default, with or without ``anytime`` (with it, Succ is 100 by construction and stops measuring
  the planner). It repairs every returned step's logits after the step loop, so the steps run and the
  keeper's choices are those of the call without it.

:class:`PlannerModule` reads those tensors from the graph batch (design.md §3), forwards the call-time
keywords (``net(gb, steps=30)``) and writes the outputs under the keys of :mod:`torchrl_grmpn.graphs.keys`.
Leading batch dimensions are flattened, so a planner also runs on a ``[T, B]`` rollout or a ``[]``
single graph.
"""
from __future__ import annotations

from typing import Iterator, Sequence, Union

import torch
from tensordict.nn import TensorDictModule
from torch import nn

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules.anytime import AnytimeKeeper, repair_loops
from torchrl_grmpn.modules.steps import AutoSteps, hop_eccentricity

__all__ = ["PlannerCore", "PlannerModule", "GRAPH_IN_KEYS", "PLANNER_OUT_KEYS", "Steps"]

#: graph tensors a core reads, in the order of its ``forward`` arguments
GRAPH_IN_KEYS = [K.POS, K.NODE_MASK, K.NBR, K.NBR_MASK, K.EDGE_COST, K.GOAL]
#: what every planner writes
PLANNER_OUT_KEYS = [K.VALUE, K.VALUES, K.LOGITS, K.STEP_LOGITS]

#: a number of processing steps: a positive int or ``"auto"``
Steps = Union[int, str]


def _check_count(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{name} must be an int, got {type(value).__name__}")
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return value


class PlannerCore(nn.Module):
    """Base of planner cores: the step loop, ``steps`` / ``history`` / ``warmup`` and batch flattening.

    Subclasses implement :meth:`_iterate` on ``[B, ...]`` tensors: it encodes the graph and returns an
    endless iterator of per-step outputs. ``_trailing`` gives, for every
    input, how many trailing (non-batch) dimensions it has. After every call, :attr:`last_steps`
    holds the number of steps the call returned the outputs of (after its warm-up).
    """

    _trailing: tuple[int, ...] = (2, 1, 2, 2, 2, 0)
    #: the node values are the whole state of the iteration and reach a fixed point: ``steps="auto"`` then
    #: runs until a step changes no value (at most one step per node), not by :class:`AutoSteps`
    converges: bool = False

    def __init__(self, steps: Steps, auto: AutoSteps | None = None, anytime: bool = False) -> None:
        super().__init__()
        self.steps = steps
        self.auto = AutoSteps() if auto is None else auto
        self.anytime = anytime
        self.last_steps: int | None = None

    @property
    def anytime(self) -> bool:
        """Default of the ``anytime`` call keyword (:mod:`~torchrl_grmpn.modules.anytime`)."""
        return self._anytime

    @anytime.setter
    def anytime(self, value: bool) -> None:
        if not isinstance(value, bool):
            raise TypeError(f"anytime must be a bool, got {type(value).__name__}")
        self._anytime = value

    @property
    def steps(self) -> Steps:
        """Default number of processing steps ``k`` (an int, or ``"auto"``; overridable per call)."""
        return self._steps

    @steps.setter
    def steps(self, value: Steps) -> None:
        self._steps = self._check_steps(value)

    @staticmethod
    def _check_steps(value) -> Steps:
        if value == "auto":
            return "auto"
        if isinstance(value, str):
            raise ValueError(f"steps must be a positive int or 'auto', got {value!r}")
        return _check_count("steps", value, 1)

    def forward(self, *tensors: torch.Tensor, steps: Steps | None = None, history: bool = True, warmup: int = 0,
                anytime: bool | None = None, repair_loops: bool = False, anytime_cost: torch.Tensor | None = None):
        steps = self.steps if steps is None else self._check_steps(steps)
        warmup = _check_count("warmup", warmup, 0)
        if anytime_cost is not None and anytime is False:
            raise ValueError("anytime_cost is the cost anytime scores on: it cannot go with anytime=False")
        if anytime is None:
            anytime = self.anytime if anytime_cost is None else True
        if not isinstance(anytime, bool):
            raise TypeError(f"anytime must be a bool, got {type(anytime).__name__}")
        if not isinstance(repair_loops, bool):
            raise TypeError(f"repair_loops must be a bool, got {type(repair_loops).__name__}")
        history = self._check_history(history, steps)
        if len(tensors) != len(self._trailing):
            raise TypeError(f"{type(self).__name__} takes {len(self._trailing)} graph tensors, got {len(tensors)}")
        for i, t in enumerate(tensors):
            if t is None:
                raise KeyError(f"{type(self).__name__}: input {i} of the graph batch is missing")
        lead, flat = self.flatten_graphs(tensors)
        if anytime_cost is not None:
            anytime_cost = self._check_anytime_cost(anytime_cost, tensors[3], flat[3])
        solve = (steps == "auto" and self.converges and history is False and not warmup and not anytime
                 and not torch.is_grad_enabled())
        solved = self._solve(*flat) if solve else None
        if solved is not None:  # the fixed point at once, as inference wants it
            v, lg, self.last_steps = solved  # its greedy policy never circles: nothing to repair
            outs = (v, v.unsqueeze(1), lg, lg.unsqueeze(1))
        else:
            outs = self._drive(self._iterate(*flat), flat, steps, history, warmup, anytime, repair_loops, anytime_cost)
        if len(lead) == 1:
            return outs
        return tuple(o.reshape(*lead, *o.shape[1:]) for o in outs)

    def flatten_graphs(self, tensors) -> tuple[torch.Size, list[torch.Tensor]]:
        """The leading batch shape (the goal's) and the graph tensors with it flattened to one dimension."""
        lead = tensors[5].shape  # the goal: one per graph
        graphs = lead.numel()  # also right for tensors without elements (no positions: pos_dim=0)
        return lead, [t.reshape(graphs, *t.shape[t.dim() - n :]) for t, n in zip(tensors, self._trailing)]

    @staticmethod
    def _check_anytime_cost(cost, nbr_mask: torch.Tensor, flat_mask: torch.Tensor) -> torch.Tensor:
        """``anytime_cost`` flattened like the graph tensors, checked: the shape of ``nbr``, finite and >= 0 on
        real slots."""
        if not isinstance(cost, torch.Tensor) or not cost.is_floating_point():
            raise TypeError("anytime_cost must be a float tensor shaped like ('graph', 'nbr'), "
                            f"got {type(cost).__name__}"
                            + (f" of {cost.dtype}" if isinstance(cost, torch.Tensor) else ""))
        if cost.shape != nbr_mask.shape:
            raise ValueError(f"anytime_cost must have the shape of ('graph', 'nbr') {tuple(nbr_mask.shape)}, "
                             f"got {tuple(cost.shape)}")
        cost = cost.reshape(flat_mask.shape)
        real = cost[flat_mask]
        if not bool(torch.isfinite(real).all()) or bool((real < 0).any()):
            raise ValueError("anytime_cost must be finite and >= 0 on every real slot")
        return cost

    @staticmethod
    def _check_history(history, steps: Steps) -> bool | frozenset:
        if isinstance(history, bool):
            return history
        if isinstance(history, (str, bytes)) or not hasattr(history, "__iter__"):
            raise TypeError(f"history must be a bool or a collection of step numbers, got {type(history).__name__}")
        keep = frozenset(_check_count("history entry", t, 1) for t in history)
        if not keep:
            raise ValueError("history must name at least one step")
        if steps == "auto" or max(keep) > steps:
            raise ValueError(f"history names step {max(keep)}, but the call runs {steps} steps")
        return keep

    def _drive(self, it: Iterator, flat: list, steps: Steps, history: bool | frozenset, warmup: int, anytime: bool,
               repair: bool = False, anytime_cost: torch.Tensor | None = None):
        if warmup:
            with torch.no_grad():
                for _ in range(warmup):
                    next(it)
        _, node_mask, nbr, nbr_mask, edge_cost, goal = flat[:6]
        if steps == "auto" and self.converges:
            k0, cap, patience = 1, max(1, int(node_mask.sum(1).max()) + 1), 0
        elif steps == "auto":
            k0, cap, patience = self.auto.bounds(hop_eccentricity(nbr, nbr_mask, node_mask, goal))
        else:
            k0, cap, patience = steps, steps, 0
        scored = edge_cost if anytime_cost is None else anytime_cost.to(edge_cost.dtype)
        keeper = AnytimeKeeper(nbr, nbr_mask, scored, goal) if anytime else None
        values, logits, policy, settled, previous = [], [], None, 0, None
        to_fixed_point = steps == "auto" and self.converges
        for t in range(1, cap + 1):
            v, lg = next(it)
            fixed = to_fixed_point and previous is not None and torch.equal(v, previous)
            previous = v if to_fixed_point else None
            if keeper is not None:
                v, lg, improved = keeper.update(v, lg)
            if history is True or (history is False and t == 1) or (not isinstance(history, bool) and t in history):
                values.append(v)
                logits.append(lg)
            elif history is False:
                values[0], logits[0] = v, lg
            if patience:
                if keeper is not None:  # settled: the kept policy's cost has stopped falling
                    settled = 0 if improved else settled + 1
                else:  # settled: the greedy policy has stopped changing
                    greedy = lg.argmax(-1)
                    settled = settled + 1 if policy is not None and torch.equal(greedy, policy) else 0
                    policy = greedy
                if t >= k0 and settled >= patience:
                    break
            if fixed:
                break
        self.last_steps = t
        if repair:  # after the loop: the steps run and the keeper's choices are those of an unrepaired call
            last = logits[-1] is lg
            logits = [repair_loops(nbr, nbr_mask, goal, x) for x in logits]
            lg = logits[-1] if last else repair_loops(nbr, nbr_mask, goal, lg)
        return v, torch.stack(values, 1), lg, torch.stack(logits, 1)

    def _solve(self, *tensors: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, int] | None:
        """The outputs at the fixed point, computed at once: ``(value [B, N], logits [B, N, K], steps)``, or ``None``.

        A core that :attr:`converges` may solve its fixed point directly (GrMPN-BF: Dijkstra on its learned
        costs); :meth:`forward` asks for it only where nothing but the fixed point is wanted (``steps="auto"``,
        ``history=False``, no warm-up, no anytime, no gradient). ``steps`` is the number of steps the iteration
        would have run. The default solves nothing, and the iteration runs.
        """
        return None

    def _iterate(self, *tensors: torch.Tensor) -> Iterator[tuple[torch.Tensor, torch.Tensor]]:  # pragma: no cover
        """Encode the graph now; return an iterator of ``(value [B, N], logits [B, N, K])`` after each step.

        The encoding runs in the call, not at the first ``next``, so that it keeps its gradient
        when the first steps run as a warm-up without one.
        """
        raise NotImplementedError


class PlannerModule(TensorDictModule):
    """A :class:`~tensordict.nn.TensorDictModule` around a :class:`PlannerCore`.

    ``steps`` is an attribute (the core's default) and a call-time keyword, ``net(gb, steps=30)`` or
    ``net(gb, steps="auto")``; so is ``anytime`` (keep the best move found so far at every node), and
    ``repair_loops`` a call-time keyword (default off: send circling walks to the goal), and ``anytime_cost``
    (the ``[B, N, K]`` costs anytime scores on instead of the given ones).
    ``history=False`` (keep only the last step's outputs) and ``warmup=n`` (run ``n`` steps without
    gradient first) are call-time keywords. :attr:`last_steps` is the number of steps
    the last call returned.
    """

    def __init__(self, core: PlannerCore, in_keys: Sequence = GRAPH_IN_KEYS, out_keys: Sequence = PLANNER_OUT_KEYS):
        super().__init__(core, in_keys=list(in_keys), out_keys=list(out_keys))

    @property
    def steps(self) -> Steps:
        """Default number of processing steps ``k`` (an int or ``"auto"``); set it to change later calls."""
        return self.module.steps

    @steps.setter
    def steps(self, value: Steps) -> None:
        self.module.steps = value

    @property
    def anytime(self) -> bool:
        """Default of the ``anytime`` keyword: keep the best move any step proposed (exact policy costs)."""
        return self.module.anytime

    @anytime.setter
    def anytime(self, value: bool) -> None:
        self.module.anytime = value

    @property
    def last_steps(self) -> int | None:
        """How many processing steps the last call returned the outputs of (``None`` before any call)."""
        return self.module.last_steps
