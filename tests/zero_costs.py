"""Graphs with zero-cost edges, duplicate points and exact ties, as real map data has them.

:func:`split_points` duplicates nodes the way road and map data does: a node ``i`` gets a twin at the same
position, joined to it by a zero-length edge in both directions, and half of ``i``'s edges move to the twin.
Every cost-to-go stays the same; every twin pair ties. :func:`zero_edges` sets some edges' cost to 0.
"""
from __future__ import annotations

import numpy as np
import torch

import torchrl_grmpn as tg


def split_points(g, rng: np.random.Generator, share: float = 0.3):
    """A copy of the one-graph batch ``g`` in which a ``share`` of the non-goal nodes have a twin (module docstring)."""
    edges, cost, pos, goal = tg.graphs.to_edge_list(g)
    edges, cost = edges.tolist(), cost.tolist()
    n = len(pos)
    twins = [int(i) for i in rng.permutation(n)[: int(share * n)] if i != goal]
    pos = np.concatenate([pos, pos[twins]]) if twins else pos
    twin_of = {i: n + t for t, i in enumerate(twins)}
    for i, t in twin_of.items():
        for e, (u, v) in enumerate(edges):
            if u == i and rng.random() < 0.5:  # this out-edge and its reverse move to the twin
                edges[e] = [t, v]
                for f, (a, b) in enumerate(edges):
                    if a == v and b == i and cost[f] == cost[e]:
                        edges[f] = [v, t]
                        break
        edges += [[i, t], [t, i]]
        cost += [0.0, 0.0]
    return tg.graphs.from_edge_list(edges, len(pos), cost=cost, pos=pos, goal=goal)


def zero_edges(g, rng: np.random.Generator, share: float = 0.2):
    """A copy of ``g`` with a ``share`` of its edges (both directions where both exist) at cost 0."""
    edges, cost, pos, goal = tg.graphs.to_edge_list(g)
    pairs = {tuple(sorted(map(int, e))) for e in edges}
    zero = {p for p in pairs if rng.random() < share}
    cost = np.where([tuple(sorted(map(int, e))) in zero for e in edges], 0.0, cost)
    return tg.graphs.from_edge_list(edges, len(pos), cost=cost, pos=pos, goal=goal)


def tie_batch(generator: str, params: dict, num: int, seed: int, how: str = "split"):
    """``num`` graphs of a domain generator with twins (``how="split"``) or zero-cost edges (``"zero"``), stacked."""
    from torchrl_grmpn.data.collate import collate
    from torchrl_grmpn.domains import get_generator

    rng = np.random.default_rng(seed)
    gen = get_generator(generator)
    graphs = []
    for _ in range(num):
        g = collate([gen(rng, **params)]).exclude(tg.graphs.keys.EXPERT, "demo")
        graphs.append(split_points(g, rng) if how == "split" else zero_edges(g, rng))
    return tg.graphs.stack([tg.graphs.with_expert(x) for x in graphs])


def hand_built_loop():
    """Four points, two of them at one place (nodes 1 and 2), goal 3: every move of 1 and 2 ties.

    0 -- 1 == 2 -- 3 with 1 == 2 a zero-length edge, and 1 -- 3, 2 -- 3 too, all other edges of length 1:
    1 and 2 are both one unit from the goal, and each finds the other (cost 0, then 1) as good as the goal.
    The lowest-slot tie rule walks 1 -> 2 -> 1 for ever.
    """
    pos = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 0.0]]
    edges = [[0, 1], [1, 2], [1, 3], [2, 3], [0, 2]]
    return tg.graphs.with_expert(tg.graphs.from_edge_list(edges, cost=[1.0, 0.0, 1.0, 1.0, 1.0], pos=pos, goal=3,
                                                          directed=False))


def greedy_loops(logits: torch.Tensor, gb) -> torch.Tensor:
    """``[B, N]``: the greedy walk of ``logits`` from the node circles forever."""
    return tg.metrics.greedy_rollout(logits, gb)["looped"]
