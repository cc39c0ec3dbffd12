r"""Terrain types seen through noisy colours (the Warcraft shortest-path benchmark's setting, generated).

A map is a type image :math:`\tau` ``[H, W]`` over :math:`T` terrain types: Voronoi patches around
:math:`P \sim \mathrm{Poisson}(HW / A)` uniform seeds (``patch_area`` :math:`A` cells per patch), each
patch of a type drawn from ``type_probs``. A pair ``patch_area=(lo, hi)`` draws each map's :math:`A`
log-uniformly in :math:`[lo, hi]`: a training family whose small maps hold several types (and so say how
the types' costs compare), beside maps of one or two big patches. Its graph is the 8-connected grid of
:mod:`~torchrl_grmpn.domains.maze` (nodes row-major, ``pos`` = (row, col) in cells, every cell a node).

* **hidden** (the expert's cost): type :math:`k` has the vertex cost :math:`w_k` (:data:`TYPE_COSTS`,
  in 1..10 as in the benchmark), and the edge :math:`u \to v` of horizontal length
  :math:`\ell_{uv} \in \{1, \sqrt 2\}` costs :math:`w_{\tau(v)} \, \ell_{uv}` (its head's cost);
* **observed**: ``cost`` = :math:`\ell_{uv}` (the given cost knows nothing of types) and
  ``x`` ``[N, 3]`` = the type's colour :math:`\mu_{\tau(i)}` (:data:`TYPE_COLOURS`, RGB in [0, 1])
  plus i.i.d. Gaussian noise :math:`\mathcal N(0, \sigma^2 I)` (``noise`` :math:`\sigma`).

The noise is strong enough that the nearest-colour classifier of one cell,
:math:`\hat\tau(i) = \arg\min_k \lVert x_i - \mu_k \rVert`, is wrong on about 17.5% of the cells at
the default :math:`\sigma = 0.15` (:func:`cell_error_rate`), so a planner has to pool over the
neighbours, which mostly share the cell's patch: a majority vote of the readings in the 3x3 window
(:func:`window_error_rate`) cuts the error to 6-7%.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from scipy.ndimage import uniform_filter
from scipy.spatial import cKDTree

from torchrl_grmpn.domains.maze import _size, grid_to_graph
from torchrl_grmpn.domains.registry import GraphSample, register_generator

__all__ = [
    "TYPE_NAMES", "TYPE_COSTS", "TYPE_COLOURS", "type_map", "observe", "classify_cells", "cell_error_rate",
    "window_error_rate", "terrain_types",
]

#: the terrain types, their hidden vertex costs and their colours (RGB in [0, 1])
TYPE_NAMES = ("road", "grass", "forest", "hills", "water")
TYPE_COSTS = np.array([1.0, 2.0, 4.0, 7.0, 10.0])
TYPE_COLOURS = np.array([
    [0.80, 0.70, 0.50],  # road: sand
    [0.45, 0.75, 0.30],  # grass: light green
    [0.15, 0.45, 0.20],  # forest: dark green
    [0.55, 0.45, 0.35],  # hills: brown
    [0.20, 0.40, 0.75],  # water: blue
])
DEFAULT_NOISE = 0.15


def _check_probs(type_probs, T: int) -> np.ndarray:
    p = np.full(T, 1.0 / T) if type_probs is None else np.asarray(type_probs, dtype=np.float64).reshape(-1)
    if p.shape != (T,) or not np.isfinite(p).all() or (p < 0).any() or not p.sum() > 0:
        raise ValueError(f"type_probs must be {T} non-negative weights (one per type), got {type_probs!r}")
    return p / p.sum()


def _patch_range(patch_area) -> tuple[float, float]:
    """``(lo, hi)`` of a ``patch_area`` that is a number of cells >= 1 or a pair ``lo <= hi`` of them."""
    def cells(a) -> bool:
        return not isinstance(a, bool) and isinstance(a, (int, float, np.integer, np.floating)) and 1.0 <= a < np.inf

    if cells(patch_area):
        return float(patch_area), float(patch_area)
    if (isinstance(patch_area, Sequence) and not isinstance(patch_area, str) and len(patch_area) == 2
            and all(cells(a) for a in patch_area) and patch_area[0] <= patch_area[1]):
        return float(patch_area[0]), float(patch_area[1])
    raise ValueError(f"patch_area must be a number of cells >= 1 or a pair (lo, hi) of them with lo <= hi, "
                     f"got {patch_area!r}")


def type_map(rng: np.random.Generator, size: int | Sequence[int], patch_area: float | Sequence[float] = 24.0,
             type_probs: Sequence[float] | None = None, num_types: int = len(TYPE_NAMES)) -> np.ndarray:
    r"""A Voronoi patch map ``[H, W]`` of type indices in ``0..num_types-1`` (module docstring).

    Examples:
        >>> t = type_map(np.random.default_rng(0), 12)
        >>> t.shape, t.dtype, int(t.min()) >= 0 and int(t.max()) < 5
        ((12, 12), dtype('int64'), True)
        >>> type_map(np.random.default_rng(0), 12, patch_area=(8, 96)).shape   # each map's patch size drawn
        (12, 12)
    """
    H, W = _size(size)
    lo, hi = _patch_range(patch_area)
    p = _check_probs(type_probs, num_types)
    area = lo if lo == hi else float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
    count = max(1, int(rng.poisson(H * W / area)))
    seeds = rng.random((count, 2)) * (H, W)
    kinds = rng.choice(num_types, size=count, p=p)
    cells = np.stack(np.divmod(np.arange(H * W), W), -1) + 0.5
    _, nearest = cKDTree(seeds).query(cells)
    return kinds[nearest].reshape(H, W).astype(np.int64)


def observe(rng: np.random.Generator, types: np.ndarray, noise: float = DEFAULT_NOISE,
            colours: np.ndarray = TYPE_COLOURS) -> np.ndarray:
    r"""Noisy colour observations :math:`x_i = \mu_{\tau(i)} + \sigma \epsilon_i` of a type map, ``[H W, C]``.

    Examples:
        >>> x = observe(np.random.default_rng(0), np.zeros((2, 2), dtype=np.int64), noise=0.0)
        >>> x.shape, x[0].tolist()
        ((4, 3), [0.8, 0.7, 0.5])
    """
    if isinstance(noise, bool) or not isinstance(noise, (int, float)) or not 0.0 <= noise < np.inf:
        raise ValueError(f"noise must be a standard deviation >= 0, got {noise!r}")
    mu = np.asarray(colours, dtype=np.float64)[np.asarray(types).reshape(-1)]
    return mu + noise * rng.standard_normal(mu.shape)


def classify_cells(x: np.ndarray, colours: np.ndarray = TYPE_COLOURS) -> np.ndarray:
    """Nearest-colour type of every observation ``x [N, C]`` -> ``[N]``.

    Examples:
        >>> classify_cells(np.array([[0.2, 0.4, 0.7], [0.8, 0.7, 0.5]])).tolist()
        [4, 0]
    """
    x = np.asarray(x, dtype=np.float64)
    colours = np.asarray(colours, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != colours.shape[1]:
        raise ValueError(f"x must have shape [N, {colours.shape[1]}], got {list(x.shape)}")
    return ((x[:, None, :] - colours[None]) ** 2).sum(-1).argmin(-1)


def cell_error_rate(x: np.ndarray, types: np.ndarray, colours: np.ndarray = TYPE_COLOURS) -> float:
    """Share of cells whose own observation's nearest colour is not their type.

    Examples:
        >>> t = type_map(np.random.default_rng(0), 30)
        >>> 0.10 <= cell_error_rate(observe(np.random.default_rng(1), t), t) < 0.35
        True
    """
    return float((classify_cells(x, colours) != np.asarray(types).reshape(-1)).mean())


def window_error_rate(x: np.ndarray, types: np.ndarray, colours: np.ndarray = TYPE_COLOURS, window: int = 3) -> float:
    """As :func:`cell_error_rate` for a majority vote of the nearest-colour types in each cell's window.

    Every cell takes the type read most often in its ``window`` x ``window`` neighbourhood (its own
    reading on a tie); ``types`` ``[H, W]`` gives the map's shape. A far smaller error than
    :func:`cell_error_rate` shows that the neighbours make a cell's type recoverable.

    Examples:
        >>> t = type_map(np.random.default_rng(0), 30)
        >>> x = observe(np.random.default_rng(1), t)
        >>> window_error_rate(x, t) < cell_error_rate(x, t) / 2
        True
    """
    t = np.asarray(types)
    if t.ndim != 2:
        raise ValueError(f"types must be the [H, W] type map, got shape {list(t.shape)}")
    if isinstance(window, bool) or not isinstance(window, (int, np.integer)) or window < 1 or window % 2 == 0:
        raise ValueError(f"window must be an odd int >= 1, got {window!r}")
    colours = np.asarray(colours, dtype=np.float64)
    own = np.eye(len(colours))[classify_cells(x, colours)].reshape(*t.shape, -1)
    votes = uniform_filter(own, size=(window, window, 1), mode="nearest") * window**2 + 0.5 * own
    return float((votes.argmax(-1) != t).mean())


@register_generator("terrain_types")
def terrain_types(
    rng: np.random.Generator,
    size: int | Sequence[int] = 12,
    noise: float = DEFAULT_NOISE,
    patch_area: float | Sequence[float] = 24.0,
    type_probs: Sequence[float] | None = None,
    type_costs: Sequence[float] | None = None,
    num_demos: int = 7,
) -> GraphSample:
    r"""One terrain-types problem: a patch map, its noisy colours, a uniform goal, ``num_demos`` starts.

    Args:
        rng: the only random source (same state, same bytes).
        size: ``H`` (square) or ``(H, W)`` cells; the benchmark's sizes are 12, 18, 24 and 30.
        noise: colour noise :math:`\sigma` (default 0.15: about 17.5% of cells misread alone).
        patch_area: mean patch size in cells, or a pair ``(lo, hi)``: each map draws its own, log-uniformly.
        type_probs: weights of the 5 types (default uniform).
        type_costs: hidden vertex costs of the 5 types (default :data:`TYPE_COSTS` = 1, 2, 4, 7, 10).
        num_demos: demonstration starts, distinct and other than the goal.

    Shapes:
        - **output**: ``pos`` ``[H W, 2]`` (row, col); ``x`` ``[H W, 3]``; ``cost`` (length) and
          ``expert_cost`` ``[E]``; ``extra["cell_type"]`` ``[H, W]`` (the hidden types, for figures
          and :func:`cell_error_rate`); ``extra["lattice_free"]`` ``[H, W]`` (all True, for the image planners)

    Examples:
        >>> s = terrain_types(np.random.default_rng(0), size=12)
        >>> s.x.shape, s.extra["cell_type"].shape, bool((s.expert_cost >= s.cost).all())
        ((144, 3), (12, 12), True)
    """
    if isinstance(num_demos, bool) or not isinstance(num_demos, (int, np.integer)) or num_demos < 0:
        raise ValueError(f"num_demos must be an int >= 0, got {num_demos!r}")
    w = TYPE_COSTS if type_costs is None else np.asarray(type_costs, dtype=np.float64).reshape(-1)
    if w.shape != TYPE_COSTS.shape or not np.isfinite(w).all() or (w <= 0).any():
        raise ValueError(f"type_costs must be {len(TYPE_COSTS)} finite costs > 0, got {type_costs!r}")
    types = type_map(rng, size, patch_area, type_probs)
    x = observe(rng, types, noise)
    n = types.size
    goal = int(rng.integers(n))
    starts = rng.choice(np.delete(np.arange(n), goal), size=min(int(num_demos), n - 1), replace=False)
    g = grid_to_graph(np.ones(types.shape, dtype=bool), goal, cost="vin",
                      demo_starts=np.asarray(starts, dtype=np.int64))
    expert = w[types.reshape(-1)[g.edges[:, 1]]] * g.cost
    return GraphSample(g.edges, g.cost, g.pos, g.goal, g.demo_starts, extra={**g.extra, "cell_type": types},
                       x=x, expert_cost=expert)
