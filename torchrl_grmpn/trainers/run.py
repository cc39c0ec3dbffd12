"""The run logic of ``grmpn train`` and ``grmpn reproduce``: train a config, evaluate the selected model, write
the run directory (``best.pt``, ``final.pt``, ``metrics.json`` with the protocol actually used).

Also here: :func:`format_metrics` (the metrics table the commands print) and :func:`evaluate_with_progress`
(:func:`~torchrl_grmpn.trainers.evaluation.evaluate_planner` with a bar over its forward passes).
"""
from __future__ import annotations

import json
import logging
import os
import pathlib
import time
from typing import Any, Callable, Mapping

import torch
import torch.distributed as dist
from omegaconf import OmegaConf

from torchrl_grmpn.checkpoints import load_model
from torchrl_grmpn.data.atomic import write_json_atomic
from torchrl_grmpn.trainers.build import build_trainer, eval_kwargs_for_test, load_splits
from torchrl_grmpn.trainers.evaluation import evaluate_planner
from torchrl_grmpn.trainers.imitation import ImitationTrainer, as_graph_batch
from torchrl_grmpn.trainers.testsets import evaluate_test_sets

__all__ = ["format_metrics", "run_training", "protocol", "init_distributed", "is_distributed", "write_json",
           "carry_recorded_wall_time", "evaluate_with_progress"]

log = logging.getLogger(__name__)

_COLUMNS = (("acc", "Acc", 100), ("succ", "Succ", 100), ("succ_grmpn", "Succ (GrMPN code)", 100),
            ("diff_grmpn", "Diff (GrMPN)", 1),
            ("diff_gvin", "Diff (GVIN)", 1), ("opt", "%Opt", 100), ("gppn_succ", "GPPN %Succ", 100))


def format_metrics(rows: Mapping[str, Mapping[str, float]]) -> str:
    """A markdown table of metric dicts (rates as percentages), one row per name.

    Examples:
        >>> print(format_metrics({"run": {"acc": 0.9, "succ": 1.0}}))
        | model | Acc | Succ |
        |---|---|---|
        | run | 90.00 | 100.00 |
    """
    cols = [c for c in _COLUMNS if any(c[0] in r for r in rows.values())]
    lines = ["| model | " + " | ".join(c[1] for c in cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for name, r in rows.items():
        cells = []
        for key, _, scale in cols:
            v = r.get(key)
            cells.append("-" if v is None else (f"{v * scale:.2f}" if scale != 1 else f"{v:.4f}"))
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _supervision(nodes: str) -> str:
    return {"demo": "demonstration nodes (paper protocol)", "all": "every reachable node (full policy)"}.get(
        nodes, str(nodes))


def protocol(cfg, trainer, *, train_size: int, val_size: int, resumed: bool) -> dict[str, Any]:
    """The protocol a run actually used, as written to ``metrics.json`` and docs/results.md.

    ``wall_time_s`` is the run's wall time so far, over every process that trained it
    (``trainer.clock``); ``wall_time_complete`` is ``False`` when the run resumed from a checkpoint
    that did not carry the clock and no ``metrics.json`` gave the earlier time
    (:func:`carry_recorded_wall_time`), so that ``wall_time_s`` covers the later processes only.
    """
    t = cfg.trainer
    return {
        "epochs_budget": int(t.epochs),
        "epochs_run": int(trainer.epoch),
        "patience": t.patience,
        "batch_size": int(t.batch_size),
        "optimizer": str(t.optimizer),
        "lr": float(t.lr),
        "lr_schedule": str(t.get("lr_schedule", "none")),
        "clip_norm": t.get("clip_norm"),
        "state_update": cfg.model.get("state_update"),
        "aggregate": cfg.model.get("aggregate"),
        "train_size": int(train_size),
        "val_size": int(val_size),
        "supervision": _supervision(str(cfg.loss.nodes)),
        "deep_supervision": bool(cfg.loss.get("deep_supervision", True)),
        "horizon_mask": bool(cfg.loss.get("horizon_mask", False)),
        "train_steps": None if cfg.loss.get("train_steps") is None else [int(v) for v in cfg.loss.train_steps],
        "warmup_steps": None if cfg.loss.get("warmup_steps") is None else [int(v) for v in cfg.loss.warmup_steps],
        "target_temperature": cfg.loss.get("target_temperature"),
        "temperature_unit": cfg.loss.get("temperature_unit", "cost"),
        "target": cfg.loss.get("target", "expert"),
        "value_weight": float(cfg.loss.get("value_weight", 0.0)),
        "value_scale": cfg.loss.get("value_scale", "edge"),
        "selection": f"best validation {t.eval_metric} ({t.eval_mode}); the test split is never used for selection",
        "best_epoch": None if trainer.validation is None else trainer.validation.best_epoch,
        "steps": cfg.model.get("steps"),
        "eval_steps": t.get("eval_steps"),
        "test_anytime": t.get("test_anytime"),
        "threshold": t.threshold,
        "seed": int(t.seed),
        "world_size": int(dist.get_world_size()) if is_distributed() else 1,
        "wall_time_s": round(float(trainer.clock.elapsed_s), 2),
        "wall_time_complete": bool(trainer.clock.complete),
        "resumed": bool(resumed),
    }


def is_distributed() -> bool:
    """Whether a ``torch.distributed`` process group of more than one rank is active."""
    return dist.is_available() and dist.is_initialized() and dist.get_world_size() > 1


def init_distributed() -> bool:
    """Initialise ``torch.distributed`` from ``torchrun``'s environment (``WORLD_SIZE`` > 1).

    Uses the NCCL backend when CUDA is available, gloo otherwise; returns whether a process group
    of more than one rank is active.
    """
    if is_distributed():
        return True
    if int(os.environ.get("WORLD_SIZE", "1")) <= 1 or not dist.is_available():
        return False
    dist.init_process_group("nccl" if torch.cuda.is_available() else "gloo")
    log.info("rank %d of %d", dist.get_rank(), dist.get_world_size())
    return True


def write_json(path: pathlib.Path, obj: Mapping[str, Any]) -> pathlib.Path:
    """Write ``obj`` as JSON atomically (temporary file, then rename)."""
    write_json_atomic(path, obj, sort_keys=False, default=float)
    return pathlib.Path(path)


def carry_recorded_wall_time(trainer: ImitationTrainer, metrics_path: str | os.PathLike) -> bool:
    """Take a resumed run's earlier wall time from its ``metrics.json`` when the checkpoint lacks the clock.

    A checkpoint written before checkpoints carried :class:`~torchrl_grmpn.trainers.hooks.TrainingClock`
    leaves the clock incomplete. The ``metrics.json`` that run wrote at its end knows the time, if it
    describes the very checkpoint resumed from (its ``epochs_run`` is the epoch resumed at) and its own
    wall time was complete; the clock then carries that time and is complete again. Returns whether it did.
    """
    path = pathlib.Path(metrics_path)
    if trainer.clock.complete or not path.exists():
        return False
    p = json.loads(path.read_text()).get("protocol") or {}
    complete = p.get("wall_time_complete", not p.get("resumed", True))  # older files: complete unless resumed
    if p.get("epochs_run") != trainer.epoch or "wall_time_s" not in p or not complete:
        return False
    trainer.clock.earlier_s, trainer.clock.complete = float(p["wall_time_s"]), True
    log.info("wall time carried from %s: %.1f s", path, float(p["wall_time_s"]))
    return True


def run_training(cfg, *, evaluate_test: bool = True, workers: int = 1,
                 on_written: Callable[[Any, pathlib.Path], Any] | None = None) -> dict[str, Any]:
    """Train (resuming when ``trainer.resume``), then evaluate the best model on the test split(s).

    The splits named by ``paper.test_splits`` (default ``[test]``) of the training env and every
    entry of ``test_sets`` (other datasets, see :mod:`torchrl_grmpn.trainers.testsets`) are
    evaluated with the model selected on validation. Writes ``<checkpoint_dir>/final.pt``,
    ``best.pt`` and ``metrics.json`` (metrics, the config, and the protocol actually used: epochs,
    train size, supervision, selection, seed, wall time); returns the metrics. Under ``torchrun``
    rank 0 generates missing data, writes files and evaluates; the other ranks only train.
    ``on_written(cfg, run_dir)`` runs on rank 0 once ``metrics.json`` is written (the commands draw the
    learning curves there, :func:`~torchrl_grmpn.report.plots.figures.write_learning_curves`).
    """
    start = time.perf_counter()
    own = (cfg.get("paper") or {}).get("test_splits")
    test_splits = (["test"] if own is None else list(own)) if evaluate_test else []
    distributed = is_distributed()
    main = not distributed or dist.get_rank() == 0
    if distributed and not main:
        dist.barrier()  # rank 0 generates missing data first
    splits = load_splits(cfg.env, ("train", "val", *test_splits), workers=workers)
    if distributed and main:
        dist.barrier()
    trainer = build_trainer(cfg, splits["train"], splits["val"], clock_start=start)
    resumed = bool(cfg.trainer.resume and trainer.checkpoint_dir is not None and trainer.resume())
    if resumed:
        carry_recorded_wall_time(trainer, trainer.checkpoint_dir / "metrics.json")
    trainer.train()
    result: dict[str, Any] = {"epochs_run": trainer.epoch, "config": OmegaConf.to_container(cfg, resolve=True)}
    if trainer.validation is not None:
        result["val_best"] = trainer.validation.best
        result["best_epoch"] = trainer.validation.best_epoch
    if trainer.checkpoint_dir is not None and trainer.is_main:
        final = trainer.save_model(trainer.checkpoint_dir / "final.pt")
        best = trainer.checkpoint_dir / "best.pt"
        net = load_model(best if best.exists() else final)
        if evaluate_test:
            kw = eval_kwargs_for_test(cfg.trainer)
            for name in test_splits:  # each result holds diff_grmpn and diff_gvin
                result[name] = evaluate_planner(net, as_graph_batch(splits[name], name), **kw)
            result.update(evaluate_test_sets(net, cfg, workers=workers))
        result["protocol"] = protocol(cfg, trainer, train_size=len(splits["train"]), val_size=len(splits["val"]),
                                      resumed=resumed)
        write_json(trainer.checkpoint_dir / "metrics.json", result)
        if on_written is not None:
            on_written(cfg, trainer.checkpoint_dir)
    return result


def evaluate_with_progress(net, graphs, *, batch_size: int = 64, steps=None, anytime=None, desc: str = "evaluate",
                           **kwargs) -> dict[str, float]:
    """:func:`~torchrl_grmpn.trainers.evaluation.evaluate_planner` with a bar labelled ``desc`` over its forward passes.

    The bar shows when this module's logger is enabled for INFO (``grmpn --quiet`` hides it), the graphs take
    more than one pass and standard error is a terminal; the metrics are those of ``evaluate_planner``.
    """
    shown = log.isEnabledFor(logging.INFO) and graphs.batch_size[0] > batch_size
    return evaluate_planner(net, graphs, batch_size=batch_size, steps=steps, anytime=anytime,
                            progress=desc if shown else None, **kwargs)
