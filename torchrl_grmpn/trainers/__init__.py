"""Imitation training through TorchRL: the trainer, its hooks, model files and config dataclasses.

One process: ``grmpn train trainer=t1_grmpn_gat_1000_maze16 trainer.epochs=20``. Several processes
(DistributedDataParallel-style gradient averaging, each rank its shard of every global minibatch;
gloo on CPU, NCCL on CUDA)::

    torchrun --standalone --nproc_per_node 2 -m torchrl_grmpn.cli train \
        trainer=t1_grmpn_gat_1000_maze16 trainer.batch_size=32

Extra test datasets (e.g. Table 4's 500-node roadmaps, with ``steps: auto``) are a config's
``test_sets`` (:mod:`torchrl_grmpn.trainers.testsets`).

What a user does with a trained planner (plan on a graph, plan a Baxter arm motion) lives in
:mod:`torchrl_grmpn.planning`; the run logic of ``grmpn train`` in :mod:`torchrl_grmpn.trainers.run`.
"""
from torchrl_grmpn.checkpoints import build_model, load_model, read_model_file, save_model
from torchrl_grmpn.trainers.evaluation import evaluate_planner, planner_logits
from torchrl_grmpn.trainers.hooks import LRSchedulerHook, MinibatchSampler, TrainingClock, ValidationHook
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
    "TrainingClock",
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
