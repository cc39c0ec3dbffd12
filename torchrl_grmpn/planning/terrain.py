r"""Plan a hike over a user's own elevation map with a planner that learned the cost of walking.

The planner sees what a map shows: horizontal lengths and elevations
(:func:`~torchrl_grmpn.domains.terrain.from_elevation`).
The cost that matters, the time a hiker needs, is hidden from it; it is used here only to score the routes:
the planner's greedy route, the shortest route in horizontal length (what a planner on the given cost walks),
and the fastest route under Tobler's hiking function (the optimum),

.. math::
    T(\pi) = \sum_{(u, v) \in \pi} \frac{d_{uv}}{v(\Delta z_{uv} / d_{uv}) / 3.6}, \qquad
    v(s) = 6\, e^{-3.5\, \lvert s + 0.05 \rvert}\ \text{km/h}.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import torch

from torchrl_grmpn.domains.terrain import from_elevation, terrain_routes
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules.base import PlannerModule
from torchrl_grmpn.graphs.walk import greedy_walk

__all__ = ["TerrainPlan", "plan_terrain", "format_terrain_plan"]

log = logging.getLogger(__name__)

Cell = Sequence[int]


@dataclass
class TerrainPlan:
    """A planned hike: the learned route beside the naive and the optimal one, in cells and seconds.

    Attributes:
        path: the planner's route, cells ``(row, col)`` from start to where it stopped.
        reached: whether it reached the goal.
        looped: whether it stopped because its next move would revisit a cell (it circles).
        time: its hiking time in seconds (Tobler), ``inf`` if it did not reach the goal.
        naive_path, naive_time: the shortest route in horizontal length and its hiking time.
        optimal_path, optimal_time: the fastest route and its hiking time.
        length: the planner's route's horizontal length in metres.
        steps: the processing steps the planner ran.
        graph: the labelled one-graph batch of the map (``from_elevation``), for figures.
    """

    path: list[tuple[int, int]]
    reached: bool
    looped: bool
    time: float
    naive_path: list[tuple[int, int]]
    naive_time: float
    optimal_path: list[tuple[int, int]]
    optimal_time: float
    length: float
    steps: int | None
    graph: object

    @property
    def excess(self) -> float:
        """How much slower than the optimum the planner's route is, as a share (0.02: 2% slower; never below 0,
        where float rounding makes the two equal routes' times differ)."""
        return max(self.time / self.optimal_time - 1.0, 0.0) if self.optimal_time > 0 else 0.0


def _cell(value: Cell, shape: tuple[int, int], name: str) -> tuple[int, int]:
    try:
        rc = tuple(int(v) for v in value)
    except (TypeError, ValueError):
        rc = ()
    if len(rc) != 2 or not (0 <= rc[0] < shape[0] and 0 <= rc[1] < shape[1]):
        raise ValueError(f"{name} must be a cell (row, col) of the {shape[0]}x{shape[1]} map, got {value!r}")
    return rc


def _walked(graph, path: Sequence[int]) -> float:
    """The expert's cost (hiking time) along ``path``, a walk on the graph's edges."""
    if len(path) < 2:
        return 0.0
    u, v = torch.as_tensor(path[:-1]), torch.as_tensor(path[1:])
    nbr, mask = graph.get(K.NBR)[0], graph.get(K.NBR_MASK)[0]
    slot = ((nbr[u] == v.unsqueeze(-1)) & mask[u]).to(torch.uint8).argmax(-1)
    return float(graph.get(K.EXPERT_COST)[0][u, slot].double().sum())


def plan_terrain(net: torch.nn.Module, elevation: np.ndarray, start: Cell, goal: Cell, *, cell_size: float = 1.0,
                 steps: int | str | None = "auto") -> TerrainPlan:
    """Plan a hike from ``start`` to ``goal`` (cells ``(row, col)``) over ``elevation`` with ``net``.

    Args:
        net: a planner that reads elevations as node features (``grmpn-bf-terrain``).
        elevation: ``[H, W]`` finite elevations in metres (a DEM).
        start, goal: cells ``(row, col)``.
        cell_size: the side of a cell in metres.
        steps: the planner's processing steps (``"auto"``: to its fixed point).

    Examples:
        >>> import torchrl_grmpn as tg
        >>> z = np.zeros((9, 9)); z[2:7, 4] = 60.0                   # a ridge between start and goal
        >>> hike = plan_terrain(tg.load_pretrained("grmpn-bf-terrain"), z, (4, 0), (4, 8), cell_size=10.0)
        >>> hike.reached, hike.time <= hike.naive_time                # round the ridge, not over it
        (True, True)
    """
    elevation = np.asarray(elevation, dtype=np.float64)
    if elevation.ndim != 2:
        raise ValueError(f"elevation must be a 2-D array [H, W], got shape {elevation.shape}")
    s, g = _cell(start, elevation.shape, "start"), _cell(goal, elevation.shape, "goal")
    W = elevation.shape[1]
    graph = from_elevation(elevation, cell_size=cell_size, goal=g)
    call = {} if steps is None else {"steps": steps}
    if isinstance(net, PlannerModule):
        call["history"] = False
    with torch.no_grad():
        out = net(graph.exclude(K.EXPERT, "demo"), **call)
    walk = greedy_walk(out.get(K.LOGITS), graph, s[0] * W + s[1])
    if walk.looped:
        log.warning("plan_terrain: the planner's walk circles at cell %s before the goal", divmod(walk.path[-1], W))
    routes = terrain_routes(elevation, s, g, cell_size=cell_size)

    def cells(nodes) -> list[tuple[int, int]]:
        return [divmod(int(n), W) for n in nodes or []]

    return TerrainPlan(
        path=cells(walk.path), reached=walk.reached, looped=walk.looped,
        time=_walked(graph, walk.path) if walk.reached else float("inf"),
        naive_path=cells(routes["naive"]), naive_time=float(routes["naive_cost"]),
        optimal_path=cells(routes["optimal"]), optimal_time=float(routes["optimal_cost"]),
        length=walk.cost, steps=net.last_steps if isinstance(net, PlannerModule) else None, graph=graph,
    )


def format_terrain_plan(plan: TerrainPlan) -> str:
    """Three lines: the planner's, the naive and the optimal route's hiking time and length in cells.

    Examples:
        >>> print(format_terrain_plan(TerrainPlan([(0, 0), (0, 1)], True, False, 7.5, [(0, 0), (0, 1)], 7.5,
        ...                                       [(0, 0), (0, 1)], 7.5, 10.0, 3, None)))
        learned : 7.5 s (+0.0% over the fastest), 2 cells, 3 steps
        naive   : 7.5 s, 2 cells (shortest horizontal route)
        fastest : 7.5 s, 2 cells (Tobler)
    """
    reach = (f"{plan.time:.1f} s (+{100 * plan.excess:.1f}% over the fastest)" if plan.reached
             else "goal not reached" + (" (the walk circles)" if plan.looped else ""))
    return (f"learned : {reach}, {len(plan.path)} cells, {plan.steps} steps\n"
            f"naive   : {plan.naive_time:.1f} s, {len(plan.naive_path)} cells (shortest horizontal route)\n"
            f"fastest : {plan.optimal_time:.1f} s, {len(plan.optimal_path)} cells (Tobler)")
