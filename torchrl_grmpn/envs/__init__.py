"""TorchRL environments and transforms over graph batches (design §2 ``envs/``)."""
from torchrl_grmpn.envs.planning import ACTION_MASK, GRAPH_INDEX, INIT, NODE, POSITION, GraphPlanningEnv, reset_request
from torchrl_grmpn.envs.policies import ExpertPolicy, RandomPolicy, expert_policy
from torchrl_grmpn.envs.transforms import NODE_FEATURES, HideExpert, NodeFeatures, PlannerTransform

__all__ = [
    "GraphPlanningEnv",
    "reset_request",
    "NodeFeatures",
    "HideExpert",
    "PlannerTransform",
    "ExpertPolicy",
    "expert_policy",
    "RandomPolicy",
    "NODE",
    "POSITION",
    "ACTION_MASK",
    "GRAPH_INDEX",
    "INIT",
    "NODE_FEATURES",
]
