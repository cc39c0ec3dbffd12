r"""Map figures of the hidden-cost domains with their routes: naive, optimal and (optionally) learned.

Every panel draws one problem's map (terrain elevation, terrain types or their noisy colours, a roadmap
with its obstacles, the swamp) and three routes from ``start`` to the goal, each scored in the
expert's cost :math:`T(\pi) = \sum_{(u,v) \in \pi} c^{\mathrm{expert}}_{uv}` in the legend:

* **naive**: Dijkstra on the given ``edge_cost`` (what a planner that learns nothing does);
* **optimal**: Dijkstra on the expert's cost (the ceiling);
* **learned**: a planner's node sequence, when given.

A problem is a :class:`~torchrl_grmpn.domains.GraphSample` (a generator's output) or a graph batch
TensorDict (a dataset item, :func:`~torchrl_grmpn.domains.terrain.from_elevation`), see
:func:`as_sample`.
"""
from __future__ import annotations

from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch
from tensordict import TensorDictBase

from torchrl_grmpn.domains.registry import GraphSample
from torchrl_grmpn.domains.routes import naive_and_optimal_routes, route_cost
from torchrl_grmpn.domains.terrain_types import TYPE_COLOURS, TYPE_NAMES
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.report.plots.figures import STYLE
from torchrl_grmpn.report.plots.prm2d_plot import draw_obstacles, draw_roadmap

__all__ = ["ROUTE_STYLE", "as_sample", "draw_routes", "plot_terrain", "plot_terrain_types", "plot_clearance",
           "plot_swamp"]

ROUTE_STYLE = {
    "naive": {"color": "tab:red", "linestyle": "--", "linewidth": 2.0, "label": "naive (given cost)"},
    "optimal": {"color": "tab:orange", "linestyle": "-", "linewidth": 2.4, "label": "optimal (expert cost)"},
    "learned": {"color": "tab:blue", "linestyle": "-.", "linewidth": 2.0, "label": "learned (planner)"},
}


def _np(x) -> np.ndarray:
    return np.asarray(x.detach().cpu() if hasattr(x, "detach") else x)


def as_sample(graph: GraphSample | TensorDictBase, index: int = 0) -> GraphSample:
    """A :class:`~torchrl_grmpn.domains.GraphSample` of one problem (graph ``index`` of a batch).

    A batch needs an ``("expert","cost")`` entry; its ``("extra", name)`` entries become ``extra[name]``.

    Examples:
        >>> import numpy as np
        >>> from torchrl_grmpn.domains.terrain import from_elevation
        >>> s = as_sample(from_elevation(np.zeros((2, 3)), goal=5))
        >>> s.pos.shape, s.x.shape, len(s.edges) == len(s.expert_cost), s.goal
        ((6, 2), (6, 1), True, 5)
    """
    if isinstance(graph, GraphSample):
        return graph
    if not isinstance(graph, TensorDictBase):
        raise TypeError(f"graph must be a GraphSample or a graph batch TensorDict, got {type(graph).__name__}")
    keys = graph.keys(include_nested=True)
    if ("expert", "cost") not in keys:
        raise ValueError("graph has no ('expert', 'cost'): these figures compare the given and the expert's cost")
    g = graph[index] if graph.batch_dims else graph
    n = int(_np(g.get(K.NODE_MASK)).sum())
    nbr, mask = _np(g.get(K.NBR))[:n], _np(g.get(K.NBR_MASK))[:n].astype(bool)
    i, k = np.nonzero(mask)
    edges = np.stack([i, nbr[i, k]], 1).astype(np.int64)
    x = _np(g.get(("graph", "x")))[:n].astype(np.float64) if ("graph", "x") in keys else None
    extra = {k[1]: _np(g.get(k)) for k in keys if isinstance(k, tuple) and k[0] == "extra"}
    return GraphSample(edges, _np(g.get(K.EDGE_COST))[:n][i, k].astype(np.float64),
                       _np(g.get(K.POS))[:n].astype(np.float64), int(_np(g.get(K.GOAL))), extra=extra, x=x,
                       expert_cost=_np(g.get(("expert", "cost")))[:n][i, k].astype(np.float64))


def draw_routes(ax, xy: np.ndarray, sample: GraphSample, start: int, learned: Sequence[int] | None = None) -> dict:
    """Draw the naive, optimal and learned routes on ``xy [N, 2]`` with their expert costs; return the routes.

    The returned dict is :func:`~torchrl_grmpn.domains.routes.naive_and_optimal_routes`'s, plus
    ``"learned"`` and ``"learned_cost"`` when a learned route is given.
    """
    routes = naive_and_optimal_routes(sample, int(start))
    if learned is not None:
        routes["learned"] = [int(v) for v in learned]
        routes["learned_cost"] = route_cost(sample.edges, sample.expert_cost, routes["learned"])
    for name in ("naive", "optimal", "learned"):
        path = routes.get(name)
        if path is not None and len(path) > 1:
            style = dict(ROUTE_STYLE[name])
            style["label"] += f": {routes[name + '_cost']:.4g}"
            ax.plot(xy[path, 0], xy[path, 1], zorder=5, **style)
    ax.scatter([xy[start, 0]], [xy[start, 1]], **STYLE["start"])
    ax.scatter([xy[sample.goal, 0]], [xy[sample.goal, 1]], **STYLE["goal"])
    ax.legend(loc="upper right", fontsize=7)
    return routes


def _axes(ax, size=(5, 5)):
    if ax is None:
        _, ax = plt.subplots(figsize=size)
    return ax


def _grid(pos: np.ndarray) -> tuple[int, int, np.ndarray]:
    """``(H, W)`` and the ``(row, col)`` of every node of a full row-major grid with ``pos`` = cell * (row, col)."""
    rows = np.unique(pos[:, 0])
    H, W = len(rows), len(pos) // len(rows)
    if H * W != len(pos):
        raise ValueError("pos is not a full row-major grid")
    rc = np.stack(np.divmod(np.arange(len(pos)), W), -1)
    return H, W, rc


def plot_terrain(graph: GraphSample | TensorDictBase, start: int, *, learned: Sequence[int] | None = None,
                 index: int = 0, ax=None, title: str | None = None):
    """Elevation (colour and contours) of a terrain problem with its routes; times in seconds in the legend.

    Examples:
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import numpy as np
        >>> from torchrl_grmpn.domains.terrain import terrain
        >>> s = terrain(np.random.default_rng(0), size=12)
        >>> ax = plot_terrain(s, start=int(s.demo_starts[0]))
        >>> len(ax.get_legend().get_texts()) >= 4   # naive, optimal, start, goal
        True
    """
    s = as_sample(graph, index)
    H, W, rc = _grid(s.pos)
    z = s.x[:, 0].reshape(H, W)
    ax = _axes(ax)
    im = ax.imshow(z, cmap="terrain", origin="upper")
    if H > 2 and W > 2 and np.ptp(z) > 0:
        ax.contour(z, levels=8, colors="k", linewidths=0.4, alpha=0.5)
    ax.figure.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label="elevation (m)")
    draw_routes(ax, rc[:, ::-1].astype(float), s, start, learned)
    ax.set_title("terrain: hiking time (s)" if title is None else title)
    return ax


def plot_terrain_types(graph: GraphSample | TensorDictBase, start: int, *, learned: Sequence[int] | None = None,
                       observed: bool = False, index: int = 0, ax=None, title: str | None = None):
    """A terrain-types map (the hidden types' colours, or what the planner sees: ``observed=True``) with routes.

    Examples:
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import numpy as np
        >>> from torchrl_grmpn.domains.terrain_types import terrain_types
        >>> s = terrain_types(np.random.default_rng(0), size=12)
        >>> ax = plot_terrain_types(s, start=int(s.demo_starts[0]), observed=True)
        >>> ax.get_title()
        'terrain types (observed colours)'
    """
    s = as_sample(graph, index)
    H, W, rc = _grid(s.pos)
    ax = _axes(ax)
    if observed:
        ax.imshow(np.clip(s.x[:, :3].reshape(H, W, 3), 0.0, 1.0), origin="upper")
    else:
        if "cell_type" not in s.extra:
            raise ValueError("the problem has no extra['cell_type']; draw it with observed=True")
        ax.imshow(TYPE_COLOURS[np.asarray(s.extra["cell_type"]).reshape(H, W)], origin="upper")
        ax.add_artist(ax.legend(handles=[Patch(color=c, label=n) for c, n in zip(TYPE_COLOURS, TYPE_NAMES)],
                                loc="lower left", fontsize=6))
    draw_routes(ax, rc[:, ::-1].astype(float), s, start, learned)
    ax.set_title(f"terrain types ({'observed colours' if observed else 'hidden types'})" if title is None else title)
    return ax


def plot_clearance(graph: GraphSample | TensorDictBase, start: int, *, learned: Sequence[int] | None = None,
                   index: int = 0, ax=None, title: str | None = None):
    """A ``prm2d_clearance`` roadmap with its obstacles and routes (costs in the clearance-weighted length).

    Examples:
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import numpy as np
        >>> from torchrl_grmpn.domains.prm2d.clearance_expert import prm2d_clearance
        >>> s = prm2d_clearance(np.random.default_rng(0), num_nodes=60)
        >>> tuple(float(v) for v in plot_clearance(s, start=int(s.demo_starts[0])).get_xlim())
        (0.0, 1.0)
    """
    s = as_sample(graph, index)
    ax = _axes(ax)
    draw_obstacles(ax, s.extra["obstacle_params"], s.extra["obstacle_kind"], s.extra["obstacle_mask"])
    draw_roadmap(ax, s.pos, s.edges)
    draw_routes(ax, s.pos, s, start, learned)
    ax.set_title("roadmap: clearance-weighted length" if title is None else title)
    return ax


def plot_swamp(graph: GraphSample | TensorDictBase, start: int, *, learned: Sequence[int] | None = None,
               boundary: float = 0.5, index: int = 0, ax=None, title: str | None = None):
    """The swamp probe: the swamp (``x > boundary``) shaded, the graph and its routes.

    Examples:
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> import numpy as np
        >>> from torchrl_grmpn.domains.probes import swamp
        >>> s = swamp(np.random.default_rng(0), num_nodes=30)
        >>> plot_swamp(s, start=int(s.demo_starts[0])).get_title()
        'swamp: 4x inside the shaded half'
    """
    s = as_sample(graph, index)
    into = s.pos[s.edges[:, 1], 0] > boundary
    factor = float(np.median(s.expert_cost[into] / np.maximum(s.cost[into], 1e-300))) if into.any() else 1.0
    ax = _axes(ax)
    ax.axvspan(boundary, 1.0, color="tab:olive", alpha=0.25, zorder=0)
    draw_roadmap(ax, s.pos, s.edges)
    draw_routes(ax, s.pos, s, start, learned)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_aspect("equal")
    ax.set_title(f"swamp: {factor:.3g}x inside the shaded half" if title is None else title)
    return ax
