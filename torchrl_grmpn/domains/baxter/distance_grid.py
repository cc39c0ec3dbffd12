"""Sampled distance fields with a guaranteed lower bound, for broad-phase and body collision tests.

A :class:`DistanceGrid` stores, on a regular grid of step :math:`h`, the exact distance :math:`f(x_v)`
from every node :math:`x_v` to a set of shapes (one field per *set* of shapes). The grid box
:math:`C` is convex and holds every shape, so projecting a point onto it never increases its distance
to them (the projection is non-expansive and fixes the shapes), and a distance function is
1-Lipschitz; hence, with :math:`\\bar p = \\Pi_C(p)` and :math:`v` its nearest node,

.. math::

    f(p) \\;\\ge\\; f(\\bar p) \\;\\ge\\; f(x_v) - \\|\\bar p - x_v\\|.

That bound is what :meth:`DistanceGrid.lower_bound` returns: one gather per point, however many shapes
there are.

Shapes:
    - :meth:`DistanceGrid.lower_bound`: ``p [B, 3, S]`` (coordinates on dim 1), ``field [S]`` (set of
      each column) ``-> [B, S]``.

Examples:
    >>> import torch
    >>> ball = lambda x: (x.norm(dim=-1, keepdim=True) - 0.5)  # distance to a ball, one set
    >>> g = DistanceGrid.build(ball, torch.tensor([-1.0] * 3), torch.tensor([1.0] * 3), 0.05)
    >>> p = torch.tensor([[[0.9, 3.0], [0.0, 0.0], [0.0, 0.0]]])   # 0.4 and 2.5 from the ball
    >>> lb = g.lower_bound(p, torch.zeros(2, dtype=torch.long))
    >>> bool(0.35 < lb[0, 0] <= 0.4), bool(0.45 < lb[0, 1] <= 2.5)
    (True, True)
"""
from __future__ import annotations

from typing import Callable

import torch

__all__ = ["DistanceGrid"]


class DistanceGrid:
    """Distance fields of ``n_sets`` shape sets on one regular grid (on one device).

    The node values are stored as float16, clipped to :math:`[-c, c]` and rounded *down* (``cap`` =
    :math:`c`; a smaller value only loosens the bound, and a clipped one only matters beyond :math:`c`), so
    the table stays small enough for the CPU caches: the lookup is one random gather per point.

    Args:
        values: ``[n_sets * X * Y * Z]`` node distances, set-major, then x, y, z.
        lo: ``[3]`` first node; res: grid step; shape: ``(X, Y, Z)``.

    The grid box must hold every shape (that is what makes :meth:`lower_bound` valid outside it).
    """

    def __init__(self, values: torch.Tensor, lo: torch.Tensor, res: float, shape, cap: float = 0.5):
        X, Y, Z = (int(s) for s in shape)
        if values.numel() % (X * Y * Z):
            raise ValueError(f"values ({values.numel()}) is not a multiple of the grid size {X * Y * Z}")
        if values.numel() >= 2**24:
            raise ValueError("grid too large for float32 index arithmetic (>= 2**24 values)")
        if values.dtype != torch.float16:
            # float16 spacing is <= 2**-12 below 0.5: lowering by 2**-12 before rounding rounds down
            v = values.to(torch.float32).clamp(-cap, cap)
            values = (v - 2.0**-12).to(torch.float16)
        self.values = values
        self.cap = float(cap)
        self.res = float(res)
        self.shape = (X, Y, Z)
        self.lo = lo.detach().to("cpu", torch.float64).reshape(3)
        self._inv = 1.0 / self.res
        self._set_size = X * Y * Z
        self._lo_f = [float(v) for v in self.lo.tolist()]
        self._max_f = [float(X - 1), float(Y - 1), float(Z - 1)]
        self._stride_f = [float(Y * Z), float(Z), 1.0]

    @classmethod
    def build(
        cls,
        dist: Callable[[torch.Tensor], torch.Tensor],
        lo: torch.Tensor,
        hi: torch.Tensor,
        res: float,
        block: int = 65536,
    ) -> "DistanceGrid":
        """Sample ``dist(points [n, 3]) -> [n, n_sets]`` on the grid from ``lo`` to (at least) ``hi``.

        Every shape must lie inside ``[lo, hi]``.
        """
        if res <= 0:
            raise ValueError(f"res must be > 0, got {res}")
        lo, hi = lo.to(torch.float32), hi.to(torch.float32)
        shape = (torch.ceil((hi - lo) / res).long() + 1).tolist()
        axes = [lo[k] + res * torch.arange(shape[k], dtype=torch.float32, device=lo.device) for k in range(3)]
        pts = torch.stack(torch.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
        vals = torch.cat([dist(pts[i : i + block]) for i in range(0, len(pts), block)])  # [n, n_sets]
        return cls(vals.t().contiguous().reshape(-1), lo, res, shape)

    @property
    def device(self) -> torch.device:
        return self.values.device

    def to(self, device) -> "DistanceGrid":
        """The same grid on ``device``."""
        return DistanceGrid(self.values.to(device), self.lo, self.res, self.shape, self.cap)

    def lower_bound(self, p: torch.Tensor, field: torch.Tensor) -> torch.Tensor:
        """Lower bounds ``[B, S]`` of the distance from points ``p [B, 3, S]`` to set ``field[s]``."""
        flat = (field * self._set_size).to(torch.float32)
        d2 = None
        for k in range(3):  # per axis on contiguous [B, S] rows: scalar operands, no broadcasting
            u = (p[:, k] - self._lo_f[k]).mul_(self._inv).clamp_(0, self._max_f[k])  # projection onto the grid box
            i = u.round()
            u.sub_(i)
            d2 = u * u if d2 is None else d2.addcmul_(u, u)
            flat = flat + i * self._stride_f[k] if k < 2 else flat + i
        return torch.take(self.values, flat.long()).float() - d2.sqrt_().mul_(self.res)
