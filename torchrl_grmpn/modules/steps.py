r"""How many processing steps a planner runs: from the graph's hops, or until its policy settles.

One message-passing step carries value information one hop, so a node :math:`i` can only be
planned for when :math:`k \ge h(i)`, the number of hops of its optimal path to the goal (or of its
fewest-hop path when no expert labels are present).

:func:`suggest_steps` picks a fixed :math:`k` for a labelled test set,

.. math::
    k = \max\Big(k_{\min},\ \big\lceil s \cdot \max_{b,\ i:\ h_b(i) < \infty} h_b(i) \big\rceil + m\Big),

pooled over the batch, with scale :math:`s` and margin :math:`m`.

:class:`AutoSteps` is what ``net(gb, steps="auto")`` runs, on any graph, labelled or not. With
:math:`\bar h = \max_{b,i} h^{\text{fewest}}_b(i)` the goal's hop eccentricity (pooled over the batch),
the planner runs at least :math:`k_0 = \max(1, \lceil \bar h \rceil)` steps, then goes on until the
greedy policy :math:`\pi^{(t)}(i) = \arg\max_k \ell^{(t)}_{ik}` of every real node has not changed
for :math:`p = \max(2, \lceil \rho\, k_0 \rceil)` consecutive steps, and never beyond
:math:`k_{\max} = \max(k_0, \lceil c\, k_0 \rceil)`:

.. math::
    k = \min\big(k_{\max},\ \min\{t \ge k_0 : \pi^{(t)} = \pi^{(t-1)} = \dots = \pi^{(t-p)}\}\big).

On a weighted graph the optimal path can take more hops than the fewest-hop one; waiting for the
policy to settle covers those nodes without knowing the expert's paths.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from tensordict import TensorDictBase

from torchrl_grmpn.graphs.hops import fewest_hops, goal_hops

__all__ = ["suggest_steps", "AutoSteps", "hop_eccentricity"]


def suggest_steps(gb: TensorDictBase, *, scale: float = 1.0, margin: int = 2, minimum: int = 1,
                  mode: str = "auto") -> int:
    """Processing steps :math:`k` enough for value to reach every node that can reach its goal.

    Args:
        gb: a graph batch (design §3 keys).
        scale, margin, minimum: :math:`k = \\max(k_{\\min}, \\lceil s\\, h_{\\max} \\rceil + m)`.
        mode: how hops are counted, see :func:`~torchrl_grmpn.graphs.hops.goal_hops`.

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


def hop_eccentricity(nbr: torch.Tensor, nbr_mask: torch.Tensor, node_mask: torch.Tensor, goal: torch.Tensor) -> int:
    """The largest finite fewest-hop count to the goal over a batch (0 when no node reaches it).

    Examples:
        >>> nbr = torch.tensor([[[1], [2], [2]]])
        >>> hop_eccentricity(nbr, torch.tensor([[[True], [True], [False]]]), torch.ones(1, 3, dtype=torch.bool),
        ...                  torch.tensor([2]))
        2
    """
    hops = fewest_hops(nbr, nbr_mask, node_mask, goal)
    finite = hops[torch.isfinite(hops)]
    return int(finite.max()) if finite.numel() else 0


@dataclass(frozen=True)
class AutoSteps:
    r"""The ``steps="auto"`` rule (module docstring): at least the hop eccentricity, then until the
    greedy policy has settled for ``patience`` steps, at most ``cap`` times the eccentricity.

    Args:
        cap: :math:`c`, the step cap as a multiple of the hop eccentricity (``>= 1``).
        patience: :math:`\rho`, the settling window as a fraction of the eccentricity.

    Examples:
        >>> rule = AutoSteps()
        >>> rule.bounds(10)
        (10, 40, 3)
    """

    cap: float = 4.0
    patience: float = 0.25

    def __post_init__(self) -> None:
        if not self.cap >= 1:
            raise ValueError(f"cap must be >= 1, got {self.cap!r}")
        if not self.patience > 0:
            raise ValueError(f"patience must be > 0, got {self.patience!r}")

    def bounds(self, eccentricity: int) -> tuple[int, int, int]:
        """``(k_0, k_max, p)`` for a batch whose goal's hop eccentricity is ``eccentricity``."""
        k0 = max(1, int(eccentricity))
        return k0, max(k0, math.ceil(self.cap * k0)), max(2, math.ceil(self.patience * k0))
