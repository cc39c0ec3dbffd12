"""``grmpn reproduce deep``: the paper's learned updates past their training size
(:mod:`torchrl_grmpn.report.experiments.deep`)."""
from __future__ import annotations

from typing import Sequence

import torchrl_grmpn as tg
from torchrl_grmpn.cli.common import command_parser, section_arguments, section_results
from torchrl_grmpn.report.experiments.deep import (DEEP_ROWS, deep_markdown, profile_figure, profile_models, row_config,
                                                   run_deep, write_section)
from torchrl_grmpn.report.paper.runs import selected_checkpoint, selected_model

__all__ = ["main"]

#: the planners of the value-profile figure: before (the paper's recipe) and after (the deep recipe)
_PROFILED = {"grmpn-gn-maze16 (paper recipe)": "grmpn-gn-maze16", "grmpn-gat-maze16 (paper recipe)": "grmpn-gat-maze16",
             "deep_gn (deep recipe)": "deep_gn"}


def _profiled(root: str) -> dict:
    rows = {r.key: r for r in DEEP_ROWS}
    models = {}
    for label, name in _PROFILED.items():
        if name in rows:
            cfg = row_config(rows[name], root)
            if selected_checkpoint(cfg).exists():
                models[label] = selected_model(cfg)
        elif name in tg.list_pretrained():
            models[label] = tg.load_pretrained(name)
    return models


def main(argv: Sequence[str] | None = None) -> int:
    """``grmpn reproduce deep [--only KEY ...] [--root runs] [--out JSON] [--results MD] [--figure PNG]
    [--collect]``."""
    p = command_parser("grmpn reproduce deep", "Train the remedies of the learned updates past their training size "
                       "that have no finished run (16x16 mazes, selected on 32x32 ones), score each zero-shot on "
                       "mazes up to 128x128 and Sparse graphs of 5,000 nodes at 0.5x to 4x the hop eccentricity and "
                       "at steps='auto', as the planner is and anytime, and rewrite the section of --results and "
                       "the value-profile figure.",
                       ["grmpn reproduce deep", "grmpn reproduce deep --only deep_gn gn_layer_norm",
                        "grmpn reproduce deep --collect     # rewrite the section from docs/deep.json only"])
    section_arguments(p, "docs/deep.json")
    p.add_argument("--figure", default="docs/figures/value_profile.png",
                   help="the value profile, before and after ('' for none)")
    a = p.parse_args(argv)
    known = {r.key for r in DEEP_ROWS}
    if a.only and set(a.only) - known:
        raise ValueError(f"--only names unknown rows {sorted(set(a.only) - known)}; rows: {sorted(known)}")
    results = section_results(a, lambda: run_deep(a.out, root=a.root, only=a.only, workers=a.workers))
    models = _profiled(a.root) if a.figure and not a.collect else {}
    if models:
        profile_figure(profile_models(models), a.figure)
    if a.results:
        write_section(results, a.results)
    print(deep_markdown(results))
    return 0
