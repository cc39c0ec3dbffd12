"""Planner modules: GrMPN (GN and GAT variants, and GrMPN-BF, ours) and the VIN, GPPN and GVIN baselines.

Every planner is a :class:`~tensordict.nn.TensorDictModule` that reads a graph batch (design.md §3)
and writes ``"value"``, ``"values"``, ``"logits"`` and ``"step_logits"`` (names in
:mod:`torchrl_grmpn.graphs.keys`), so one loss, one metric module and one environment serve them all.
"""
from torchrl_grmpn.modules import bellman, lattice
from torchrl_grmpn.modules.actor import make_masked_actor, node_slot_logits
from torchrl_grmpn.modules.base import PlannerCore, PlannerModule
from torchrl_grmpn.modules.bellman import BellmanGrMPN, BellmanGrMPNCore, learned_edge_costs
from torchrl_grmpn.modules.encoders import GCNChainEncoder, GNChainEncoder, MLPChainEncoder, make_chain_encoder
from torchrl_grmpn.modules.gat import GATStep
from torchrl_grmpn.modules.gn import GNStep
from torchrl_grmpn.modules.grmpn import GrMPN, GrMPNCore
from torchrl_grmpn.modules.gppn import GPPN, GPPNCore
from torchrl_grmpn.modules.gvin import GVIN, GVINCore
from torchrl_grmpn.modules.mlp import MLP
from torchrl_grmpn.modules.vin import VIN, VINCore

__all__ = [
    "GrMPN",
    "GrMPNCore",
    "BellmanGrMPN",
    "BellmanGrMPNCore",
    "learned_edge_costs",
    "VIN",
    "VINCore",
    "GPPN",
    "GPPNCore",
    "GVIN",
    "GVINCore",
    "make_masked_actor",
    "node_slot_logits",
    "GNStep",
    "GATStep",
    "MLP",
    "PlannerCore",
    "PlannerModule",
    "MLPChainEncoder",
    "GCNChainEncoder",
    "GNChainEncoder",
    "make_chain_encoder",
    "bellman",
    "lattice",
]
