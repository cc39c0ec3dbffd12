r"""GrMPN-BF (ours): a GrMPN whose processing step is the Bellman backup itself, over learned edge costs.

The encoders learn a positive cost for every edge; the processor is value iteration on those costs,
with the max over out-neighbours that the Bellman equation has, and no learned update in the loop:

.. math::
    h_i &= f_h(u_i), \qquad
    \hat c_{ij} = \frac{c_{ij}}{\bar c}\, \exp\!\big(\rho \tanh f_c([\,w_{ij},\, h_i,\, h_j\,])\big) \\
    V^{(0)}_i &= -M\ (i \ne g), \qquad V^{(t)}_g = 0, \qquad
    V^{(t)}_i = \max\Big(-M,\ \max_{j \in \mathcal N(i)} \big(V^{(t-1)}_j - \hat c_{ij}\big)\Big) \\
    \ell^{(t)}_{ij} &= \big(V^{(t-1)}_j - \hat c_{ij}\big) / \tau

:math:`u` are the node inputs and :math:`w` the edge inputs (:mod:`~torchrl_grmpn.modules.inputs`); where
the cost lives in what the planner observes, :math:`u` and :math:`w` also hold the observed node and edge
features, and ``perception_layers`` rounds of neighbourhood aggregation refine :math:`h` before the cost MLP
(:mod:`~torchrl_grmpn.modules.features`). Positions and costs enter in
units of the graph's mean edge cost :math:`\bar c` (:func:`~torchrl_grmpn.modules.ops.mean_edge_cost`),
so nothing the network sees grows with the graph; ``node_inputs="config"`` and ``"position"`` see the raw
configurations, for costs that depend on where a node is (a joint angle, a region of the plane).
:math:`\rho` bounds how far a learned cost may stray from the given one (a factor :math:`e^{\pm\rho}`;
``cost_range=None`` drops the bound, :math:`\hat c_{ij} = (c_{ij}/\bar c)\, e^{f_c}`, for costs that grow
exponentially with an input and must extrapolate past the training range),
:math:`\tau` is a learned temperature, and
:math:`M = n\,\max \hat c + 1` (``n`` real nodes, no gradient) is below the value of any simple path, so
:math:`V_i = -M` means "no path found yet" and a node with a found path always prefers it.

Why this shape. Every :math:`\hat c \ge 0` (zero only where the given cost is), and :math:`V^{(0)}` is
below the fixed point, so the values
rise monotonically and reach the exact fixed point :math:`V^*` (the negated shortest-path cost under
:math:`\hat c`) after as many steps as the longest of those paths has hops, at most :math:`n - 1`; after
that no step changes anything. More steps never make this planner worse, on a graph of any size, and
``steps="auto"`` runs it exactly to its fixed point (:attr:`PlannerCore.converges`). What is learned is
the cost model: imitation (cross-entropy of the expert's move under :math:`\ell`) fits :math:`\hat c`
so that the shortest paths under it are the expert's, which is learning to plan as inverse optimal
control. Where the expert's cost is the given edge cost, the best it can do is recover Dijkstra
(:math:`f_c` constant); where the expert's cost depends on what the nodes and edges look like, it has to
learn that dependence, and then plans on larger graphs with it. It trains on its fixed point alone, with
Boltzmann targets over the expert's excess costs (:data:`torchrl_grmpn.objectives.BELLMAN_LOSS`), which the
true costs fit exactly; one-hot targets would reward distorting the costs to break the expert's ties.

Ties. Across a zero-cost edge (duplicate points) both ends have the same value, so both may find the
other among their best moves and a greedy walk would circle. Every node therefore keeps Bellman-Ford's
predecessor, the best slot of the last step at which its value *strictly* rose,

.. math::
    p^{(t)}_i = \begin{cases} \arg\max_k q^{(t)}_{ik} & V^{(t)}_i > V^{(t-1)}_i \\
    p^{(t-1)}_i & \text{otherwise,} \end{cases}

and its logit is raised by one ulp (:func:`~torchrl_grmpn.modules.fixed_point.prefer_slot`), which decides exact ties
and nothing else: :math:`q_{ip_i}` is always a largest :math:`q_{ik}` (the values only rise), so the arg-max is the
predecessor, the values and the loss are those without the raise. The predecessor graph has no cycle at
any step :math:`t`: along a kept move :math:`i \to j`, set at step :math:`t_i`,
:math:`V^{(t)}_i = V^{(t_i-1)}_j - \hat c_{ij} \le V^{(t_i-1)}_j \le V^{(t)}_j` (rounding is monotone),
so around a cycle all these are equal, :math:`V^{(t_i-1)}_j = V^{(t)}_j`, i.e. :math:`j` last rose
before :math:`i` did, :math:`t_j < t_i`, which cannot hold all the way round. At the fixed point the
greedy walk therefore reaches the goal from every node that can reach it, whatever ties the costs have.
"""
from __future__ import annotations

import math

import torch
from torch import nn

from torchrl_grmpn.modules.base import GRAPH_IN_KEYS, PlannerCore, PlannerModule
from torchrl_grmpn.modules.features import (
    Perception,
    check_scan_positions,
    feature_count,
    feature_edge_dim,
    feature_edge_inputs,
    observed_keys,
    observed_trailing,
    parse_feature_inputs,
    split_observed,
)
from torchrl_grmpn.modules.fixed_point import bellman_fixed_point, prefer_slot
from torchrl_grmpn.modules.inputs import edge_input_dim, edge_inputs, node_input_dim, node_inputs
from torchrl_grmpn.modules.mlp import MLP
from torchrl_grmpn.modules.ops import flat_index, gather_nodes, mean_edge_cost

__all__ = ["BellmanGrMPN", "BellmanGrMPNCore", "learned_edge_costs", "COST_INITS"]

#: how the cost correction starts: zero (``"given"``: the given costs, Dijkstra's plan) or PyTorch's default
#: initialisation (``"random"``: costs off by random factors, an ablation of what imitation recovers)
COST_INITS = ("given", "random")

#: with ``cost_range=None`` the log-factor f_c is clamped here, only to keep costs finite in float32
_LOG_FACTOR_CAP = 30.0

#: node inputs that see the raw configurations, not positions in units of the mean edge cost
_RAW_INPUTS = ("config", "position")


def _positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 or not math.isfinite(value):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return float(value)


class BellmanGrMPNCore(PlannerCore):
    """The GrMPN-BF network on graph tensors (see :class:`BellmanGrMPN` for the arguments).

    Shapes:
        - **pos** ``[B, N, D]``, **node_mask** ``[B, N]``, **nbr**, **nbr_mask**, **edge_cost**
          ``[B, N, K]``, **goal** ``[B]`` (any extra leading batch dimensions are flattened)
        - **output**: ``value [B, N]`` (minus the learned cost-to-go, in the graph's units),
          ``values [B, k, N]``, ``logits [B, N, K]``, ``step_logits [B, k, N, K]``
    """

    converges = True

    def __init__(
        self,
        hidden: int = 16,
        steps: int | str = "auto",
        layers: int = 2,
        activation: str = "relu",
        pos_dim: int = 2,
        node_inputs: str = "goal",
        edge_inputs: str = "cost_rel",
        cost_range: float | None = 2.0,
        temperature: float = 0.5,
        cost_init: str = "given",
        node_features: int = 0,
        edge_features: int = 0,
        feature_inputs: str = "node",
        perception_layers: int = 0,
        perception: str = "mean",
    ) -> None:
        super().__init__(steps)
        if cost_init not in COST_INITS:
            raise ValueError(f"cost_init must be one of {COST_INITS}, got {cost_init!r}")
        if isinstance(hidden, bool) or not isinstance(hidden, int) or hidden < 1:
            raise ValueError(f"hidden must be a positive int, got {hidden!r}")
        if isinstance(pos_dim, bool) or not isinstance(pos_dim, int) or pos_dim < 0:
            raise ValueError(f"pos_dim must be a non-negative int, got {pos_dim!r}")
        self.pos_dim, self.node_mode, self.edge_mode = pos_dim, node_inputs, edge_inputs
        self.node_features = feature_count("node_features", node_features)
        self.edge_features = feature_count("edge_features", edge_features)
        self.feature_modes = parse_feature_inputs(feature_inputs)
        check_scan_positions(self.feature_modes, pos_dim)
        self._trailing = PlannerCore._trailing + observed_trailing(node_features, edge_features)
        self.cost_range = None if cost_range is None else _positive("cost_range", cost_range)
        node_in = node_input_dim(node_inputs, pos_dim) + node_features * ("node" in self.feature_modes)
        edge_in = edge_input_dim(edge_inputs, pos_dim) + feature_edge_dim(self.feature_modes, node_features,
                                                                          edge_features)
        self.encode_node = MLP(node_in, hidden, hidden, layers, activation)
        self.perception = Perception(hidden, perception_layers, layers, activation, perception, edge_dim=edge_in)
        self.edge_cost_net = MLP(edge_in + 2 * hidden, 1, hidden, layers, activation)
        if cost_init == "given":  # learning starts from the given costs: Dijkstra's plan
            nn.init.zeros_(self.edge_cost_net[-1].weight)
            nn.init.zeros_(self.edge_cost_net[-1].bias)
        self.log_temperature = nn.Parameter(torch.tensor(math.log(_positive("temperature", temperature))))

    @property
    def uses_positions(self) -> bool:
        """Whether the inputs read ``("graph", "pos")``; a model that does not plans on graphs with or without
        coordinates, of any dimension (``node_inputs="goal"`` with ``edge_inputs="cost"`` or ``"ones"``)."""
        return self.node_mode != "goal" or self.edge_mode not in ("cost", "ones")

    def edge_costs(
        self, pos, node_mask, nbr, nbr_mask, edge_cost, goal, *observed
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The learned costs :math:`\\hat c` ``[B, N, K]`` (in units of :math:`\\bar c`) and :math:`\\bar c` ``[B]``.

        ``observed`` holds ``("graph", "x")`` when the model has ``node_features``, then ``("graph", "edge_attr")``
        when it has ``edge_features``.
        """
        if pos.shape[-1] != self.pos_dim and self.uses_positions:
            raise ValueError(f"('graph', 'pos') has {pos.shape[-1]} coordinates but the model was built with "
                             f"pos_dim={self.pos_dim}")
        x, edge_attr = split_observed(observed, self.node_features, self.edge_features, nbr.shape)
        pos = pos if pos.is_floating_point() else pos.float()
        unit = mean_edge_cost(edge_cost, nbr_mask).to(pos.dtype)
        scaled, cost = pos / unit.view(-1, 1, 1), edge_cost.to(pos.dtype) / unit.view(-1, 1, 1)
        index = flat_index(nbr)
        u = node_inputs(self.node_mode, pos if self.node_mode in _RAW_INPUTS else scaled, goal)
        if x is not None and "node" in self.feature_modes:
            u = torch.cat([u, x], -1)
        w = edge_inputs(self.edge_mode, scaled, cost, index)
        if self.node_features or self.edge_features:
            given = edge_cost.to(pos.dtype)
            feat = feature_edge_inputs(self.feature_modes, x, edge_attr, given, unit, index, pos)
            w = torch.cat([w, feat.to(w.dtype)], -1)
        h = self.perception(self.encode_node(u), nbr, nbr_mask, index, w)
        # f_c runs on the real slots only, its first layer split as W [w, h_i, h_j] = W_w w + W_i h_i + W_j h_j:
        # the node terms are computed per node (N rows, not N K) and gathered
        first, H = self.edge_cost_net[0], h.shape[-1]
        F = w.shape[-1]
        b, i, k = nbr_mask.nonzero(as_tuple=True)
        j = nbr[b, i, k]
        node_i = nn.functional.linear(h, first.weight[:, F:F + H], first.bias)
        node_j = nn.functional.linear(h, first.weight[:, F + H:])
        z = nn.functional.linear(w[b, i, k], first.weight[:, :F]) + node_i[b, i] + node_j[b, j]
        for layer in list(self.edge_cost_net)[1:]:
            z = layer(z)
        z = z.squeeze(-1)
        factor = torch.exp(z.clamp(-_LOG_FACTOR_CAP, _LOG_FACTOR_CAP) if self.cost_range is None
                           else self.cost_range * torch.tanh(z))
        costs = torch.zeros_like(cost)
        costs[b, i, k] = cost[b, i, k].clamp_min(0) * factor
        return costs, unit

    @staticmethod
    def _floor(costs: torch.Tensor, node_mask: torch.Tensor) -> torch.Tensor:
        """:math:`-M` ``[B, 1]``, below the value of every simple path of the graph (no gradient)."""
        with torch.no_grad():
            return -(node_mask.sum(1).to(costs.dtype) * costs.flatten(1).amax(1) + 1.0).view(-1, 1)

    def _solve(self, pos, node_mask, nbr, nbr_mask, edge_cost, goal, *observed):
        """The fixed point by Dijkstra on :math:`\\hat c`
        (:func:`~torchrl_grmpn.modules.fixed_point.bellman_fixed_point`).

        Values are those of the iteration to float rounding; the slot of Dijkstra's acyclic optimal move is
        lifted just above the node's largest logit (:func:`~torchrl_grmpn.modules.fixed_point.prefer_slot`), so
        the greedy policy is that move, optimal under :math:`\\hat c`, and never circles.
        """
        costs, unit = self.edge_costs(pos, node_mask, nbr, nbr_mask, edge_cost, goal, *observed)
        dist, action, steps = bellman_fixed_point(costs, nbr, nbr_mask, node_mask, goal)
        floor = self._floor(costs, node_mask)
        v = torch.where(torch.isfinite(dist), -dist, floor.double()).to(costs.dtype)
        q = gather_nodes(v, flat_index(nbr), nbr.shape) - costs
        logits = prefer_slot((q / self.log_temperature.exp()).masked_fill(~nbr_mask, float("-inf")), action)
        return v * unit.view(-1, 1) * node_mask.to(costs.dtype), logits, steps

    def _iterate(self, pos, node_mask, nbr, nbr_mask, edge_cost, goal, *observed):
        B, N, K = nbr.shape
        costs, unit = self.edge_costs(pos, node_mask, nbr, nbr_mask, edge_cost, goal, *observed)
        index = flat_index(nbr)
        floor = self._floor(costs, node_mask)
        is_goal = torch.nn.functional.one_hot(goal, N).bool()
        scale = unit.view(B, 1) * node_mask.to(costs.dtype)
        temperature = self.log_temperature.exp()

        zero = torch.zeros_like(floor)

        def iterate():
            v = torch.where(is_goal, zero, floor).expand(B, N)
            pred = torch.full((B, N), -1, dtype=torch.long, device=nbr.device)  # no move kept yet
            while True:
                q = gather_nodes(v, index, nbr.shape) - costs  # finite on empty slots too: no NaN gradient
                best, arg = q.masked_fill(~nbr_mask, float("-inf")).max(-1)
                new = torch.where(is_goal, zero, torch.maximum(floor, best))
                with torch.no_grad():  # Bellman-Ford's predecessor: the move of the last strict improvement
                    pred = torch.where((new > v) & ~is_goal, arg, pred)
                v = new
                yield v * scale, prefer_slot((q / temperature).masked_fill(~nbr_mask, float("-inf")), pred)

        return iterate()


def learned_edge_costs(net: "BellmanGrMPN", gb) -> torch.Tensor:
    """The edge costs a trained GrMPN-BF plans with, in the graph's units, ``[B, N, K]`` (0 on empty slots).

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 3.0], goal=2, pos=[[0, 0], [1, 0], [4, 0]])
        >>> learned_edge_costs(BellmanGrMPN(), g).shape
        torch.Size([1, 3, 1])
    """
    lead, flat = net.module.flatten_graphs([gb.get(key) for key in net.in_keys])
    costs, unit = net.module.edge_costs(*flat)
    return (costs * unit.view(-1, 1, 1)).reshape(*lead, *costs.shape[1:])


class BellmanGrMPN(PlannerModule):
    """GrMPN-BF (ours): value iteration over learned edge costs, as a :class:`~tensordict.nn.TensorDictModule`.

    Reads the graph keys of a graph batch and writes ``"value"`` ``[B, N]``, ``"values"`` ``[B, k, N]``,
    ``"logits"`` ``[B, N, K]`` and ``"step_logits"`` ``[B, k, N, K]``, like every planner of the package;
    the update rule is in :mod:`~torchrl_grmpn.modules.bellman`.

    Args:
        hidden: width of the node encoding and of the cost MLP.
        steps: default number of processing steps: ``"auto"`` (run to the fixed point, at most one step
            per node) or a positive int.
        layers, activation: of the MLPs.
        pos_dim: width ``D`` of ``("graph", "pos")``.
        node_inputs: what the node encoder sees (:mod:`~torchrl_grmpn.modules.inputs`); ``"goal"``
            (the goal flag) keeps the costs free of where the goal is.
        edge_inputs: what the cost MLP sees of an edge, besides both nodes' encodings.
        cost_range: :math:`\\rho`, a learned cost lies within :math:`e^{\\pm\\rho}` of the given one; ``None``
            leaves the log-factor unbounded, :math:`\\hat c = c\\, e^{f_c}` (clamped at :math:`e^{\\pm 30}` for float
            safety), so that a cost that grows exponentially with an input (Tobler's time with the slope)
            extrapolates past the inputs training saw instead of saturating.
        temperature: initial :math:`\\tau` of the slot logits.
        cost_init: ``"given"`` (the cost correction starts at zero: the planner starts as Dijkstra on the
            given costs) or ``"random"`` (default initialisation: an ablation).
        node_features: width ``F`` of the observed node features ``("graph", "x")`` it reads (0: none).
        edge_features: width ``F'`` of the observed edge features ``("graph", "edge_attr")`` it reads (0: none).
        feature_inputs: what of the node features enters (:mod:`~torchrl_grmpn.modules.features`):
            ``"node"`` (into the node encoder), ``"diff"`` / ``"rate"`` (their change along an edge, per unit of
            given cost for ``"rate"``), ``"scan"`` (range scans turned into each edge's frame), joined with ``+``.
        perception_layers: rounds of neighbourhood aggregation over the node encodings before the cost MLP
            (:class:`~torchrl_grmpn.modules.features.Perception`), for costs that depend on a neighbourhood.
        perception: how a round pools the neighbours: ``"mean"``, ``"attention"`` (weights from the node
            encodings, so a node listens to the neighbours that look like it) or ``"message"`` (a message per
            edge from both ends' encodings and the edge's inputs, so a node tells a neighbour across a boundary
            from one inside its patch).

    Examples:
        >>> import torchrl_grmpn as tg
        >>> path = tg.graphs.from_edge_list([[i, i + 1] for i in range(9)], cost=[1.0] * 9, goal=9, directed=False)
        >>> net = BellmanGrMPN(pos_dim=0, edge_inputs="cost")   # a graph without coordinates
        >>> out = net(path)   # steps="auto": to the fixed point
        >>> net.last_steps    # 9 hops carry the goal's value to node 0; one more step changes nothing
        10
        >>> moves = path["graph", "nbr"].gather(-1, out["logits"].argmax(-1, keepdim=True)).squeeze(-1)
        >>> moves[0, :9].tolist()   # from every node, on to the next one: the only way to 9
        [1, 2, 3, 4, 5, 6, 7, 8, 9]
        >>> torch.equal(net(path, steps=40)["value"], out["value"])   # past the fixed point nothing changes
        True
    """

    def __init__(
        self,
        hidden: int = 16,
        steps: int | str = "auto",
        layers: int = 2,
        activation: str = "relu",
        pos_dim: int = 2,
        node_inputs: str = "goal",
        edge_inputs: str = "cost_rel",
        cost_range: float | None = 2.0,
        temperature: float = 0.5,
        cost_init: str = "given",
        node_features: int = 0,
        edge_features: int = 0,
        feature_inputs: str = "node",
        perception_layers: int = 0,
        perception: str = "mean",
    ) -> None:
        core = BellmanGrMPNCore(hidden, steps, layers, activation, pos_dim, node_inputs, edge_inputs, cost_range,
                                temperature, cost_init, node_features, edge_features, feature_inputs,
                                perception_layers, perception)
        super().__init__(core, in_keys=GRAPH_IN_KEYS + observed_keys(node_features, edge_features))
