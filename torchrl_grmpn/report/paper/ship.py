"""Ship a reproduced row's selected model as a pretrained checkpoint (a maintainer's step).

Usage::

    grmpn ship grmpn-gat-maze12 t1_grmpn_gat_5000_maze12 [--root runs]

The row's run (``<root>/<table>/<preset>``, written by ``grmpn reproduce``) must be finished under
its current preset: a run that ``grmpn reproduce`` would train or evaluate again is refused. The
selected checkpoint (``best.pt``, else ``final.pt``) is copied to ``torchrl_grmpn/pretrained/<name>.pt``
and the entry ``<name>`` of ``pretrained/index.json`` is rewritten from the run's metrics.json: the
env, epochs run, best validation epoch, the test metrics of the paper's columns, the preset that
trained it and, for a row validated at another k than it was built with, that k (the loaded
planner's default). Both files are written atomically. A trainer preset of no table (the scale
evaluation's ``scale_*``) ships the same way from the run directory the preset names under ``<root>``.
"""
from __future__ import annotations

import json
import logging
import os
import pathlib

from torchrl_grmpn.checkpoints import load_model
from torchrl_grmpn.pretrained import PRETRAINED_DIR, check_name, publish
from torchrl_grmpn.report.paper.runs import find_row, row_config, run_changes, selected_checkpoint
from torchrl_grmpn.trainers.config import compose

__all__ = ["ship_pretrained", ]

log = logging.getLogger(__name__)

#: the metrics of each test split that the index records
INDEX_METRICS = ("acc", "diff_grmpn", "diff_gvin", "succ")


def ship_pretrained(
    name: str, preset: str, *, root: str = "runs", target: str | os.PathLike = PRETRAINED_DIR
) -> dict:
    """Copy the selected model of ``preset``'s finished run into ``target`` as ``<name>.pt``; return its index entry.

    Raises:
        ValueError: ``name`` is not a valid checkpoint name, ``preset`` is a zero-shot table row (which
            trains nothing) or no trainer preset at all, its run is missing, or its run is not finished
            under the current preset (the message says what changed).
    """
    check_name(name)
    try:
        row = find_row(preset)
    except ValueError:
        row = None  # a trainer preset of no table (e.g. the scale evaluation's): its run is where it says
    if row is not None and row.train_from is not None:
        raise ValueError(f"preset {preset!r} is zero-shot: ship the row that trains its model, {row.train_from!r}")
    if row is None:
        try:
            cfg = compose([f"trainer={preset}"])
        except Exception as err:
            raise ValueError(f"no table row or trainer preset is named {preset!r}: {err}") from err
        ck = pathlib.PurePosixPath(str(cfg.trainer.checkpoint_dir))  # under runs/, as the preset says
        if ck.parts and ck.parts[0] == "runs":
            cfg.trainer.checkpoint_dir = str(pathlib.Path(root, *ck.parts[1:]))
        splits = ("test", *cfg.get("test_sets", {}))
    else:
        cfg = row_config(row, quick=False, root=root, data_root="data", epochs=None, patience=None)
        splits = row.test_splits
    run = pathlib.Path(cfg.trainer.checkpoint_dir)
    if not (run / "metrics.json").is_file():
        raise ValueError(f"preset {preset!r} has no finished run under {str(run)!r}: run `grmpn reproduce` first")
    res = json.loads((run / "metrics.json").read_text())
    changes = run_changes(res, cfg)
    if changes:
        raise ValueError(f"the run of {preset!r} is not its preset's result: done under {' and '.join(changes.values())}")
    proto = res.get("protocol", {})
    entry = {
        "best_val_epoch": proto.get("best_epoch"),
        "env": cfg.env.name,
        "epochs_run": proto.get("epochs_run"),
        "test": {split: {m: round(float(res[split][m]), 4) for m in INDEX_METRICS if m in res[split]}
                 for split in splits if isinstance(res.get(split), dict)},
        "trained_by": f"grmpn train trainer={preset}",
        # a loaded planner keeps its best moves: more steps never make its walk costlier (a planner that
        # converges, GrMPN-BF, is already so and plans faster without)
        "anytime": not _converges(selected_checkpoint(cfg)),
    }
    if proto.get("eval_steps") is not None:
        entry["steps"] = int(proto["eval_steps"])
    elif proto.get("steps") == "auto":
        entry["steps"] = "auto"
    published = publish(selected_checkpoint(cfg), name, entry, target=target)
    log.info("shipped %s from %s: %s", name, run, entry["test"])
    return published


def _converges(path: pathlib.Path) -> bool:
    return bool(getattr(load_model(path).module, "converges", False))
