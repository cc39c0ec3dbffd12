r"""2D mazes as lattice graphs: GPPN-style DFS mazes, VIN-style gridworlds, and :func:`grid_to_graph`.

A maze is a boolean image ``free`` ``[H, W]``. Its graph has one node per free cell (numbered in
row-major order), obstacle cells are not nodes, and each node links to its free Moore neighbours
(8-connectivity) with cost

.. math::
    c\big((r, c), (r + \delta_r, c + \delta_c)\big) =
    \begin{cases} 1 & \text{cost="gppn"} \\ \sqrt{\delta_r^2 + \delta_c^2} & \text{cost="vin"} \end{cases}

A diagonal move only needs its target cell free (corners may be cut, as in VIN and GPPN).

Generators (registered for :func:`torchrl_grmpn.data.generate`):

* ``"maze"`` — GPPN: randomised depth-first carving on a stride-2 lattice (cells at even
  ``(row, col)``), then *decimation*: every remaining wall between two lattice cells is removed with
  probability :math:`\rho \sim U[0, 1]` drawn once per maze. The result is always connected.
* ``"gridworld"`` — VIN: a border wall and random axis-aligned rectangular obstacles; starts are
  drawn from the goal's connected component.

Both draw the goal uniformly among free cells and ``num_demos`` (default 7) distinct demonstration
starts among the other free cells.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from scipy.ndimage import label

from torchrl_grmpn.domains.registry import GraphSample, register_generator

__all__ = ["grid_to_graph", "dfs_maze", "vin_gridworld", "cell_index", "maze", "gridworld"]

# Moore offsets in the order that makes row-major neighbour indices increase
_OFFSETS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)], dtype=np.int64)
_COSTS = ("gppn", "vin")


def _as_free(free: np.ndarray, name: str = "free") -> np.ndarray:
    arr = np.asarray(free)
    if arr.ndim != 2 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty [H, W] boolean image, got shape {list(arr.shape)}")
    if arr.dtype != np.bool_:
        if not np.isin(arr, (0, 1)).all():
            raise TypeError(f"{name} must be boolean (or 0/1), got dtype {arr.dtype}")
        arr = arr.astype(bool)
    return arr


def cell_index(free: np.ndarray) -> np.ndarray:
    """Node index of every cell ``[H, W]`` (int64, -1 on obstacles), row-major over free cells.

    Examples:
        >>> cell_index(np.array([[1, 0], [1, 1]], dtype=bool)).tolist()
        [[0, -1], [1, 2]]
    """
    free = _as_free(free)
    idx = np.full(free.shape, -1, dtype=np.int64)
    idx[free] = np.arange(int(free.sum()))
    return idx


def grid_to_graph(
    free: np.ndarray,
    goal: Sequence[int] | int,
    cost: str = "gppn",
    demo_starts: np.ndarray | None = None,
) -> GraphSample:
    r"""The lattice graph of a free-cell image (module docstring for the convention).

    Args:
        free: ``[H, W]`` bool, True on free cells.
        goal: the goal cell ``(row, col)`` (must be free), or a node index.
        cost: ``"gppn"`` (every move costs 1) or ``"vin"`` (:math:`\sqrt 2` on diagonals).
        demo_starts: optional node indices of demonstration starts.

    Shapes:
        - **free**: ``[H, W]``
        - **output**: ``edges`` ``[E, 2]`` sorted by (source, target); ``pos`` ``[N, 2]`` = (row, col);
          ``extra["lattice_free"]`` ``[H, W]``.

    Examples:
        >>> free = np.array([[1, 1], [0, 1]], dtype=bool)
        >>> g = grid_to_graph(free, goal=(1, 1), cost="vin")
        >>> g.edges.tolist(), np.round(g.cost, 3).tolist(), g.goal
        ([[0, 1], [0, 2], [1, 0], [1, 2], [2, 0], [2, 1]], [1.0, 1.414, 1.0, 1.0, 1.414, 1.0], 2)
    """
    free = _as_free(free)
    if cost not in _COSTS:
        raise ValueError(f"cost must be one of {_COSTS}, got {cost!r}")
    H, W = free.shape
    idx = cell_index(free)
    n = int(free.sum())
    if n == 0:
        raise ValueError("free has no free cell")
    if isinstance(goal, (int, np.integer)) and not isinstance(goal, bool):
        if not 0 <= int(goal) < n:
            raise ValueError(f"goal={goal} is outside [0, {n})")
        g = int(goal)
    else:
        rc = tuple(int(v) for v in goal)
        if len(rc) != 2 or not (0 <= rc[0] < H and 0 <= rc[1] < W) or not free[rc]:
            raise ValueError(f"goal must be a free cell (row, col) of the {H}x{W} image, got {goal!r}")
        g = int(idx[rc])
    padded = np.full((H + 2, W + 2), -1, dtype=np.int64)
    padded[1:-1, 1:-1] = idx
    # dst[r, c, k]: node index of the k-th Moore neighbour of (r, c), -1 when blocked
    dst = np.stack([padded[1 + dr : 1 + dr + H, 1 + dc : 1 + dc + W] for dr, dc in _OFFSETS], -1)
    valid = (dst >= 0) & free[..., None]
    r, c, k = np.nonzero(valid)  # row-major: by source, then by offset (= increasing target)
    edges = np.stack([idx[r, c], dst[r, c, k]], -1)
    if cost == "gppn":
        w = np.ones(len(k))
    else:
        w = np.where(np.abs(_OFFSETS[k]).sum(-1) == 2, np.sqrt(2.0), 1.0)
    rows, cols = np.nonzero(free)
    pos = np.stack([rows, cols], -1).astype(np.float64)
    starts = np.zeros(0, dtype=np.int64) if demo_starts is None else np.asarray(demo_starts, dtype=np.int64)
    return GraphSample(edges, w, pos, g, starts, {"lattice_free": free.copy()})


def _size(size: int | Sequence[int]) -> tuple[int, int]:
    hw = (size, size) if isinstance(size, (int, np.integer)) else tuple(size) if isinstance(size, (list, tuple)) else ()
    if len(hw) != 2 or any(not isinstance(v, (int, np.integer)) or v < 2 for v in hw):
        raise ValueError(f"size must be an int >= 2 or a pair (H, W) of such ints, got {size!r}")
    return int(hw[0]), int(hw[1])


def dfs_maze(rng: np.random.Generator, size: int | Sequence[int], decimation: float | None = None) -> np.ndarray:
    r"""A GPPN maze image: randomised DFS on a stride-2 lattice, then decimation.

    Lattice cells sit at even ``(row, col)``; carving from cell :math:`u` to an unvisited neighbour
    :math:`v` frees :math:`v` and the wall cell between them. Decimation then frees each remaining
    wall cell between two lattice cells (and the dead-end wall cells of an even-sized border) with
    probability :math:`\rho` (``decimation``; drawn from :math:`U[0, 1]` when ``None``). Cells with
    both coordinates odd stay walls.

    Shapes:
        - **output**: ``[H, W]`` bool

    Examples:
        >>> m = dfs_maze(np.random.default_rng(0), 7, decimation=0.0)
        >>> m.shape, bool(m[0, 0]), bool(m[1, 1])
        ((7, 7), True, False)
    """
    H, W = _size(size)
    ch, cw = (H + 1) // 2, (W + 1) // 2
    ncell = ch * cw
    free = np.zeros((H, W), dtype=bool)
    flat = free.reshape(-1)
    # neighbour table: cell -> [(neighbour cell, flat index of the wall between)]
    nbrs = []
    for i in range(ch):
        for j in range(cw):
            lst = []
            if i > 0:
                lst.append(((i - 1) * cw + j, (2 * i - 1) * W + 2 * j))
            if i < ch - 1:
                lst.append(((i + 1) * cw + j, (2 * i + 1) * W + 2 * j))
            if j > 0:
                lst.append((i * cw + j - 1, 2 * i * W + 2 * j - 1))
            if j < cw - 1:
                lst.append((i * cw + j + 1, 2 * i * W + 2 * j + 1))
            nbrs.append(lst)
    cell_flat = [2 * (c // cw) * W + 2 * (c % cw) for c in range(ncell)]
    u = rng.random(2 * ncell).tolist()
    visited = [False] * ncell
    cur = int(rng.integers(ncell))
    visited[cur] = True
    flat[cell_flat[cur]] = True
    stack = [cur]
    t = 0
    while stack:
        cur = stack[-1]
        cand = [x for x in nbrs[cur] if not visited[x[0]]]
        if not cand:
            stack.pop()
            continue
        nxt, wall = cand[int(u[t] * len(cand))]
        t += 1
        visited[nxt] = True
        flat[wall] = True
        flat[cell_flat[nxt]] = True
        stack.append(nxt)
    rate = float(rng.random()) if decimation is None else float(decimation)
    if not 0.0 <= rate <= 1.0:
        raise ValueError(f"decimation must be in [0, 1], got {decimation}")
    rr, cc = np.indices((H, W))
    connector = ((rr + cc) % 2 == 1) & ~free
    opened = connector & (rng.random((H, W)) < rate)
    return free | opened


def vin_gridworld(
    rng: np.random.Generator, size: int | Sequence[int],
    max_obstacles: int | None = None, max_obstacle_size: int | None = None,
) -> np.ndarray:
    r"""A VIN gridworld image: a border wall and up to ``max_obstacles`` random rectangles.

    Each rectangle has sides in :math:`[1, \text{max\_obstacle\_size}]` and a uniform top-left corner.
    Defaults follow VIN's generator: ``max_obstacles = max(H, W) // 2 + 1``,
    ``max_obstacle_size = max(2, max(H, W) // 4)``.

    Examples:
        >>> g = vin_gridworld(np.random.default_rng(0), 8)
        >>> g.shape, bool(g[0].any()), bool(g[1:-1, 1:-1].any())
        ((8, 8), False, True)
    """
    H, W = _size(size)
    if H < 3 or W < 3:
        raise ValueError(f"a gridworld needs size >= 3 (one free cell inside the border), got {size!r}")
    m = max(H, W)
    n_obs = m // 2 + 1 if max_obstacles is None else int(max_obstacles)
    side = max(2, m // 4) if max_obstacle_size is None else int(max_obstacle_size)
    if n_obs < 0 or side < 1:
        raise ValueError("max_obstacles must be >= 0 and max_obstacle_size >= 1")
    free = np.ones((H, W), dtype=bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    count = int(rng.integers(0, n_obs + 1))
    hs = rng.integers(1, side + 1, size=count)
    ws = rng.integers(1, side + 1, size=count)
    r0 = rng.integers(1, H - 1, size=count)
    c0 = rng.integers(1, W - 1, size=count)
    for h, w, r, c in zip(hs, ws, r0, c0):
        candidate = free.copy()
        candidate[r : r + h, c : c + w] = False
        if candidate.sum() >= 2:  # keep a goal and a start
            free = candidate
    return free


def _component(free: np.ndarray, cell: tuple[int, int]) -> np.ndarray:
    lab, _ = label(free, structure=np.ones((3, 3), dtype=int))
    return lab == lab[cell]


def _finish(
    rng: np.random.Generator, free: np.ndarray, cost: str, num_demos: int, reach: np.ndarray | None
) -> GraphSample:
    if not isinstance(num_demos, (int, np.integer)) or num_demos < 0:
        raise ValueError(f"num_demos must be an int >= 0, got {num_demos!r}")
    idx = cell_index(free)
    n = int(free.sum())
    goal = int(rng.integers(n))
    if reach is None:
        pool = np.arange(n)
    else:
        rows, cols = np.nonzero(free)
        goal_rc = (int(rows[goal]), int(cols[goal]))
        pool = idx[_component(free, goal_rc) & free]
    pool = pool[pool != goal]
    starts = rng.choice(pool, size=min(int(num_demos), len(pool)), replace=False) if len(pool) else pool
    return grid_to_graph(free, goal, cost=cost, demo_starts=np.asarray(starts, dtype=np.int64))


@register_generator("maze")
def maze(
    rng: np.random.Generator,
    size: int | Sequence[int] = 16,
    cost: str = "gppn",
    num_demos: int = 7,
    decimation: float | None = None,
) -> GraphSample:
    """One GPPN maze problem (see :func:`dfs_maze`); goal and ``num_demos`` starts uniform among free cells.

    Examples:
        >>> s = maze(np.random.default_rng(0), size=12)
        >>> s.extra["lattice_free"].shape, len(s.demo_starts), s.pos.shape[1]
        ((12, 12), 7, 2)
    """
    free = dfs_maze(rng, size, decimation)
    return _finish(rng, free, cost, num_demos, None)


@register_generator("gridworld")
def gridworld(
    rng: np.random.Generator,
    size: int | Sequence[int] = 16,
    cost: str = "vin",
    num_demos: int = 7,
    max_obstacles: int | None = None,
    max_obstacle_size: int | None = None,
) -> GraphSample:
    """One VIN gridworld problem (see :func:`vin_gridworld`); starts lie in the goal's component.

    Examples:
        >>> s = gridworld(np.random.default_rng(1), size=8)
        >>> s.extra["lattice_free"].shape, bool(s.cost.max() > 1.0)
        ((8, 8), True)
    """
    free = vin_gridworld(rng, size, max_obstacles, max_obstacle_size)
    return _finish(rng, free, cost, num_demos, free)
