r"""Small named probes of learning a hidden cost.

``"swamp"``: :math:`N` uniform points in the unit square, each joined to its ``k`` nearest and to the
Euclidean minimum spanning tree (undirected, so the graph is connected). The planner is given the
positions and each edge's length :math:`\ell_{uv}`; the expert plans on

.. math::
    c_{uv} = \ell_{uv} \cdot \begin{cases} f & p_v^{(0)} > b \\ 1 & \text{otherwise} \end{cases}

(``factor`` :math:`f = 4`, ``boundary`` :math:`b = 0.5`): an edge into the swamp, the right half of the
square, costs four times its length. A planner that learns the swamp recovers :math:`f` as the ratio of
its learned cost inside to outside.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import minimum_spanning_tree
from scipy.spatial import cKDTree
from scipy.spatial.distance import pdist, squareform

from torchrl_grmpn.domains.families import _count, family_sample
from torchrl_grmpn.domains.registry import GraphSample, register_generator

__all__ = ["swamp"]


@register_generator("swamp")
def swamp(rng: np.random.Generator, num_nodes: int = 15, k: int = 3, factor: float = 4.0, boundary: float = 0.5,
          num_demos: int = 1) -> GraphSample:
    r"""One swamp problem (module docstring): a k-nearest + MST graph whose right half costs ``factor`` x.

    Shapes:
        - **output**: ``pos`` ``[N, 2]``; ``cost`` (length) and ``expert_cost`` ``[E]``

    Examples:
        >>> s = swamp(np.random.default_rng(0), num_nodes=20)
        >>> into = s.pos[s.edges[:, 1], 0] > 0.5
        >>> scaled = np.allclose(s.expert_cost[into], 4 * s.cost[into])
        >>> kept = np.array_equal(s.expert_cost[~into], s.cost[~into])
        >>> bool(scaled), bool(kept)
        (True, True)
    """
    n = _count(num_nodes, "num_nodes", 2)
    k = _count(k, "k", 1)
    if k >= n:
        raise ValueError(f"k must be < num_nodes = {n}, got {k}")
    for name, v in (("factor", factor), ("boundary", boundary)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            raise ValueError(f"{name} must be a finite number, got {v!r}")
    if factor <= 0:
        raise ValueError(f"factor must be > 0, got {factor!r}")
    pos = rng.random((n, 2))
    _, nn = cKDTree(pos).query(pos, k + 1)
    tree = minimum_spanning_tree(squareform(pdist(pos))).tocoo()
    pairs = np.concatenate([np.stack([np.repeat(np.arange(n), k), nn[:, 1:].ravel()], -1),
                            np.stack([tree.row, tree.col], -1)], 0)
    s = family_sample(rng, pos, pairs, num_demos)
    s.expert_cost = s.cost * np.where(s.pos[s.edges[:, 1], 0] > boundary, float(factor), 1.0)
    return s
