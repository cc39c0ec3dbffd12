r"""Batched PRM roadmaps in torch: sample, reject in collision, connect the k nearest, check edges.

For :math:`n` milestones in a :math:`d`-dimensional space each milestone is joined to its
:math:`k` nearest neighbours, with the PRM* choice (Karaman & Frazzoli, 2011)

.. math::
    k(n) = \left\lceil e \left(1 + \tfrac{1}{d}\right) \ln n \right\rceil ,

and a candidate edge is kept when the local planner (:func:`.collision.motions_in_collision`, fixed
resolution by default) finds it free. The roadmap is undirected: an edge is kept when either end
point has the other among its :math:`k` nearest, and is stored in both directions with its Euclidean
length as cost. All scenes of a batch are processed together.

``connection="forest"`` builds the *basic* PRM of LaValle (2006, §5.6.1, Fig. 5.25) instead: milestones
are inserted in sample order, and milestone :math:`i` tries its :math:`k` nearest earlier milestones,
nearest first, joining one only when it lies in another connected component (``same_component``, a
union-find test) and the edge is free. Every accepted edge merges two components, so the roadmap is a
spanning forest of the free candidate edges, with one path between any two milestones. Accepting an edge exactly when
it joins two components, in the order :math:`(i, \lVert q_i - q_j \rVert)`, is Kruskal's rule, so the
forest is the minimum spanning forest for the edge weights :math:`w_{ij} = i + \lVert q_i - q_j \rVert / 2`
(:math:`\lVert\cdot\rVert < \sqrt 2` in the unit square keeps that order), computed with
:func:`scipy.sparse.csgraph.minimum_spanning_tree`; only the current forest's edges are collision-checked
(see :func:`_insertion_forest`).

Randomness comes only from a :class:`numpy.random.Generator` (configurations are drawn with numpy and
then checked in torch), so the same generator state gives the same roadmaps bit for bit.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import torch
from scipy.sparse.csgraph import minimum_spanning_tree

from torchrl_grmpn.domains.prm2d.collision import as_obstacles, motions_in_collision, points_in_collision

__all__ = ["Roadmap", "CONNECTIONS", "prm_star_k", "sample_free", "build_roadmaps"]

CONNECTIONS = ("all", "forest")


@dataclass
class Roadmap:
    """One roadmap: ``pos [N, 2]`` float64, ``edges [E, 2]`` int64 (both directions), ``cost [E]`` float64."""

    pos: np.ndarray
    edges: np.ndarray
    cost: np.ndarray


def prm_star_k(n: int, d: int = 2) -> int:
    """The PRM* neighbour count :math:`\\lceil e (1 + 1/d) \\ln n \\rceil`, at most ``n - 1``.

    Examples:
        >>> prm_star_k(200), prm_star_k(500), prm_star_k(2)
        (22, 26, 1)
    """
    if n < 2 or d < 1:
        raise ValueError(f"need n >= 2 and d >= 1, got n={n}, d={d}")
    return max(1, min(n - 1, math.ceil(math.e * (1.0 + 1.0 / d) * math.log(n))))


def sample_free(
    params: torch.Tensor,
    kind: torch.Tensor,
    mask: torch.Tensor,
    num_nodes: int,
    rng: np.random.Generator,
    robot_radius: float = 0.0,
    max_rounds: int = 200,
) -> torch.Tensor:
    """Draw ``num_nodes`` collision-free configurations per scene by rejection, ``[B, N, 2]`` float64.

    Configurations are uniform in :math:`[r, 1 - r]^2` (the robot stays inside the unit square).

    Examples:
        >>> from torchrl_grmpn.domains.prm2d.scene import random_scene
        >>> s = random_scene(np.random.default_rng(0))
        >>> p, k, m = as_obstacles(s.params, s.kind, s.mask)
        >>> x = sample_free(p, k, m, 50, np.random.default_rng(0))
        >>> x.shape, bool(points_in_collision(x, p, k, m).any())
        (torch.Size([1, 50, 2]), False)
    """
    if not 0 <= robot_radius < 0.5:
        raise ValueError(f"robot_radius must be in [0, 0.5), got {robot_radius}")
    B = params.shape[0]
    pos = torch.zeros(B, num_nodes, 2, dtype=params.dtype)
    have = torch.zeros(B, dtype=torch.long)
    for _ in range(max_rounds):
        need = (have < num_nodes).nonzero().flatten()
        if need.numel() == 0:
            return pos
        missing = int((num_nodes - have[need]).max())
        cand = rng.uniform(robot_radius, 1.0 - robot_radius, size=(need.numel(), 2 * missing + 16, 2))
        cand = torch.from_numpy(cand).to(params.dtype)
        free = ~points_in_collision(cand, params[need], kind[need], mask[need], robot_radius)
        rank = torch.cumsum(free, 1) - 1 + have[need].unsqueeze(1)
        take = free & (rank < num_nodes)
        bi, ci = take.nonzero(as_tuple=True)
        pos[need[bi], rank[bi, ci]] = cand[bi, ci]
        have[need] = torch.clamp(have[need] + free.sum(1), max=num_nodes)
    raise ValueError(
        f"could not sample {num_nodes} free configurations in {max_rounds} rounds: the free space is too small "
        "(fewer or smaller obstacles, or a smaller robot_radius)"
    )


def build_roadmaps(
    params,
    kind,
    mask,
    num_nodes: int,
    rng: np.random.Generator,
    *,
    robot_radius: float = 0.0,
    resolution: float | None = 0.005,
    k: int | None = None,
    connection: str = "all",
) -> list[Roadmap]:
    """PRM roadmaps of ``num_nodes`` milestones for a batch of scenes.

    Args:
        params, kind, mask: obstacles ``[B, M, 5]``, ``[B, M]``, ``[B, M]`` (or one scene without the
            batch dimension), see :mod:`.scene`.
        num_nodes: milestones per roadmap (exact).
        rng: the only random source.
        robot_radius: disc robot radius (0: a point robot).
        resolution: edge-check spacing; ``None`` checks edges exactly.
        k: neighbours per milestone; default :func:`prm_star_k` ``(num_nodes, 2)``.
        connection: ``"all"`` keeps every free edge to the :math:`k` nearest (PRM*); ``"forest"`` is
            LaValle's basic PRM, which joins the :math:`k` nearest earlier milestones only across
            components (see the module docstring).

    Shapes:
        - **output**: ``B`` :class:`Roadmap` s, ``pos [num_nodes, 2]``, ``edges [E_b, 2]``, ``cost [E_b]``

    Examples:
        >>> from torchrl_grmpn.domains.prm2d.scene import random_scene
        >>> rng = np.random.default_rng(0)
        >>> scenes = [random_scene(rng) for _ in range(3)]
        >>> maps = build_roadmaps(np.stack([s.params for s in scenes]), np.stack([s.kind for s in scenes]),
        ...                       np.stack([s.mask for s in scenes]), 100, rng)
        >>> len(maps), maps[0].pos.shape, maps[0].edges.shape[1]
        (3, (100, 2), 2)
        >>> e = maps[0].edges; bool((np.sort(e, 0) == np.sort(e[:, ::-1], 0)).all())   # both directions
        True
        >>> f = build_roadmaps(scenes[0].params, scenes[0].kind, scenes[0].mask, 100, np.random.default_rng(0),
        ...                    connection="forest")[0]
        >>> from scipy.sparse.csgraph import connected_components
        >>> c, _ = connected_components(sp.coo_matrix((f.cost, tuple(f.edges.T)), shape=(100, 100)))
        >>> len(f.edges) // 2 == 100 - c   # a forest: one edge fewer than nodes per component
        True
    """
    if not isinstance(num_nodes, (int, np.integer)) or num_nodes < 2:
        raise ValueError(f"num_nodes must be an int >= 2, got {num_nodes!r}")
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    k = prm_star_k(num_nodes, 2) if k is None else int(k)
    if not 1 <= k < num_nodes:
        raise ValueError(f"k must be in [1, num_nodes), got {k}")
    if connection not in CONNECTIONS:
        raise ValueError(f"connection must be one of {CONNECTIONS}, got {connection!r}")
    P, Kd, M = as_obstacles(params, kind, mask)
    B, n = P.shape[0], int(num_nodes)
    pos = sample_free(P, Kd, M, n, rng, robot_radius)
    d2 = ((pos.unsqueeze(2) - pos.unsqueeze(1)) ** 2).sum(-1)
    if connection == "forest":  # only milestones inserted before i are candidates
        d2.masked_fill_(torch.ones(n, n, dtype=torch.bool).triu(), math.inf)
    else:
        d2.diagonal(dim1=1, dim2=2).fill_(math.inf)
    dist, nn = d2.topk(k, dim=-1, largest=False)  # [B, n, k]
    valid = torch.isfinite(dist)  # with "forest", milestone i < k has only i earlier ones
    i, nn = torch.arange(n).view(1, n, 1).expand_as(nn)[valid], nn[valid]
    lo, hi = torch.minimum(i, nn), torch.maximum(i, nn)
    key = (torch.arange(B).view(B, 1, 1).expand(B, n, k)[valid] * n + lo) * n + hi
    key = torch.unique(key.flatten())  # sorted: deterministic edge order
    b, lo, hi = key // (n * n), (key // n) % n, key % n
    length = (pos[b, hi] - pos[b, lo]).norm(dim=-1)

    def free(idx: torch.Tensor) -> torch.Tensor:  # the local planner on candidates idx
        e = b[idx]
        return ~motions_in_collision(pos[e, lo[idx]], pos[e, hi[idx]], e, P, Kd, M, robot_radius, resolution)

    if connection == "forest":
        keep = _insertion_forest(b, lo, hi, length, B, n, free)
    else:
        keep = free(torch.arange(b.numel()))
    b, lo, hi, length = b[keep], lo[keep], hi[keep], length[keep]
    counts = torch.bincount(b, minlength=B).tolist()
    out = []
    pos_np = pos.numpy()
    for bi, lo_b, hi_b, len_b in zip(range(B), lo.split(counts), hi.split(counts), length.split(counts)):
        e = torch.stack((lo_b, hi_b), 1)
        edges = torch.cat((e, e.flip(1)), 0).numpy().astype(np.int64)
        cost = torch.cat((len_b, len_b), 0).numpy().astype(np.float64)
        out.append(Roadmap(pos_np[bi].copy(), edges, cost))
    return out


def _insertion_forest(b, lo, hi, length, B: int, n: int, free) -> torch.Tensor:
    """Mask of the candidates (``lo < hi`` in roadmap ``b``) that insertion with ``same_component`` accepts.

    The accepted set is the minimum spanning forest of the free candidates for the weights
    ``hi + length / 2`` (Kruskal in insertion order). It is found lazily, as LaValle's test avoids
    checking edges inside a component: take the forest of the candidates not known to collide, check
    only its unchecked edges, drop those that collide and repeat. When every forest edge is known free
    the forest is that of the free candidates (a minimum spanning forest of a superset that lies inside
    the subset is the subset's), usually after a few rounds and a fraction of the checks.
    """
    w = (hi.double() + length.double() / 2.0).numpy()
    key = (lo * n + hi).numpy()
    start = np.searchsorted(b.numpy(), np.arange(B + 1))  # candidates sorted by roadmap
    state = torch.zeros(b.numel(), dtype=torch.int8)  # 0 unchecked, 1 free, -1 in collision
    while True:
        forest = torch.zeros(b.numel(), dtype=torch.bool)
        alive = (state >= 0).numpy()
        for bi in range(B):
            sl = slice(start[bi], start[bi + 1])
            idx = start[bi] + np.flatnonzero(alive[sl])
            if idx.size == 0:
                continue
            tree = minimum_spanning_tree(sp.csr_matrix((w[idx], (lo[idx].numpy(), hi[idx].numpy())), shape=(n, n)))
            tree = tree.tocoo()
            got = np.minimum(tree.row, tree.col).astype(np.int64) * n + np.maximum(tree.row, tree.col)
            forest[start[bi] + np.searchsorted(key[sl], got)] = True
        todo = (forest & (state == 0)).nonzero().flatten()
        if todo.numel() == 0:
            return forest
        state[todo] = torch.where(free(todo), 1, -1).to(torch.int8)
