"""A table row's run directory: the row's composed config, whether its finished run still stands, its model.

``grmpn reproduce`` trains a row unless :func:`finished_run` finds its ``metrics.json`` written under the
current preset; the results' status column and :mod:`torchrl_grmpn.report.paper.ship` ask :func:`run_changes`
the same question, so that what is trained again and what the results call stale never disagree.

Examples:
    >>> cfg = row_config(find_row("t7_grmpn_gn_treelike"), quick=False, root="runs", data_root="data",
    ...                  epochs=None, patience=None)
    >>> cfg.trainer.checkpoint_dir, selected_checkpoint(cfg).name in ("best.pt", "final.pt")
    ('runs/table7/t7_grmpn_gn_treelike', True)
"""
from __future__ import annotations

import inspect
import json
import logging
import pathlib
from typing import TYPE_CHECKING, Any

from hydra.utils import get_class
from omegaconf import OmegaConf

from torchrl_grmpn.checkpoints import load_model
from torchrl_grmpn.data.manifest import sha256_file
from torchrl_grmpn.report.paper.tables import TABLES, Row
from torchrl_grmpn.trainers.config import compose
from torchrl_grmpn.trainers.testsets import resolve_env

if TYPE_CHECKING:
    import torch
    from omegaconf import DictConfig

__all__ = ["QUICK_SIZE", "config_changes", "find_row", "finished_run", "row_config", "run_changes",
           "selected_checkpoint", "selected_model"]

log = logging.getLogger(__name__)

#: graphs per split of a ``--quick`` run
QUICK_SIZE = 8


def find_row(preset: str) -> Row:
    """The row of any paper table whose preset is ``preset`` (``ValueError`` when none is)."""
    for table in TABLES.values():
        for row in table:
            if row.preset == preset:
                return row
    raise ValueError(f"no table row has the preset {preset!r}")


def _quick_env(env: Any, data_root: str) -> dict:
    env = resolve_env(env)
    env["splits"] = {s: QUICK_SIZE for s in env["splits"]}
    env["root"] = f"{data_root}/quick/{env['name']}"
    return env


def row_config(
    row: Row, *, quick: bool, root: str, data_root: str, epochs: int | None, patience: int | None
) -> DictConfig:
    """The composed config of ``row``'s preset, its run directory ``<root>/<table>/<preset>``.

    ``epochs`` / ``patience`` (when not None) override the preset's budget; ``quick`` trains one epoch on
    splits of :data:`QUICK_SIZE` graphs generated under ``<data_root>/quick``.
    """

    ck = f"{root}/{row.table}/{row.preset}"
    o = [f"trainer={row.preset}", f"trainer.checkpoint_dir={ck}", f"trainer.log_dir={ck}/logs",
         "trainer.progress_bar=false"]
    if quick:
        o += ["trainer.epochs=1", "trainer.batch_size=8"]
    if epochs is not None:
        o.append(f"trainer.epochs={int(epochs)}")
    if patience is not None:
        o.append(f"trainer.patience={int(patience)}")
    cfg = compose(o)
    if quick:
        OmegaConf.update(cfg, "env", _quick_env(cfg.env, data_root), merge=False)
        for name in list(cfg.get("test_sets") or {}):
            OmegaConf.update(cfg, f"test_sets.{name}.env", _quick_env(cfg.test_sets[name].env, data_root), merge=False)
    return cfg


def config_changes(res: dict, cfg: DictConfig) -> list[str]:
    """The model and loss entries of a finished run that its row's preset now sets differently.

    An entry the run did not record (it was written before the option existed) counts as the default of
    the class that built that run (the model's, or the loss's constructor).

    Examples:
        >>> from omegaconf import OmegaConf
        >>> ran = {"config": {"model": {"_target_": "torchrl_grmpn.modules.GrMPN", "hidden": 16},
        ...                   "loss": {"_target_": "torchrl_grmpn.objectives.GrMPNImitationLoss", "nodes": "demo"}}}
        >>> now = OmegaConf.create({"model": {"_target_": "torchrl_grmpn.modules.GrMPN", "hidden": 16,
        ...                                   "readout": "value", "aggregate": "max"},
        ...                         "loss": {"_target_": "torchrl_grmpn.objectives.GrMPNImitationLoss", "nodes": "demo",
        ...                                  "deep_supervision": True, "horizon_mask": True}})
        >>> config_changes(ran, now)
        ['loss.horizon_mask', 'model.aggregate']
    """

    changed = set()
    for section in ("model", "loss"):
        ran = res.get("config", {}).get(section)
        if not ran or cfg.get(section) is None:
            continue
        now = OmegaConf.to_container(cfg[section], resolve=True)
        keys = {k for k in set(ran) & set(now) if ran[k] != now[k]}
        if ran.get("_target_") == now.get("_target_") and "_target_" in now:
            defaults = _constructor_defaults(now["_target_"])
            keys |= {k for k in set(now) - set(ran) if k in defaults and now[k] != defaults[k]}
        changed |= {f"{section}.{k}" for k in keys}
    return sorted(changed)


def _constructor_defaults(target: str) -> dict:
    """The keyword defaults of the class a config's ``_target_`` names."""

    params = inspect.signature(get_class(target)).parameters.values()
    return {p.name: p.default for p in params if p.default is not inspect.Parameter.empty}


def _set_aside(directory: pathlib.Path) -> pathlib.Path:
    """Rename a run directory to the first free ``<name>.previous-N`` (its checkpoints no longer fit)."""
    n = 1
    while directory.with_name(f"{directory.name}.previous-{n}").exists():
        n += 1
    return directory.rename(directory.with_name(f"{directory.name}.previous-{n}"))


def run_changes(res: dict, cfg: DictConfig, source_cfg: DictConfig | None = None) -> dict[str, str]:
    """Why the finished run ``res`` is no longer its row's result under the current preset: ``{kind: reason}``.

    * ``recipe``: the preset now builds the run's model or loss differently (see :func:`config_changes`).
      ``reproduce`` sets the run aside and trains the row from scratch.
    * ``budget``: the preset has another epoch or patience budget. Training goes on from the last checkpoint.
      This kind is skipped for zero-shot rows, whose budget is the budget of the row that trained the model.
    * ``source``: a zero-shot row (``source_cfg`` is the config of the row that trains its model) whose
      recorded checkpoint digest is not that of the training row's selected checkpoint on disk. The row is
      evaluated again.

    An empty dict means the run stands. ``reproduce`` decides what to train from this helper, and the
    results' status column reports it.

    Examples:
        >>> from omegaconf import OmegaConf
        >>> cfg = OmegaConf.create({"trainer": {"epochs": 30, "patience": 30}})
        >>> run_changes({"protocol": {"epochs_budget": 30, "patience": 30}}, cfg)
        {}
        >>> run_changes({"protocol": {"epochs_budget": 10, "patience": 5}}, cfg)
        {'budget': 'an earlier budget (preset: 30 epochs, patience 30)'}
    """

    out: dict[str, str] = {}
    changed = config_changes(res, cfg)
    if changed:
        out["recipe"] = f"an earlier recipe (preset changed: {', '.join(changed)})"
    proto = res.get("protocol") or {}
    if source_cfg is None and proto and (proto.get("epochs_budget"), proto.get("patience")) != (
            int(cfg.trainer.epochs), cfg.trainer.patience):
        out["budget"] = f"an earlier budget (preset: {cfg.trainer.epochs} epochs, patience {cfg.trainer.patience})"
    if source_cfg is not None:
        checkpoint = selected_checkpoint(source_cfg)
        if checkpoint.exists() and proto.get("checkpoint_sha256") != sha256_file(checkpoint):
            out["source"] = f"an earlier model of {proto.get('trained_by', 'its training row')} (retrained since)"
    return out


def finished_run(cfg: DictConfig, source_cfg: DictConfig | None = None) -> dict | None:
    """The row's metrics.json when it exists and :func:`run_changes` finds nothing changed, else None.

    A run whose model or loss its preset now builds differently (say another readout) is set aside
    (``<dir>.previous-N``), and the row trains again from scratch.
    """
    path = pathlib.Path(cfg.trainer.checkpoint_dir) / "metrics.json"
    if not path.exists():
        return None
    res = json.loads(path.read_text())
    changes = run_changes(res, cfg, source_cfg)
    if "recipe" in changes:
        moved = _set_aside(path.parent)
        log.info("%s: done under %s; the old run is now %s", path.parent, changes["recipe"], moved)
        return None
    if changes:
        log.info("%s: done under %s; running it again", path.parent, " and ".join(changes.values()))
        return None
    return res


def selected_checkpoint(cfg: DictConfig) -> pathlib.Path:
    """The checkpoint a run's results come from: ``best.pt`` (validation selection), else ``final.pt``."""
    ck = pathlib.Path(cfg.trainer.checkpoint_dir)
    return ck / "best.pt" if (ck / "best.pt").exists() else ck / "final.pt"


def selected_model(cfg: DictConfig) -> torch.nn.Module:
    """The planner of :func:`selected_checkpoint`, loaded with ``weights_only=True``."""

    return load_model(selected_checkpoint(cfg))
