"""Problem generators: mazes, irregular graphs, 2D PRM roadmaps, the Baxter arm and the scale families."""
from torchrl_grmpn.domains.registry import GraphSample, get_generator, list_generators, register_generator

__all__ = ["GraphSample", "get_generator", "list_generators", "register_generator"]
