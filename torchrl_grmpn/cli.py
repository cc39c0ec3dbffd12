"""The ``grmpn`` command line: ``grmpn <command> [args...]``.

Each command lives beside the code it drives and is imported only when called, so that
``grmpn --help`` stays fast:

=============  =====================================================================
command        what it does
=============  =====================================================================
``demo``       generate a small maze set, train GrMPN, evaluate, write a table and a figure
``generate``   generate a dataset (``grmpn generate maze --size 16 --num 1000 --out data/maze16``)
``train``      train with Hydra overrides (``grmpn train env=maze16 model=grmpn_gat``)
``eval``       evaluate a checkpoint on a dataset (Acc / Succ / Diff)
``plan``       plan on a graph file with a checkpoint, beside Dijkstra's optimal cost
``plot``       value maps, roadmaps with paths, learning curves
``reproduce``  regenerate a table of the paper (``grmpn reproduce table1``)
=============  =====================================================================
"""
from __future__ import annotations

import importlib
import logging
import sys
from typing import Sequence

COMMANDS = {
    "demo": "torchrl_grmpn.demo:main",
    "generate": "torchrl_grmpn.data.cli:main",
    "train": "torchrl_grmpn.trainers.cli:train_main",
    "eval": "torchrl_grmpn.trainers.cli:eval_main",
    "plan": "torchrl_grmpn.trainers.cli:plan_main",
    "plot": "torchrl_grmpn.report.cli:main",
    "reproduce": "torchrl_grmpn.report.reproduce:main",
}


def main(argv: Sequence[str] | None = None) -> int:
    """Dispatch ``grmpn <command> ...`` to the command's ``main(argv) -> int``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"grmpn: unknown command {name!r}; choose from {', '.join(COMMANDS)}", file=sys.stderr)
        return 2
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    module, func = COMMANDS[name].split(":")
    return int(getattr(importlib.import_module(module), func)(rest) or 0)


if __name__ == "__main__":
    sys.exit(main())
