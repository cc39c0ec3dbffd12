"""The imitation trainer: a :class:`torchrl.trainers.Trainer` over a dataset of graph batches."""
from __future__ import annotations

import importlib.util
import logging
import os
import pathlib
import random
from typing import Any, Mapping

import numpy as np
import torch
import torch.distributed as dist
from tensordict import TensorDictBase
from torch import optim
from torchrl.checkpoint import Checkpoint, CheckpointRotation, resolve_checkpoint_path
from torchrl.record.loggers import Logger
from torchrl.record.loggers import get_logger
from torchrl.trainers import Trainer

from torchrl_grmpn.checkpoints import save_model
from torchrl_grmpn.graphs.validation import check_graph_batch
from torchrl_grmpn.objectives.imitation import GrMPNImitationLoss
from torchrl_grmpn.trainers.evaluation import evaluate_planner
from torchrl_grmpn.trainers.hooks import (LRSchedulerHook, MinibatchSampler, ProgressHook, TrainingClock,
                                          ValidationHook)
from torchrl_grmpn.trainers.source import EpochSource
from torchrl_grmpn.trainers.stepper import ImitationStepper

__all__ = ["ImitationTrainer", "as_graph_batch", "make_logger", "seed_everything"]

log = logging.getLogger(__name__)

_CLOCK = "trainer_module.clock"  # the TrainingClock's checkpoint component


def as_graph_batch(data: Any, name: str = "data") -> TensorDictBase:
    """A padded graph batch from a graph batch, or from a dataset split (``len`` + slicing)."""
    if isinstance(data, TensorDictBase):
        return check_graph_batch(data, name)
    if hasattr(data, "__len__") and hasattr(data, "__getitem__"):
        if len(data) == 0:
            raise ValueError(f"{name} is empty")
        return check_graph_batch(data[0 : len(data)], name)
    raise TypeError(f"{name} must be a graph batch TensorDict or a dataset split, got {type(data).__name__}")


def seed_everything(seed: int, deterministic: bool = False) -> None:
    """Seed Python, NumPy and torch; optionally make torch use deterministic algorithms."""
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)
    if deterministic:
        torch.use_deterministic_algorithms(True, warn_only=True)


def make_logger(kind: str | Logger | None, log_dir: str | os.PathLike, exp_name: str) -> Logger | None:
    """A TorchRL logger: ``"csv"`` (default), ``"tensorboard"`` or ``"wandb"`` (when installed), or ``None``."""
    if kind is None or isinstance(kind, Logger):
        return kind
    if kind == "none":
        return None

    needs = {"tensorboard": "tensorboard", "wandb": "wandb"}
    if kind in needs and importlib.util.find_spec(needs[kind]) is None:
        raise ValueError(f"logger={kind!r} needs the {needs[kind]!r} package (pip install torchrl_grmpn[{kind}])")
    if kind not in ("csv", "tensorboard", "wandb"):
        raise ValueError(f"logger must be 'csv', 'tensorboard', 'wandb' or 'none', got {kind!r}")
    return get_logger(kind, logger_name=str(log_dir), experiment_name=exp_name)


def _optimizer(name: str | optim.Optimizer, params, lr: float, weight_decay: float) -> optim.Optimizer:
    if isinstance(name, optim.Optimizer):
        return name
    if name == "rmsprop":
        return optim.RMSprop(params, lr=lr, weight_decay=weight_decay)
    if name == "adam":
        return optim.Adam(params, lr=lr, weight_decay=weight_decay)
    raise ValueError(f"optimizer must be 'rmsprop', 'adam' or a torch Optimizer, got {name!r}")


def _scheduler(name: str, opt: optim.Optimizer, epochs: int, gamma: float, step_size: int):
    if name in (None, "none"):
        return None
    if name == "cosine":
        return optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(epochs, 1))
    if name == "step":
        return optim.lr_scheduler.StepLR(opt, step_size=step_size, gamma=gamma)
    if name == "exponential":
        return optim.lr_scheduler.ExponentialLR(opt, gamma=gamma)
    raise ValueError(f"lr_schedule must be 'none', 'cosine', 'step' or 'exponential', got {name!r}")


class ImitationTrainer(Trainer):
    r"""Imitation training of a graph planner through :class:`torchrl.trainers.Trainer`.

    One Trainer "batch" is one epoch over the training graphs (see
    :class:`~torchrl_grmpn.trainers.source.EpochSource`); each epoch runs
    :math:`\lceil B_\text{train} / b \rceil` optimisation steps on minibatches of :math:`b` graphs
    drawn without replacement from a dataset replay buffer
    (:class:`~torchrl_grmpn.trainers.hooks.MinibatchSampler`), each minimising
    :class:`~torchrl_grmpn.objectives.GrMPNImitationLoss` with RMSProp (lr :math:`10^{-3}`, the
    paper's setting) or Adam, gradient clipping and an optional per-epoch LR schedule. After
    every ``eval_every`` epochs the planner is evaluated on the validation split; the best model
    (validation only, never test) is written to ``<checkpoint_dir>/best.pt`` and training stops
    early after ``patience`` evaluations without improvement or once ``target`` is reached.

    Checkpoints go through :mod:`torchrl.checkpoint` (a :class:`~torchrl.checkpoint.CheckpointRotation`
    under ``<checkpoint_dir>/rotation``) after every epoch and hold the model, optimiser, LR
    schedule, sampler permutation and generator, validation state, epoch counter and global RNG
    state and the run's elapsed wall time: :meth:`resume` continues a killed run exactly.

    Under ``torchrun`` with an initialised ``torch.distributed`` process group, each rank trains on
    its shard of every global minibatch and gradients are averaged with the node-weighted
    all-reduce that :class:`~torch.nn.parallel.DistributedDataParallel` performs
    (:class:`~torchrl_grmpn.trainers.stepper.ImitationStepper`), so :math:`W` ranks with global
    batch :math:`b` follow the 1-rank trajectory (a test checks it with 2 gloo ranks); rank 0 alone
    writes logs and checkpoints, and every rank resumes from them. ``grmpn train`` initialises the
    process group from torchrun's environment (gloo on CPU, NCCL on CUDA)::

        torchrun --standalone --nproc_per_node 2 -m torchrl_grmpn.cli train \
            trainer=t1_grmpn_gat_1000_maze16 trainer.batch_size=32 trainer.epochs=20

    ``trainer.batch_size`` is the global minibatch and must be divisible by the number of ranks.

    Args:
        loss_module: the imitation loss wrapping the planner.
        train_data: training graphs (graph batch or dataset split).
        val_data: validation graphs; ``None`` disables validation, early stopping and best-model
            selection.

    Keyword Args:
        epochs, batch_size: epochs and graphs per (global) minibatch.
        optimizer: ``"rmsprop"`` (default), ``"adam"`` or a torch optimiser; ``lr``, ``weight_decay``.
        clip_norm: global gradient-norm clip (``None``: no clipping).
        lr_schedule: ``"none"``, ``"cosine"``, ``"step"`` or ``"exponential"`` (``lr_gamma``, ``lr_step``).
        eval_every, eval_metric, eval_mode, patience, min_delta, target: validation and early stopping.
        eval_kwargs: keyword arguments of :func:`~torchrl_grmpn.trainers.evaluation.evaluate_planner`.
        logger: ``"csv"`` (default), ``"tensorboard"``, ``"wandb"``, ``"none"`` or a TorchRL Logger.
        log_dir, exp_name: where loggers write.
        checkpoint_dir: where checkpoints and ``best.pt`` go (``None``: no checkpoints).
        keep_last: rotated checkpoints to keep.
        replay_buffer: an empty replay buffer to hold the training graphs (default: a
            ``TensorDictReplayBuffer`` over a ``LazyTensorStorage``).
        model_spec: the planner's config (``_target_`` + kwargs), stored in ``best.pt`` so that
            ``grmpn eval`` and :func:`~torchrl_grmpn.checkpoints.load_model` rebuild it.
        seed: seeds Python/NumPy/torch and the minibatch generator. deterministic: torch
            deterministic algorithms. The planner exists before the trainer, so its initial weights
            are not covered: call :func:`seed_everything` with the same seed before building it, as
            ``grmpn train`` does, for a run whose every byte follows from the seed.
        progress_bar: a tqdm bar over the run's optimisation steps with a short postfix (loss, val Acc,
            val Succ) and one INFO line an epoch (:class:`~torchrl_grmpn.trainers.hooks.ProgressHook`); every
            metric goes to the logger.
        clock_start: the :func:`time.perf_counter` value this process's share of the run's wall time
            counts from (default: now); :attr:`clock` adds the time of the processes a resumed run
            continued (:class:`~torchrl_grmpn.trainers.hooks.TrainingClock`).

    Examples:
        >>> import tempfile, torch
        >>> from torch import nn
        >>> from tensordict.nn import TensorDictModule
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [1, 0], [2, 1]], goal=2, cost=[1.0] * 4)
        >>> gb = tg.graphs.with_expert(tg.graphs.stack([g] * 4))
        >>> class SlotScores(nn.Module):
        ...     def __init__(self):
        ...         super().__init__()
        ...         self.w = nn.Parameter(torch.zeros(2))
        ...     def forward(self, m):
        ...         return self.w.expand(m.shape).masked_fill(~m, float("-inf"))
        >>> net = TensorDictModule(SlotScores(), in_keys=[("graph", "nbr_mask")], out_keys=["logits"])
        >>> with tempfile.TemporaryDirectory() as d:
        ...     trainer = ImitationTrainer(GrMPNImitationLoss(net, nodes="all"), gb, gb, epochs=3,
        ...                                batch_size=2, logger="none", checkpoint_dir=d,
        ...                                progress_bar=False, lr=0.1)
        ...     trainer.train()
        ...     trainer.validation.best_epoch > 0, (pathlib.Path(d) / "best.pt").exists()
        (True, True)
    """

    def __init__(
        self,
        loss_module: GrMPNImitationLoss,
        train_data: Any,
        val_data: Any = None,
        *,
        epochs: int = 100,
        batch_size: int = 32,
        optimizer: str | optim.Optimizer = "rmsprop",
        lr: float = 1e-3,
        weight_decay: float = 0.0,
        clip_norm: float | None = None,
        lr_schedule: str = "none",
        lr_gamma: float = 0.5,
        lr_step: int = 10,
        eval_every: int = 1,
        eval_metric: str = "acc",
        eval_mode: str = "max",
        patience: int | None = None,
        min_delta: float = 0.0,
        target: float | None = None,
        eval_kwargs: Mapping[str, Any] | None = None,
        logger: str | Logger | None = "csv",
        log_dir: str | os.PathLike = "runs",
        exp_name: str = "grmpn",
        checkpoint_dir: str | os.PathLike | None = None,
        keep_last: int = 2,
        model_spec: Mapping[str, Any] | None = None,
        replay_buffer: Any = None,
        seed: int = 0,
        deterministic: bool = False,
        progress_bar: bool = True,
        clock_start: float | None = None,
    ) -> None:
        if not isinstance(loss_module, GrMPNImitationLoss):
            raise TypeError(f"loss_module must be a GrMPNImitationLoss, got {type(loss_module).__name__}")
        if epochs < 0:
            raise ValueError(f"epochs must be >= 0, got {epochs}")
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise TypeError(f"seed must be an int, got {type(seed).__name__}")
        seed_everything(seed, deterministic)

        self.distributed = dist.is_available() and dist.is_initialized() and dist.get_world_size() > 1
        rank = dist.get_rank() if self.distributed else 0
        world = dist.get_world_size() if self.distributed else 1
        self.is_main = rank == 0
        if self.distributed:  # start every rank from rank 0's weights, as DistributedDataParallel does
            with torch.no_grad():
                for p in loss_module.parameters():
                    dist.broadcast(p.data, src=0)
        train = as_graph_batch(train_data, "train_data")
        val = None if val_data is None else as_graph_batch(val_data, "val_data")
        self.model_spec = dict(model_spec or {})
        self.net = loss_module.actor_network
        sampler = MinibatchSampler(train, batch_size, seed, rank=rank, world_size=world, replay_buffer=replay_buffer)
        source = EpochSource(train.batch_size[0], epochs)
        opt = _optimizer(optimizer, loss_module.parameters(), lr, weight_decay)
        self.checkpoint_dir = None if checkpoint_dir is None else pathlib.Path(checkpoint_dir)
        ckpt = rotation = None
        if self.checkpoint_dir is not None:
            ckpt = Checkpoint()  # every rank can load (resume); only rank 0 has a rotation to write to
            if self.is_main:
                rotation = CheckpointRotation(self.checkpoint_dir / "rotation", keep_last=keep_last)
        super().__init__(
            collector=source,
            total_frames=train.batch_size[0] * epochs,
            frame_skip=1,
            optim_steps_per_batch=sampler.steps_per_epoch,
            loss_module=loss_module,
            optimizer=opt,
            optimization_stepper=ImitationStepper(),
            logger=make_logger(logger, log_dir, exp_name) if self.is_main else None,
            clip_grad_norm=True,
            clip_norm=clip_norm,
            progress_bar=False,  # the console is ProgressHook's: one bar, one short line an epoch
            seed=None,
            save_trainer_interval=0,
            log_interval=0,
            checkpoint=ckpt,
            checkpoint_rotation=rotation,
        )
        self.seed = seed
        self.epochs = epochs
        sampler.register(self)
        self.clock = TrainingClock(start=clock_start)
        self.clock.register(self)
        scheduler = _scheduler(lr_schedule, opt, epochs, lr_gamma, lr_step)
        if scheduler is not None:
            LRSchedulerHook(scheduler).register(self)
        self.validation = None
        if val is not None:
            kwargs = dict(eval_kwargs or {})
            self.validation = ValidationHook(
                lambda: evaluate_planner(self.net, val, **kwargs),
                metric=eval_metric,
                mode=eval_mode,
                every=eval_every,
                patience=patience,
                min_delta=min_delta,
                target=target,
                best_path=None if self.checkpoint_dir is None or not self.is_main else self.checkpoint_dir / "best.pt",
                save_best=self._save_best,
            )
            self.validation.register(self)
        self.progress = ProgressHook(sampler.steps_per_epoch, epochs, enabled=progress_bar and self.is_main,
                                     validation=self.validation)
        self.progress.register(self)

    # ------------------------------------------------------------------ model files
    def _save_best(self, path: pathlib.Path, meta: Mapping[str, Any]) -> None:
        save_model(path, self.net, self.model_spec, {"seed": self.seed, **meta})

    def save_model(self, path: str | os.PathLike, **meta: Any) -> pathlib.Path:
        """Write the current planner (weights + ``model_spec``) to ``path``."""
        return save_model(path, self.net, self.model_spec, {"seed": self.seed, "epoch": self.epoch, **meta})

    @property
    def epoch(self) -> int:
        """Epochs completed."""
        return self.collector.epoch

    @property
    def done(self) -> bool:
        """Whether every epoch ran or validation stopped the run."""
        stopped = self.validation is not None and self.validation.stopped
        return stopped or self.collector.epoch >= self.collector.epochs

    # ------------------------------------------------------------------ resume
    def latest_checkpoint(self) -> pathlib.Path | None:
        """The newest checkpoint under ``<checkpoint_dir>/rotation``, or ``None``."""
        if self.checkpoint_dir is None:
            return None
        rot = self.checkpoint_dir / "rotation"
        if not rot.is_dir():
            return None
        try:
            return pathlib.Path(resolve_checkpoint_path(rot))
        except (FileNotFoundError, ValueError, RuntimeError):
            return None

    def resume(self, path: str | os.PathLike | None = None) -> bool:
        """Load ``path`` (default the latest checkpoint); returns whether a checkpoint was loaded."""
        if path is None:
            path = self.latest_checkpoint()
            if path is None:
                return False
        if self.checkpoint is None:
            raise ValueError("resume needs checkpoint_dir")
        path = self._resolve_checkpoint_path(path)
        legacy = False
        if Checkpoint.is_checkpoint(path):
            stored = set(Checkpoint.manifest(path)["components"])
            # a checkpoint written before checkpoints carried the clock: everything else must be there
            legacy = set(self.checkpoint.components) - stored == {_CLOCK}
        self.load_from_file(path, **({"strict": "warn"} if legacy else {}))
        if legacy:
            self.clock.mark_incomplete()
        log.info("resumed from %s at epoch %d", path, self.collector.epoch)
        return True

    def train(self) -> None:
        """Run the remaining epochs (nothing when :attr:`done`)."""
        if self.done:
            return
        super().train()
