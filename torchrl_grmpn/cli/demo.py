"""``grmpn demo``: 16x16 mazes -> GrMPN-GAT -> Acc/Succ/Diff table -> value-map figure (:mod:`torchrl_grmpn.demo`)."""
from __future__ import annotations

import pathlib
from typing import Sequence

from torchrl_grmpn.cli.common import command_parser
from torchrl_grmpn.data.atomic import write_text_atomic
from torchrl_grmpn.demo import run_demo
from torchrl_grmpn.trainers.run import format_metrics

__all__ = ["main"]


def main(argv: Sequence[str] = ()) -> int:
    """``grmpn demo [--out DIR] [--train N] [--epochs N]``: the demo pipeline, then its table."""
    p = command_parser("grmpn demo", "Generate a small set of 16x16 mazes, train GrMPN-GAT on it, evaluate it on "
                       "the test mazes, and write a metrics table, learning curves and a value-map figure "
                       "(a few minutes on 2 CPU cores; a second run resumes).",
                       ["grmpn demo", "grmpn demo --out /tmp/demo --train 100 --epochs 5"])
    p.add_argument("--out", default="demo_out", help="output directory (a second run resumes there)")
    p.add_argument("--train", type=int, default=300, help="training mazes")
    p.add_argument("--epochs", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=1, help="processes for maze generation")
    a = p.parse_args(list(argv))
    r = run_demo(a.out, train=a.train, epochs=a.epochs, seed=a.seed, workers=a.workers)
    table = format_metrics({"GrMPN-GAT (maze 16x16, test)": r["metrics"]})
    table_path = pathlib.Path(a.out) / "metrics.md"
    write_text_atomic(table_path, table + "\n")
    print(f"\n{table}\n")
    print(f"best model: {r['checkpoint']} ({r['seconds']:.0f} s in all)\ntable: {table_path}\n"
          f"learning curves: {r['curves']}\nvalue maps: {r['figure']}")
    return 0
