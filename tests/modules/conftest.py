"""Small graph batches for the module tests: random geometric graphs and 8-connected lattices."""
from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.sparse.csgraph import minimum_spanning_tree
from scipy.spatial import distance_matrix

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K

MOORE = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


def random_graph(rng: np.random.Generator, n: int, k: int = 3):
    """``n`` points in the unit square, each linked to its ``k`` nearest, plus an MST; undirected."""
    pos = rng.random((n, 2))
    d = distance_matrix(pos, pos)
    edges = {(i, int(j)) for i in range(n) for j in np.argsort(d[i])[1 : k + 1]}
    mst = minimum_spanning_tree(d).tocoo()
    edges |= {(int(a), int(b)) for a, b in zip(mst.row, mst.col)}
    return tg.graphs.from_edge_list(sorted(edges), pos=pos, goal=int(rng.integers(n)), directed=False)


def random_batch(seed: int, num: int, n: int = 12, k: int = 3):
    rng = np.random.default_rng(seed)
    return tg.graphs.with_expert(tg.graphs.stack([random_graph(rng, n + int(rng.integers(0, 4)), k)
                                                  for _ in range(num)]))


def lattice_graph(free: np.ndarray, goal_cell: tuple[int, int] | None = None, rng=None):
    """Free cells of ``free`` [H, W] as nodes, 8-connected with unit cost (GPPN convention)."""
    H, W = free.shape
    cells = [(r, c) for r in range(H) for c in range(W) if free[r, c]]
    index = {rc: i for i, rc in enumerate(cells)}
    edges = [
        (index[(r, c)], index[(r + dr, c + dc)])
        for (r, c) in cells
        for dr, dc in MOORE
        if (r + dr, c + dc) in index
    ]
    if goal_cell is None:
        goal_cell = cells[int(rng.integers(len(cells)))] if rng is not None else cells[-1]
    g = tg.graphs.from_edge_list(edges, len(cells), cost=np.ones(len(edges)), pos=np.asarray(cells, float),
                                 goal=index[goal_cell], max_degree=8)
    g.set(K.LATTICE_FREE, torch.as_tensor(free, dtype=torch.bool)[None])
    return g


def lattice_batch(seed: int, num: int, size: int = 6, density: float = 0.25):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(num):
        free = rng.random((size, size)) > density
        free[0, 0] = True
        out.append(lattice_graph(free, rng=rng))
    return tg.graphs.with_expert(tg.graphs.stack(out))


@pytest.fixture
def graphs():
    return random_batch(0, 4)


@pytest.fixture
def lattices():
    return lattice_batch(0, 3)


@pytest.fixture
def one_thread():
    """Tiny models train faster on one thread than on cores shared with other processes."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)
