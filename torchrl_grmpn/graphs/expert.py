r"""The Dijkstra expert: cost-to-go, optimal slots and shortest paths for a whole batch.

For goal :math:`g` the cost-to-go is :math:`d(i) = \min_{\text{paths } i \to g} \sum c`, computed by a
single-source Dijkstra from :math:`g` over the reversed edges (``scipy.sparse.csgraph``). All graphs of
the batch form one block-diagonal matrix and one call with every goal as a source and
``min_only=True`` labels the whole batch: blocks are disconnected, so each node's nearest source is its
own graph's goal.

A slot :math:`k` of node :math:`i` with neighbour :math:`j` is optimal when

.. math::
    c_{ij} + d(j) \le d(i) + 10^{-9} \max(d(i), 1).

Ties and zero costs. Zero-cost edges are allowed (duplicate points in map data give them): Dijkstra is
exact on non-negative costs. ``("expert", "optimal")`` holds *every* optimal slot, ties included, so
across a zero-cost edge both ends may list each other. ``("expert", "action")`` is the lowest optimal
slot, except at the nodes whose chain of lowest optimal slots would circle (a cycle of tied moves, at cost
0 or within the tolerance): those take the slot of Dijkstra's shortest-path tree, which is acyclic
(:func:`_acyclic`). So following ``action`` reaches the goal from every node that can reach it, and
:func:`shortest_path` never loops. Acc counts a tied move optimal only where it closes no such cycle
(:mod:`torchrl_grmpn.metrics`).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import torch
from scipy.sparse.csgraph import dijkstra
from tensordict import TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.validation import check_graph_batch

__all__ = ["cost_to_go", "cost_through_slots", "optimal_slots", "with_expert", "shortest_path", "expert_edge_cost",
           "TIE_RTOL"]

#: relative tolerance under which two path costs count as tied
TIE_RTOL = 1e-9


def expert_edge_cost(td: TensorDictBase) -> torch.Tensor:
    """The slot costs ``[B, N, K]`` the expert plans with: ``("expert","cost")`` when present, else ``edge_cost``.

    Every label, metric, reward and loss target that replans reads its costs here, so a batch that
    holds a hidden cost is labelled and scored in it, and one that does not is as it always was.

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1]], cost=[1.0], goal=1)
        >>> expert_edge_cost(g).tolist()
        [[[1.0], [0.0]]]
        >>> g.set(("expert", "cost"), torch.tensor([[[4.0], [0.0]]]))["expert", "cost"].shape
        torch.Size([1, 2, 1])
        >>> expert_edge_cost(g).tolist()
        [[[4.0], [0.0]]]
    """
    cost = td.get(K.EXPERT_COST, None)
    return td.get(K.EDGE_COST) if cost is None else cost


def _repeats_a_neighbour(nbr: torch.Tensor, mask: torch.Tensor) -> bool:
    """Whether some node lists one neighbour in two real slots (``[B, N, K]`` inputs)."""
    if nbr.shape[-1] < 2:
        return False
    ids = torch.where(mask, nbr, -1 - torch.arange(nbr.shape[-1], device=nbr.device))  # empty slots never match
    ids = ids.sort(-1).values
    return bool((ids[..., 1:] == ids[..., :-1]).any())


def _reversed(td: TensorDictBase):
    """The block-diagonal reversed adjacency (CSR, float64) and the global goal indices."""
    nbr, mask = td.get(K.NBR), td.get(K.NBR_MASK)
    B, N, _ = nbr.shape
    b, i, k = mask.nonzero(as_tuple=True)
    src = (b * N + i).numpy()
    dst = (b * N + nbr[b, i, k]).numpy()
    w = expert_edge_cost(td)[b, i, k].double().numpy()
    # reversed graph: an edge i -> j becomes j -> i; duplicates keep the minimum cost. The builders never
    # store a neighbour twice, so the sort that finds duplicates runs only for a batch that does
    if _repeats_a_neighbour(nbr, mask):
        order = np.lexsort((w, src, dst))
        dst, src, w = dst[order], src[order], w[order]
        first = np.ones(len(w), dtype=bool)
        first[1:] = (dst[1:] != dst[:-1]) | (src[1:] != src[:-1])
        dst, src, w = dst[first], src[first], w[first]
    rev = sp.csr_matrix((w, (dst, src)), shape=(B * N, B * N))
    goals = (torch.arange(B) * N + td.get(K.GOAL)).numpy()
    return rev, goals


def cost_to_go(td: TensorDictBase) -> torch.Tensor:
    """Cost-to-go to each graph's goal, ``[B, N]`` float64, ``inf`` where unreachable or padded.

    In the expert's cost (:func:`expert_edge_cost`).

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 5.0], goal=2)
        >>> cost_to_go(g).tolist()
        [[2.0, 1.0, 0.0]]
    """
    td = check_graph_batch(td, "td")
    B, N, _ = td.get(K.NBR).shape
    rev, goals = _reversed(td)
    dist = dijkstra(rev, directed=True, indices=goals, min_only=True)
    dist = torch.from_numpy(dist).view(B, N)
    return dist.masked_fill(~td.get(K.NODE_MASK), float("inf"))


def _tree_slots(td: TensorDictBase) -> torch.Tensor:
    """The slot of each node's next node on Dijkstra's shortest-path tree (-1 where none), [B, N]."""
    nbr, mask = td.get(K.NBR), td.get(K.NBR_MASK)
    B, N, _ = nbr.shape
    rev, goals = _reversed(td)
    _, pred, _ = dijkstra(rev, directed=True, indices=goals, min_only=True, return_predecessors=True)
    pred = torch.from_numpy(pred).long().view(B, N)
    nxt = pred - (torch.arange(B) * N).unsqueeze(1)
    hit = mask & (nbr == nxt.unsqueeze(-1)) & (pred >= 0).unsqueeze(-1)
    return torch.where(hit.any(-1), hit.to(torch.uint8).argmax(-1), torch.full_like(pred, -1))


def _acyclic(td: TensorDictBase, action: torch.Tensor, has: torch.Tensor) -> torch.Tensor:
    """Replace the actions of nodes whose action chain never reaches the goal by tree actions.

    With zero-cost (or tied within tolerance) edges, the lowest optimal slots can form a cycle
    (``a -> b -> a`` at cost 0). Chains are followed for ``N`` steps at once by pointer doubling;
    the nodes that do not reach the goal take their Dijkstra-tree slot, which always terminates.
    """
    nbr = td.get(K.NBR)
    B, N, _ = nbr.shape
    node = torch.arange(N).expand(B, N)
    nxt = torch.where(has, torch.gather(nbr, -1, action.clamp(min=0).unsqueeze(-1)).squeeze(-1), node)
    hop, reach = nxt, 1
    while reach < N:
        hop = torch.gather(hop, 1, hop)
        reach *= 2
    stuck = has & (hop != td.get(K.GOAL).unsqueeze(1))
    if not bool(stuck.any()):
        return action
    return torch.where(stuck, _tree_slots(td), action)


def cost_through_slots(edge_cost: torch.Tensor, nbr: torch.Tensor, nbr_mask: torch.Tensor,
                       dist: torch.Tensor) -> torch.Tensor:
    """The cost to the goal through each slot, :math:`c_{ij} + d(j)`, in the dtype of ``dist``.

    Shapes:
        - **edge_cost**, **nbr**, **nbr_mask**: ``[B, N, K]``; **dist**: ``[B, N]``
        - **output**: ``[B, N, K]`` (``inf`` on padded slots)

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], goal=2, cost=[1.0, 1.0, 3.0])
        >>> cost_through_slots(g[K.EDGE_COST], g[K.NBR], g[K.NBR_MASK], cost_to_go(g))[0, 0].tolist()
        [2.0, 3.0]
    """
    through = edge_cost.to(dist.dtype) + torch.gather(dist, 1, nbr.flatten(1)).view_as(nbr)
    return through.masked_fill(~nbr_mask, float("inf"))


def optimal_slots(td: TensorDictBase, dist: torch.Tensor) -> torch.Tensor:
    """Every optimal slot ``[B, N, K]`` (bool) given the cost-to-go ``dist`` ``[B, N]``, in the expert's cost.

    The goal and unreachable nodes have no optimal slot.
    """
    mask = td.get(K.NBR_MASK)
    dist = dist.double()
    q = cost_through_slots(expert_edge_cost(td), td.get(K.NBR), mask, dist)
    d = dist.unsqueeze(-1)
    tol = TIE_RTOL * torch.clamp(d.abs(), min=1.0)
    optimal = mask & torch.isfinite(q) & torch.isfinite(d) & (q <= d + tol)
    at_goal = torch.zeros_like(dist, dtype=torch.bool)
    at_goal.scatter_(1, td.get(K.GOAL).unsqueeze(1), True)
    return optimal & ~at_goal.unsqueeze(-1)


def with_expert(td: TensorDictBase) -> TensorDictBase:
    """Write the expert labels ``("expert", "dist" | "action" | "optimal")`` into ``td`` (in place).

    ``action`` is the lowest optimal slot (-1 at the goal and at unreachable nodes), except where
    zero-cost ties would make those slots loop (``a -> b -> a`` at cost 0): such nodes take the slot
    of Dijkstra's shortest-path tree instead, so following ``action`` always reaches the goal.
    ``dist`` is stored in the dtype of the edge costs. Where the batch holds ``("expert","cost")`` the
    labels are those of that cost (:func:`expert_edge_cost`), not of ``("graph","edge_cost")``.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 2.0], goal=2)
        >>> g = with_expert(g)
        >>> g["expert", "action"].tolist(), g["expert", "optimal"][0, 0].tolist()
        ([[0, 0, -1]], [True, True])
    """
    dist = cost_to_go(td)
    optimal = optimal_slots(td, dist)
    has = optimal.any(-1)
    action = torch.where(has, optimal.to(torch.uint8).argmax(-1), torch.full_like(has, -1, dtype=torch.long))
    action = _acyclic(td, action, has)
    td.set(K.EXPERT_DIST, dist.to(td.get(K.EDGE_COST).dtype))
    td.set(K.EXPERT_ACTION, action)
    td.set(K.EXPERT_OPTIMAL, optimal)
    return td


def shortest_path(td: TensorDictBase, start: int, index: int = 0) -> list[int] | None:
    """An optimal node sequence from ``start`` to the goal of graph ``index``, or ``None`` if unreachable.

    Uses the labels of :func:`with_expert` (computed on the fly when absent).

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 5.0], goal=2)
        >>> shortest_path(g, 0)
        [0, 1, 2]
    """
    if K.EXPERT_ACTION not in td.keys(include_nested=True):
        td = with_expert(td.clone())
    B, N, _ = td.get(K.NBR).shape
    if not 0 <= index < B:
        raise ValueError(f"index={index} is outside [0, {B})")
    if not 0 <= start < N or not bool(td.get(K.NODE_MASK)[index, start]):
        raise ValueError(f"start={start} is not a real node of graph {index}")
    goal = int(td.get(K.GOAL)[index])
    if not torch.isfinite(td.get(K.EXPERT_DIST)[index, start]):
        return None
    action = td.get(K.EXPERT_ACTION)[index].tolist()
    nbr = td.get(K.NBR)[index].tolist()
    path, node = [start], start
    while node != goal:
        node = nbr[node][action[node]]
        path.append(node)
        if len(path) > N:
            raise RuntimeError("expert labels form a cycle; were they computed on this graph?")
    return path
