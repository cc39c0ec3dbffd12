r"""Choose the number of processing steps :math:`k` of a planner at test time from the graph.

One message-passing step carries value information one hop, so a node :math:`i` can only be
planned for when :math:`k \ge h(i)`, the number of hops of its optimal path to the goal (or of its
fewest-hop path when no expert labels are present). The suggestion is

.. math::
    k = \max\Big(k_{\min},\ \big\lceil s \cdot \max_{b,\ i:\ h_b(i) < \infty} h_b(i) \big\rceil + m\Big),

pooled over the batch, with scale :math:`s` and margin :math:`m`. This fixes the long-range failures
the paper reports on 500-node roadmaps, where a fixed :math:`k` is too small for far nodes.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
import torch
from scipy.sparse.csgraph import dijkstra
from tensordict import TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.validation import check_graph_batch

__all__ = ["goal_hops", "suggest_steps"]


def goal_hops(gb: TensorDictBase, mode: str = "auto") -> torch.Tensor:
    """Hops from every node to its graph's goal, ``[B, N]`` float64 (``inf`` if it cannot reach it).

    ``mode="expert"`` counts the hops of the expert's optimal path (needs ``("expert", "action")``),
    ``"fewest"`` the fewest hops (a breadth-first search), ``"auto"`` the first when labels exist.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 5.0], goal=2)
        >>> goal_hops(g, "fewest").tolist(), goal_hops(tg.graphs.with_expert(g)).tolist()
        ([[1.0, 1.0, 0.0]], [[2.0, 1.0, 0.0]])
    """
    gb = check_graph_batch(gb, "gb")
    if mode not in ("auto", "expert", "fewest"):
        raise ValueError(f"mode must be 'auto', 'expert' or 'fewest', got {mode!r}")
    has_expert = K.EXPERT_ACTION in gb.keys(include_nested=True)
    if mode == "expert" and not has_expert:
        raise ValueError("mode='expert' needs ('expert', 'action'): run tg.graphs.with_expert first")
    nbr, mask = gb.get(K.NBR), gb.get(K.NBR_MASK)
    B, N, _ = nbr.shape
    if mode == "fewest" or not has_expert:
        b, i, k = mask.nonzero(as_tuple=True)
        src, dst = (b * N + i).numpy(), (b * N + nbr[b, i, k]).numpy()
        rev = sp.csr_matrix((np.ones(len(src)), (dst, src)), shape=(B * N, B * N))
        goals = (torch.arange(B) * N + gb.get(K.GOAL)).numpy()
        hops = dijkstra(rev, directed=True, unweighted=True, indices=goals, min_only=True)
        return torch.from_numpy(hops).view(B, N).masked_fill(~gb.get(K.NODE_MASK), math.inf)
    # follow the expert: pointer doubling over next(i) = nbr[i, action[i]] (the goal points to itself)
    action = gb.get(K.EXPERT_ACTION)
    reach = torch.isfinite(gb.get(K.EXPERT_DIST)) & gb.get(K.NODE_MASK)
    nxt = torch.gather(nbr, 2, action.clamp(min=0).unsqueeze(-1)).squeeze(-1)
    nxt = torch.where(action >= 0, nxt, torch.arange(N).expand(B, N))
    depth = (action >= 0).double()
    for _ in range(max(1, math.ceil(math.log2(max(N, 2)))) + 1):
        depth = depth + torch.gather(depth, 1, nxt)
        nxt = torch.gather(nxt, 1, nxt)
    return depth.masked_fill(~reach, math.inf)


def suggest_steps(gb: TensorDictBase, *, scale: float = 1.0, margin: int = 2, minimum: int = 1,
                  mode: str = "auto") -> int:
    """Processing steps :math:`k` enough for value to reach every node that can reach its goal.

    Args:
        gb: a graph batch (design §3 keys).
        scale, margin, minimum: :math:`k = \\max(k_{\\min}, \\lceil s\\, h_{\\max} \\rceil + m)`.
        mode: how hops are counted, see :func:`goal_hops`.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> path = tg.graphs.from_edge_list([[i, i + 1] for i in range(9)], cost=[1.0] * 9, goal=9)
        >>> suggest_steps(path), suggest_steps(path, margin=0, minimum=20)
        (11, 20)
    """
    if scale <= 0 or margin < 0 or minimum < 1:
        raise ValueError(f"need scale > 0, margin >= 0 and minimum >= 1, got {scale}, {margin}, {minimum}")
    hops = goal_hops(gb, mode)
    finite = hops[torch.isfinite(hops)]
    longest = float(finite.max()) if finite.numel() else 0.0
    return max(int(minimum), math.ceil(scale * longest) + int(margin))
