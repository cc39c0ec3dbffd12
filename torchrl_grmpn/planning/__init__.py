"""What a user does with a trained planner: plan on a graph (:mod:`~torchrl_grmpn.planning.graph`), plan a hike
over an elevation map (:mod:`~torchrl_grmpn.planning.terrain`) and plan a Baxter arm motion
(:mod:`~torchrl_grmpn.planning.arm`).

Examples:
    >>> import networkx as nx
    >>> from torchrl_grmpn.planning import plan, plan_arm_motion
    >>> from torchrl_grmpn.modules import GrMPN
    >>> g = nx.path_graph(3)
    >>> nx.set_node_attributes(g, {i: (float(i), 0.0) for i in g}, "pos")
    >>> plan(GrMPN(variant="gat", hidden=8, steps=3, pos_dim=2), g, 0, 2)["optimal_cost"]
    2.0
"""
from torchrl_grmpn.planning.arm import (ArmPlan, Configuration, format_arm_plan, path_is_collision_free,
                                        plan_arm_motion, random_free_configuration)
from torchrl_grmpn.planning.graph import greedy_path, optimal_cost, plan, read_graph_file
from torchrl_grmpn.planning.terrain import TerrainPlan, format_terrain_plan, plan_terrain

__all__ = ["plan", "read_graph_file", "greedy_path", "optimal_cost", "ArmPlan", "plan_arm_motion",
           "format_arm_plan", "path_is_collision_free", "random_free_configuration", "Configuration", "TerrainPlan",
           "plan_terrain", "format_terrain_plan"]
