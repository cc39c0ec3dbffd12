"""Training objectives: the imitation loss of GrMPN and its baselines (a TorchRL ``LossModule``)."""
from torchrl_grmpn.objectives.imitation import GrMPNImitationLoss

__all__ = ["GrMPNImitationLoss"]
