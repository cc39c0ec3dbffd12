r"""Graph families that no paper table trains on, for zero-shot planning at scale.

Every family lays :math:`N` nodes in the unit square, joins them by undirected edges of Euclidean cost
and draws the goal uniformly among the nodes of the largest connected component, so that most nodes
can reach it:

=============  ======================================================================================
family         edges
=============  ======================================================================================
``delaunay``   the Delaunay triangulation of :math:`N` uniform points (planar, mean degree ≈ 6)
``streets``    a jittered :math:`s \times s` street grid: 4-neighbour streets, each closed with
               probability ``closure``, plus a diagonal through a block with probability ``diagonal``
``knn``        each of :math:`N` uniform points joined to its ``k`` nearest (symmetrised)
``geometric``  a random geometric graph: points closer than :math:`r = \sqrt{\bar d / (\pi N)}`,
               with :math:`\bar d` the target mean degree (``degree``)
=============  ======================================================================================

Generators are registered for :func:`torchrl_grmpn.data.generate` (``grmpn generate delaunay
--num-nodes 2000 …``); each takes the numpy generator as its only random source.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import Delaunay, cKDTree

from torchrl_grmpn.domains.registry import GraphSample, register_generator

__all__ = ["FAMILIES", "delaunay", "streets", "knn", "geometric", "family_sample"]

#: the registered family generators
FAMILIES = ("delaunay", "streets", "knn", "geometric")


def _count(value, name: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} must be an int >= {low}, got {value!r}")
    return int(value)


def _probability(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
        raise ValueError(f"{name} must be a probability in [0, 1], got {value!r}")
    return float(value)


def family_sample(rng: np.random.Generator, pos: np.ndarray, pairs: np.ndarray, num_demos: int = 1) -> GraphSample:
    """A :class:`~torchrl_grmpn.domains.GraphSample` from undirected ``pairs`` ``[E, 2]`` on ``pos``.

    Edges go both ways with Euclidean cost; the goal and ``num_demos`` demonstration starts are drawn
    among the nodes of the largest connected component.

    Examples:
        >>> s = family_sample(np.random.default_rng(0), np.array([[0.0, 0.0], [3.0, 4.0], [9.0, 9.0]]),
        ...                   np.array([[0, 1]]))
        >>> s.edges.tolist(), s.cost.tolist(), s.goal in (0, 1)
        ([[0, 1], [1, 0]], [5.0, 5.0], True)
    """
    n = len(pos)
    pairs = np.unique(np.sort(np.asarray(pairs, dtype=np.int64).reshape(-1, 2), axis=1), axis=0)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    both = np.concatenate([pairs, pairs[:, ::-1]], 0)
    edges = both[np.lexsort((both[:, 1], both[:, 0]))]
    cost = np.linalg.norm(pos[edges[:, 1]] - pos[edges[:, 0]], axis=1)
    adj = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    _, label = connected_components(adj, directed=False)
    largest = np.flatnonzero(label == np.bincount(label).argmax())
    goal = int(rng.choice(largest))
    others = largest[largest != goal]
    starts = rng.choice(others, size=min(_count(num_demos, "num_demos", 0), len(others)), replace=False)
    return GraphSample(edges, cost, pos, goal, np.asarray(starts, dtype=np.int64))


@register_generator("delaunay")
def delaunay(rng: np.random.Generator, num_nodes: int = 1000, num_demos: int = 1) -> GraphSample:
    """The Delaunay triangulation of ``num_nodes`` uniform points in the unit square.

    Examples:
        >>> s = delaunay(np.random.default_rng(0), num_nodes=50)
        >>> s.pos.shape, 4 < len(s.edges) / 50 < 7
        ((50, 2), True)
    """
    n = _count(num_nodes, "num_nodes", 3)
    pos = rng.random((n, 2))
    tri = Delaunay(pos).simplices
    pairs = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [0, 2]]], 0)
    return family_sample(rng, pos, pairs, num_demos)


@register_generator("streets")
def streets(rng: np.random.Generator, size: int = 32, closure: float = 0.1, diagonal: float = 0.05,
            jitter: float = 0.3, num_demos: int = 1) -> GraphSample:
    """A ``size`` x ``size`` street grid in the unit square with random closures and diagonals.

    Intersection :math:`(r, c)` sits at :math:`((c + 0.5 + u) / s, (r + 0.5 + u') / s)` with
    :math:`u, u' \\sim \\mathcal U(-j/2, j/2)` (``jitter`` :math:`j`).

    Examples:
        >>> s = streets(np.random.default_rng(0), size=6, closure=0.0, diagonal=0.0)
        >>> s.pos.shape, len(s.edges) // 2   # 2 * 6 * 5 streets
        ((36, 2), 60)
    """
    size = _count(size, "size", 2)
    closure, diagonal, jitter = (_probability(v, name) for v, name in
                                 ((closure, "closure"), (diagonal, "diagonal"), (jitter, "jitter")))
    r, c = np.divmod(np.arange(size * size), size)
    pos = np.stack([c + 0.5, r + 0.5], -1) + (rng.random((size * size, 2)) - 0.5) * jitter
    pos = pos / size
    idx = np.arange(size * size).reshape(size, size)
    streets_ = np.concatenate([np.stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()], -1),
                               np.stack([idx[:-1].ravel(), idx[1:].ravel()], -1)], 0)
    streets_ = streets_[rng.random(len(streets_)) >= closure]
    diag = np.stack([idx[:-1, :-1].ravel(), idx[1:, 1:].ravel()], -1)
    anti = np.stack([idx[:-1, 1:].ravel(), idx[1:, :-1].ravel()], -1)
    flip = rng.random(len(diag)) < 0.5
    diagonals = np.where(flip[:, None], diag, anti)[rng.random(len(diag)) < diagonal]
    return family_sample(rng, pos, np.concatenate([streets_, diagonals], 0), num_demos)


@register_generator("knn")
def knn(rng: np.random.Generator, num_nodes: int = 1000, k: int = 6, num_demos: int = 1) -> GraphSample:
    """Each of ``num_nodes`` uniform points joined to its ``k`` nearest, both ways.

    Examples:
        >>> s = knn(np.random.default_rng(0), num_nodes=40, k=3)
        >>> bool((np.bincount(s.edges[:, 0], minlength=40) >= 3).all())
        True
    """
    n = _count(num_nodes, "num_nodes", 2)
    k = _count(k, "k", 1)
    if k >= n:
        raise ValueError(f"k must be < num_nodes = {n}, got {k}")
    pos = rng.random((n, 2))
    _, nn = cKDTree(pos).query(pos, k + 1)
    pairs = np.stack([np.repeat(np.arange(n), k), nn[:, 1:].ravel()], -1)
    return family_sample(rng, pos, pairs, num_demos)


@register_generator("geometric")
def geometric(rng: np.random.Generator, num_nodes: int = 1000, degree: float = 8.0, num_demos: int = 1) -> GraphSample:
    """A random geometric graph of mean degree about ``degree`` on ``num_nodes`` uniform points.

    Examples:
        >>> s = geometric(np.random.default_rng(0), num_nodes=400, degree=8.0)
        >>> 6 < len(s.edges) / 400 < 9
        True
    """
    n = _count(num_nodes, "num_nodes", 2)
    if isinstance(degree, bool) or not isinstance(degree, (int, float)) or not degree > 0:
        raise ValueError(f"degree must be a positive number, got {degree!r}")
    pos = rng.random((n, 2))
    radius = float(np.sqrt(degree / (np.pi * n)))
    pairs = cKDTree(pos).query_pairs(radius, output_type="ndarray")
    return family_sample(rng, pos, pairs, num_demos)
