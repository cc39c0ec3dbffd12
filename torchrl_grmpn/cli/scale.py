"""``grmpn scale`` (also ``grmpn reproduce scale``): planning at scale (:mod:`torchrl_grmpn.report.experiments.scale`)."""
from __future__ import annotations

import json
import os
import pathlib
from typing import Sequence

from torchrl_grmpn.cli.common import command_parser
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
    p.add_argument("--out", default="docs/scale.json", help="results file (resumed if present)")
    p.add_argument("--results", default="docs/results.md", help="markdown file whose scale section to rewrite")
    p.add_argument("--figure", default="docs/figures/scale.png")
    p.add_argument("--only", nargs="*", help="evaluate only these checkpoints")
    p.add_argument("--collect", action="store_true", help="evaluate nothing: write the section from --out")
    a = p.parse_args(argv)
    if a.collect:
        results = json.loads(pathlib.Path(a.out).read_text())
    else:
        results = run_scale(a.out, only=a.only)
    scale_figure(results, a.figure)
    if a.results:
        write_section(results, a.results, os.path.relpath(a.figure, pathlib.Path(a.results).parent))
    print(scale_markdown(results))
    return 0
