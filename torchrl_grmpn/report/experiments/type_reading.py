r"""How well a terrain-types map can be read, and how well it must be read for a route of optimal cost.

On :mod:`~torchrl_grmpn.domains.terrain_types` a planner sees each cell's type :math:`\tau_i` only through a
noisy colour :math:`x_i = \mu_{\tau_i} + \sigma \epsilon_i`. Every measurement here plans with Dijkstra on the
true type costs :math:`w` over a *read* type map :math:`\hat\tau`, so that what it scores is the reading alone:

* :func:`potts_belief_propagation` reads the map by loopy belief propagation over an 8-connected Potts model,

  .. math::
      p(\tau \mid x) \propto \prod_i \exp\!\big(-\lVert x_i - \mu_{\tau_i} \rVert^2 / 2\sigma^2\big)
      \prod_{i \sim j} e^{\beta [\tau_i = \tau_j]},

  :math:`\hat\tau_i = \arg\max_k b_i(k)` of its beliefs: a reader that knows the colours, the noise and that
  neighbours tend to share a type (not the Voronoi shape of the patches);
* :func:`misread_boundary` gives the true map with each patch-boundary cell (:func:`boundary_cells`: one of its
  8 neighbours has another type) read as a neighbour's other type with probability :math:`r`: how a given
  boundary error rate costs %Opt;
* :func:`planner_types` reads the map a trained GrMPN-BF plans on: each cell's mean log learned factor over the
  edges into it, assigned to the nearest of the per-type medians (so a uniform scale or a compression of the
  cost ratios is not counted as a misread);
* :func:`plan_on_types` scores Dijkstra's moves over the costs :math:`\hat\tau` implies, walked and counted in
  the expert's (true) cost with :func:`~torchrl_grmpn.metrics.evaluate`; :func:`read_errors` counts the misread
  cells inside patches and on their boundaries.

``grmpn analysis types --data data/terrain_types12 --split val30 [--checkpoint best.pt]`` prints
:func:`reading_report` (docs/results.md, section "Learning costs the graph does not give").
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import torch
from tensordict import TensorDictBase

from torchrl_grmpn.domains.terrain_types import DEFAULT_NOISE, TYPE_COLOURS, TYPE_COSTS
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.metrics import evaluate
from torchrl_grmpn.modules import bellman
from torchrl_grmpn.modules.ops import flat_index, gather_nodes
from torchrl_grmpn.report.experiments.hidden import dijkstra_logits

__all__ = ["boundary_cells", "potts_belief_propagation", "misread_boundary", "planner_types", "plan_on_types",
           "read_errors", "reading_report"]

#: the 8 neighbours of a cell, as (row, column) offsets
_OFFSETS = tuple((dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0))


def _type_map(types) -> np.ndarray:
    t = np.asarray(types)
    if t.ndim != 2 or not np.issubdtype(t.dtype, np.integer):
        raise ValueError(f"types must be an [H, W] integer type map, got {t.dtype} of shape {list(t.shape)}")
    return t


def _neighbour_stack(t: np.ndarray) -> np.ndarray:
    """``[8, H, W]``: each cell's 8 neighbours (a border cell repeats itself where a neighbour is missing)."""
    H, W = t.shape
    padded = np.pad(t, 1, mode="edge")
    return np.stack([padded[1 + dr:1 + dr + H, 1 + dc:1 + dc + W] for dr, dc in _OFFSETS])


def boundary_cells(types) -> np.ndarray:
    """``[H, W]`` bool: the cells with a neighbour (of 8) of another type.

    Examples:
        >>> boundary_cells(np.array([[0, 0, 1], [0, 0, 1], [0, 0, 1]])).astype(int).tolist()
        [[0, 1, 1], [0, 1, 1], [0, 1, 1]]
    """
    t = _type_map(types)
    return (_neighbour_stack(t) != t).any(0)


def potts_belief_propagation(x, shape: Sequence[int], noise: float = DEFAULT_NOISE, beta: float = 1.5,
                             iterations: int = 30, colours=TYPE_COLOURS) -> np.ndarray:
    """The type map ``[H, W]`` that loopy belief propagation reads from colours ``x`` ``[H W, C]`` (module docstring).

    Examples:
        >>> from torchrl_grmpn.domains.terrain_types import classify_cells, observe
        >>> t = np.repeat([[1, 1, 1, 2, 2, 2]], 6, axis=0)              # grass | forest
        >>> x = observe(np.random.default_rng(0), t, noise=0.2)
        >>> int((classify_cells(x).reshape(t.shape) != t).sum())        # each cell by its own colour
        11
        >>> int((potts_belief_propagation(x, t.shape, noise=0.2) != t).sum())
        0
    """
    H, W = (int(s) for s in shape)
    colours = np.asarray(colours, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    if x.shape != (H * W, colours.shape[1]):
        raise ValueError(f"x must have shape [{H * W}, {colours.shape[1]}] (shape {[H, W]}), got {list(x.shape)}")
    if not (np.isfinite(noise) and noise > 0 and np.isfinite(beta) and beta >= 0):
        raise ValueError(f"noise must be > 0 and beta >= 0, got noise={noise!r}, beta={beta!r}")
    if isinstance(iterations, bool) or not isinstance(iterations, int) or iterations < 1:
        raise ValueError(f"iterations must be a positive int, got {iterations!r}")
    T = len(colours)
    log_phi = -((x[:, None, :] - colours[None]) ** 2).sum(-1).reshape(H, W, T) / (2 * noise ** 2)
    phi = np.exp(log_phi - log_phi.max(-1, keepdims=True))
    psi = np.exp(beta * np.eye(T))
    incoming = {d: np.full((H, W, T), 1.0 / T) for d in _OFFSETS}  # incoming[d][i]: the message from i + d
    for _ in range(iterations):
        belief = phi * np.prod(list(incoming.values()), axis=0)
        sent = {}
        for dr, dc in _OFFSETS:  # i sends to i + d everything but what i + d sent it
            out = (belief / np.maximum(incoming[(dr, dc)], 1e-300)) @ psi
            out /= out.sum(-1, keepdims=True)
            arrived = np.full((H, W, T), 1.0 / T)  # a border cell's missing neighbour sends nothing
            arrived[max(dr, 0):H + min(dr, 0), max(dc, 0):W + min(dc, 0)] = \
                out[max(-dr, 0):H + min(-dr, 0), max(-dc, 0):W + min(-dc, 0)]
            sent[(-dr, -dc)] = arrived
        incoming = sent
    return (phi * np.prod(list(incoming.values()), axis=0)).argmax(-1)


def misread_boundary(types, rate: float, rng: np.random.Generator) -> np.ndarray:
    """``types`` with each boundary cell read, with probability ``rate``, as one of its neighbours' other types.

    Examples:
        >>> t = np.array([[0, 0, 1], [0, 0, 1], [0, 0, 1]])
        >>> misread_boundary(t, 1.0, np.random.default_rng(0)).tolist()   # every boundary cell takes the other type
        [[0, 1, 0], [0, 1, 0], [0, 1, 0]]
    """
    t = _type_map(types)
    if not 0.0 <= rate <= 1.0:
        raise ValueError(f"rate must be a probability in [0, 1], got {rate!r}")
    nbrs = _neighbour_stack(t)
    other = nbrs != t
    flip = other.any(0) & (rng.random(t.shape) < rate)
    pick = np.where(other, rng.random(nbrs.shape), -1.0).argmax(0)  # a random neighbour of another type
    return np.where(flip, np.take_along_axis(nbrs, pick[None], 0)[0], t)


def planner_types(net: Any, gb: TensorDictBase, types) -> np.ndarray:
    """The type map ``[H, W]`` a trained GrMPN-BF plans one graph ``gb`` on (module docstring; ``types``: the
    true map)."""
    t = _type_map(types)
    with torch.no_grad():
        learned = bellman.learned_edge_costs(net, gb.exclude(K.EXPERT, "demo"))[0].double()
    nbr, mask = gb.get(K.NBR)[0], gb.get(K.NBR_MASK)[0]
    log_factor = torch.log((learned / gb.get(K.EDGE_COST)[0].double().clamp_min(1e-12)).clamp_min(1e-12))[mask]
    heads = nbr[mask]
    total = torch.zeros(t.size, dtype=torch.double).index_add_(0, heads, log_factor)
    count = torch.zeros(t.size, dtype=torch.double).index_add_(0, heads, torch.ones_like(log_factor))
    cell = (total / count.clamp_min(1.0)).numpy()
    flat = t.reshape(-1)
    medians = np.array([np.median(cell[flat == k]) if (flat == k).any() else np.inf for k in range(int(t.max()) + 1)])
    return np.abs(cell[:, None] - medians[None]).argmin(-1).reshape(t.shape)


def plan_on_types(gb: TensorDictBase, types, type_costs=TYPE_COSTS, threshold: str = "5%") -> dict[str, float]:
    """Acc / Succ / %Opt in the expert's cost of Dijkstra on the costs a read type map ``types`` ``[H, W]`` implies.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> from torchrl_grmpn.data.collate import collate
        >>> from torchrl_grmpn.domains.terrain_types import terrain_types
        >>> s = terrain_types(np.random.default_rng(0), size=8)
        >>> gb = tg.graphs.with_expert(collate([s]))
        >>> plan_on_types(gb, s.extra["cell_type"])["opt"]   # the true map: every walk is optimal
        1.0
    """
    t = torch.as_tensor(_type_map(types).reshape(1, -1))
    nbr, mask, length = gb.get(K.NBR), gb.get(K.NBR_MASK), gb.get(K.EDGE_COST)
    if nbr.shape[0] != 1 or nbr.shape[1] != t.shape[1]:
        raise ValueError(f"gb must be one graph of {t.shape[1]} nodes (the map's cells), got nbr {list(nbr.shape)}")
    w = torch.as_tensor(np.asarray(type_costs, dtype=np.float64))
    costs = (w[gather_nodes(t, flat_index(nbr), nbr.shape)] * length.double()).masked_fill(~mask, 0.0)
    planned = gb.exclude(K.EXPERT, "demo").clone(recurse=False)
    planned.set(K.GRAPH, gb.get(K.GRAPH).clone(recurse=False))
    planned.set(K.EDGE_COST, costs.to(length.dtype))
    m = evaluate(dijkstra_logits(planned, "given"), gb, threshold=threshold)
    return {k: float(m[k]) for k in ("acc", "succ", "opt", "num_nodes")}


def read_errors(read, types) -> dict[str, tuple[int, int]]:
    """``{"interior": (misread, cells), "boundary": (misread, cells)}`` of a read map against the true one.

    Examples:
        >>> t = np.array([[0, 0, 1], [0, 0, 1], [0, 0, 1]])
        >>> read_errors(np.zeros_like(t), t)
        {'interior': (0, 3), 'boundary': (3, 6)}
    """
    read, t = _type_map(read), _type_map(types)
    edge = boundary_cells(t)
    wrong = read != t
    return {"interior": (int(wrong[~edge].sum()), int((~edge).sum())),
            "boundary": (int(wrong[edge].sum()), int(edge.sum()))}


def reading_report(graphs: Sequence[TensorDictBase], *, net: Any = None, betas: Sequence[float] = (1.5,),
                   rates: Sequence[float] = (0.003, 0.01, 0.03), noise: float = DEFAULT_NOISE,
                   seed: int = 0) -> dict[str, dict[str, float]]:
    """Per reader (``"bp beta=…"``, ``"boundary misread r=…"``, ``"planner"`` with ``net``): its boundary and
    interior error rates and the pooled Acc / Succ / %Opt of :func:`plan_on_types` over ``graphs`` (one-graph
    batches of a terrain-types split, with ``("extra", "cell_type")``)."""
    rng = np.random.default_rng(seed)
    readers = {f"bp beta={b:g}": (lambda gb, t, b=b: potts_belief_propagation(
        gb.get(K.NODE_X)[0].numpy(), t.shape, noise=noise, beta=b)) for b in betas}
    readers.update({f"boundary misread r={r:g}": (lambda gb, t, r=r: misread_boundary(t, r, rng)) for r in rates})
    if net is not None:
        readers["planner"] = lambda gb, t: planner_types(net, gb, t)
    report = {}
    for name, read in readers.items():
        errors = {"interior": [0, 0], "boundary": [0, 0]}
        scores = {"acc": 0.0, "succ": 0.0, "opt": 0.0}
        nodes = 0.0
        for gb in graphs:
            t = gb.get(("extra", "cell_type"))[0].numpy()
            r = read(gb, t)
            for where, (wrong, cells) in read_errors(r, t).items():
                errors[where][0] += wrong
                errors[where][1] += cells
            m = plan_on_types(gb, r)
            for k in scores:
                scores[k] += m[k] * m["num_nodes"]
            nodes += m["num_nodes"]
        report[name] = {f"{where}_error": wrong / max(cells, 1) for where, (wrong, cells) in errors.items()}
        report[name].update({k: v / max(nodes, 1.0) for k, v in scores.items()})
    return report
