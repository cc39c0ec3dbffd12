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

import torch
from tensordict import TensorDictBase

from torchrl_grmpn.graphs.hops import goal_hops

__all__ = ["suggest_steps"]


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
