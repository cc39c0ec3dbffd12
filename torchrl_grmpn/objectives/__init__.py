"""Training objectives: the imitation loss of GrMPN and its baselines (a TorchRL ``LossModule``)."""
from torchrl_grmpn.objectives.imitation import BELLMAN_LOSS, GrMPNImitationLoss, any_optimal_nll, masked_slot_nll

__all__ = ["GrMPNImitationLoss", "BELLMAN_LOSS", "any_optimal_nll", "masked_slot_nll"]
