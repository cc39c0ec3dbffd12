r"""Transforms for :class:`~torchrl_grmpn.envs.GraphPlanningEnv`: node features, label hiding, planners.

* :class:`NodeFeatures` writes per-node input features (goal / current-node indicators, positions,
  offsets to the goal) into ``("graph", "x")``.
* :class:`HideExpert` removes the expert labels (and anything else named) from what a policy sees.
* :class:`PlannerTransform` runs a planner module on the observation graph and writes its value map,
  its slot logits and the logits of the current node's slots into the observation.
"""
from __future__ import annotations

from typing import Sequence

import torch
from tensordict import NestedKey, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.data.tensor_specs import Composite, Unbounded
from torchrl.envs.transforms import ExcludeTransform, ModuleTransform, Transform

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.envs.planning import NODE, _row

__all__ = ["NodeFeatures", "HideExpert", "PlannerTransform", "NODE_FEATURES"]

#: the features :class:`NodeFeatures` knows, with their width (``D`` = position dimension)
NODE_FEATURES = ("goal", "current", "pos", "goal_offset", "goal_distance")


def _width(name: str, D: int) -> int:
    return D if name in ("pos", "goal_offset") else 1


class NodeFeatures(Transform):
    r"""Write per-node features ``("graph", "x")`` [*B, N, F] from the graph, the goal and the current node.

    For node :math:`i` with position :math:`p_i`, goal :math:`g` and current node :math:`s`, the
    feature vector concatenates, in the order given:

    .. math::
        \text{goal}: [i = g], \quad \text{current}: [i = s], \quad \text{pos}: p_i, \quad
        \text{goal\_offset}: p_i - p_g, \quad \text{goal\_distance}: \lVert p_i - p_g \rVert_2 .

    Padded nodes get zeros.

    Args:
        features: names among :data:`NODE_FEATURES` (default ``("goal", "pos")``, the GrMPN input).
        out_key: where to write the features.

    Shapes:
        - **output**: ``out_key`` [*B, N, F] with ``F`` the sum of the widths (1, 1, D, D, 1).

    Examples:
        >>> import torchrl_grmpn as tg
        >>> from torchrl.envs import TransformedEnv
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 1.0], goal=2, pos=[[0.0], [1.0], [2.0]])
        >>> base = tg.envs.GraphPlanningEnv(g, batch_size=[1], seed=0)
        >>> env = TransformedEnv(base, NodeFeatures(("goal", "goal_offset")))
        >>> env.reset()["graph", "x"][0].tolist()
        [[0.0, -2.0], [0.0, -1.0], [1.0, 0.0]]
    """

    def __init__(self, features: Sequence[str] = ("goal", "pos"), out_key: NestedKey = ("graph", "x")) -> None:
        features = tuple(features)
        bad = [f for f in features if f not in NODE_FEATURES]
        if not features or bad:
            raise ValueError(f"features must be a non-empty subset of {NODE_FEATURES}, got {features}")
        super().__init__(in_keys=[K.POS, K.NODE_MASK, K.GOAL, NODE], out_keys=[out_key])
        self.features = features

    def features_of(self, td: TensorDictBase) -> torch.Tensor:
        """The feature tensor ``[*B, N, F]`` of an observation TensorDict."""
        pos, node_mask, goal = td.get(K.POS), td.get(K.NODE_MASK), td.get(K.GOAL)
        N = pos.shape[-2]
        ar = torch.arange(N, device=pos.device)
        goal_pos = _row(pos, goal).unsqueeze(-2)
        parts = []
        for name in self.features:
            if name == "goal":
                parts.append((ar == goal.unsqueeze(-1)).to(pos.dtype).unsqueeze(-1))
            elif name == "current":
                parts.append((ar == td.get(NODE).unsqueeze(-1)).to(pos.dtype).unsqueeze(-1))
            elif name == "pos":
                parts.append(pos)
            elif name == "goal_offset":
                parts.append(pos - goal_pos)
            else:
                parts.append(torch.linalg.vector_norm(pos - goal_pos, dim=-1, keepdim=True))
        x = torch.cat(parts, -1)
        return x * node_mask.unsqueeze(-1).to(x.dtype)

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        next_tensordict.set(self.out_keys[0], self.features_of(next_tensordict))
        return next_tensordict

    forward = _call

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        if self.out_keys[0] in observation_spec.keys(include_nested=True):
            raise ValueError(
                f"the environment already observes {self.out_keys[0]!r} (the bank's own node features); "
                "give NodeFeatures another out_key, e.g. ('graph', 'features')"
            )
        pos = observation_spec[K.POS]
        D = pos.shape[-1]
        F = sum(_width(f, D) for f in self.features)
        observation_spec[self.out_keys[0]] = Unbounded(
            shape=(*pos.shape[:-1], F), dtype=pos.dtype, device=pos.device
        )
        return observation_spec


class HideExpert(ExcludeTransform):
    """Remove the expert labels (or any entries named) from the observations a policy sees.

    Unlike :class:`~torchrl.envs.transforms.ExcludeTransform`, a key may name a whole sub-TensorDict
    (``"expert"``) and a key the environment does not produce is ignored. The entries are removed
    from the observation and state specs alike (the environment's step does not need them).

    Examples:
        >>> import torchrl_grmpn as tg
        >>> from torchrl.envs import TransformedEnv
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 1.0], goal=2)
        >>> env = TransformedEnv(tg.envs.GraphPlanningEnv(g, batch_size=[1], expert=True), HideExpert())
        >>> "expert" in env.reset().keys()
        False
    """

    def __init__(self, *keys: NestedKey) -> None:
        super().__init__(*(keys or (K.EXPERT, "demo")))

    @staticmethod
    def _drop(spec: Composite, key: NestedKey) -> None:
        if key in spec.keys(include_nested=True):
            del spec[key]

    def transform_output_spec(self, output_spec: Composite) -> Composite:
        obs = output_spec["full_observation_spec"]
        for key in self.excluded_keys:
            self._drop(obs, key)
        return output_spec

    def transform_input_spec(self, input_spec: Composite) -> Composite:
        state = input_spec["full_state_spec"]
        if state is not None:
            for key in self.excluded_keys:
                self._drop(state, key)
        return input_spec


class PlannerTransform(ModuleTransform):
    r"""Run a planner module on the observation graph; write its value map and slot logits.

    The module sees the observation (flattened to one batch dimension, without its ``"expert"``
    entries, ``("expert","cost")`` included, nor its ``"demo"`` ones) and must write ``"value"``
    [B, N] and/or ``"logits"`` [B, N, K] (design §4). The transform writes

    .. math::
        V \to \texttt{value\_key}, \qquad
        \ell \to \texttt{logits\_key}\ (\ell_{ik} = V(\mathrm{nbr}_{ik}) \text{ when the module writes no logits}),
        \qquad \ell_{s,\cdot} \to \texttt{action\_logits\_key},

    with :math:`-\infty` on padded slots and :math:`s` the current node. ``action_logits`` is what a
    categorical actor over slots reads.

    Args:
        module: a ``TensorDictModuleBase`` (e.g. a GrMPN network) writing ``"value"``/``"logits"``.

    Keyword Args:
        value_key, logits_key, action_logits_key: where to write (``None`` skips an entry).
        every_step: recompute at every step (``True``) or once per reset, carrying the maps through
            the episode (``False``, default: the graph and the goal do not change within an
            episode; only ``action_logits`` is re-read at the new node).
        no_grad: run the module without gradients (default ``True``).
        steps: ``None`` (default) calls the module as it is; an int or ``"auto"`` calls a planner
            of this package as ``module(td, steps=steps, history=False)``: ``"auto"`` lets it choose
            its steps from the graph (:mod:`torchrl_grmpn.modules.steps`), and only its last step
            is kept.

    Shapes:
        - **value_key**: [*B, N]; **logits_key**: [*B, N, K]; **action_logits_key**: [*B, K].

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> from tensordict.nn import TensorDictModule
        >>> from torchrl.envs import TransformedEnv
        >>> from torchrl.envs.utils import check_env_specs
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2]], goal=2, pos=[[2.0], [1.0], [0.0]], directed=False)
        >>> planner = TensorDictModule(lambda pos: -pos.sum(-1), in_keys=[("graph", "pos")], out_keys=["value"])
        >>> env = TransformedEnv(tg.envs.GraphPlanningEnv(g, batch_size=[2], seed=0), PlannerTransform(planner))
        >>> check_env_specs(env)
        >>> env.reset()["planner", "value"][0].tolist()
        [-2.0, -1.0, -0.0]
    """

    def __init__(
        self,
        module: TensorDictModuleBase,
        *,
        value_key: NestedKey | None = ("planner", "value"),
        logits_key: NestedKey | None = ("planner", "logits"),
        action_logits_key: NestedKey | None = ("planner", "action_logits"),
        every_step: bool = False,
        no_grad: bool = True,
        steps: int | str | None = None,
    ) -> None:
        if not callable(module):
            raise TypeError(f"module must be a callable TensorDict module, got {type(module).__name__}")
        if value_key is None and logits_key is None and action_logits_key is None:
            raise ValueError("at least one of value_key, logits_key, action_logits_key must be given")
        super().__init__(module=module, no_grad=no_grad)
        self.value_key, self.logits_key, self.action_logits_key = value_key, logits_key, action_logits_key
        self.every_step = bool(every_step)
        if (steps is not None and steps != "auto"
                and (isinstance(steps, bool) or not isinstance(steps, int) or steps < 1)):
            raise ValueError(f"steps must be None, a positive int or 'auto', got {steps!r}")
        self.call_kwargs = {} if steps is None else {"steps": steps, "history": False}

    def _in_keys(self):
        return [K.POS, K.NODE_MASK, K.NBR, K.NBR_MASK, K.EDGE_COST, K.GOAL, NODE]

    def _out_keys(self):
        return [k for k in (self.value_key, self.logits_key, self.action_logits_key) if k is not None]

    def _plan(self, td: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor]:
        batch = td.batch_size
        hidden = td.exclude(K.EXPERT, "demo")  # labels, the hidden cost and demonstrations never reach a planner
        flat = hidden.reshape(-1) if td.batch_dims != 1 else hidden
        if flat.batch_dims == 0:
            flat = flat.unsqueeze(0)
        nbr, nbr_mask = flat.get(K.NBR), flat.get(K.NBR_MASK)
        with torch.no_grad() if self.no_grad else torch.enable_grad():
            out = self.module(flat.copy(), **self.call_kwargs)
        out = out if isinstance(out, TensorDictBase) else flat
        keys = out.keys(include_nested=True)
        if K.VALUE not in keys and K.LOGITS not in keys:
            raise ValueError("the planner module wrote neither 'value' [B, N] nor 'logits' [B, N, K]")
        value = out.get(K.VALUE) if K.VALUE in keys else None
        if K.LOGITS in keys:
            logits = out.get(K.LOGITS)
        else:
            logits = torch.gather(value, 1, nbr.flatten(1)).view_as(nbr)
        logits = logits.masked_fill(~nbr_mask, float("-inf"))
        if value is None:
            value = logits.max(-1).values
        N, Kk = nbr.shape[-2:]
        return value.reshape(*batch, N), logits.reshape(*batch, N, Kk)

    def _write(self, td: TensorDictBase, value: torch.Tensor, logits: torch.Tensor) -> TensorDictBase:
        if self.value_key is not None:
            td.set(self.value_key, value)
        if self.logits_key is not None:
            td.set(self.logits_key, logits)
        if self.action_logits_key is not None:
            td.set(self.action_logits_key, _row(logits, td.get(NODE)))
        return td

    def _call(self, tensordict: TensorDictBase) -> TensorDictBase:
        return self._write(tensordict, *self._plan(tensordict))

    forward = _call

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        cached = self.logits_key is not None and self.logits_key in tensordict.keys(include_nested=True)
        if self.value_key is not None:
            cached = cached and self.value_key in tensordict.keys(include_nested=True)
        if self.every_step or not cached:
            return self._call(next_tensordict)
        value = tensordict.get(self.value_key) if self.value_key is not None else None
        return self._write(next_tensordict, value, tensordict.get(self.logits_key))

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        nbr = observation_spec[K.NBR]
        *bs, N, Kk = nbr.shape
        dtype = observation_spec[K.EDGE_COST].dtype
        dev = nbr.device
        if self.value_key is not None:
            observation_spec[self.value_key] = Unbounded(shape=(*bs, N), dtype=dtype, device=dev)
        if self.logits_key is not None:
            observation_spec[self.logits_key] = Unbounded(shape=(*bs, N, Kk), dtype=dtype, device=dev)
        if self.action_logits_key is not None:
            observation_spec[self.action_logits_key] = Unbounded(shape=(*bs, Kk), dtype=dtype, device=dev)
        return observation_spec
