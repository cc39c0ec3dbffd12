r"""Irregular graphs (GVIN / GrMPN §4.2): geographical threshold graphs in :math:`[0, 1]^2` plus a Euclidean MST.

Node :math:`i` gets a uniform position :math:`x_i \in [0,1]^2` and a weight :math:`w_i`;
:func:`networkx.geographical_threshold_graph` joins :math:`i, j` when

.. math::
    (w_i + w_j)\, \lVert x_i - x_j \rVert^{-2} \ge \theta,

evaluated for all pairs at once with numpy (``backend="numpy"``, the default; the same rule as
networkx's pure-Python loop over pairs, checked edge for edge in the tests) or by networkx itself
(``backend="networkx"``). The edges of the Euclidean minimum spanning tree (``scipy.sparse.csgraph``) are added so that
every graph is connected. Edge cost = Euclidean length, edges in both directions.

Presets (``kind``) and their statistics (docs/datasets.md; Table 6 of the paper):

=========  ======================  ==========  =====================================
kind       weights :math:`w_i`     theta       what it gives
=========  ======================  ==========  =====================================
dense      1 (all equal)           20.5        100 nodes ≈1.1k edges, 150 ≈2.5k
sparse     Exp(1) (networkx)       97          100 nodes ≈285 edges
tree       Exp(1)                  200         50 nodes ≈ MST + 10 edges (near-trees)
=========  ======================  ==========  =====================================

Statistics of an undirected graph with :math:`N` nodes, :math:`E` edges and degrees :math:`d_i`:
``%Sparsity`` :math:`= 2E / N^2` and ``Regularity`` :math:`= \bar d / \operatorname{std}(d)` (mean
over std of the degree; a regular graph has infinite regularity). These two definitions reproduce
the paper's pairs (edges, %sparsity): 285/0.057, 1097/0.219, 2493/0.221 exactly.
"""
from __future__ import annotations

import networkx as nx
import numpy as np
from scipy.sparse.csgraph import minimum_spanning_tree
from scipy.spatial.distance import pdist, squareform

from torchrl_grmpn.domains.registry import GraphSample, register_generator

__all__ = ["PRESETS", "irregular", "irregular_graph", "threshold_pairs", "graph_statistics"]

#: kind -> (weight model, theta)
PRESETS = {"dense": ("constant", 20.5), "sparse": ("exponential", 97.0), "tree": ("exponential", 200.0)}
_WEIGHTS = ("constant", "exponential")


_BACKENDS = ("numpy", "networkx")


def threshold_pairs(pos: np.ndarray, weight: np.ndarray, theta: float, backend: str = "numpy") -> np.ndarray:
    r"""Pairs ``[M, 2]`` (``i < j``, sorted) joined by the geographical threshold rule.

    :math:`(w_i + w_j)\, \lVert x_i - x_j \rVert^{-2} \ge \theta`, as
    :func:`networkx.geographical_threshold_graph` with its default ``p_dist``.

    Examples:
        >>> pos = np.array([[0.0, 0.0], [0.1, 0.0], [1.0, 1.0]])
        >>> threshold_pairs(pos, np.ones(3), theta=10.0).tolist()
        [[0, 1]]
    """
    if backend not in _BACKENDS:
        raise ValueError(f"backend must be one of {_BACKENDS}, got {backend!r}")
    n = len(pos)
    if backend == "networkx":
        G = nx.geographical_threshold_graph(
            n, float(theta), pos={i: pos[i].tolist() for i in range(n)}, weight={i: float(weight[i]) for i in range(n)}
        )
        pairs = np.asarray([(min(u, v), max(u, v)) for u, v in G.edges()], dtype=np.int64).reshape(-1, 2)
        return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    i, j = np.triu_indices(n, 1)
    d = np.sqrt(((pos[i] - pos[j]) ** 2).sum(-1))
    with np.errstate(divide="ignore"):
        join = (weight[i] + weight[j]) * d**-2.0 >= theta
    return np.stack([i[join], j[join]], -1).astype(np.int64)


def irregular_graph(
    rng: np.random.Generator, num_nodes: int, theta: float, weights: str = "exponential", backend: str = "numpy"
) -> tuple[np.ndarray, np.ndarray]:
    """Positions ``[N, 2]`` and undirected edges ``[E, 2]`` (``i < j``, sorted) of one graph.

    Examples:
        >>> pos, edges = irregular_graph(np.random.default_rng(0), 20, theta=50.0)
        >>> pos.shape, len(edges) >= 19   # at least the spanning tree
        ((20, 2), True)
    """
    if not isinstance(num_nodes, (int, np.integer)) or num_nodes < 2:
        raise ValueError(f"num_nodes must be an int >= 2, got {num_nodes!r}")
    if not np.isfinite(theta) or theta <= 0:
        raise ValueError(f"theta must be a positive number, got {theta!r}")
    if weights not in _WEIGHTS:
        raise ValueError(f"weights must be one of {_WEIGHTS}, got {weights!r}")
    n = int(num_nodes)
    pos = rng.random((n, 2))
    w = np.ones(n) if weights == "constant" else rng.exponential(1.0, n)
    tree = minimum_spanning_tree(squareform(pdist(pos))).tocoo()
    mst = np.stack([np.minimum(tree.row, tree.col), np.maximum(tree.row, tree.col)], -1).astype(np.int64)
    pairs = np.concatenate([threshold_pairs(pos, w, theta, backend), mst], 0)
    edges = np.unique(pairs, axis=0)
    return pos, edges


@register_generator("irregular")
def irregular(
    rng: np.random.Generator,
    num_nodes: int = 100,
    kind: str = "dense",
    theta: float | None = None,
    weights: str | None = None,
    num_demos: int = 1,
    backend: str = "numpy",
) -> GraphSample:
    """One irregular-graph problem: a ``kind`` preset graph, a uniform goal, ``num_demos`` other starts.

    ``theta``/``weights`` override the preset's; ``backend`` picks who evaluates the threshold rule
    (:func:`threshold_pairs`; both give the same graph).

    Shapes:
        - **output**: ``pos`` ``[N, 2]``; ``edges`` ``[2E, 2]`` (both directions, sorted); ``cost`` ``[2E]``

    Examples:
        >>> s = irregular(np.random.default_rng(0), num_nodes=10, kind="sparse")
        >>> s.pos.shape, bool(np.allclose(s.cost, np.linalg.norm(s.pos[s.edges[:, 1]] - s.pos[s.edges[:, 0]], axis=1)))
        ((10, 2), True)
    """
    if kind not in PRESETS:
        raise ValueError(f"kind must be one of {sorted(PRESETS)}, got {kind!r}")
    if not isinstance(num_demos, (int, np.integer)) or num_demos < 0:
        raise ValueError(f"num_demos must be an int >= 0, got {num_demos!r}")
    w_model, th = PRESETS[kind]
    pos, und = irregular_graph(rng, num_nodes, th if theta is None else float(theta), weights or w_model, backend)
    both = np.concatenate([und, und[:, ::-1]], 0)
    edges = both[np.lexsort((both[:, 1], both[:, 0]))]
    cost = np.linalg.norm(pos[edges[:, 1]] - pos[edges[:, 0]], axis=1)
    goal = int(rng.integers(num_nodes))
    others = np.delete(np.arange(num_nodes), goal)
    starts = rng.choice(others, size=min(int(num_demos), len(others)), replace=False)
    return GraphSample(edges, cost, pos, goal, np.asarray(starts, dtype=np.int64))


def graph_statistics(samples) -> dict[str, float]:
    """Mean ``edges`` (undirected), ``sparsity`` (2E/N²) and ``regularity`` (mean/std degree) of samples.

    Examples:
        >>> ss = [irregular(np.random.default_rng(i), num_nodes=30, kind="dense") for i in range(3)]
        >>> sorted(graph_statistics(ss))
        ['edges', 'regularity', 'sparsity']
    """
    E, S, R = [], [], []
    for s in samples:
        n = len(s.pos)
        e = np.asarray(s.edges)
        und = e[e[:, 0] < e[:, 1]]
        deg = np.bincount(und.reshape(-1), minlength=n)
        E.append(len(und))
        S.append(2 * len(und) / n**2)
        R.append(deg.mean() / max(deg.std(), 1e-12))
    return {"edges": float(np.mean(E)), "sparsity": float(np.mean(S)), "regularity": float(np.mean(R))}
