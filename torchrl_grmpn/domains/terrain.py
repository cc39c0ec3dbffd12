r"""Hiking over terrain: the planner sees horizontal lengths and elevations, the expert plans in time.

A map is an elevation image :math:`z` ``[H, W]`` in metres on square cells of side :math:`a`
(``cell_size``, metres). Its graph has one node per cell, numbered row-major (node :math:`rW + c`), and
each node links to its 8 Moore neighbours. For the edge :math:`u \to v`:

* **observed** (planner inputs): ``pos`` = :math:`a \cdot (r, c)` (horizontal coordinates, metres),
  ``x`` = :math:`z` (elevation, metres, ``[N, 1]``), ``cost`` = the horizontal length
  :math:`d = a` (straight) or :math:`a\sqrt 2` (diagonal);
* **hidden** (the expert's cost): Tobler's hiking time in seconds,

.. math::
    t(d, \Delta z) = \frac{d}{v / 3.6}, \qquad
    v = 6 \exp\!\big(-3.5 \, \lvert \Delta z / d + 0.05 \rvert\big) \ \text{km/h},
    \qquad \Delta z = z_v - z_u ,

fastest (6 km/h) on a gentle 5% descent and anisotropic: :math:`t(d, \Delta z) \ne t(d, -\Delta z)`.

Elevations of the ``"terrain"`` generator are fractal value noise (:func:`value_noise`): octave
:math:`o = 0..O-1` interpolates uniform lattice values in :math:`[-1, 1]` on a lattice of period
:math:`\lambda / 2^o` cells (``wavelength`` :math:`\lambda`) with a random phase, smoothstep-weighted,
and the octaves are summed with amplitudes :math:`p^o` (``persistence``) and normalised to
:math:`n \in [-1, 1]`; then :math:`z = R\,(n + 1) / 2` with the relief :math:`R \sim U[R_0, R_1]` metres
drawn per map. The statistics are the same at every map size (the period is in cells), so slopes on a
256x256 map look like those on a 16x16 one.

:func:`from_elevation` labels a user's own elevation array (a DEM) the same way.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from tensordict import TensorDictBase

from torchrl_grmpn.domains.maze import _size, grid_to_graph
from torchrl_grmpn.domains.registry import GraphSample, register_generator
from torchrl_grmpn.domains.routes import naive_and_optimal_routes
from torchrl_grmpn.domains.validation import check_number
from torchrl_grmpn.graphs import from_edge_list, keys as K, with_expert

__all__ = ["tobler_speed", "tobler_time", "value_noise", "terrain_sample", "terrain", "from_elevation",
           "terrain_routes"]


def tobler_speed(slope: np.ndarray | float) -> np.ndarray:
    r"""Tobler's hiking speed :math:`6 \exp(-3.5 \lvert s + 0.05 \rvert)` km/h at slope :math:`s = \Delta z / d`.

    Examples:
        >>> float(tobler_speed(-0.05)), round(float(tobler_speed(0.0)), 3)
        (6.0, 5.037)
    """
    return 6.0 * np.exp(-3.5 * np.abs(np.asarray(slope, dtype=np.float64) + 0.05))


def tobler_time(d: np.ndarray | float, dz: np.ndarray | float) -> np.ndarray:
    r"""Tobler's hiking time in seconds over horizontal length ``d`` (metres) and rise ``dz`` (metres).

    :math:`t = d / (v / 3.6)` with :math:`v` = :func:`tobler_speed` :math:`(\Delta z / d)` in km/h.

    Shapes:
        - **d**, **dz**: broadcastable arrays (``d > 0``); **output**: their broadcast shape

    Examples:
        >>> round(float(tobler_time(6.0, -0.3)), 9)    # 6 m at the fastest slope (-5%): 6 km/h = 5/3 m/s
        3.6
        >>> bool(tobler_time(10.0, 2.0) > tobler_time(10.0, -2.0))   # uphill is slower
        True
    """
    d = np.asarray(d, dtype=np.float64)
    dz = np.asarray(dz, dtype=np.float64)
    if (d <= 0).any() or not np.isfinite(d).all():
        raise ValueError("d must hold finite horizontal lengths > 0")
    if not np.isfinite(dz).all():
        raise ValueError("dz must be finite")
    return d / (tobler_speed(dz / d) / 3.6)


def _octave(rng: np.random.Generator, H: int, W: int, period: float) -> np.ndarray:
    phase = rng.random(2) * period
    ur, uc = (np.arange(H) + phase[0]) / period, (np.arange(W) + phase[1]) / period
    ir, ic = np.floor(ur).astype(np.int64), np.floor(uc).astype(np.int64)
    fr, fc = ur - ir, uc - ic
    sr, sc = fr * fr * (3.0 - 2.0 * fr), fc * fc * (3.0 - 2.0 * fc)  # smoothstep
    lattice = rng.uniform(-1.0, 1.0, size=(int(ir[-1]) + 2, int(ic[-1]) + 2))
    top = lattice[np.ix_(ir, ic)] * (1 - sc) + lattice[np.ix_(ir, ic + 1)] * sc
    bottom = lattice[np.ix_(ir + 1, ic)] * (1 - sc) + lattice[np.ix_(ir + 1, ic + 1)] * sc
    return top * (1 - sr[:, None]) + bottom * sr[:, None]


def value_noise(
    rng: np.random.Generator,
    size: int | Sequence[int],
    wavelength: float = 16.0,
    octaves: int = 4,
    persistence: float = 0.5,
) -> np.ndarray:
    r"""Fractal value noise in :math:`[-1, 1]` on an ``[H, W]`` grid (module docstring for the sum).

    Args:
        rng: the only random source.
        size: ``H`` (square) or ``(H, W)``.
        wavelength: period of the coarsest octave, in cells (> 0).
        octaves: number of octaves :math:`O \ge 1`; the finest period :math:`\lambda / 2^{O-1}` must be
            at least one cell.
        persistence: amplitude ratio :math:`p \in (0, 1]` between successive octaves.

    Shapes:
        - **output**: ``[H, W]`` float64

    Examples:
        >>> n = value_noise(np.random.default_rng(0), (8, 12))
        >>> again = value_noise(np.random.default_rng(0), (8, 12))
        >>> n.shape, bool(np.abs(n).max() <= 1.0), bool(np.array_equal(n, again))
        ((8, 12), True, True)
    """
    H, W = _size(size)
    if isinstance(octaves, bool) or not isinstance(octaves, (int, np.integer)) or octaves < 1:
        raise ValueError(f"octaves must be an int >= 1, got {octaves!r}")
    if not isinstance(wavelength, (int, float)) or isinstance(wavelength, bool) or not np.isfinite(wavelength):
        raise ValueError(f"wavelength must be a number of cells, got {wavelength!r}")
    if wavelength / 2 ** (octaves - 1) < 1.0:
        raise ValueError(f"wavelength / 2**(octaves - 1) must be >= 1 cell, got wavelength={wavelength}, "
                         f"octaves={octaves}")
    if not isinstance(persistence, (int, float)) or isinstance(persistence, bool) or not 0.0 < persistence <= 1.0:
        raise ValueError(f"persistence must be in (0, 1], got {persistence!r}")
    total = np.zeros((H, W))
    for o in range(int(octaves)):
        total += persistence**o * _octave(rng, H, W, wavelength / 2**o)
    return total / sum(persistence**o for o in range(int(octaves)))


def _relief(rng: np.random.Generator, relief) -> float:
    lo_hi = (relief, relief) if isinstance(relief, (int, float)) and not isinstance(relief, bool) else tuple(relief)
    if len(lo_hi) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in lo_hi) or not (
        0.0 <= lo_hi[0] <= lo_hi[1] < np.inf
    ):
        raise ValueError(f"relief must be metres >= 0 or a range (low, high) with 0 <= low <= high, got {relief!r}")
    return float(rng.uniform(lo_hi[0], lo_hi[1]))


def terrain_sample(elevation: np.ndarray, cell_size: float = 1.0, goal: int | Sequence[int] = 0,
                   demo_starts: np.ndarray | None = None) -> GraphSample:
    r"""The hidden-cost problem of an elevation image (module docstring for the costs).

    Args:
        elevation: ``[H, W]`` finite elevations in metres, ``H * W >= 2``.
        cell_size: side of a cell in metres (> 0).
        goal: goal node (row-major index ``r * W + c``) or cell ``(row, col)``.
        demo_starts: optional start nodes of demonstrations.

    Shapes:
        - **output**: ``pos`` ``[N, 2]`` metres; ``x`` ``[N, 1]``; ``edges`` ``[E, 2]``; ``cost``,
          ``expert_cost`` ``[E]``; ``N = H W``; ``extra["lattice_free"]`` ``[H, W]`` (all True: every cell is a
          node, so the image planners see the map as an image)

    Examples:
        >>> s = terrain_sample(np.array([[0.0, 1.0]]), cell_size=2.0, goal=1)
        >>> s.edges.tolist(), s.cost.tolist(), np.round(s.expert_cost, 3).tolist()
        ([[0, 1], [1, 0]], [2.0, 2.0], [8.226, 5.797])
    """
    z = np.asarray(elevation)
    if z.ndim != 2:
        raise ValueError(f"elevation must be a 2-D [H, W] array, got shape {list(z.shape)}")
    if z.size < 2:
        raise ValueError(f"elevation must have at least 2 cells, got shape {list(z.shape)}")
    if not (np.issubdtype(z.dtype, np.floating) or np.issubdtype(z.dtype, np.integer)) or z.dtype == np.bool_:
        raise TypeError(f"elevation must hold real numbers (metres), got dtype {z.dtype}")
    z = z.astype(np.float64)
    if not np.isfinite(z).all():
        r, c = np.argwhere(~np.isfinite(z))[0]
        raise ValueError(f"elevation holds NaN or inf (first at cell ({r}, {c})); fill the gaps of the DEM first")
    a = check_number(cell_size, "cell_size")
    g = grid_to_graph(np.ones(z.shape, dtype=bool), goal, cost="vin", demo_starts=demo_starts)
    flat = z.reshape(-1)
    d = g.cost * a
    dz = flat[g.edges[:, 1]] - flat[g.edges[:, 0]]
    return GraphSample(g.edges, d, g.pos * a, g.goal, g.demo_starts, g.extra, x=flat[:, None].copy(),
                       expert_cost=tobler_time(d, dz))


@register_generator("terrain")
def terrain(
    rng: np.random.Generator,
    size: int | Sequence[int] = 16,
    cell_size: float = 10.0,
    relief: float | Sequence[float] = (20.0, 80.0),
    wavelength: float = 16.0,
    octaves: int = 4,
    persistence: float = 0.5,
    num_demos: int = 7,
) -> GraphSample:
    r"""One procedural hiking problem: a fractal elevation map, a uniform goal, ``num_demos`` other starts.

    Args:
        rng: the only random source (same state, same bytes).
        size: ``H`` (square) or ``(H, W)`` cells.
        cell_size: cell side in metres.
        relief: the map's largest possible height range :math:`R` in metres, or a range
            ``(low, high)`` it is drawn from per map (default 20-80 m: slopes of up to about 40%
            on 10 m cells).
        wavelength, octaves, persistence: the noise (:func:`value_noise`; periods 16, 8, 4, 2 cells).
        num_demos: demonstration starts, distinct and other than the goal.

    Shapes:
        - **output**: ``pos`` ``[H W, 2]`` metres; ``x`` ``[H W, 1]`` elevation; ``cost`` (horizontal
          length) and ``expert_cost`` (Tobler time, s) ``[E]``

    Examples:
        >>> s = terrain(np.random.default_rng(0), size=6)
        >>> s.pos.shape, s.x.shape, len(s.demo_starts), bool((s.expert_cost >= s.cost / (6 / 3.6)).all())
        ((36, 2), (36, 1), 7, True)
    """
    if isinstance(num_demos, bool) or not isinstance(num_demos, (int, np.integer)) or num_demos < 0:
        raise ValueError(f"num_demos must be an int >= 0, got {num_demos!r}")
    H, W = _size(size)
    a = check_number(cell_size, "cell_size")
    R = _relief(rng, relief)
    z = R * (value_noise(rng, (H, W), wavelength, octaves, persistence) + 1.0) / 2.0
    n = H * W
    goal = int(rng.integers(n))
    others = np.delete(np.arange(n), goal)
    starts = rng.choice(others, size=min(int(num_demos), len(others)), replace=False)
    return terrain_sample(z, a, goal, np.asarray(starts, dtype=np.int64))


def from_elevation(elevation: np.ndarray, cell_size: float = 1.0, goal: int | Sequence[int] = 0) -> TensorDictBase:
    r"""A labelled one-graph batch (``batch_size=[1]``) from any 2-D elevation array (e.g. a DEM).

    Nodes are the cells in row-major order; ``("graph","pos")`` = horizontal coordinates in metres,
    ``("graph","x")`` = elevation in metres, ``("graph","edge_cost")`` = horizontal length in metres,
    ``("expert","cost")`` = Tobler's hiking time in seconds, ``("lattice","free")`` = the all-True image (so
    that VIN and GPPN plan on it too), and the expert labels (``("expert","dist" | "action" | "optimal")``)
    plan on that time.

    Args:
        elevation: ``[H, W]`` finite elevations in metres (``H * W >= 2``).
        cell_size: side of a cell in metres.
        goal: goal node ``r * W + c`` or cell ``(row, col)``.

    Shapes:
        - **output**: ``pos`` ``[1, H W, 2]``, ``x`` ``[1, H W, 1]``, ``nbr`` ``[1, H W, K]`` (``K = 8`` once
          ``H, W >= 3``), ``("lattice","free")`` ``[1, H, W]``

    Examples:
        >>> g = from_elevation(np.array([[0.0, 0.0], [0.0, 5.0]]), cell_size=10.0, goal=3)
        >>> diagonal = round(float(g["expert", "dist"][0, 0]), 2)  # seconds
        >>> g["graph", "x"].shape, g["graph", "nbr"].shape, diagonal
        (torch.Size([1, 4, 1]), torch.Size([1, 4, 3]), 34.84)
    """
    s = terrain_sample(elevation, cell_size, goal)
    g = from_edge_list(s.edges, len(s.pos), goal=s.goal, cost=s.cost, pos=s.pos, x=s.x, expert_cost=s.expert_cost)
    g.set(K.LATTICE_FREE, torch.from_numpy(s.extra["lattice_free"]).unsqueeze(0))  # for the image planners
    return with_expert(g)


def terrain_routes(
    elevation: np.ndarray, start: int | Sequence[int], goal: int | Sequence[int], cell_size: float = 1.0
) -> dict:
    r"""The naive (shortest horizontal) and the Tobler-optimal (fastest) routes over ``elevation``.

    ``start`` and ``goal`` are nodes ``r * W + c`` or cells ``(row, col)``. Returns
    :func:`~torchrl_grmpn.domains.routes.naive_and_optimal_routes`'s dict: node lists ``"naive"`` and
    ``"optimal"``, and their hiking times ``"naive_cost"`` >= ``"optimal_cost"`` in seconds.

    Examples:
        >>> z = np.zeros((3, 3)); z[1, 1] = 50.0          # a peak in the middle
        >>> r = terrain_routes(z, (1, 0), (1, 2), cell_size=10.0)
        >>> 4 in r["naive"], 4 in r["optimal"], bool(r["naive_cost"] > r["optimal_cost"])
        (True, False, True)
    """
    s = terrain_sample(elevation, cell_size, goal)
    H, W = np.shape(elevation)
    if isinstance(start, (int, np.integer)) and not isinstance(start, bool):
        node = int(start)
    else:
        rc = tuple(int(v) for v in start)
        if len(rc) != 2 or not (0 <= rc[0] < H and 0 <= rc[1] < W):
            raise ValueError(f"start must be a node or a cell (row, col) of the {H}x{W} map, got {start!r}")
        node = rc[0] * W + rc[1]
    return naive_and_optimal_routes(s, node)
