r"""GrMPN: encode, ``k`` shared-weight message-passing steps, decode a value per node at every step.

.. math::
    h_i &= f_h(u_i), \qquad r_i = f_R([h_i, \mathbb 1_g(i)]), \qquad \hat e_{ij} = f_e(w_{ij}) \\
    (v^{(t)}, e^{(t)}) &= \mathrm{Step}\big(r, h, v^{(t-1)}, e^{(t-1)}, \hat e\big), \quad t = 1..k,
        \qquad v^{(0)} = 0,\; e^{(0)} = \hat e \\
    V^{(t)}_i &= f_{\mathrm{dec}}(v^{(t)}_i), \qquad
    \ell^{(t)}_{ik} = V^{(t)}_{\mathrm{nbr}(i,k)} \;(-\infty \text{ on padded or missing slots})

With ``readout="q"`` the slot logit also sees the edge it takes,
:math:`\ell^{(t)}_{ik} = V^{(t)}_{\mathrm{nbr}(i,k)} + u^\top \hat e_{ik}` (a learned linear term on the
encoded edge): a node value alone cannot rank neighbours reached through edges of different costs
(on a graph with non-uniform costs the optimal move maximises :math:`-c_{ij} + V_j`, not :math:`V_j`).
The paper's rule, ``readout="value"``, is the default.

The step's output replaces the node state (``state_update="mlp"``, the paper's
:math:`v_i = g^v(m_i)`), or updates it: ``"residual"`` adds it,
:math:`v^{(t)} = v^{(t-1)} + \mathrm{Step}(\ldots)`, and ``"gru"`` gates it as GPPN gates its LSTM,
:math:`v^{(t)} = \mathrm{GRU}\big(\mathrm{Step}(\ldots),\, v^{(t-1)}\big)`. Both let a node keep
what it knows while the values of far nodes are still arriving.

Past the training size (docs/design.md, "Why the learned values fade"): with ``norm="none"`` the step's MLPs
and the decoder hold no LayerNorm, so they are piecewise linear and the value can grow with the cost-to-go
(a LayerNorm'd decoder maps any latent into a bounded range); ``norm="spectral"`` also holds every linear layer
of the step at spectral norm 1, so that no layer amplifies a change of the state (with :math:`\gamma \le 1` and,
for GrMPN-GN, ``edge_state=False``: the edge recurrence :math:`[b, e] \to e` can add up to :math:`\sqrt 2` a
step); with ``absorbing_goal=True`` the goal has no
out-neighbours inside the processor, :math:`\mathcal N(g) = \emptyset`, its state the terminal state of
value iteration.

:math:`u` are the node inputs (:mod:`~torchrl_grmpn.modules.inputs`; with a node encoder
:math:`f_v`, the configuration of the node and of the goal are embedded first), :math:`w` the edge
inputs, and Step is :class:`~torchrl_grmpn.modules.gn.GNStep` (Algorithm 1) or
:class:`~torchrl_grmpn.modules.gat.GATStep`. The action at node :math:`i` is the softmax over the
logits :math:`\ell_{i\cdot}`, i.e. over :math:`i`'s out-neighbours' values.
"""
from __future__ import annotations

import torch
from torch import nn

from torchrl_grmpn.modules.base import GRAPH_IN_KEYS, PlannerCore, PlannerModule
from torchrl_grmpn.modules.discount import Discount
from torchrl_grmpn.modules.encoders import make_chain_encoder
from torchrl_grmpn.modules.features import (
    check_scan_positions,
    feature_count,
    feature_edge_dim,
    feature_edge_inputs,
    observed_keys,
    observed_trailing,
    parse_feature_inputs,
    split_observed,
)
from torchrl_grmpn.modules.gat import GATStep
from torchrl_grmpn.modules.gn import GNStep
from torchrl_grmpn.modules.inputs import edge_input_dim, edge_inputs, node_input_dim, node_inputs
from torchrl_grmpn.modules.mlp import MLP
from torchrl_grmpn.modules.ops import flat_index, gather_goal, goal_flag, mean_edge_cost, slot_logits

__all__ = ["GrMPNCore", "GrMPN", "STATE_UPDATES", "LENGTH_SCALES", "NORMS", "edge_length_units"]

#: how a step's output becomes the next node state (see the module docstring)
STATE_UPDATES = ("mlp", "residual", "gru")
#: the unit of length of the inputs: as given, or each graph's mean edge cost
LENGTH_SCALES = ("none", "edge")
#: the normalisation inside the processing step's MLPs and the decoder (see the module docstring)
NORMS = ("layer", "none", "spectral")


def edge_length_units(pos: torch.Tensor, edge_cost: torch.Tensor, nbr_mask: torch.Tensor):
    r"""Positions and edge costs in units of each graph's mean edge cost :math:`\bar c_b`.

    .. math::
        \bar c_b = \frac{\sum_{i,k} m_{bik}\, c_{bik}}{\max(1, \sum_{i,k} m_{bik})}, \qquad
        x \to x / \bar c_b, \quad c \to c / \bar c_b

    so that a planner's inputs do not depend on the scale at which a graph is drawn: a roadmap of
    5,000 nodes in the unit square has edges about five times shorter than one of 200.

    Shapes:
        - **pos** ``[B, N, D]``, **edge_cost**, **nbr_mask** ``[B, N, K]``; **output**: the same shapes

    Examples:
        >>> pos = torch.tensor([[[0.0, 0.0], [0.0, 2.0]]])
        >>> cost = torch.tensor([[[2.0], [2.0]]]); mask = torch.tensor([[[True], [True]]])
        >>> p, c = edge_length_units(pos, cost, mask)
        >>> p[0, 1].tolist(), c[0, 0].tolist()
        ([0.0, 1.0], [1.0])
    """
    unit = mean_edge_cost(edge_cost, nbr_mask).to(pos.dtype).view(-1, 1, 1)
    return pos / unit, edge_cost.to(pos.dtype) / unit


class GrMPNCore(PlannerCore):
    """The GrMPN network on graph tensors (see :class:`GrMPN` for the arguments).

    Shapes:
        - **pos** ``[B, N, D]``, **node_mask** ``[B, N]``, **nbr**, **nbr_mask**, **edge_cost**
          ``[B, N, K]``, **goal** ``[B]`` (any extra leading batch dimensions are flattened)
        - **output**: ``value [B, N]``, ``values [B, k, N]``, ``logits [B, N, K]``,
          ``step_logits [B, k, N, K]``
    """

    def __init__(
        self,
        variant: str = "gat",
        hidden: int = 16,
        steps: int | str = 20,
        heads: int = 4,
        layers: int = 2,
        activation: str = "relu",
        pos_dim: int = 2,
        node_inputs: str = "relative",
        edge_inputs: str = "cost_rel",
        edge_parity: bool = False,
        node_encoder: str | nn.Module | None = None,
        gamma: float = 0.99,
        learn_gamma: bool = False,
        head_reduce: str = "sum",
        readout: str = "value",
        state_update: str = "mlp",
        aggregate: str = "sum",
        attention_scale: str = "none",
        length_scale: str = "none",
        node_features: int = 0,
        edge_features: int = 0,
        feature_inputs: str = "node",
        norm: str = "layer",
        absorbing_goal: bool = False,
        edge_state: bool = True,
    ) -> None:
        super().__init__(steps)
        if norm not in NORMS:
            raise ValueError(f"norm must be one of {NORMS}, got {norm!r}")
        for name, flag_value in (("absorbing_goal", absorbing_goal), ("edge_state", edge_state)):
            if not isinstance(flag_value, bool):
                raise TypeError(f"{name} must be a bool, got {type(flag_value).__name__}")
        self.norm, self.absorbing_goal = norm, absorbing_goal
        layer_norm, spectral = norm == "layer", norm == "spectral"
        if length_scale not in LENGTH_SCALES:
            raise ValueError(f"length_scale must be one of {LENGTH_SCALES}, got {length_scale!r}")
        self.length_scale = length_scale
        if readout not in ("value", "q"):
            raise ValueError(f"readout must be 'value' or 'q', got {readout!r}")
        if state_update not in STATE_UPDATES:
            raise ValueError(f"state_update must be one of {STATE_UPDATES}, got {state_update!r}")
        if variant not in ("gat", "gn"):
            raise ValueError(f"variant must be 'gat' or 'gn', got {variant!r}")
        if isinstance(hidden, bool) or not isinstance(hidden, int) or hidden < 1:
            raise ValueError(f"hidden must be a positive int, got {hidden!r}")
        if isinstance(pos_dim, bool) or not isinstance(pos_dim, int) or pos_dim < 0:
            raise ValueError(f"pos_dim must be a non-negative int, got {pos_dim!r}")
        self.variant, self.pos_dim = variant, pos_dim
        self.node_mode = node_inputs
        self.edge_mode = "ones" if edge_parity else edge_inputs
        node_dim = node_input_dim(node_inputs, pos_dim)
        if node_encoder is not None:
            if node_inputs != "config":
                raise ValueError("node_encoder needs node_inputs='config' (it embeds raw configurations)")
            if isinstance(node_encoder, str):
                node_encoder = make_chain_encoder(node_encoder, pos_dim, hidden, layers, activation)
            elif not isinstance(node_encoder, nn.Module):
                raise TypeError(f"node_encoder must be None, 'mlp', 'gcn', 'gn' or an nn.Module, got {type(node_encoder).__name__}")
            node_dim = 1 + 2 * hidden
        self.node_encoder = node_encoder
        self.node_features = feature_count("node_features", node_features)
        self.edge_features = feature_count("edge_features", edge_features)
        self.feature_modes = parse_feature_inputs(feature_inputs)
        check_scan_positions(self.feature_modes, pos_dim)
        self._trailing = PlannerCore._trailing + observed_trailing(node_features, edge_features)
        node_dim += node_features * ("node" in self.feature_modes)
        edge_dim = edge_input_dim(self.edge_mode, pos_dim) + feature_edge_dim(self.feature_modes, node_features,
                                                                              edge_features)
        self.encode_node = MLP(node_dim, hidden, hidden, layers, activation)
        self.encode_edge = MLP(edge_dim, hidden, hidden, layers, activation)
        self.reward = MLP(hidden + 1, hidden, hidden, layers, activation)
        if variant == "gn":
            if attention_scale != "none":
                raise ValueError(f"attention_scale={attention_scale!r} is a GrMPN-GAT option; GrMPN-GN has no attention")
            self.step = GNStep(hidden, layers, activation, aggregate, layer_norm=layer_norm, spectral_norm=spectral,
                               edge_state=edge_state)
        elif aggregate != "sum":
            raise ValueError(f"aggregate={aggregate!r} is a GrMPN-GN option; GrMPN-GAT aggregates by attention")
        elif not edge_state:
            raise ValueError("edge_state=False is a GrMPN-GN option; GrMPN-GAT has no edge state")
        else:
            self.step = GATStep(hidden, heads, layers, activation, head_reduce, attention_scale=attention_scale,
                                layer_norm=layer_norm, spectral_norm=spectral)
        self.gamma = Discount(gamma, learn_gamma)
        self.decode = MLP(hidden, 1, hidden, layers, activation, layer_norm=layer_norm)
        self.readout = readout
        self.edge_readout = nn.Linear(hidden, 1, bias=False) if readout == "q" else None
        self.state_update = state_update
        self.gru = nn.GRUCell(hidden, hidden) if state_update == "gru" else None

    def _node_features(self, pos: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        if self.node_encoder is None:
            return node_inputs(self.node_mode, pos, goal)
        flag = goal_flag(goal, pos.shape[1], pos.dtype).unsqueeze(-1)
        z = self.node_encoder(pos)
        return torch.cat([flag, z, gather_goal(z, goal).expand_as(z)], -1)

    def _update_state(self, v: torch.Tensor, update: torch.Tensor) -> torch.Tensor:
        if self.state_update == "residual":
            return v + update
        if self.gru is not None:
            return self.gru(update.reshape(-1, update.shape[-1]), v.reshape(-1, v.shape[-1])).view_as(v)
        return update

    def _iterate(self, pos, node_mask, nbr, nbr_mask, edge_cost, goal, *observed):
        if pos.shape[-1] != self.pos_dim:
            raise ValueError(f"('graph', 'pos') has {pos.shape[-1]} coordinates but the model was built with pos_dim={self.pos_dim}")
        B, N, _ = nbr.shape
        x, edge_attr = split_observed(observed, self.node_features, self.edge_features, nbr.shape)
        pos = pos.float() if not pos.is_floating_point() else pos
        given = edge_cost
        if self.length_scale == "edge":
            pos, edge_cost = edge_length_units(pos, edge_cost, nbr_mask)
        index = flat_index(nbr)
        u = self._node_features(pos, goal)
        if x is not None and "node" in self.feature_modes:
            u = torch.cat([u, x], -1)
        h = self.encode_node(u)
        flag = goal_flag(goal, N, h.dtype).unsqueeze(-1)
        r = self.reward(torch.cat([h, flag], -1))
        w = edge_inputs(self.edge_mode, pos, edge_cost, index)
        if self.node_features or self.edge_features:
            unit = mean_edge_cost(given, nbr_mask)
            w = torch.cat([w, feature_edge_inputs(self.feature_modes, x, edge_attr, given.to(w.dtype), unit, index, pos)], -1)
        e_hat = self.encode_edge(w)
        edges = self.step.prepare_edges(e_hat)
        edge_term = None if self.edge_readout is None else self.edge_readout(e_hat).squeeze(-1)
        gamma = self.gamma()
        node = node_mask.to(h.dtype)
        # the slots messages flow through: with an absorbing goal, none out of the goal (it backs up nothing)
        passing = nbr_mask & ~flag.bool() if self.absorbing_goal else nbr_mask

        def iterate():
            v, e = torch.zeros_like(h), e_hat
            while True:
                update, e = self.step(r, h, v, e, edges, index, passing, gamma)
                v = self._update_state(v, update)
                value = self.decode(v).squeeze(-1) * node
                logits = slot_logits(value, nbr, nbr_mask)
                yield value, logits if edge_term is None else logits + edge_term

        return iterate()


class GrMPN(PlannerModule):
    """Graph-based Motion Planning Network as a :class:`~tensordict.nn.TensorDictModule`.

    Reads the graph keys of a graph batch and writes ``"value"`` ``[B, N]``, ``"values"`` ``[B, k, N]``,
    ``"logits"`` ``[B, N, K]`` and ``"step_logits"`` ``[B, k, N, K]``.

    Args:
        variant: ``"gat"`` (GrMPN-GAT) or ``"gn"`` (GrMPN-GN, Algorithm 1).
        hidden: latent width (paper: 16; 32 for 20x20 mazes and Baxter).
        steps: default number of processing steps ``k`` (paper: 10/15/20 on 12/16/20 mazes, 20 on
            irregular graphs, 40 on 500-node roadmaps), or ``"auto"`` (chosen from each graph,
            :mod:`~torchrl_grmpn.modules.steps`); ``net(gb, steps=30)`` or ``net.steps = 30`` override it.
        heads: GAT heads (action channels).
        layers: layers of every MLP (paper: 2).
        activation: MLP activation (paper: ReLU).
        pos_dim: width ``D`` of ``("graph", "pos")`` (2 for mazes and the plane, 7 for Baxter).
        node_inputs: ``"relative"`` (goal flag and goal-minus-position), ``"goal"`` (flag only) or
            ``"config"`` (flag, configuration and goal configuration).
        edge_inputs: ``"cost_rel"`` (cost and relative position), ``"cost"``, ``"rel"`` or ``"ones"``.
        edge_parity: replace every edge input by ones, as the original code did (ablation).
        node_encoder: ``None`` or the Baxter node encoder :math:`f_v`: ``"mlp"``, ``"gcn"``, ``"gn"``
            over the joint chain (:mod:`~torchrl_grmpn.modules.encoders`), or any module mapping
            ``[..., D]`` to ``[..., hidden]``; needs ``node_inputs="config"``.
        gamma: discount of the processing steps; ``learn_gamma=True`` learns it.
        head_reduce: GAT heads ``"sum"`` (paper) or ``"mean"`` (original code).
        readout: slot logits from the neighbour's value (``"value"``, paper) or from the value plus a
            learned term of the edge (``"q"``, see the module docstring).
        state_update: the step's output replaces the node state (``"mlp"``, paper) or updates it
            (``"residual"``, ``"gru"``; see the module docstring).
        aggregate: GrMPN-GN's aggregation over out-neighbours, ``"sum"`` (paper) or ``"max"``
            (:class:`~torchrl_grmpn.modules.gn.GNStep`).
        attention_scale: GrMPN-GAT's attention scores as they are (``"none"``, paper) or times
            :math:`\log(1 + d_i)` (``"log_degree"``, :mod:`~torchrl_grmpn.modules.gat`).
        length_scale: positions and edge costs as given (``"none"``) or in units of each graph's
            mean edge cost (``"edge"``, :func:`edge_length_units`): inputs that do not change when a
            graph is drawn at another scale.
        node_features, edge_features, feature_inputs: the observed features it reads, ``("graph", "x")``
            ``[B, N, F]`` and ``("graph", "edge_attr")`` ``[B, N, K, F']`` (widths; 0: none), and what of the node
            features enters: ``"node"``, ``"diff"``, ``"rate"``, joined with ``+``
            (:mod:`~torchrl_grmpn.modules.features`), for costs that live in what the planner observes.
        norm: LayerNorm inside the processing step's MLPs and the decoder (``"layer"``, paper) or none
            (``"none"``): a LayerNorm'd MLP maps a latent of any size into a bounded range, so its values
            stop growing a few tens of hops from the goal; without it the ReLU MLPs are piecewise linear
            and can carry a cost-to-go that grows with the graph (see the module docstring); ``"spectral"``:
            no LayerNorm and every linear layer of the step at spectral norm 1, so that no layer of the step
            amplifies a change of the state (the decoder stays free; see the module docstring).
        absorbing_goal: the goal receives no messages (``True``): its state is the same at every step, the
            terminal state of value iteration, so the values around it have a fixed anchor. With ``False``
            (paper) the goal backs up its neighbours like any node, and its own value can fall below a
            neighbour's, which turns the neighbour's move away from the goal.
        edge_state: GrMPN-GN's edge update reads its previous edge state (``True``, Algorithm 1) or not
            (:class:`~torchrl_grmpn.modules.gn.GNStep`).

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], pos=[[0, 0], [1, 0], [1, 1]], goal=2,
        ...                              directed=False)
        >>> net = GrMPN(variant="gat", hidden=16, steps=5)
        >>> out = net(g)
        >>> out["value"].shape, out["values"].shape, out["logits"].shape, out["step_logits"].shape
        (torch.Size([1, 3]), torch.Size([1, 5, 3]), torch.Size([1, 3, 2]), torch.Size([1, 5, 3, 2]))
        >>> net(g, steps=8)["values"].shape
        torch.Size([1, 8, 3])
    """

    def __init__(
        self,
        variant: str = "gat",
        hidden: int = 16,
        steps: int | str = 20,
        heads: int = 4,
        layers: int = 2,
        activation: str = "relu",
        pos_dim: int = 2,
        node_inputs: str = "relative",
        edge_inputs: str = "cost_rel",
        edge_parity: bool = False,
        node_encoder: str | nn.Module | None = None,
        gamma: float = 0.99,
        learn_gamma: bool = False,
        head_reduce: str = "sum",
        readout: str = "value",
        state_update: str = "mlp",
        aggregate: str = "sum",
        attention_scale: str = "none",
        length_scale: str = "none",
        node_features: int = 0,
        edge_features: int = 0,
        feature_inputs: str = "node",
        norm: str = "layer",
        absorbing_goal: bool = False,
        edge_state: bool = True,
    ) -> None:
        core = GrMPNCore(
            variant, hidden, steps, heads, layers, activation, pos_dim, node_inputs, edge_inputs, edge_parity,
            node_encoder, gamma, learn_gamma, head_reduce, readout, state_update, aggregate, attention_scale,
            length_scale, node_features, edge_features, feature_inputs, norm, absorbing_goal, edge_state,
        )
        super().__init__(core, in_keys=GRAPH_IN_KEYS + observed_keys(node_features, edge_features))
