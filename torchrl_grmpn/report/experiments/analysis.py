r"""Where a planner's Acc comes from: Acc by hops to the goal, how close the runner-up moves are, how
much Acc a value readout can reach at all, and whether the planner depends on absolute lengths.

Four measurements quoted in docs/design.md and docs/results.md:

* :func:`accuracy_by_hops` splits Acc by the fewest hops :math:`h(s)` from node :math:`s` to its
  goal. Value information moves about one hop per processing step, so nodes with :math:`h(s) > k`
  show what the planner does without it. :func:`hop_profile` measures, from the labels alone, how many
  nodes are more than :math:`k` hops from their goal along the optimal path.
* :func:`neighbour_gaps` measures how much exact Acc asks of a planner: for each counted node, the
  relative gap between the best and the second-best out-neighbour,

  .. math::
      g(s) = \frac{q_{(2)}(s) - q_{(1)}(s)}{q_{(1)}(s)}, \qquad q_j(s) = c_{sj} + d(j),

  with :math:`q_{(1)} \le q_{(2)}` the two smallest costs-to-go through a neighbour. Dense roadmaps
  have many nodes with :math:`g(s)` near 0, where a near-optimal move still counts as wrong.
  :func:`accuracy_by_gap` splits a planner's Acc by :math:`g(s)`.
* :func:`value_readout_ceiling` is the Acc of the value readout (``readout="value"``: the move is
  :math:`\arg\max_j V_j` over the out-neighbours) fed the exact value :math:`V = -d`, against the
  optimal move :math:`\arg\min_j c_{sj} + d(j)`. Where edge costs differ the two disagree: the
  readout goes to the neighbour nearest the goal, not through the cheapest edge-plus-remainder. The
  Q readout (``readout="q"``, :math:`V_j + u^\top \hat e_{sj}`) can express the optimal move.
* :func:`accuracy_under_scaling` is the Acc of a planner on the same graphs with every position and
  edge cost multiplied by :math:`\lambda > 0`. The optimal moves do not change
  (:math:`\arg\min_j \lambda\,(c_{sj} + d(j))` is :math:`\arg\min_j c_{sj} + d(j)`), so a planner whose Acc
  moves with :math:`\lambda` reads absolute lengths; a test set whose edges are shorter than the training edges
  can then be brought to the training scale.

Usage::

    grmpn analysis hops --checkpoint runs/table1/<preset>/best.pt --data data/maze20_200 [--steps 30]
    grmpn analysis hops --data data/treelike50 --split train --graphs 500
    grmpn analysis gaps --data data/prm2d_200 [--checkpoint <best.pt>]
    grmpn analysis readout --data data/prm2d_200
    grmpn analysis scale --checkpoint <best.pt> --data data/treelike50 --factors 1,1.3,2
"""
from __future__ import annotations

import math
from typing import Any, Sequence

import torch
from tensordict import TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.expert import cost_to_go
from torchrl_grmpn.graphs.hops import goal_hops
from torchrl_grmpn.graphs.validation import check_graph_batch
from torchrl_grmpn.metrics import counted_nodes, optimal_moves, runner_up_gap

__all__ = ["accuracy_by_hops", "hop_profile", "neighbour_gaps", "accuracy_by_gap", "value_readout_ceiling",
           "accuracy_under_scaling", ]

HOP_EDGES = (10, 15, 20, 25, 30)


def accuracy_by_hops(net: Any, gb: TensorDictBase, edges: Sequence[int] = HOP_EDGES,
                     steps: int | None = None) -> list[dict[str, float]]:
    """Acc of ``net`` on ``gb`` per band of fewest hops to the goal: ``1..e_1``, ``e_1+1..e_2``, ..., ``> e_last``.

    Returns:
        one ``{"lo", "hi", "fraction", "acc"}`` per band (``hi`` is ``inf`` for the last; ``fraction``
        of the counted nodes; ``acc`` is ``nan`` for an empty band).

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 3.0], goal=2)
        >>> [(b["lo"], b["fraction"], b["acc"]) for b in accuracy_by_hops(torch.tensor([[0.0, -1.0, 0.0]]), g, [1])]
        [(1, 1.0, 0.5), (2, 0.0, nan)]
    """
    edges = [int(e) for e in edges]
    if not edges or edges != sorted(edges) or edges[0] < 1:
        raise ValueError(f"edges must be increasing positive hop counts, got {edges}")
    hit, counted = optimal_moves(net, gb, **({} if steps is None else {"steps": int(steps)}))
    hops = goal_hops(gb, "fewest")
    bounds = list(zip([1] + [e + 1 for e in edges], edges + [math.inf]))
    return _acc_in_bands(hit, counted, [(lo, hi, (hops >= lo) & (hops <= hi)) for lo, hi in bounds])


def hop_profile(gb: TensorDictBase, edges: Sequence[int] = HOP_EDGES) -> dict[str, float]:
    """How far the counted nodes of ``gb`` are from their goal along the optimal path, in hops: the longest
    such path (``max_hops``) and the fraction of nodes beyond each of ``edges`` (``beyond_<e>``).

    A planner with :math:`k` processing steps has no value information from the goal at a node more than
    :math:`k` hops out along its optimal path (value iteration is exact after :math:`k` sweeps exactly when
    every optimal path has at most :math:`k` edges); labels only, no planner.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.with_expert(tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 5.0], goal=2))
        >>> hop_profile(g, [1])  # node 0 goes through node 1: 2 hops
        {'max_hops': 2.0, 'beyond_1': 0.5}
    """
    hops = goal_hops(check_graph_batch(gb, "gb"), "expert")
    h = hops[counted_nodes(gb, hops)]
    out = {"max_hops": float(h.max()) if h.numel() else 0.0}
    for e in edges:
        out[f"beyond_{int(e)}"] = float((h > int(e)).double().mean()) if h.numel() else 0.0
    return out


def _pooled_acc(hit: torch.Tensor, counted: torch.Tensor) -> float:
    """Fraction of the counted nodes whose move is optimal."""
    return int((hit & counted).sum()) / max(int(counted.sum()), 1)


def _acc_in_bands(hit: torch.Tensor, counted: torch.Tensor, bands: list) -> list[dict[str, float]]:
    """``{"lo", "hi", "fraction", "acc"}`` of each ``(lo, hi, mask)`` band among the counted nodes."""
    total = int(counted.sum())
    out = []
    for lo, hi, mask in bands:
        band = counted & mask
        n = int(band.sum())
        out.append({"lo": lo, "hi": hi, "fraction": n / total if total else math.nan,
                    "acc": int((hit & band).sum()) / n if n else math.nan})
    return out


def _runner_up_gaps(gb: TensorDictBase, dist: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """Per node ``(gap [B, N], counted [B, N])`` (:func:`~torchrl_grmpn.metrics.moves.runner_up_gap`)."""
    gb = check_graph_batch(gb, "gb")
    dist = cost_to_go(gb) if dist is None else dist
    return runner_up_gap(gb, dist), counted_nodes(gb, dist)


def neighbour_gaps(gb: TensorDictBase, thresholds: Sequence[float] = (0.01, 0.02, 0.05)) -> dict[str, float]:
    """Mean out-degree and out-edge cost of the counted nodes, and the fraction whose runner-up move is within
    each relative gap.

    A node with a single out-neighbour has no runner-up and counts as far from a tie.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 2.01], goal=2)
        >>> {k: round(v, 3) for k, v in neighbour_gaps(g, [0.01]).items()}
        {'out_degree': 1.5, 'mean_edge_cost': 1.337, 'within_0.01': 0.5}
    """
    gap, counted = _runner_up_gaps(gb)
    edges = gb.get(K.NBR_MASK) & counted.unsqueeze(-1)
    out = {"out_degree": float(edges.sum(-1)[counted].double().mean()),
           "mean_edge_cost": float(gb.get(K.EDGE_COST)[edges].double().mean())}
    for t in thresholds:
        out[f"within_{t:g}"] = float(((gap <= float(t)) & counted).sum()) / max(int(counted.sum()), 1)
    return out


def accuracy_by_gap(net: Any, gb: TensorDictBase, edges: Sequence[float] = (0.01, 0.02, 0.05),
                    steps: int | None = None) -> list[dict[str, float]]:
    """Acc of ``net`` on ``gb`` per band of the runner-up gap :math:`g(s)`: ``[0, e_1]``, ``(e_1, e_2]``, ...,
    ``> e_last``.

    Separates the nodes where a wrong move is nearly as good as the best (small :math:`g`) from those
    where it is a real mistake. Returns one ``{"lo", "hi", "fraction", "acc"}`` per band, as
    :func:`accuracy_by_hops`.

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 2.01], goal=2)
        >>> # node 0 is a near-tie (2.01 against 2) and the planner takes the runner-up there
        >>> [(b["hi"], b["fraction"], b["acc"]) for b in accuracy_by_gap(torch.tensor([[0.0, -1.0, 0.0]]), g, [0.01])]
        [(0.01, 0.5, 0.0), (inf, 0.5, 1.0)]
    """
    edges = [float(e) for e in edges]
    if not edges or edges != sorted(edges) or edges[0] <= 0:
        raise ValueError(f"edges must be increasing positive relative gaps, got {edges}")
    dist = cost_to_go(check_graph_batch(gb, "gb"))  # one Dijkstra for the labels and the gaps
    hit, counted = optimal_moves(net, gb, dist=dist, **({} if steps is None else {"steps": int(steps)}))
    gap, _ = _runner_up_gaps(gb, dist)
    bounds = list(zip([0.0] + edges, edges + [math.inf]))
    return _acc_in_bands(hit, counted, [(lo, hi, (gap <= hi) & ((gap > lo) | (lo == 0.0))) for lo, hi in bounds])


def value_readout_ceiling(gb: TensorDictBase) -> float:
    r"""Acc of the value readout fed the exact value :math:`V = -d`: the move :math:`\arg\max_j V_j`.

    The best Acc a planner whose slot logits are its neighbours' values alone can reach by learning the
    cost-to-go (another learnt :math:`V` can do better on some graphs, none reaches 1 where the
    optimal moves of two nodes ask for opposite orders of the same two neighbours).

    Examples:
        >>> import torchrl_grmpn as tg
        >>> # from 0 the goal is cheaper through 1 (1 + 1) than directly (3), but the goal has the larger value
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 3.0], goal=2)
        >>> value_readout_ceiling(g)  # node 1 moves right, node 0 does not
        0.5
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 1.5], goal=2)
        >>> value_readout_ceiling(g)  # now the direct edge is the optimal move from 0 too
        1.0
    """
    gb = check_graph_batch(gb, "gb")
    hit, counted = optimal_moves(-cost_to_go(gb), gb)
    return _pooled_acc(hit, counted)


def accuracy_under_scaling(net: Any, gb: TensorDictBase, factors: Sequence[float],
                           steps: int | None = None) -> dict[float, float]:
    """Acc of ``net`` on ``gb`` with every position and edge cost multiplied by each factor.

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 3.0], goal=2)
        >>> g["graph", "pos"] = torch.tensor([[[0.0, 0.0], [2.0, 0.0], [1.0, 0.0]]])
        >>> by_x = lambda td: td.set("value", td["graph", "pos"][..., 0])  # a value read off the positions
        >>> accuracy_under_scaling(by_x, g, [1.0, 10.0])  # its ranking of the neighbours ignores the scale
        {1.0: 1.0, 10.0: 1.0}
    """
    gb = check_graph_batch(gb, "gb")
    factors = [float(c) for c in factors]
    if not factors or not all(math.isfinite(c) and c > 0 for c in factors):
        raise ValueError(f"factors must be positive finite numbers, got {factors}")
    out = {}
    for c in factors:
        scaled = gb.clone()
        scaled.set(K.POS, gb.get(K.POS) * c)
        scaled.set(K.EDGE_COST, gb.get(K.EDGE_COST) * c)
        hit, counted = optimal_moves(net, scaled, **({} if steps is None else {"steps": int(steps)}))
        out[c] = _pooled_acc(hit, counted)
    return out
