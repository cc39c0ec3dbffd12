r"""How well a planner reproduces recorded routes (``("demo","next")``): scores that need no cost at all."""
from __future__ import annotations

from typing import Any, Callable

import torch
from tensordict import TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.validation import check_graph_batch
from torchrl_grmpn.metrics.moves import logits_of

__all__ = ["route_match"]


def route_match(policy_or_logits: Callable[..., Any] | torch.Tensor, gb: TensorDictBase, *,
                max_steps: int | None = None, **call_kwargs: Any) -> dict[str, float]:
    r"""How well a planner reproduces held-out recorded routes (``("demo","next")``), with no cost at all.

    *Moves matched*: over the demonstrated nodes :math:`\mathcal{D} = \{i : \mathrm{next}(i) \ge 0\}`,

    .. math::
        \mathrm{move\_match} = \frac{1}{|\mathcal{D}|} \sum_{i \in \mathcal{D}}
            \mathbb{1}\big[\mathrm{nbr}(i, \pi(i)) = \mathrm{next}(i)\big].

    *Route overlap*: the routes are read back from the labels: every demonstrated node that no other
    node's label points to starts one, :math:`r = (r_0, \mathrm{next}(r_0), \dots, g)`. The greedy walk
    :math:`w` from :math:`r_0` follows :math:`\pi` until it reaches the goal, is stuck, revisits a node
    or has taken ``max_steps`` steps (default ``N``). With :math:`V(\cdot)` the node set and
    :math:`E(\cdot)` the set of consecutive pairs, pooled over the routes :math:`R`:

    .. math::
        \mathrm{node\_overlap} = \frac{\sum_{r \in R} |V(r) \cap V(w_r)|}{\sum_{r \in R} |V(r)|}, \qquad
        \mathrm{edge\_overlap} = \frac{\sum_{r \in R} |E(r) \cap E(w_r)|}{\sum_{r \in R} |E(r)|},

    and ``reached`` is the share of routes whose walk reaches the goal.

    Args:
        policy_or_logits: as in :func:`evaluate` (the planner sees the batch without its ``"expert"``
            and ``"demo"`` entries).
        gb: a graph batch with ``("demo","next")`` (:func:`~torchrl_grmpn.graphs.from_paths`).

    Returns:
        ``{"move_match", "node_overlap", "edge_overlap", "reached", "num_moves", "num_routes"}``.

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 3], [0, 2], [2, 3]], cost=[1.0] * 4, goal=3)
        >>> g = tg.graphs.from_paths(g, [[0, 1, 3]])
        >>> m = route_match(torch.tensor([[0.0, -1.0, 0.0, 1.0]]), g)   # values: 0 -> 2 -> 3
        >>> m["move_match"], m["node_overlap"], m["edge_overlap"]
        (0.5, 0.6666666666666666, 0.0)
    """
    gb = check_graph_batch(gb, "gb")
    if K.DEMO_NEXT not in gb.keys(include_nested=True):
        raise ValueError(f"route_match needs the recorded routes {K.DEMO_NEXT!r} in gb (tg.graphs.from_paths)")
    logits = logits_of(policy_or_logits, gb, call_kwargs)
    nbr, nxt, goal = gb.get(K.NBR), gb.get(K.DEMO_NEXT), gb.get(K.GOAL)
    B, N, _ = nbr.shape
    legal = torch.isfinite(logits.max(-1).values)
    step = torch.gather(nbr, -1, logits.argmax(-1, keepdim=True)).squeeze(-1)
    step = torch.where(legal, step, torch.full_like(step, -1))
    demo = nxt >= 0
    matched = int((demo & (step == nxt)).sum())
    num_moves = int(demo.sum())
    pointed = torch.zeros(B, N, dtype=torch.bool)
    pointed.scatter_(1, nxt.clamp(min=0), demo)
    cap = N if max_steps is None else int(max_steps)
    steps, nexts = step.tolist(), nxt.tolist()
    shared = {"nodes": 0, "edges": 0, "reached": 0}
    total = {"nodes": 0, "edges": 0}
    starts = (demo & ~pointed).nonzero().tolist()
    for b, s in starts:
        route, node = [s], s
        while nexts[b][node] >= 0 and len(route) <= N:
            node = nexts[b][node]
            route.append(node)
        walk, node, seen = [s], s, {s}
        while node != int(goal[b]) and len(walk) - 1 < cap and steps[b][node] >= 0 and steps[b][node] not in seen:
            node = steps[b][node]
            walk.append(node)
            seen.add(node)
        shared["reached"] += int(walk[-1] == int(goal[b]))
        shared["nodes"] += len(set(route) & seen)
        shared["edges"] += len(set(zip(route, route[1:])) & set(zip(walk, walk[1:])))
        total["nodes"] += len(set(route))
        total["edges"] += len(set(zip(route, route[1:])))
    nan = float("nan")
    return {
        "move_match": matched / num_moves if num_moves else nan,
        "node_overlap": shared["nodes"] / total["nodes"] if total["nodes"] else nan,
        "edge_overlap": shared["edges"] / total["edges"] if total["edges"] else nan,
        "reached": shared["reached"] / len(starts) if starts else nan,
        "num_moves": num_moves,
        "num_routes": len(starts),
    }
