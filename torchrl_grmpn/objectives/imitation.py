"""Masked cross-entropy imitation of the Dijkstra expert, with deep supervision over processing steps."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import torch
from tensordict import TensorDict, TensorDictBase, TensorDictParams
from tensordict.nn import TensorDictModule, dispatch
from tensordict.utils import NestedKey
from torchrl.objectives.common import LossModule

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.demos import demo_slots
from torchrl_grmpn.graphs.expert import cost_through_slots
from torchrl_grmpn.graphs.hops import expert_hops
from torchrl_grmpn.modules.base import PlannerModule
from torchrl_grmpn.modules.ops import mean_edge_cost
from torchrl_grmpn.objectives.value_loss import check_value_scale, check_value_weight, scaled_cost_to_go_loss
from torchrl_grmpn.objectives.slot_losses import any_optimal_nll, masked_slot_nll, soft_slot_nll

__all__ = ["GrMPNImitationLoss", "masked_slot_nll", "any_optimal_nll", "BELLMAN_LOSS"]

#: the loss settings GrMPN-BF (:mod:`torchrl_grmpn.modules.bellman`) trains with: its fixed point supervised (no
#: per-step supervision) with Boltzmann targets over the expert's excess costs at 5% of the mean edge cost, which
#: the exact costs fit best; one-hot targets reward distorting the costs to break near-ties (docs/design.md)
BELLMAN_LOSS = {"deep_supervision": False, "target_temperature": 0.05, "temperature_unit": "edge"}

def _step_range(name: str, value, minimum: int) -> tuple[int, int] | None:
    """``None`` or a validated pair ``(lo, hi)`` with ``minimum <= lo <= hi``."""
    if value is None:
        return None
    try:
        lo, hi = (int(v) for v in value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be None or a pair (lo, hi) of ints, got {value!r}") from None
    if not minimum <= lo <= hi:
        raise ValueError(f"{name} must satisfy {minimum} <= lo <= hi, got {value!r}")
    return lo, hi


class GrMPNImitationLoss(LossModule):
    r"""Imitation loss of graph planners: cross-entropy of the expert's next-node slot.

    For every supervised node :math:`s` (a node on a demonstration trajectory in the paper's
    protocol, or every node that can reach the goal in the full-policy protocol) with expert slot
    :math:`a^*_s`, and for every processing step :math:`t = 1..k` whose slot logits
    :math:`\ell^{(t)}_{s,\cdot}` the planner writes,

    .. math::
        \mathcal{L} = \frac{1}{k} \sum_{t=1}^{k} \frac{1}{|S|} \sum_{s \in S}
            -\log \operatorname{softmax}_{j \in \mathcal{N}(s)}\big(\ell^{(t)}_{s,j}\big)_{a^*_s}

    where :math:`\mathcal{N}(s)` are the real out-neighbour slots (padded slots hold ``-inf``).
    With ``deep_supervision=False``, or when the planner does not write ``"step_logits"``, only the
    last step's ``"logits"`` are used (:math:`k = 1`). The supervised set :math:`S` is pooled over
    the whole batch (not averaged per graph).

    With ``horizon_mask=True``, step :math:`t` supervises only the nodes whose expert path has
    :math:`h(s) \le t` hops (:func:`~torchrl_grmpn.graphs.hops.expert_hops`): value information moves
    about one hop per step, so at step :math:`t` a farther node cannot know its move yet, and its
    label would only teach a guess. With :math:`M_t = \{s \in S : h(s) \le t\}`,

    .. math::
        \mathcal{L} = \frac{1}{\sum_t |M_t|} \sum_{t=1}^{k} \sum_{s \in M_t}
            -\log \operatorname{softmax}_{j \in \mathcal{N}(s)}\big(\ell^{(t)}_{s,j}\big)_{a^*_s},

    which is the loss above when no node is masked.

    With ``target_temperature=tau``, the target of node :math:`s` is no longer its expert slot but a
    Boltzmann distribution over the expert's own action values: with :math:`d` the expert's
    cost-to-go and :math:`\Delta_{sj} = c_{sj} + d_j - d_s \ge 0` the excess cost of moving to
    :math:`j`,

    .. math::
        p^*_{sj} = \frac{\exp(-\Delta_{sj} / \tau)}{\sum_{j' \in \mathcal{N}(s)} \exp(-\Delta_{sj'} / \tau)},
        \qquad -\log \operatorname{softmax}(\ell)_{a^*_s} \;\to\;
        -\textstyle\sum_j p^*_{sj} \log \operatorname{softmax}(\ell)_{j}.

    A move that costs :math:`\Delta \ll \tau` more than the best is then taught as almost as good
    as the best, and one that costs :math:`\Delta \gg \tau` more as wrong: the loss spends the
    model's capacity on the choices that change the path's cost rather than on near-ties (on the
    100-node Sparse test graphs a quarter of the nodes have a runner-up within 0.01 of the best
    cost-to-go). As :math:`\tau \to 0` the target is uniform over the optimal slots (the expert slot
    when it is the only one). It is an ablation setting: on Tables 2 and 3 it lowered Succ
    (docs/design.md).

    With ``train_steps=(lo, hi)``, each call draws :math:`k \sim \mathcal{U}\{lo, \dots, hi\}`
    (torch's global generator, so a seeded run repeats) and runs the planner for :math:`k` steps:
    weights shared across steps then learn an update that keeps improving past the default
    :math:`k`, so that more steps at test time (for example from the graph's hop diameter) help
    rather than hurt.

    With ``warmup_steps=(lo, hi)`` (progressive training, after Bansal et al., 2022), each call also
    draws :math:`n \sim \mathcal{U}\{lo, \dots, hi\}` and first runs :math:`n` steps without gradient
    (``warmup=n``), then supervises the :math:`k` steps after them as above, step :math:`t` counting as
    step :math:`n + t` for ``horizon_mask``. The update is then taught to improve, or keep, a state
    that iteration reached, not a state tied to a step index: what a planner needs to go on
    improving, or stay put, when it runs many more steps than it was trained with.

    With ``target="demo"`` the targets are recorded routes, not an expert: the supervised nodes are
    those with a demonstrated next node, :math:`S = \{s : \mathrm{next}(s) \ge 0\}` (``("demo",
    "next")``, :func:`~torchrl_grmpn.graphs.from_paths`), and :math:`a^*_s` is the slot leading to
    :math:`\mathrm{next}(s)`, so a planner trains with no cost and no expert label at all.

    With ``value_weight=lambda > 0`` the values are also taught the expert's cost-to-go, as ``"loss_value"``
    (:mod:`~torchrl_grmpn.objectives.value_loss`; the trainer sums every ``loss_*`` entry), at every supervised step
    (the last only without deep supervision), in mean edge costs or, ``value_scale="free"``, up to a factor per graph.

    The expert's cost. Where the batch holds ``("expert","cost")`` (a cost hidden from the planner),
    the Boltzmann targets' excess costs :math:`\Delta` and the ``"edge"`` temperature unit are in that
    cost, as the expert's labels are; otherwise in ``("graph","edge_cost")``.

    The returned ``"accuracy"`` is the detached fraction of supervised nodes whose arg-max slot of
    the final logits is optimal (any slot of ``("expert", "optimal")`` when present, ties
    included; otherwise the slot ``("expert", "action")``). ``"num_targets"`` is :math:`|S|`.

    Args:
        actor_network (TensorDictModule): a planner writing ``"logits"`` (and optionally
            ``"step_logits"``) from a graph batch: GrMPN, VIN, GPPN, GVIN, ...

    Keyword Args:
        nodes (str): ``"demo"`` (supervise ``("demo", "mask")`` nodes, the paper's protocol) or
            ``"all"`` (every real node with an expert action, the full-policy protocol).
            Default ``"demo"``.
        deep_supervision (bool): average over every step output (default ``True``).
        horizon_mask (bool): supervise step :math:`t` only at nodes at most :math:`t` expert hops from
            their goal (default ``False``). Needs ``deep_supervision=True``, a planner that writes
            ``"step_logits"`` and ``("expert", "dist")`` in the batch.
        train_steps (tuple of two ints, optional): the range ``(lo, hi)`` the number of
            processing steps of each call is drawn from; ``None`` (default) runs the planner's own
            ``k``. Needs a planner whose call takes ``steps=`` (every planner of this package).
        warmup_steps (tuple of two ints, optional): the range ``(lo, hi)``, ``0 <= lo <= hi``, of the
            number of steps run without gradient before the supervised ones; ``None`` (default)
            runs none. Needs a planner whose call takes ``warmup=``.
        temperature_unit (str): the unit of ``target_temperature``: ``"cost"`` (default, the graph's
            cost units) or ``"edge"`` (each graph's mean edge cost, so that one :math:`\tau` fits graphs
            drawn at any scale).
        target (str): ``"expert"`` (default: the expert's slot :math:`a^*_s`), ``"optimal"``
            (:func:`any_optimal_nll`: the log-probability of moving along any optimal slot of
            ``("expert", "optimal")``, so that ties are not broken as the expert's were) or ``"demo"``
            (the demonstrated moves of ``("demo", "next")``; needs ``nodes="demo"``, no expert labels).
        target_temperature (float, optional): the temperature :math:`\tau > 0` (in cost units) of
            Boltzmann targets over the expert's excess costs; ``None`` (default) supervises the
            expert's slot. Needs ``("expert", "dist")``, ``("graph", "edge_cost")``, ``("graph", "nbr")``
            and ``("graph", "nbr_mask")`` in the batch.
        value_weight (float): the weight :math:`\lambda \ge 0` of the value loss (default 0: none).
        value_scale (str): ``"edge"`` (default) or ``"free"`` (GrMPN-BF, whose costs have no fixed unit).

    Shapes:
        - **logits**: ``[B, N, K]``; **step_logits**: ``[B, k, N, K]``
        - **expert action**: ``[B, N]`` (``-1`` at the goal and at unreachable nodes)
        - **output**: scalars ``loss_imitation``, ``accuracy``, ``num_targets``

    Examples:
        >>> import torch
        >>> from torch import nn
        >>> from tensordict.nn import TensorDictModule
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [1, 0], [2, 1]], goal=2, cost=[1.0] * 4)
        >>> gb = tg.graphs.with_expert(tg.graphs.stack([g, g]))
        >>> class SlotScores(nn.Module):
        ...     def __init__(self, k):
        ...         super().__init__()
        ...         self.w = nn.Parameter(torch.zeros(k))
        ...     def forward(self, nbr_mask):
        ...         logits = self.w.expand(nbr_mask.shape).masked_fill(~nbr_mask, float("-inf"))
        ...         return logits
        >>> net = TensorDictModule(SlotScores(2), in_keys=[("graph", "nbr_mask")], out_keys=["logits"])
        >>> loss = GrMPNImitationLoss(net, nodes="all")
        >>> out = loss(gb)
        >>> sorted(out.keys())
        ['accuracy', 'loss_imitation', 'num_targets']
        >>> out["loss_imitation"].backward()
        >>> int(out["num_targets"])   # nodes 0 and 1 of both graphs (2 is the goal)
        4
    """

    @dataclass
    class _AcceptedKeys:
        """Configurable tensordict keys.

        Attributes:
            logits (NestedKey): last-step slot logits ``[B, N, K]``. Defaults to ``"logits"``.
            step_logits (NestedKey): per-step slot logits ``[B, k, N, K]``. Defaults to
                ``"step_logits"``.
            expert_action (NestedKey): expert slot ``[B, N]``. Defaults to ``("expert", "action")``.
            expert_optimal (NestedKey): every optimal slot ``[B, N, K]`` (for accuracy). Defaults to
                ``("expert", "optimal")``.
            demo_mask (NestedKey): demonstration nodes ``[B, N]``. Defaults to ``("demo", "mask")``.
            node_mask (NestedKey): real nodes ``[B, N]``. Defaults to ``("graph", "node_mask")``.
            expert_dist (NestedKey): cost-to-go ``[B, N]`` (``horizon_mask``). Defaults to ``("expert", "dist")``.
            nbr (NestedKey): out-neighbours ``[B, N, K]`` (``horizon_mask``, ``target_temperature``).
                Defaults to ``("graph", "nbr")``.
            nbr_mask (NestedKey): real slots ``[B, N, K]`` (``target_temperature``). Defaults to
                ``("graph", "nbr_mask")``.
            edge_cost (NestedKey): slot costs ``[B, N, K]`` (``target_temperature``). Defaults to
                ``("graph", "edge_cost")``.
            expert_cost (NestedKey): the expert's hidden slot costs ``[B, N, K]``, used instead of
                ``edge_cost`` where present. Defaults to ``("expert", "cost")``.
            demo_next (NestedKey): demonstrated next nodes ``[B, N]`` (``target="demo"``). Defaults to
                ``("demo", "next")``.
            values, goal (NestedKey): per-step values ``[B, k, N]`` and goal ``[B]`` (``value_weight``). Default
                ``"values"``, ``"goal"``.
        """

        logits: NestedKey = K.LOGITS
        step_logits: NestedKey = K.STEP_LOGITS
        expert_action: NestedKey = K.EXPERT_ACTION
        expert_optimal: NestedKey = K.EXPERT_OPTIMAL
        demo_mask: NestedKey = K.DEMO_MASK
        node_mask: NestedKey = K.NODE_MASK
        expert_dist: NestedKey = K.EXPERT_DIST
        nbr: NestedKey = K.NBR
        nbr_mask: NestedKey = K.NBR_MASK
        edge_cost: NestedKey = K.EDGE_COST
        expert_cost: NestedKey = K.EXPERT_COST
        demo_next: NestedKey = K.DEMO_NEXT
        values: NestedKey = K.VALUES
        goal: NestedKey = K.GOAL

    tensor_keys: _AcceptedKeys
    default_keys = _AcceptedKeys
    out_keys = ["loss_imitation", "accuracy", "num_targets"]

    actor_network: TensorDictModule
    actor_network_params: TensorDictParams
    target_actor_network_params: TensorDictParams

    def __init__(
        self,
        actor_network: TensorDictModule,
        *,
        nodes: Literal["demo", "all"] = "demo",
        deep_supervision: bool = True,
        horizon_mask: bool = False,
        train_steps: tuple[int, int] | None = None,
        target_temperature: float | None = None,
        warmup_steps: tuple[int, int] | None = None,
        target: Literal["expert", "optimal", "demo"] = "expert",
        temperature_unit: Literal["cost", "edge"] = "cost",
        value_weight: float = 0.0,
        value_scale: Literal["edge", "free"] = "edge",
    ) -> None:
        if not isinstance(actor_network, TensorDictModule) and not hasattr(actor_network, "in_keys"):
            raise TypeError(
                f"actor_network must be a TensorDictModule (with in_keys), got {type(actor_network).__name__}"
            )
        if nodes not in ("demo", "all"):
            raise ValueError(f"nodes must be 'demo' or 'all', got {nodes!r}")
        if temperature_unit not in ("cost", "edge"):
            raise ValueError(f"temperature_unit must be 'cost' or 'edge', got {temperature_unit!r}")
        if target not in ("expert", "optimal", "demo"):
            raise ValueError(f"target must be 'expert', 'optimal' or 'demo', got {target!r}")
        if target != "expert" and target_temperature is not None:
            raise ValueError(f"target={target!r} and target_temperature are two kinds of target; give one")
        if target == "demo" and nodes != "demo":
            raise ValueError("target='demo' supervises the nodes of ('demo', 'next') only; it needs nodes='demo'")
        if target == "demo" and horizon_mask:
            raise ValueError("horizon_mask counts expert hops; target='demo' has no expert labels")
        if horizon_mask and not deep_supervision:
            raise ValueError("horizon_mask=True masks the step outputs of deep supervision; "
                             "it needs deep_supervision=True")
        train_steps = _step_range("train_steps", train_steps, 1)
        warmup_steps = _step_range("warmup_steps", warmup_steps, 0)
        if target_temperature is not None:
            if isinstance(target_temperature, bool) or not isinstance(target_temperature, (int, float)):
                raise TypeError(f"target_temperature must be None or a positive number, got {target_temperature!r}")
            if not 0 < target_temperature < float("inf"):
                raise ValueError(f"target_temperature must be a positive finite number, got {target_temperature!r}")
            target_temperature = float(target_temperature)
        super().__init__()
        self.target_temperature = target_temperature
        self.target = target
        self.temperature_unit = temperature_unit
        self.train_steps = train_steps
        self.warmup_steps = warmup_steps
        self._in_keys = None
        self.nodes = nodes
        self.deep_supervision = bool(deep_supervision)
        self.horizon_mask = bool(horizon_mask)
        self.value_weight, self.value_scale = check_value_weight(value_weight, target), check_value_scale(value_scale)
        self.convert_to_functional(actor_network, "actor_network")

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        pass

    def _set_in_keys(self) -> None:
        if self.target == "demo":
            keys = [self.tensor_keys.demo_next, self.tensor_keys.nbr, self.tensor_keys.nbr_mask,
                    self.tensor_keys.node_mask, *self.actor_network.in_keys]
            self._in_keys = list(dict.fromkeys(keys))
            return
        keys = [self.tensor_keys.expert_action, self.tensor_keys.node_mask, *self.actor_network.in_keys]
        if self.nodes == "demo":
            keys.append(self.tensor_keys.demo_mask)
        if self.horizon_mask:
            keys += [self.tensor_keys.expert_dist, self.tensor_keys.nbr]
        if self.target == "optimal":
            keys.append(self.tensor_keys.expert_optimal)
        if self.target_temperature is not None or self.value_weight:
            keys += [self.tensor_keys.expert_dist, self.tensor_keys.nbr, self.tensor_keys.nbr_mask,
                     self.tensor_keys.edge_cost]
        if self.value_weight:
            keys.append(self.tensor_keys.goal)
        self._in_keys = list(dict.fromkeys(keys))

    def set_keys(self, **kwargs) -> None:
        super().set_keys(**kwargs)
        self._in_keys = None

    @property
    def in_keys(self):
        if self._in_keys is None:
            self._set_in_keys()
        return self._in_keys

    @in_keys.setter
    def in_keys(self, values):
        self._in_keys = values

    def target_slots(self, tensordict: TensorDictBase) -> torch.Tensor:
        """The target slot of every node ``[B, N]`` (long, -1 where none): the expert's, or the demonstrated one."""
        if self.target != "demo":
            return tensordict.get(self.tensor_keys.expert_action)
        nxt = tensordict.get(self.tensor_keys.demo_next, default=None)
        if nxt is None:
            raise KeyError(f"target='demo' needs {self.tensor_keys.demo_next!r} in the batch (tg.graphs.from_paths)")
        view = tensordict.empty()
        view.set(K.DEMO_NEXT, nxt)
        view.set(K.NBR, tensordict.get(self.tensor_keys.nbr))
        view.set(K.NBR_MASK, tensordict.get(self.tensor_keys.nbr_mask))
        return demo_slots(view)

    def target_mask(self, tensordict: TensorDictBase) -> torch.Tensor:
        """The supervised nodes ``[B, N]`` (bool) of a graph batch under this loss's protocol."""
        if self.target == "demo":
            return tensordict.get(self.tensor_keys.node_mask) & (self.target_slots(tensordict) >= 0)
        action = tensordict.get(self.tensor_keys.expert_action)
        mask = tensordict.get(self.tensor_keys.node_mask) & (action >= 0)
        if self.nodes == "demo":
            demo = tensordict.get(self.tensor_keys.demo_mask, default=None)
            if demo is None:
                raise KeyError(
                    f"nodes='demo' needs {self.tensor_keys.demo_mask!r} in the batch; "
                    "use nodes='all' for full-policy supervision"
                )
            mask = mask & demo
        return mask

    def soft_targets(self, tensordict: TensorDictBase) -> torch.Tensor:
        """The Boltzmann targets :math:`p^*` ``[B, N, K]`` over the expert's excess costs (see above).

        Slots that are padded or lead to a node that cannot reach the goal get 0; a node without any
        such slot (the goal, unreachable nodes) gets all zeros.
        """
        dist = tensordict.get(self.tensor_keys.expert_dist)
        get = tensordict.get
        cost = get(self.tensor_keys.expert_cost, default=None)  # the expert's own (hidden) cost, where given
        cost = get(self.tensor_keys.edge_cost) if cost is None else cost
        through = cost_through_slots(cost, get(self.tensor_keys.nbr), get(self.tensor_keys.nbr_mask), dist)
        ok = torch.isfinite(through) & torch.isfinite(dist).unsqueeze(-1)
        excess = torch.where(ok, through - dist.unsqueeze(-1), torch.zeros_like(through))
        tau = torch.as_tensor(self.target_temperature, dtype=excess.dtype, device=excess.device)
        if self.temperature_unit == "edge":  # in units of each graph's mean edge cost
            mean = mean_edge_cost(cost, get(self.tensor_keys.nbr_mask))
            tau = tau * mean.to(excess.dtype)[..., None, None]
        score = (-excess.clamp_min(0) / tau).masked_fill(~ok, float("-inf"))
        p = torch.softmax(score, -1)
        return torch.where(ok, p, torch.zeros_like(p))

    def _value_loss(self, tensordict: TensorDictBase, step_mask: torch.Tensor) -> torch.Tensor:
        """:mod:`~torchrl_grmpn.objectives.value_loss` over ``step_mask`` ``[B, k, N]``."""
        get = tensordict.get
        values = get(self.tensor_keys.values, default=None)
        values = values if values is None or step_mask.shape[1] != 1 else values[:, -1:]  # the last step's
        if values is None or values.shape != step_mask.shape:
            raise KeyError(f"value_weight > 0 needs the planner's {self.tensor_keys.values!r} [B, k, N] at every step")
        cost = get(self.tensor_keys.expert_cost, default=None)
        cost = get(self.tensor_keys.edge_cost) if cost is None else cost
        unit = mean_edge_cost(cost, get(self.tensor_keys.nbr_mask))
        dist, goal = get(self.tensor_keys.expert_dist), get(self.tensor_keys.goal)
        return scaled_cost_to_go_loss(self.value_scale, values, dist, goal, unit, step_mask)

    @dispatch
    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Run the planner on a graph batch and compute the imitation loss.

        Returns:
            a TensorDict with ``loss_imitation`` (differentiable), ``accuracy`` and ``num_targets``
            (detached).
        """
        tensordict = tensordict.copy()
        action = self.target_slots(tensordict)
        mask = self.target_mask(tensordict)
        call = {}
        if self.train_steps is not None:
            lo, hi = self.train_steps
            call["steps"] = int(torch.randint(lo, hi + 1, ()))
        offset = 0
        if self.warmup_steps is not None:
            lo, hi = self.warmup_steps
            offset = call["warmup"] = int(torch.randint(lo, hi + 1, ()))
        if not self.deep_supervision and isinstance(self.actor_network, PlannerModule):
            call["history"] = False  # only the last step is supervised: no [B, k, N, K] stack
        with self.actor_network_params.to_module(self.actor_network, preserve_module_state=False):
            tensordict = self.actor_network(tensordict, **call)
        logits = tensordict.get(self.tensor_keys.logits)
        step_logits = tensordict.get(self.tensor_keys.step_logits, default=None) if self.deep_supervision else None
        if self.horizon_mask and step_logits is None:
            raise KeyError(f"horizon_mask=True needs the planner's {self.tensor_keys.step_logits!r} (per-step logits)")
        count = mask.sum()
        denom = count.clamp_min(1).to(logits.dtype)
        soft = None if self.target_temperature is None else self.soft_targets(tensordict).to(logits.dtype)
        optimal = tensordict.get(self.tensor_keys.expert_optimal) if self.target == "optimal" else None
        if step_logits is not None:
            if optimal is not None:
                nll = any_optimal_nll(step_logits, optimal.unsqueeze(1))
            elif soft is None:
                nll = masked_slot_nll(step_logits, action.unsqueeze(1).expand(step_logits.shape[:-1]))
            else:
                nll = soft_slot_nll(step_logits, soft.unsqueeze(1))
            step_mask = mask.unsqueeze(1).expand(nll.shape)
            if self.horizon_mask:
                reach = torch.isfinite(tensordict.get(self.tensor_keys.expert_dist)) & mask
                hops = expert_hops(tensordict.get(self.tensor_keys.nbr), action, reach)
                step = torch.arange(offset + 1, offset + nll.shape[1] + 1, device=nll.device).view(1, -1, 1)
                step_mask = step_mask & (hops.unsqueeze(1) <= step)
            loss = (nll * step_mask).sum() / step_mask.sum().clamp_min(1).to(logits.dtype)
            if self.value_weight:
                value_loss = self.value_weight * self._value_loss(tensordict, step_mask)
        else:
            if self.value_weight:  # the last step's values ([B, 1, N] without deep supervision)
                value_loss = self.value_weight * self._value_loss(tensordict, mask.unsqueeze(1))
            if optimal is not None:
                nll = any_optimal_nll(logits, optimal)
            else:
                nll = masked_slot_nll(logits, action) if soft is None else soft_slot_nll(logits, soft)
            loss = (nll * mask).sum() / denom
        with torch.no_grad():
            pred = logits.argmax(-1)
            optimal = tensordict.get(self.tensor_keys.expert_optimal, default=None) if self.target != "demo" else None
            hit = pred == action if optimal is None else optimal.gather(-1, pred.unsqueeze(-1)).squeeze(-1)
            acc = (hit & mask).sum().to(logits.dtype) / denom
        out = TensorDict({"loss_imitation": loss, "accuracy": acc.detach(), "num_targets": count.detach()},
                         batch_size=[])
        if self.value_weight:
            out.set("loss_value", value_loss)
        self._clear_weakrefs(tensordict, out, "actor_network_params")
        return out
