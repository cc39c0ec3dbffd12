"""Graph batches: the padded neighbour-list schema, conversions, and the Dijkstra expert."""
from torchrl_grmpn.graphs import keys
from torchrl_grmpn.graphs.batching import pad, stack, trim
from torchrl_grmpn.graphs.build import from_edge_list, from_scipy, to_edge_list
from torchrl_grmpn.graphs.networkx_conversion import from_networkx, to_networkx
from torchrl_grmpn.graphs.demos import demo_slots, from_paths
from torchrl_grmpn.graphs.flat import from_flat, to_flat
from torchrl_grmpn.graphs.hops import goal_hops
from torchrl_grmpn.graphs.expert import (cost_to_go, cost_through_slots, expert_edge_cost, optimal_slots, shortest_path,
                                         with_expert)
from torchrl_grmpn.graphs.pyg import HAS_PYG, from_pyg, to_pyg
from torchrl_grmpn.graphs.validation import check_graph_batch
from torchrl_grmpn.graphs.walk import GreedyWalk, greedy_walk

__all__ = [
    "keys",
    "pad",
    "stack",
    "trim",
    "from_edge_list",
    "from_networkx",
    "from_scipy",
    "to_edge_list",
    "to_networkx",
    "cost_to_go",
    "optimal_slots",
    "shortest_path",
    "with_expert",
    "expert_edge_cost",
    "from_paths",
    "demo_slots",
    "goal_hops",
    "check_graph_batch",
    "to_flat",
    "from_flat",
    "to_pyg",
    "from_pyg",
    "HAS_PYG",
    "GreedyWalk",
    "greedy_walk",
]
