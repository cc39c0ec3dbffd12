"""``grmpn reproduce table1|table2|table3|table7 [--quick]``: train every row, write docs/results.md.

Resumable: a row whose ``<checkpoint_dir>/metrics.json`` exists is skipped; a row interrupted
mid-training resumes from its last checkpoint. Missing datasets are generated first. ``--quick``
trains only the GrMPN rows (Table 1: the 200-maze 12x12 column) on tiny splits for one epoch, to
check the pipeline; its numbers are not a reproduction.
"""
from __future__ import annotations

import argparse
import json
import logging
import pathlib
from typing import Sequence

from torchrl_grmpn.report.paper_tables import Row, rows

__all__ = ["main", "reproduce", "results_markdown"]

log = logging.getLogger(__name__)


def _overrides(row: Row, quick: bool, root: str) -> list[str]:
    o = [f"trainer={row.preset}", f"trainer.checkpoint_dir={root}/{row.table}/{row.preset}",
         f"trainer.log_dir={root}/{row.table}/{row.preset}/logs", "trainer.progress_bar=false"]
    if quick:
        o += ["trainer.epochs=1", "trainer.batch_size=8", f"env.root=data/quick/{row.env}"]
    return o


def _quick_rows(table: str) -> list[Row]:
    out = [r for r in rows(table) if r.label.startswith("GrMPN")]
    return [r for r in out if r.table != "table1" or (r.preset.endswith("maze12") and "_200_" in r.preset)]


def reproduce(table: str, *, quick: bool = False, root: str = "runs", results: str | None = "docs/results.md") -> dict:
    """Train every row of ``table`` (skipping finished rows) and return ``{preset: metrics.json}``."""
    from omegaconf import OmegaConf

    from torchrl_grmpn.trainers.cli import run_training
    from torchrl_grmpn.trainers.config import compose

    root = f"{root}/quick" if quick else root
    done: dict[str, dict] = {}
    for row in (_quick_rows(table) if quick else rows(table)):
        cfg = compose(_overrides(row, quick, root))
        if quick:
            OmegaConf.update(cfg, "env.splits", {s: 8 for s in cfg.env.splits}, merge=False)
        metrics = pathlib.Path(cfg.trainer.checkpoint_dir) / "metrics.json"
        if metrics.exists():
            done[row.preset] = json.loads(metrics.read_text())
            continue
        try:
            done[row.preset] = run_training(cfg)
        except (ImportError, AttributeError) as e:  # a baseline module that is not installed yet
            log.warning("row %s skipped: %s", row.preset, e)
            done[row.preset] = {"error": str(e)}
    if results:
        path = pathlib.Path(results)
        path.parent.mkdir(parents=True, exist_ok=True)
        section = results_markdown(table, done, quick=quick)
        old = path.read_text() if path.exists() else "# Results: the paper vs ours\n"
        marker = f"<!-- {table}{'-quick' if quick else ''} -->"
        parts = old.split(marker)
        text = parts[0].rstrip() + "\n\n" + marker + "\n" + section + "\n" + marker + (parts[2] if len(parts) > 2 else "\n")
        tmp = path.with_suffix(".tmp")
        tmp.write_text(text)
        tmp.replace(path)
    return done


def results_markdown(table: str, done: dict, *, quick: bool = False) -> str:
    """The markdown section of ``table``: paper vs ours per row and test column (rates in %)."""
    lines = [f"## {table}{' (--quick: pipeline check, not a reproduction)' if quick else ''}", "",
             "Protocol: demonstration-node supervision (full policy for GPPN), model selected on the "
             "validation split, metrics pooled over every node of the test split(s).", "",
             "| row | column | paper Acc | ours Acc | paper Succ | ours Succ | paper Diff | ours Diff (GrMPN) | ours Diff (GVIN) | seed |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows(table):
        res = done.get(row.preset)
        if res is None:
            continue
        splits = list(row.test_splits)
        for (col, paper), split in zip(row.paper.items(), splits * len(row.paper)):
            ours = res.get(split, {})
            f = lambda v, s=100: "-" if v is None else f"{v * s:.2f}" if s != 1 else f"{v:.4f}"  # noqa: E731
            seed = res.get("config", {}).get("trainer", {}).get("seed", "-")
            lines.append(
                f"| {row.label} | {col} | {paper.get('acc', '-')} | {f(ours.get('acc'))} | {paper.get('succ', '-')} | "
                f"{f(ours.get('succ'))} | {paper.get('diff', '-')} | {f(ours.get('diff_grmpn'), 1)} | "
                f"{f(ours.get('diff_gvin'), 1)} | {seed} |"
                + (f" error: {res['error']}" if "error" in res else "")
            )
    return "\n".join(lines)


def main(argv: Sequence[str]) -> int:
    p = argparse.ArgumentParser(prog="grmpn reproduce")
    p.add_argument("table", choices=("table1", "table2", "table3", "table7"))
    p.add_argument("--quick", action="store_true")
    p.add_argument("--root", default="runs")
    p.add_argument("--results", default="docs/results.md")
    a = p.parse_args(list(argv))
    done = reproduce(a.table, quick=a.quick, root=a.root, results=a.results)
    print(results_markdown(a.table, done, quick=a.quick))
    return 0
