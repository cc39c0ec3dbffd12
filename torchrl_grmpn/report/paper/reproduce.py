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
budget (each row's, from :mod:`torchrl_grmpn.report.paper.tables`: the paper gives none).

``--collect`` trains nothing: it rewrites the section from the runs already there (and keeps what the
file shows for the others), then the summary table that README.md and docs/results.md open with.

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

import json
import logging
import pathlib
import re

from omegaconf import OmegaConf

from torchrl_grmpn.data.manifest import sha256_file
from torchrl_grmpn.report.paper.curves import CURVES_TABLES, curves_figures
from torchrl_grmpn.report.paper.merge import write_results
from torchrl_grmpn.report.paper.runs import find_row, finished_run, row_config, selected_checkpoint, selected_model
from torchrl_grmpn.report.paper.summary import write_summary
from torchrl_grmpn.report.paper.tables import Row, rows
from torchrl_grmpn.report.plots.figures import write_run_curves
from torchrl_grmpn.trainers.run import run_training, write_json
from torchrl_grmpn.trainers.testsets import evaluate_test_sets

__all__ = ["reproduce", "select_rows"]

log = logging.getLogger(__name__)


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


def _run_row(row: Row, *, workers: int, **kw) -> dict:
    """Train (or, for a zero-shot row, evaluate) a row unless done; a done row gains its preset's new test sets.

    A finished row whose metrics.json lacks some of the preset's ``test_sets`` (added after it was
    trained) has the selected model evaluated on those only, so that a new column needs no retraining.
    A zero-shot row records the SHA-256 of the checkpoint it evaluated and is evaluated again once its
    source row has been retrained.
    """

    cfg = row_config(row, **kw)
    if row.train_from is None:
        res = finished_run(cfg)
        if res is None:
            return run_training(cfg, workers=workers, on_written=write_run_curves)
        src_cfg = None
    else:  # zero-shot row: the model trained by another row (e.g. Table 7's Tree-like)
        src_cfg = row_config(find_row(row.train_from), **kw)
        src = finished_run(src_cfg) or run_training(src_cfg, workers=workers, on_written=write_run_curves)
        res = finished_run(cfg, src_cfg)  # evaluated again once the training row has been retrained
        if res is None:
            res = {"config": OmegaConf.to_container(cfg, resolve=True),
                   "protocol": {**src.get("protocol", {}), "trained_by": row.train_from,
                                "checkpoint_sha256": sha256_file(selected_checkpoint(src_cfg)),
                                "evaluation": "zero-shot: the trained model of " + row.train_from}}
    missing = [name for name in (cfg.get("test_sets") or {}) if name not in res]
    if missing:
        log.info("%s: evaluating test sets %s", row.preset, missing)
        only = {"trainer": cfg.trainer, "test_sets": {name: cfg.test_sets[name] for name in missing}}
        res = {**res, **evaluate_test_sets(selected_model(src_cfg or cfg), only, workers=workers)}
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
    readme: str | pathlib.Path | None = "auto",
) -> dict:
    """Train the selected rows of ``table`` (skipping finished ones); return ``{preset: metrics}``.

    ``collect_only=True`` trains nothing: it writes the results of the rows already run (the other
    rows show as "not run", or are left out with ``only_done=True``).

    After the table's section, the summary table between the ``<!-- summary -->`` markers of ``results`` and
    of ``readme`` (``"auto"``: :func:`default_readme`; ``None``: none) is rewritten from every section of
    ``results`` (:func:`~torchrl_grmpn.report.results_markdown.write_summary`).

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
        figures = curves_figures(table, done, kw, results) if table in CURVES_TABLES else []
        write_results(results, table, done, quick=quick, only_done=only_done, root=root,
                      keep_previous=keep_previous, figures=figures)
        readme = default_readme(results) if readme == "auto" else readme
        write_summary(results, *([readme] if readme else []))
    return done


def default_readme(results: str | pathlib.Path) -> pathlib.Path | None:
    """The README.md whose summary follows ``results``: for ``<repo>/docs/results.md``, ``<repo>/README.md``.

    Other results files (``docs/ablation.md``, a test's file) update no README.

    Examples:
        >>> default_readme("docs/results.md") == pathlib.Path("README.md").resolve()
        True
        >>> default_readme("docs/ablation.md") is None
        True
    """
    path = pathlib.Path(results).resolve()
    return path.parent.parent / "README.md" if path.name == "results.md" and path.parent.name == "docs" else None
