r"""What a planner observes beyond the graph: node features ``("graph", "x")`` and edge features ``("graph", "edge_attr")``.

Where the cost of a move lives in the data and not in the graph (a slope read off elevations, a terrain type
seen through a noisy colour, the clearance a range sensor hints at), the planner sees it only through these
observations. ``feature_inputs=`` chooses what of them enters, with :math:`x_i` the features of node
:math:`i`, :math:`a_{ij}` those of the edge :math:`i \to j` and :math:`c_{ij}` its given cost:

* ``"node"``: :math:`x_i` joins the node inputs (what a node looks like: a colour, sensor distances);
* ``"diff"``: :math:`x_j - x_i` joins the edge inputs (a change along the edge);
* ``"rate"``: :math:`(x_j - x_i) / \max(c_{ij}, 10^{-3} \bar c)` joins the edge inputs (a change per unit of
  given cost: the slope :math:`\Delta z / d` when :math:`x` is an elevation and :math:`c` a length, the same
  on a map of any size);
* ``"scan"``: :math:`x_i` and :math:`x_j` are polar scans (reading :math:`m` of :math:`F` looks along the world angle
  :math:`2\pi m / F`, as a range sensor's rays), and the edge sees both turned into its own frame,
  :math:`\big[x_i(\theta_{ij} + 2\pi m / F),\ x_j(\theta_{ij} + 2\pi m / F)\big]_{m < F}` with
  :math:`\theta_{ij}` the edge's heading in the plane, read between two rays by linear interpolation: reading 0
  looks along the edge, whatever its heading, so a cost learned from it is the same for a turned scene
  (the range-sensor observations of the clearance domain; 2-D positions only);
* modes combine with ``+`` (``"node+rate"``); edge features :math:`a_{ij}` always join the edge inputs when
  the planner is built with ``edge_features > 0``.

:class:`Perception` then lets a node's embedding see its neighbourhood, for costs that one node's own
observation does not settle (neighbouring cells share a terrain type; clearance is a property of the
surroundings):

.. math::
    h^{(0)}_i = f_h(u_i), \qquad
    h^{(l+1)}_i = h^{(l)}_i + f_{l+1}\Big(\big[\,h^{(l)}_i,\ \tfrac{1}{|\mathcal N(i)|}\textstyle\sum_{j \in \mathcal N(i)} h^{(l)}_j\,\big]\Big)

with :math:`u_i` the node inputs and :math:`\mathcal N(i)` the out-neighbours. It is a mean over neighbours,
so it is invariant to node order and to the graph's size. With ``aggregate="attention"`` the mean is weighted,
:math:`\sum_j \alpha_{ij} h_j` with :math:`\alpha_{i\cdot} = \operatorname{softmax}_j\big(q_l(h_i)^\top k_l(h_j) / \sqrt{d}\big)`,
so that a node can listen to the neighbours that look like it (the cells of its own patch) and not to those
across a boundary. With ``aggregate="message"`` every edge carries a message of its own, computed from both ends
and the edge's inputs :math:`w_{ij}` (its given cost, the feature differences along it),

.. math::
    h^{(l+1)}_i = h^{(l)}_i + f_{l+1}\Big(\big[\,h^{(l)}_i,\ \tfrac{1}{|\mathcal N(i)|}\textstyle\sum_{j} g_{l+1}\big([h^{(l)}_i, h^{(l)}_j, w_{ij}]\big)\,\big]\Big),

so a round can tell a neighbour across a boundary from one inside the patch before it pools (an edge-conditioned
convolution; still a mean over neighbours, so invariant to node order and to the graph's size).
"""
from __future__ import annotations

import math

import torch
from torch import nn

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules.mlp import MLP
from torchrl_grmpn.modules.ops import gather_nodes

__all__ = ["FEATURE_MODES", "parse_feature_inputs", "feature_count", "observed_keys", "observed_trailing",
           "split_observed", "feature_edge_dim", "feature_edge_inputs", "check_scan_positions", "scan_in_edge_frame",
           "PERCEPTION_AGGREGATES", "Perception"]

FEATURE_MODES = ("node", "diff", "rate", "scan")

#: how a round of :class:`Perception` pools the neighbours
PERCEPTION_AGGREGATES = ("mean", "attention", "message")

#: a change per unit of given cost divides by at least this share of the graph's mean edge cost
_RATE_FLOOR = 1e-3


def parse_feature_inputs(feature_inputs: str) -> frozenset[str]:
    """The modes of a ``feature_inputs`` string (``"node+rate"`` → ``{"node", "rate"}``).

    Examples:
        >>> sorted(parse_feature_inputs("node+rate"))
        ['node', 'rate']
    """
    if not isinstance(feature_inputs, str) or not feature_inputs:
        raise ValueError(f"feature_inputs must be a '+'-joined string of {list(FEATURE_MODES)}, got {feature_inputs!r}")
    modes = frozenset(feature_inputs.split("+"))
    unknown = sorted(modes - set(FEATURE_MODES))
    if unknown:
        raise ValueError(f"feature_inputs has unknown mode(s) {unknown}; known: {list(FEATURE_MODES)}")
    return modes


def check_scan_positions(modes: frozenset[str], pos_dim: int) -> None:
    """Refuse ``"scan"`` on positions that are not 2-D (an edge's heading is an angle in the plane)."""
    if "scan" in modes and pos_dim != 2:
        raise ValueError(f"feature_inputs 'scan' needs 2-D positions (pos_dim=2), got pos_dim={pos_dim}")


def feature_count(name: str, value) -> int:
    """A width of observed features (``node_features``, ``edge_features``): a non-negative int."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"{name} must be a non-negative int, got {value!r}")
    return value


def observed_keys(node_features: int, edge_features: int) -> list:
    """The graph-batch keys a planner with these feature widths reads after the graph keys.

    Examples:
        >>> observed_keys(1, 0)
        [('graph', 'x')]
    """
    return [K.NODE_X] * bool(node_features) + [K.EDGE_ATTR] * bool(edge_features)


def observed_trailing(node_features: int, edge_features: int) -> tuple[int, ...]:
    """How many non-batch dimensions each of :func:`observed_keys` has (``x`` [N, F], ``edge_attr`` [N, K, F'])."""
    return (2,) * bool(node_features) + (3,) * bool(edge_features)


def split_observed(
    observed, node_features: int, edge_features: int, nbr_shape
) -> tuple[torch.Tensor | None, torch.Tensor | None]:
    """``("graph", "x")`` and ``("graph", "edge_attr")`` from a core's extra inputs (``None`` where not read), checked.

    Examples:
        >>> x, attr = split_observed([torch.zeros(1, 3, 2)], 2, 0, torch.Size([1, 3, 4]))
        >>> x.shape, attr
        (torch.Size([1, 3, 2]), None)
    """
    observed = list(observed)
    x = observed.pop(0).float() if node_features else None
    edge_attr = observed.pop(0).float() if edge_features else None
    if x is not None and (x.dim() != 3 or x.shape[-1] != node_features or x.shape[:2] != nbr_shape[:2]):
        raise ValueError(f"('graph', 'x') must have shape [B, N, {node_features}] (node_features), "
                         f"got {tuple(x.shape)}")
    if edge_attr is not None and (edge_attr.dim() != 4 or edge_attr.shape[-1] != edge_features
                                  or edge_attr.shape[:3] != nbr_shape):
        raise ValueError(f"('graph', 'edge_attr') must have shape [B, N, K, {edge_features}] (edge_features), "
                         f"got {tuple(edge_attr.shape)}")
    return x, edge_attr


def feature_edge_dim(modes: frozenset[str], node_features: int, edge_features: int) -> int:
    """Width of :func:`feature_edge_inputs`.

    Examples:
        >>> feature_edge_dim(frozenset({"diff", "rate"}), 1, 2)
        4
    """
    return node_features * (("diff" in modes) + ("rate" in modes) + 2 * ("scan" in modes)) + edge_features


def scan_in_edge_frame(x: torch.Tensor, heading: torch.Tensor) -> torch.Tensor:
    r"""Polar scans ``x [..., F]`` read in a frame turned by ``heading [...]`` (radians): ``[..., F]``.

    Reading :math:`m` of the result is :math:`x(\theta + 2\pi m / F)`, linearly interpolated between the
    two rays around that angle (the scan is periodic).

    Examples:
        >>> scan = torch.tensor([[0.0, 1.0, 2.0, 3.0]])          # rays at 0, 90, 180, 270 degrees
        >>> scan_in_edge_frame(scan, torch.tensor([math.pi / 2])).tolist()  # heading 90: ray 1 comes first
        [[1.0, 2.0, 3.0, 0.0]]
        >>> scan_in_edge_frame(scan, torch.tensor([math.pi / 4]))[0, 0].item()  # between rays 0 and 1
        0.5
    """
    F = x.shape[-1]
    at = heading.to(x.dtype).unsqueeze(-1) * (F / (2.0 * math.pi)) + torch.arange(F, dtype=x.dtype, device=x.device)
    at = torch.remainder(at, F)
    low = at.floor()
    frac = at - low
    low = low.long() % F
    high = (low + 1) % F
    return torch.gather(x, -1, low) * (1.0 - frac) + torch.gather(x, -1, high) * frac


def feature_edge_inputs(modes: frozenset[str], x: torch.Tensor | None, edge_attr: torch.Tensor | None,
                        edge_cost: torch.Tensor, unit: torch.Tensor, index: torch.Tensor,
                        pos: torch.Tensor | None = None) -> torch.Tensor:
    """The feature part of the edge inputs, ``[B, N, K, F_e]`` (see the module docstring).

    Shapes:
        - **x**: ``[B, N, F]`` or ``None``; **edge_attr**: ``[B, N, K, F']`` or ``None``
        - **edge_cost**: ``[B, N, K]`` (the given cost); **unit**: ``[B]`` (the mean edge cost :math:`\\bar c`)
        - **index**: ``[B * N * K]`` from :func:`~torchrl_grmpn.modules.ops.flat_index`
        - **pos**: ``[B, N, 2]``, needed by ``"scan"`` only (the edges' headings)

    Examples:
        >>> from torchrl_grmpn.modules.ops import flat_index
        >>> x = torch.tensor([[[0.0], [2.0]]])                       # elevations
        >>> nbr = torch.tensor([[[1], [0]]]); cost = torch.tensor([[[4.0], [4.0]]])
        >>> rate = feature_edge_inputs(frozenset({"rate"}), x, None, cost, torch.tensor([4.0]), flat_index(nbr))
        >>> rate.flatten().tolist()
        [0.5, -0.5]
    """
    parts = []
    if x is not None and ({"diff", "rate"} & modes):
        diff = gather_nodes(x, index, edge_cost.shape) - x.unsqueeze(2)
        if "diff" in modes:
            parts.append(diff)
        if "rate" in modes:
            floor = (_RATE_FLOOR * unit).view(-1, 1, 1).to(diff.dtype)
            parts.append(diff / torch.maximum(edge_cost.to(diff.dtype), floor).unsqueeze(-1))
    if x is not None and "scan" in modes:
        if pos is None or pos.dim() != 3 or pos.shape[-1] != 2:
            raise ValueError("feature_inputs 'scan' turns the scans into each edge's heading in the plane: it needs "
                             f"('graph', 'pos') of shape [B, N, 2], got {None if pos is None else tuple(pos.shape)}")
        step = gather_nodes(pos.to(x.dtype), index, edge_cost.shape) - pos.to(x.dtype).unsqueeze(2)
        heading = torch.atan2(step[..., 1], step[..., 0])
        tail = x.unsqueeze(2).expand(*edge_cost.shape, x.shape[-1])
        head = gather_nodes(x, index, edge_cost.shape)
        parts += [scan_in_edge_frame(tail, heading), scan_in_edge_frame(head, heading)]
    if edge_attr is not None:
        parts.append(edge_attr.to(edge_cost.dtype if edge_cost.is_floating_point() else torch.float32))
    if not parts:
        return edge_cost.new_zeros(*edge_cost.shape, 0, dtype=torch.float32)
    return torch.cat(parts, -1)


class Perception(nn.Module):
    r"""Rounds of neighbourhood aggregation over node embeddings (the second line of the module's update rule).

    Args:
        hidden: width of the embeddings :math:`h`.
        layers: rounds of aggregation (0: the embeddings pass through unchanged).
        mlp_layers, activation: of every round's MLP.
        aggregate: ``"mean"`` (default), ``"attention"`` or ``"message"`` (module docstring).
        edge_dim: width of the edge inputs :math:`w_{ij}` that ``"message"`` reads (ignored otherwise).

    Shapes:
        - **h**: ``[B, N, hidden]``; **nbr**, **nbr_mask**: ``[B, N, K]``; **index**: ``[B * N * K]``
        - **edge**: ``[B, N, K, edge_dim]`` (``"message"`` only; ``None`` otherwise)
        - **output**: ``[B, N, hidden]``

    Examples:
        >>> from torchrl_grmpn.modules.ops import flat_index
        >>> nbr = torch.tensor([[[1], [0], [2]]]); mask = torch.tensor([[[True], [True], [False]]])
        >>> p = Perception(8, layers=2)
        >>> p(torch.randn(1, 3, 8), nbr, mask, flat_index(nbr)).shape
        torch.Size([1, 3, 8])
        >>> m = Perception(8, layers=2, aggregate="message", edge_dim=3)
        >>> m(torch.randn(1, 3, 8), nbr, mask, flat_index(nbr), torch.randn(1, 3, 1, 3)).shape
        torch.Size([1, 3, 8])
    """

    def __init__(self, hidden: int, layers: int = 0, mlp_layers: int = 2, activation: str = "relu",
                 aggregate: str = "mean", edge_dim: int = 0) -> None:
        super().__init__()
        if isinstance(layers, bool) or not isinstance(layers, int) or layers < 0:
            raise ValueError(f"perception_layers must be a non-negative int, got {layers!r}")
        if aggregate not in PERCEPTION_AGGREGATES:
            raise ValueError(f"perception aggregate must be one of {PERCEPTION_AGGREGATES}, got {aggregate!r}")
        self.aggregate = aggregate
        self.rounds = nn.ModuleList(MLP(2 * hidden, hidden, hidden, mlp_layers, activation) for _ in range(layers))
        attend = aggregate == "attention"
        self.query = nn.ModuleList(nn.Linear(hidden, hidden, bias=False) for _ in range(layers * attend))
        self.key = nn.ModuleList(nn.Linear(hidden, hidden, bias=False) for _ in range(layers * attend))
        self.edge_dim = feature_count("edge_dim", edge_dim)
        message = aggregate == "message"
        self.messages = nn.ModuleList(MLP(2 * hidden + self.edge_dim, hidden, hidden, mlp_layers, activation)
                                      for _ in range(layers * message))

    def forward(self, h: torch.Tensor, nbr: torch.Tensor, nbr_mask: torch.Tensor, index: torch.Tensor,
                edge: torch.Tensor | None = None) -> torch.Tensor:
        if not len(self.rounds):
            return h
        if self.aggregate == "message" and (edge is None or tuple(edge.shape) != (*nbr.shape, self.edge_dim)):
            raise ValueError(f"Perception(aggregate='message') needs the edge inputs of shape "
                             f"{[*nbr.shape, self.edge_dim]}, got {None if edge is None else list(edge.shape)}")
        weight = nbr_mask.to(h.dtype).unsqueeze(-1)
        degree = weight.sum(2).clamp_min(1.0)
        for l, layer in enumerate(self.rounds):
            h = h + layer(torch.cat([h, self._pool(l, h, nbr, nbr_mask, index, edge, weight, degree)], -1))
        return h

    def _pool(self, l: int, h: torch.Tensor, nbr: torch.Tensor, nbr_mask: torch.Tensor, index: torch.Tensor,
              edge: torch.Tensor | None, weight: torch.Tensor, degree: torch.Tensor) -> torch.Tensor:
        """Round ``l``'s pooled neighbourhood ``[B, N, hidden]``: a mean, an attention-weighted sum or a mean of
        messages."""
        if self.aggregate == "message":
            return (self._message(l, h, index, nbr.shape, edge) * weight).sum(2) / degree
        nb = gather_nodes(h, index, nbr.shape)
        if self.aggregate == "attention":
            score = (self.query[l](h).unsqueeze(2) * gather_nodes(self.key[l](h), index, nbr.shape)).sum(-1)
            score = score.masked_fill(~nbr_mask, float("-inf")) / h.shape[-1] ** 0.5
            alpha = torch.softmax(score, -1).nan_to_num(0.0).unsqueeze(-1)  # a node without neighbours: 0
            return (nb * alpha).sum(2)
        return (nb * weight).sum(2) / degree

    def _message(self, l: int, h: torch.Tensor, index: torch.Tensor, nbr_shape: torch.Size,
                 edge: torch.Tensor) -> torch.Tensor:
        """:math:`g_l([h_i, h_j, w_{ij}])` ``[B, N, K, hidden]``, its first layer split into a node term and an edge
        term."""
        net, H = self.messages[l], h.shape[-1]
        first = net[0]
        z = (nn.functional.linear(h, first.weight[:, :H], first.bias).unsqueeze(2)
             + gather_nodes(nn.functional.linear(h, first.weight[:, H:2 * H]), index, nbr_shape)
             + nn.functional.linear(edge.to(h.dtype), first.weight[:, 2 * H:]))
        for module in list(net)[1:]:
            z = module(z)
        return z
