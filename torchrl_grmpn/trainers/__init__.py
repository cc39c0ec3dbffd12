"""Imitation training through TorchRL: the trainer, its hooks, model files and config dataclasses."""
from torchrl_grmpn.trainers.checkpoints import build_model, load_model, read_model_file, save_model
from torchrl_grmpn.trainers.evaluation import evaluate_planner, planner_logits
from torchrl_grmpn.trainers.hooks import LRSchedulerHook, MinibatchSampler, ValidationHook
from torchrl_grmpn.trainers.imitation import ImitationTrainer, as_graph_batch, make_logger, seed_everything
from torchrl_grmpn.trainers.source import EpochSource
from torchrl_grmpn.trainers.stepper import ImitationStepper

__all__ = [
    "ImitationTrainer",
    "ImitationStepper",
    "EpochSource",
    "MinibatchSampler",
    "ValidationHook",
    "LRSchedulerHook",
    "evaluate_planner",
    "planner_logits",
    "save_model",
    "load_model",
    "read_model_file",
    "build_model",
    "as_graph_batch",
    "make_logger",
    "seed_everything",
]
