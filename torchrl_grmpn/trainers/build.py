"""Build an :class:`~torchrl_grmpn.trainers.ImitationTrainer` from a composed Hydra config."""
from __future__ import annotations

import logging
import pathlib
from typing import Any, Mapping

from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from torchrl_grmpn import data
from torchrl_grmpn.trainers.imitation import ImitationTrainer, seed_everything

__all__ = ["dataset_path", "load_splits", "build_trainer", "eval_kwargs", "eval_kwargs_for_test"]

log = logging.getLogger(__name__)


def dataset_path(env: Mapping[str, Any]) -> pathlib.Path:
    """The dataset directory (``root``) of a :class:`~torchrl_grmpn.trainers.config.GraphDatasetConfig`."""
    return pathlib.Path(str(env["root"]))


def load_splits(env: Mapping[str, Any], splits=("train", "val", "test"), *, generate: bool = True,
                workers: int = 1) -> dict[str, Any]:
    """Load (generating first when missing) the dataset of ``env`` and return its splits."""

    path = dataset_path(env)
    if not path.exists():
        if not generate:
            raise FileNotFoundError(f"dataset {str(path)!r} does not exist (run `grmpn generate` first)")
        env = OmegaConf.to_container(env, resolve=True) if isinstance(env, DictConfig) else dict(env)
        log.info("generating %s with %s", path, env["generator"])
        data.generate(
            env["generator"], str(path), splits=dict(env["splits"]), seed=int(env["seed"]), workers=workers,
            split_params=dict(env.get("split_params") or {}) or None, **dict(env["params"]),
        )
    ds = data.load(str(path))
    return {s: ds.split(s) for s in splits}


def eval_kwargs(tcfg: Mapping[str, Any]) -> dict[str, Any]:
    """Keyword arguments of :func:`~torchrl_grmpn.trainers.evaluation.evaluate_planner` from a trainer config."""
    return {
        "batch_size": int(tcfg.get("eval_batch_size", 64)),
        "steps": tcfg.get("eval_steps"),
        "threshold": tcfg.get("threshold", 3.0),
        "nodes": str(tcfg.get("eval_nodes", "all")),
        "starts": str(tcfg.get("eval_starts", "all")),
    }


def eval_kwargs_for_test(tcfg: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`eval_kwargs` of the test splits: validation's, run anytime when ``trainer.test_anytime`` says so.

    Validation scores the planner as it is trained (model selection never sees anytime); the test splits and
    test sets score it as it is used, where more steps never make a walk worse (:mod:`~torchrl_grmpn.modules.anytime`).

    Examples:
        >>> eval_kwargs_for_test({"test_anytime": True})["anytime"], "anytime" in eval_kwargs_for_test({})
        (True, False)
    """
    kw = eval_kwargs(tcfg)
    anytime = tcfg.get("test_anytime")
    if anytime is not None:
        if not isinstance(anytime, bool):
            raise ValueError(f"trainer.test_anytime must be true, false or null, got {anytime!r}")
        kw["anytime"] = anytime
    return kw


def build_trainer(
    cfg: DictConfig, train_data: Any = None, val_data: Any = None, *, clock_start: float | None = None
) -> ImitationTrainer:
    """Instantiate model, loss, optional TorchRL replay buffer / logger, and the trainer from ``cfg``.

    ``cfg`` has the groups of :class:`~torchrl_grmpn.trainers.config.TrainConfig`; TorchRL's
    ``replay_buffer`` (with ``storage`` / ``sampler``) and ``logger`` nodes are used when present.
    When ``train_data`` is ``None`` the env's dataset is loaded (generated when missing).
    ``clock_start`` is passed to the trainer (when this process's share of the wall time began).
    """
    if train_data is None:
        splits = load_splits(cfg.env, ("train", "val"))
        train_data, val_data = splits["train"], splits["val"]
    t = cfg.trainer
    model_spec = OmegaConf.to_container(cfg.model, resolve=True)
    seed_everything(int(t.seed), bool(t.deterministic))  # the same seed gives the same initial weights
    net = instantiate(cfg.model, _convert_="all")
    loss = instantiate(cfg.loss)(net)
    replay_buffer = None
    if cfg.get("replay_buffer") is not None:
        rb = OmegaConf.to_container(cfg.replay_buffer, resolve=True)
        for part in ("storage", "sampler", "writer"):
            if rb.get(part) is None and cfg.get(part) is not None:
                rb[part] = OmegaConf.to_container(cfg[part], resolve=True)
        n = len(train_data) if not hasattr(train_data, "batch_size") else train_data.batch_size[0]
        if isinstance(rb.get("storage"), dict) and rb["storage"].get("max_size") is None:
            rb["storage"]["max_size"] = int(n)
        replay_buffer = instantiate(rb)
    logger: Any = t.logger
    if cfg.get("logger") is not None:
        lcfg = OmegaConf.to_container(cfg.logger, resolve=True)
        lcfg.setdefault("exp_name", t.exp_name)
        if lcfg.get("exp_name") in (None, "???"):
            lcfg["exp_name"] = t.exp_name
        if "log_dir" in lcfg and lcfg["log_dir"] is None:
            lcfg["log_dir"] = t.log_dir
        logger = instantiate(lcfg)
    return ImitationTrainer(
        loss,
        train_data,
        val_data,
        epochs=int(t.epochs),
        batch_size=int(t.batch_size),
        optimizer=str(t.optimizer),
        lr=float(t.lr),
        weight_decay=float(t.weight_decay),
        clip_norm=t.clip_norm,
        lr_schedule=str(t.lr_schedule),
        lr_gamma=float(t.lr_gamma),
        lr_step=int(t.lr_step),
        eval_every=int(t.eval_every),
        eval_metric=str(t.eval_metric),
        eval_mode=str(t.eval_mode),
        patience=t.patience,
        min_delta=float(t.min_delta),
        target=t.target,
        eval_kwargs=eval_kwargs(t),
        logger=logger,
        log_dir=str(t.log_dir),
        exp_name=str(t.exp_name),
        checkpoint_dir=t.checkpoint_dir,
        keep_last=int(t.keep_last),
        model_spec=model_spec,
        replay_buffer=replay_buffer,
        seed=int(t.seed),
        deterministic=bool(t.deterministic),
        progress_bar=bool(t.progress_bar),
        clock_start=clock_start,
    )
