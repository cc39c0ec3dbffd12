"""The registry of per-item problem generators used by :func:`torchrl_grmpn.data.generate`.

A generator makes **one** problem from a seeded :class:`numpy.random.Generator` and returns a
:class:`GraphSample` of plain numpy arrays (no torch: generators run in worker processes, and each
item's randomness comes only from its own ``rng`` so that results do not depend on the number of
workers). The dataset writer turns samples into graph batches, labels them with the Dijkstra expert
and marks the demonstration trajectories that start at ``demo_starts``.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Callable, Dict, Optional

import numpy as np

__all__ = ["GraphSample", "register_generator", "get_generator", "list_generators"]


@dataclass
class GraphSample:
    """One generated planning problem.

    Attributes:
        edges: ``[E, 2]`` int64 directed edges ``(source, target)`` (give both directions for an
            undirected graph).
        cost: ``[E]`` float64 edge costs (>= 0).
        pos: ``[N, D]`` float64 node coordinates or configurations.
        goal: goal node.
        demo_starts: ``[S]`` int64 start nodes of the demonstration trajectories (may be empty).
        extra: per-graph arrays stored beside the graph (e.g. ``{"lattice_free": [H, W] bool}`` or
            obstacle parameters); every sample of a dataset must give the same keys and shapes.
        x: optional ``[N, F]`` float observed node features (``("graph","x")``: elevation, sensor
            readings, a terrain's colour).
        edge_attr: optional ``[E, F']`` float observed edge features (``("graph","edge_attr")``), one
            row per entry of ``edges``.
        expert_cost: optional ``[E]`` float cost the expert plans with (``("expert","cost")``, >= 0),
            one per entry of ``edges`` and hidden from every planner; ``None`` means the expert plans
            on ``cost``. Each of the three is given by every sample of a dataset or by none.
    """

    edges: np.ndarray
    cost: np.ndarray
    pos: np.ndarray
    goal: int
    demo_starts: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    extra: Dict[str, np.ndarray] = field(default_factory=dict)
    x: Optional[np.ndarray] = None
    edge_attr: Optional[np.ndarray] = None
    expert_cost: Optional[np.ndarray] = None


GeneratorFn = Callable[..., GraphSample]
_GENERATORS: Dict[str, GeneratorFn] = {}


def register_generator(name: str) -> Callable[[GeneratorFn], GeneratorFn]:
    """Register ``fn(rng: np.random.Generator, **params) -> GraphSample`` under ``name``.

    Examples:
        >>> @register_generator("toy-path")
        ... def toy(rng, n=3):
        ...     e = np.array([[i, i + 1] for i in range(n - 1)])
        ...     return GraphSample(e, np.ones(len(e)), np.zeros((n, 1)), goal=n - 1)
        >>> get_generator("toy-path")(np.random.default_rng(0)).goal
        2
    """

    def deco(fn: GeneratorFn) -> GeneratorFn:
        _GENERATORS[name] = fn
        return fn

    return deco


_BUILTIN = ("maze", "irregular", "prm2d", "baxter", "families", "terrain", "terrain_types", "prm2d.clearance_expert",
            "baxter.clearance_expert", "probes")


def _load_builtin() -> None:
    # importing a domain module registers its generators
    for name in _BUILTIN:
        try:
            importlib.import_module(f"torchrl_grmpn.domains.{name}")
        except ModuleNotFoundError as err:
            if err.name != f"torchrl_grmpn.domains.{name}":
                raise


def get_generator(name: str) -> GeneratorFn:
    """Return the generator registered under ``name`` (ValueError listing the known names otherwise)."""
    if name not in _GENERATORS:
        _load_builtin()
    if name not in _GENERATORS:
        raise ValueError(f"unknown generator {name!r}; known: {sorted(_GENERATORS)}")
    return _GENERATORS[name]


def list_generators() -> list[str]:
    """Names of the registered generators."""
    _load_builtin()
    return sorted(_GENERATORS)
