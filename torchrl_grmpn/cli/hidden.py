"""``grmpn reproduce hidden``: learning costs the graph does not give
(:mod:`torchrl_grmpn.report.experiments.hidden`)."""
from __future__ import annotations

import os
import pathlib
from typing import Sequence

from torchrl_grmpn.cli.common import command_parser, section_arguments, section_results
from torchrl_grmpn.report.experiments.hidden import (HIDDEN_ROWS, cost_figure, hidden_markdown, route_figure,
                                                     run_hidden, write_section)

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """``grmpn reproduce hidden [--only PRESET ...] [--root runs] [--out JSON] [--results MD] [--collect]``."""
    p = command_parser("grmpn reproduce hidden", "Train the hidden-cost rows that have no finished run, score each "
                       "planner in the expert's cost at the training size and on larger graphs beside Dijkstra on "
                       "the given and on the true cost, and rewrite the section 'Learning costs the graph does not "
                       "give' of --results with its figures.",
                       ["grmpn reproduce hidden", "grmpn reproduce hidden --only hidden_grmpn_bf_terrain",
                        "grmpn reproduce hidden --collect     # rewrite the section from docs/hidden.json only"])
    section_arguments(p, "docs/hidden.json")
    p.add_argument("--figures", default="docs/figures",
                   help="folder of hidden_costs.png and hidden_routes.png (\"\": none)")
    a = p.parse_args(argv)
    results = section_results(a, lambda: run_hidden(a.out, root=a.root, only=a.only, workers=a.workers))
    rows = [r for r in HIDDEN_ROWS if r.key in results and r.planner == "GrMPN-BF"]  # the figures: one per domain
    figures = {"costs": pathlib.Path(a.figures, "hidden_costs.png"),
               "routes": pathlib.Path(a.figures, "hidden_routes.png")}
    if rows and a.figures and not a.collect:
        cost_figure(rows, figures["costs"], root=a.root)
        route_figure(rows, figures["routes"], root=a.root)
    if a.results:
        base = pathlib.Path(a.results).parent
        write_section(results, a.results, {k: os.path.relpath(v, base) for k, v in figures.items()})
    print(hidden_markdown(results))
    return 0
