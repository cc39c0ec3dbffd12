"""Problem generators: mazes, irregular graphs, 2D PRM roadmaps and the Baxter arm."""
from torchrl_grmpn.domains.registry import GraphSample, get_generator, list_generators, register_generator

__all__ = ["GraphSample", "get_generator", "list_generators", "register_generator"]
