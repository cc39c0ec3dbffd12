"""``grmpn scale`` (also ``grmpn reproduce scale``): planning at scale
(:mod:`torchrl_grmpn.report.experiments.scale`)."""
from __future__ import annotations

import os
import pathlib
from typing import Sequence

from torchrl_grmpn.cli.common import command_parser, section_arguments, section_results
from torchrl_grmpn.report.experiments.scale import run_scale, scale_figure, scale_markdown, write_section

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """``grmpn reproduce scale [--only NAME ...] [--out JSON] [--results MD] [--figure PNG]``."""
    p = command_parser("grmpn reproduce scale", "Evaluate shipped planners zero-shot on graphs 4x to 64x their "
                       "training size and on graph families no training set holds, at 0.5x to 4x the hop "
                       "eccentricity and at steps='auto', as they are and anytime; resumes from --out and "
                       "rewrites the scale section of --results and its figure.",
                       ["grmpn reproduce scale", "grmpn reproduce scale --only grmpn-gat-maze16",
                        "grmpn reproduce scale --collect     # rewrite the section from docs/scale.json only"])
    section_arguments(p, "docs/scale.json", root=False, workers=False)
    p.add_argument("--figure", default="docs/figures/scale.png")
    a = p.parse_args(argv)
    results = section_results(a, lambda: run_scale(a.out, only=a.only))
    scale_figure(results, a.figure)
    if a.results:
        write_section(results, a.results, os.path.relpath(a.figure, pathlib.Path(a.results).parent))
    print(scale_markdown(results))
    return 0
