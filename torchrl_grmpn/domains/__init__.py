"""Problem generators: mazes, irregular graphs, 2D PRM roadmaps, the Baxter arm and the scale families,
and the hidden-cost domains, whose expert plans on a cost the planner is not given: ``terrain``
(Tobler's hiking time over elevation), ``terrain_types`` (type costs seen through noisy colours),
``prm2d_clearance`` (length weighted by the clearance from obstacles) and the ``swamp`` probe.

Domain modules load on first use: ``tg.domains.terrain.from_elevation(dem)``.
"""
import importlib

from torchrl_grmpn.domains.registry import GraphSample, get_generator, list_generators, register_generator

__all__ = ["GraphSample", "get_generator", "list_generators", "register_generator"]

_MODULES = ("maze", "irregular", "families", "prm2d", "baxter", "terrain", "terrain_types", "probes", "routes")


def __getattr__(name: str):
    if name in _MODULES:
        return importlib.import_module(f"torchrl_grmpn.domains.{name}")
    raise AttributeError(f"module 'torchrl_grmpn.domains' has no attribute {name!r}")
