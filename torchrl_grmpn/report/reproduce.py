"""``grmpn reproduce table1|table2|table3|table4|table5|table7``: train every row, write docs/results.md.

Usage::

    grmpn reproduce table1 --rows 'GrMPN-GAT-200' --epochs 20 --patience 5 --workers 2
    grmpn reproduce table4            # the -T rows evaluate Table 7's Tree-like models zero-shot
    grmpn reproduce table1 --quick    # pipeline check on tiny splits, one epoch

Resumable: a row whose ``<checkpoint_dir>/metrics.json`` exists with the same epoch and patience
budget is not trained again (test sets added to its preset since are evaluated with its selected
model); a row interrupted mid-training resumes from its last checkpoint.
Missing datasets are generated first (``--workers`` processes). ``--rows REGEX`` selects rows whose
label or preset matches (``re.search``); ``--epochs`` / ``--patience`` override the presets'
budget (each row's, from :mod:`torchrl_grmpn.report.paper_tables`: the paper gives none).

The results section lists every row of the table: the paper's numbers beside ours for each of the
paper's columns and metrics (Table 1: Acc and Succ per maze size; Tables 2-5 and 7: Acc, Succ and
Diff, ours under both Diff conventions), "not run" where a row has no result yet, and a protocol
table (epochs run and budget, train size, supervision, selection on validation, seed, wall time).
A row with no run directory under ``--root`` keeps what the results file already shows for it, cell by
cell (rows trained on another machine); ``--fresh`` shows such rows as "not run" instead.

``--quick`` trains only the GrMPN rows (Table 1: the 200-maze 12x12 column) on splits of 8 graphs
for one epoch, under ``<root>/quick`` and ``<data-root>/quick``; its numbers are not a reproduction.
"""
from __future__ import annotations

import argparse
import inspect
import json
import logging
import pathlib
import re
from typing import Any, Sequence

from torchrl_grmpn.data.atomic import write_text_atomic
from torchrl_grmpn.report.paper_tables import TABLES, Row, columns, rows

__all__ = ["main", "previous_results", "reproduce", "results_markdown", "select_rows", "write_results"]

log = logging.getLogger(__name__)

QUICK_SIZE = 8


def select_rows(table: str, pattern: str | None = None, *, quick: bool = False) -> list[Row]:
    """The rows of ``table`` to run: those matching ``pattern`` (label or preset), quick's subset.

    Examples:
        >>> [r.preset for r in select_rows("table7", "GAT")]
        ['t7_grmpn_gat_treelike']
        >>> len(select_rows("table1", quick=True))
        2
    """
    out = rows(table)
    if quick:
        out = [r for r in out if r.label.startswith("GrMPN")]
        out = [r for r in out if r.table != "table1" or (r.preset.endswith("maze12") and "_200_" in r.preset)]
    if pattern:
        try:
            rx = re.compile(pattern)
        except re.error as e:
            raise ValueError(f"rows must be a regular expression, got {pattern!r}: {e}") from e
        out = [r for r in out if rx.search(r.label) or rx.search(r.preset)]
    return out


def _find_row(preset: str) -> Row:
    for table in TABLES.values():
        for row in table:
            if row.preset == preset:
                return row
    raise ValueError(f"no table row has the preset {preset!r}")


def _quick_env(env: Any, data_root: str) -> dict:
    from torchrl_grmpn.trainers.testsets import resolve_env

    env = resolve_env(env)
    env["splits"] = {s: QUICK_SIZE for s in env["splits"]}
    env["root"] = f"{data_root}/quick/{env['name']}"
    return env


def _config(row: Row, *, quick: bool, root: str, data_root: str, epochs: int | None, patience: int | None):
    from omegaconf import OmegaConf

    from torchrl_grmpn.trainers.config import compose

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


def _config_changes(res: dict, cfg) -> list[str]:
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
        >>> _config_changes(ran, now)
        ['loss.horizon_mask', 'model.aggregate']
    """
    from omegaconf import OmegaConf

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
    from hydra.utils import get_class

    params = inspect.signature(get_class(target)).parameters.values()
    return {p.name: p.default for p in params if p.default is not inspect.Parameter.empty}


def _set_aside(directory: pathlib.Path) -> pathlib.Path:
    """Rename a run directory to the first free ``<name>.previous-N`` (its checkpoints no longer fit)."""
    n = 1
    while directory.with_name(f"{directory.name}.previous-{n}").exists():
        n += 1
    return directory.rename(directory.with_name(f"{directory.name}.previous-{n}"))


def _run_changes(res: dict, cfg, source_cfg=None) -> dict[str, str]:
    """Why the finished run ``res`` is no longer its row's result under the current preset: ``{kind: reason}``.

    * ``recipe``: the preset now builds the run's model or loss differently (see :func:`_config_changes`).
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
        >>> _run_changes({"protocol": {"epochs_budget": 30, "patience": 30}}, cfg)
        {}
        >>> _run_changes({"protocol": {"epochs_budget": 10, "patience": 5}}, cfg)
        {'budget': 'an earlier budget (preset: 30 epochs, patience 30)'}
    """
    from torchrl_grmpn.data.manifest import sha256_file

    out: dict[str, str] = {}
    changed = _config_changes(res, cfg)
    if changed:
        out["recipe"] = f"an earlier recipe (preset changed: {', '.join(changed)})"
    proto = res.get("protocol") or {}
    if source_cfg is None and proto and (proto.get("epochs_budget"), proto.get("patience")) != (
            int(cfg.trainer.epochs), cfg.trainer.patience):
        out["budget"] = f"an earlier budget (preset: {cfg.trainer.epochs} epochs, patience {cfg.trainer.patience})"
    if source_cfg is not None:
        checkpoint = _selected_checkpoint(source_cfg)
        if checkpoint.exists() and proto.get("checkpoint_sha256") != sha256_file(checkpoint):
            out["source"] = f"an earlier model of {proto.get('trained_by', 'its training row')} (retrained since)"
    return out


def _finished(cfg, source_cfg=None) -> dict | None:
    """The row's metrics.json when it exists and :func:`_run_changes` finds nothing changed, else None.

    A run whose model or loss its preset now builds differently (say another readout) is set aside
    (``<dir>.previous-N``), and the row trains again from scratch.
    """
    path = pathlib.Path(cfg.trainer.checkpoint_dir) / "metrics.json"
    if not path.exists():
        return None
    res = json.loads(path.read_text())
    changes = _run_changes(res, cfg, source_cfg)
    if "recipe" in changes:
        moved = _set_aside(path.parent)
        log.info("%s: done under %s; the old run is now %s", path.parent, changes["recipe"], moved)
        return None
    if changes:
        log.info("%s: done under %s; running it again", path.parent, " and ".join(changes.values()))
        return None
    return res


def _selected_checkpoint(cfg) -> pathlib.Path:
    ck = pathlib.Path(cfg.trainer.checkpoint_dir)
    return ck / "best.pt" if (ck / "best.pt").exists() else ck / "final.pt"


def _selected_model(cfg):
    from torchrl_grmpn.trainers.checkpoints import load_model

    return load_model(_selected_checkpoint(cfg))


def _run_row(row: Row, *, workers: int, **kw) -> dict:
    """Train (or, for a zero-shot row, evaluate) a row unless done; a done row gains its preset's new test sets.

    A finished row whose metrics.json lacks some of the preset's ``test_sets`` (added after it was
    trained) has the selected model evaluated on those only, so that a new column needs no retraining.
    A zero-shot row records the SHA-256 of the checkpoint it evaluated and is evaluated again once its
    source row has been retrained.
    """
    from omegaconf import OmegaConf

    from torchrl_grmpn.data.manifest import sha256_file
    from torchrl_grmpn.trainers.cli import run_training, write_json
    from torchrl_grmpn.trainers.testsets import evaluate_test_sets

    cfg = _config(row, **kw)
    if row.train_from is None:
        res = _finished(cfg)
        if res is None:
            return run_training(cfg, workers=workers)
        src_cfg = None
    else:  # zero-shot row: the model trained by another row (e.g. Table 7's Tree-like)
        src_cfg = _config(_find_row(row.train_from), **kw)
        src = _finished(src_cfg) or run_training(src_cfg, workers=workers)
        res = _finished(cfg, src_cfg)  # evaluated again once the training row has been retrained
        if res is None:
            res = {"config": OmegaConf.to_container(cfg, resolve=True),
                   "protocol": {**src.get("protocol", {}), "trained_by": row.train_from,
                                "checkpoint_sha256": sha256_file(_selected_checkpoint(src_cfg)),
                                "evaluation": "zero-shot: the trained model of " + row.train_from}}
    missing = [name for name in (cfg.get("test_sets") or {}) if name not in res]
    if missing:
        log.info("%s: evaluating test sets %s", row.preset, missing)
        only = {"trainer": cfg.trainer, "test_sets": {name: cfg.test_sets[name] for name in missing}}
        res = {**res, **evaluate_test_sets(_selected_model(src_cfg or cfg), only, workers=workers)}
        write_json(pathlib.Path(cfg.trainer.checkpoint_dir) / "metrics.json", res)
    return res


def reproduce(
    table: str,
    *,
    quick: bool = False,
    root: str = "runs",
    data_root: str = "data",
    results: str | None = "docs/results.md",
    rows_pattern: str | None = None,
    epochs: int | None = None,
    patience: int | None = None,
    workers: int = 1,
    collect_only: bool = False,
    only_done: bool = False,
    keep_previous: bool = True,
) -> dict:
    """Train the selected rows of ``table`` (skipping finished ones); return ``{preset: metrics}``.

    ``collect_only=True`` trains nothing: it writes the results of the rows already run (the other
    rows show as "not run", or are left out with ``only_done=True``).

    Rows that fail with an ``ImportError`` (an optional dependency) or a ``RuntimeError`` are
    recorded with their error and shown so in the results; the other rows still run.
    """
    if epochs is not None and epochs < 1:
        raise ValueError(f"epochs must be >= 1, got {epochs}")
    if patience is not None and patience < 1:
        raise ValueError(f"patience must be >= 1, got {patience}")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    root = f"{root}/quick" if quick else root
    kw = dict(quick=quick, root=root, data_root=data_root, epochs=epochs, patience=patience)
    done: dict[str, dict] = {}
    for row in rows(table):  # rows already run show in the results, whatever their budget
        path = pathlib.Path(root) / row.table / row.preset / "metrics.json"
        if path.exists():
            done[row.preset] = json.loads(path.read_text())
    for row in [] if collect_only else select_rows(table, rows_pattern, quick=quick):
        try:
            done[row.preset] = _run_row(row, workers=workers, **kw)
        except (ImportError, RuntimeError) as e:
            log.warning("row %s failed: %s", row.preset, e)
            done[row.preset] = {"error": f"{type(e).__name__}: {e}"}
    if results:
        write_results(results, table, done, quick=quick, only_done=only_done, root=root,
                      keep_previous=keep_previous)
    return done


def write_results(
    results: str | pathlib.Path, table: str, done: dict, *, quick: bool = False, only_done: bool = False,
    root: str = "runs", keep_previous: bool = True,
) -> pathlib.Path:
    """Replace (or append) ``table``'s section of the markdown file ``results``, atomically.

    With ``keep_previous``, a row that has no result in ``done`` keeps the cells and protocol line that
    the section being replaced shows for it (see :func:`previous_results`).
    """
    path = pathlib.Path(results)
    path.parent.mkdir(parents=True, exist_ok=True)
    old = path.read_text() if path.exists() else "# Results: the paper vs ours\n"
    marker = f"<!-- {table}{'-quick' if quick else ''} -->"
    parts = old.split(marker)
    previous = previous_results(parts[1]) if keep_previous and len(parts) > 2 else None
    section = results_markdown(table, done, quick=quick, only_done=only_done, root=root, previous=previous)
    text = parts[0].rstrip() + "\n\n" + marker + "\n" + section + "\n" + marker + (parts[2] if len(parts) > 2 else "\n")
    return write_text_atomic(path, text)


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def previous_results(section: str) -> dict[str, dict]:
    """What a results section written earlier shows for each row: the cells of ours, and protocol lines.

    Returns ``{"cells": {(column header, row label): cell}, "protocol": {preset: line}}``, the rows
    marked "not run" left out. :func:`results_markdown` puts them back for the rows with no result.

    Examples:
        >>> section = results_markdown("table7", {"t7_grmpn_gn_treelike": {"test": {"acc": 0.9, "succ": 0.95}}})
        >>> kept = previous_results(section)
        >>> kept["cells"][("Tree-like (150 nodes) Acc (ours)", "GrMPN-GN")], list(kept["protocol"])
        ('90.00', ['t7_grmpn_gn_treelike'])
        >>> "| GrMPN-GN | 87.1 | 90.00 |" in results_markdown("table7", {}, previous=kept)
        True
    """
    cells: dict[tuple[str, str], str] = {}
    protocol: dict[str, str] = {}
    head: list[str] | None = None
    for line in section.splitlines():
        if not line.startswith("|"):
            head = None
            continue
        row = _cells(line)
        if head is None:
            head = row
        elif set(line.strip()) <= set("|-"):
            continue
        elif head[:2] == ["row", "preset"]:
            if len(row) > 2 and row[2] != "not run":
                protocol[row[1]] = line
        else:
            cells.update({(h, row[0]): c for h, c in zip(head[1:], row[1:]) if c != "not run"})
    return {"cells": cells, "protocol": protocol}


_NAMES = {"acc": "Acc", "succ": "Succ", "diff": "Diff"}


def _ours_cell(res: dict | None, key: str, metric: str, kept: str | None = None) -> str:
    """Our cell of ``metric`` ("acc", "succ", "diff" (GrMPN convention) or "diff_gvin") on test set ``key``.

    A row without a result shows ``kept`` (what an earlier results section showed), else "not run".
    """
    if res is None:
        return kept or "not run"
    if "error" in res:
        return "error"
    m = res.get(key)
    if not isinstance(m, dict):
        return "-"
    v = m.get("diff_grmpn" if metric == "diff" else metric)
    if v is None or v != v:
        return "-"
    return f"{v:.4f}" if metric.startswith("diff") else f"{100 * v:.2f}"


def _paper(nums: dict, metric: str) -> str:
    v = nums.get(metric)
    return "-" if v is None else str(v)


def _recipe(res: dict) -> str:
    """Optimiser, learning rate, schedule, clipping, loss steps and (GrMPN) model options of a finished run.

    Read from the run's protocol (a zero-shot row carries the protocol of the run that trained it),
    else from its config (runs written before the protocol recorded them).
    """
    cfg = res.get("config", {})
    t, m, p = cfg.get("trainer", {}), cfg.get("model", {}), res.get("protocol", {})
    if not t and not p:
        return "-"

    def get(key: str, default):
        value = p.get(key)
        return value if value is not None else t.get(key, m.get(key, default))

    text = f"{get('optimizer', '-')} {get('lr', '-')}, {get('lr_schedule', 'none')}"
    if get("clip_norm", None) is not None:
        text += f", clip {get('clip_norm', None)}"
    if p.get("deep_supervision") is False:
        text += ", last-step loss"
    if p.get("horizon_mask"):
        text += ", horizon-masked steps"
    if p.get("train_steps"):
        lo, hi = p["train_steps"]
        text += f", k drawn from {lo}..{hi}"
    if p.get("target_temperature") is not None:
        text += f", soft targets (tau {p['target_temperature']})"
    if "GVIN" in str(m.get("_target_", "")):
        text += f"; {m.get('kernel_norm', 'degree')} kernel"  # runs before the option had the degree kernel
    if "GrMPN" in str(m.get("_target_", "")):
        text += f"; {get('state_update', 'mlp')} update"
        if m.get("variant") == "gn":
            text += f", {get('aggregate', 'sum')} aggregation"
        if m.get("readout") == "q":
            text += ", Q readout"
        if m.get("attention_scale", "none") != "none":
            text += f", {m['attention_scale'].replace('_', '-')} attention"
    return text


def _metrics_table(groups: dict, cols: list, metrics: tuple, *, with_paper: bool, done: dict,
                   kept: dict) -> list[str]:
    """Markdown lines of one metrics table: a line per label, per column its metrics (paper beside ours).

    ``kept`` maps (column header, label) to the cell an earlier results section shows: it fills the
    cells of the rows with no result in ``done``.
    """
    has_diff = "diff" in metrics
    ours = " (ours)" if with_paper else ""
    head = ["row"]
    for c in cols:
        for m in metrics:
            head += [f"{c} {_NAMES[m]} (paper)", f"{c} {_NAMES[m]}{ours}"] if with_paper else [f"{c} {_NAMES[m]}"]
        if has_diff:
            head.append(f"{c} Diff GVIN conv.{ours}")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for label, grp in groups.items():
        cells = [label]
        for c in cols:
            hit = next(((r, key, nums) for r in grp for cc, key, nums in columns(r) if cc == c), None)
            if hit is None:  # the row's presets report nothing in this column
                cells += ["-"] * (len(metrics) * (2 if with_paper else 1) + has_diff)
                continue
            res = done.get(hit[0].preset)
            for m in metrics:
                if with_paper:
                    cells.append(_paper(hit[2], m))
                cells.append(_ours_cell(res, hit[1], m, kept.get((f"{c} {_NAMES[m]}{ours}", label))))
            if has_diff:
                cells.append(_ours_cell(res, hit[1], "diff_gvin", kept.get((f"{c} Diff GVIN conv.{ours}", label))))
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _below_paper(table_lines: list[str]) -> str:
    """One sentence naming every GrMPN cell of a paper-beside-ours table that is worse than the paper's.

    Acc and Succ are worse when lower, Diff when higher; cells without two numbers are skipped.

    Examples:
        >>> lines = ["| row | A Acc (paper) | A Acc (ours) | A Diff (paper) | A Diff (ours) |", "|---|---|---|---|---|",
        ...          "| GVIN | 50.0 | 40.00 | 0.1 | 0.2 |", "| GrMPN-GN | 80.0 | 79.50 | 0.1 | 0.05 |"]
        >>> _below_paper(lines)
        'GrMPN cells below the paper: GrMPN-GN, A Acc 79.50 (paper 80.0).'
        >>> _below_paper(lines[:3] + ["| GrMPN-GAT | 80.0 | 80.00 | 0.1 | 0.10 |"])
        'Every GrMPN cell is at or above the paper.'
        >>> _below_paper(lines[:3] + ["| GrMPN-GAT | 80.0 | not run | 0.1 | not run |"])
        'No GrMPN cell has a result yet.'
    """
    head = _cells(table_lines[0])
    worse, compared = [], 0
    for line in table_lines[2:]:
        cells, row = _cells(line), []
        if "GrMPN" not in cells[0]:
            continue
        for i, name in enumerate(head):
            if not name.endswith(" (paper)") or i + 1 >= len(cells) or head[i + 1] != name[:-8] + " (ours)":
                continue
            try:
                paper, ours = float(cells[i]), float(cells[i + 1])
            except ValueError:
                continue
            compared += 1
            if (ours > paper) if name[:-8].endswith("Diff") else (ours < paper):
                row.append(f"{name[:-8]} {cells[i + 1]} (paper {cells[i]})")
        if row:
            worse.append(f"{cells[0]}, " + ", ".join(row))
    if worse:
        return "GrMPN cells below the paper: " + "; ".join(worse) + "."
    return "Every GrMPN cell is at or above the paper." if compared else "No GrMPN cell has a result yet."


def results_markdown(
    table: str, done: dict, *, quick: bool = False, only_done: bool = False, root: str = "runs",
    previous: dict | None = None,
) -> str:
    """The markdown section of ``table``: every row, the paper's numbers beside ours, and the protocol.

    ``previous`` (from :func:`previous_results`) fills in the rows that have no result in ``done``. Their
    status is the one written then; it is not checked against the presets again. ``root`` is where the
    runs are, for the status column (which presets changed since a run, which zero-shot sources were
    retrained).

    Rates are percentages; "ours Diff" uses the GrMPN convention (total excess over successes,
    the original code's), and a column gives ours under GVIN's (mean excess over successes).

    Examples:
        >>> text = results_markdown("table7", {})
        >>> text.count("not run") >= 9, "| GrMPN-GAT | 88.2 | not run |" in text
        (True, True)
        >>> "| GrMPN-GAT | t7_grmpn_gat_treelike | not run | - / 8 | 8 |" in text  # the preset's budget
        True
        >>> "No GrMPN cell has a result yet." in text
        True
        >>> done = {"t7_grmpn_gn_treelike": {"test": {"acc": 0.9, "succ": 0.95, "diff": 0.03}}}
        >>> text = results_markdown("table7", done, only_done=True)
        >>> "| GrMPN-GN | 87.1 | 90.00 |" in text, "GrMPN-GAT" in text
        (True, False)
        >>> "Every GrMPN cell is at or above the paper." in text
        True
        >>> done["t7_grmpn_gn_treelike"]["test"]["diff_grmpn"] = 0.05  # Diff: lower is better
        >>> "below the paper: GrMPN-GN, Tree-like (150 nodes) Diff 0.0500 (paper 0.032)." in results_markdown("table7", done)
        True
    """
    previous = previous or {"cells": {}, "protocol": {}}
    kept = [r.preset for r in rows(table) if r.preset not in done and r.preset in previous["protocol"]]
    table_rows = rows(table)
    if only_done:  # the rows that have a result, or the whole table when none has
        table_rows = [r for r in table_rows if r.preset in done or r.preset in kept] or table_rows
    # one line per label (Table 1 spreads a label over the maze-size columns of three presets)
    groups: dict[str, list[Row]] = {}
    for r in table_rows:
        groups.setdefault(r.label, []).append(r)
    metrics: tuple = table_rows[0].metrics
    has_diff = "diff" in metrics
    paper_cols: list[str] = []  # in order of first appearance
    ours_cols: list[str] = []
    for r in table_rows:
        for i, (c, _, _) in enumerate(columns(r)):
            cols = paper_cols if i < len(r.paper) else ours_cols
            if c not in cols:
                cols.append(c)
    title = f"## {table}{' (--quick: pipeline check, not a reproduction)' if quick else ''}"
    lines = [title, "",
             "Rates in %. Paper numbers from the paper's table; ours from the model selected on the "
             "validation split, metrics pooled over every node of each test set. "
             + ("Ours Diff: GrMPN convention (total excess cost over all starts / successes); the GVIN "
                "convention (mean excess over successes) in its own column. " if has_diff else "")
             + "'not run': no result yet; '-': not reported / not evaluated.", ""]
    if kept:
        lines[-1:-1] = ["", f"{len(kept)} of the {len(rows(table))} rows were kept from the earlier version of this "
                        "section: their run directories were not on the machine that wrote this one "
                        "(`grmpn reproduce --fresh` shows them as 'not run')."]
    paper_table = _metrics_table(groups, paper_cols, metrics, with_paper=True, done=done, kept=previous["cells"])
    lines += paper_table + ["", _below_paper(paper_table)]
    if ours_cols:
        lines += ["", "Ours only (test sets the paper does not report):", ""]
        lines += _metrics_table(groups, ours_cols, metrics, with_paper=False, done=done, kept=previous["cells"])
    lines += ["", "Protocol of our runs:", "",
              "| row | preset | status | epochs run / budget | patience | train graphs | supervision | "
              "recipe | best val epoch | k (train; per test set) | seed | wall time (s) |", "|" + "---|" * 12]
    fixed = dict(quick=False, root=root, data_root="data", epochs=None, patience=None)
    for r in table_rows:
        res = done.get(r.preset)
        if res is None and r.preset in kept:
            lines.append(previous["protocol"][r.preset])
            continue
        if res is None:
            lines.append(f"| {r.label} | {r.preset} | not run | - / {r.epochs} | {r.patience} | - | - | - | - | {r.steps} | - | - |")
            continue
        if "error" in res:
            lines.append(f"| {r.label} | {r.preset} | {res['error'][:80]} | - / {r.epochs} | {r.patience} | - | - | - | - | "
                         f"{r.steps} | - | - |")
            continue
        p = res.get("protocol", {})
        k = str(p.get("steps", r.steps)) + (f"; val/test: {p['eval_steps']}" if p.get("eval_steps") else "") + "".join(
            f"; {name}: {int(res[name]['steps'])}" for name in r.test_sets
            if isinstance(res.get(name), dict) and res[name].get("steps") == res[name].get("steps")
            and res[name].get("steps") is not None)
        status = "done" + (f" (zero-shot, model of {p['trained_by']})" if p.get("trained_by") else "")
        if not quick:  # what reproduce would train or evaluate again
            source = None if r.train_from is None else _config(_find_row(r.train_from), **fixed)
            changes = _run_changes(res, _config(r, **fixed), source)
            if changes:
                status += " under " + " and ".join(changes.values())
        # a run resumed from a checkpoint without the training clock knows its later processes' time only
        wall = p.get("wall_time_s", "-")
        if p.get("resumed") and "wall_time_s" in p and not p.get("wall_time_complete", False):
            wall = f"{wall} (since resume)"
        lines.append(
            f"| {r.label} | {r.preset} | {status} | {p.get('epochs_run', res.get('epochs_run', '-'))} / "
            f"{p.get('epochs_budget', '-')} | {p.get('patience', '-')} | {p.get('train_size', '-')} | "
            f"{p.get('supervision', '-')} | {_recipe(res)} | {p.get('best_epoch', res.get('best_epoch', '-'))} | "
            f"{k} | {p.get('seed', '-')} | {wall} |"
        )
    lines += ["", "Model selection: the best validation Acc; the test sets are never used for selection."]
    return "\n".join(lines)


def main(argv: Sequence[str]) -> int:
    """``grmpn reproduce TABLE [--quick] [--rows REGEX] [--epochs N] [--patience N] [--workers N] [--fresh]``."""
    p = argparse.ArgumentParser(prog="grmpn reproduce", description="train a paper table's rows, write results")
    p.add_argument("table", choices=sorted(TABLES))
    p.add_argument("--quick", action="store_true", help="tiny splits, one epoch, GrMPN rows only")
    p.add_argument("--rows", default=None, metavar="REGEX", help="only rows whose label or preset matches")
    p.add_argument("--epochs", type=int, default=None, help="override the presets' epoch budget")
    p.add_argument("--patience", type=int, default=None, help="override the presets' early-stopping patience")
    p.add_argument("--workers", type=int, default=1, help="processes for dataset generation")
    p.add_argument("--collect", action="store_true", help="train nothing: write the results of the rows already run")
    p.add_argument("--only-done", action="store_true", help="leave the rows without a result out of the tables")
    p.add_argument("--fresh", action="store_true",
                   help="rows without a run directory show as 'not run' (default: they keep what --results shows)")
    p.add_argument("--root", default="runs", help="where runs (checkpoints, metrics.json) go")
    p.add_argument("--data-root", default="data", help="datasets of --quick go under DATA_ROOT/quick")
    p.add_argument("--results", default="docs/results.md", help="markdown file to update ('' for none)")
    a = p.parse_args(list(argv))
    done = reproduce(a.table, quick=a.quick, root=a.root, data_root=a.data_root, results=a.results or None,
                     rows_pattern=a.rows, epochs=a.epochs, patience=a.patience, workers=a.workers,
                     collect_only=a.collect, only_done=a.only_done, keep_previous=not a.fresh)
    print(results_markdown(a.table, done, quick=a.quick, only_done=a.only_done, root=a.root))
    return 0
