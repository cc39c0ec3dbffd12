"""The ``grmpn`` command line: ``grmpn [--quiet | --debug] <command> [args...]``.

Each command is one thin file of this package (``cli/<command>.py``: parse, call the library, print),
imported only when called, so that ``grmpn --help`` stays fast. A command's error (an unknown checkpoint, an
unreadable file, a node that is not in the graph, a goal the start cannot reach) is one line on stderr and
exit status 2; ``--debug`` shows the traceback instead.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import os
import pickle
import sys
from typing import Sequence

from tqdm.contrib.logging import logging_redirect_tqdm

from torchrl_grmpn.cli.common import command_error

__all__ = ["main", "COMMANDS", "MAINTAINER_COMMANDS", "USER_ERRORS"]

#: command -> (entry point ``module:function(argv) -> int``, one-line summary, example)
COMMANDS = {
    "demo": ("torchrl_grmpn.cli.demo:main", "generate 16x16 mazes, train GrMPN-GAT, evaluate, write a table "
             "and a figure", "grmpn demo --out demo_out"),
    "generate": ("torchrl_grmpn.cli.generate:main", "generate a dataset from a generator or an env preset",
                 "grmpn generate maze --size 16 --num 1000 --out data/maze16"),
    "train": ("torchrl_grmpn.cli.train:main", "train a planner (Hydra overrides)",
              "grmpn train env=maze16_1000 model=grmpn_gat trainer.epochs=30"),
    "eval": ("torchrl_grmpn.cli.eval:main", "evaluate a checkpoint on a dataset split (Acc / Succ / Diff)",
             "grmpn eval --checkpoint grmpn-gat-maze16 --data data/maze16"),
    "plan": ("torchrl_grmpn.cli.plan:main", "plan on a graph file, beside Dijkstra's optimal path",
             "grmpn plan --checkpoint grmpn-gat-irregular-dense --graph g.graphml --start 0 --goal 7"),
    "plan-arm": ("torchrl_grmpn.cli.plan_arm:main",
                 "plan a Baxter arm motion in a scene, beside Dijkstra and OMPL PRM*",
                 "grmpn plan-arm --checkpoint runs/baxter/best.pt --scene-seed 3 --start random --goal random"),
    "plot": ("torchrl_grmpn.cli.plot:main", "value maps, graphs with paths, roadmaps, the arm, learning curves",
             "grmpn plot values --checkpoint grmpn-gat-maze16 --data data/maze16"),
    "reproduce": ("torchrl_grmpn.cli.reproduce:main", "train a table of the paper and write docs/results.md",
                  "grmpn reproduce table1 --quick"),
}

#: the maintainer's commands (training the generalists, shipping checkpoints, measurements), listed apart
MAINTAINER_COMMANDS = {
    "generalist": ("torchrl_grmpn.cli.generalist:main", "train (or --ship) a generalist planner on a mix of families",
                   "grmpn generalist --recipe bf --out runs/generalist_bf"),
    "ship": ("torchrl_grmpn.cli.ship:main", "ship a reproduced row's selected model as a pretrained checkpoint",
             "grmpn ship grmpn-gat-maze12 t1_grmpn_gat_5000_maze12"),
    "scale": ("torchrl_grmpn.cli.scale:main", "evaluate shipped planners at scale (docs/results.md, planning at scale)",
              "grmpn scale --only grmpn-bf-general"),
    "hidden": ("torchrl_grmpn.cli.hidden:main", "train and score the hidden-cost rows (docs/results.md, learning costs "
               "the graph does not give)", "grmpn hidden --only hidden_grmpn_bf_terrain"),
    "deep": ("torchrl_grmpn.cli.deep:main", "train and score the remedies of the learned updates past their training "
             "size (docs/results.md)", "grmpn deep --only deep_gn"),
    "analysis": ("torchrl_grmpn.cli.analysis:main", "measurements of a dataset or a planner: hops, gaps, readout, "
                 "scale", "grmpn analysis hops --data data/maze16"),
}
_ALL = {**COMMANDS, **MAINTAINER_COMMANDS}

#: the exceptions a command's bad input raises; anything else is a bug and keeps its traceback
USER_ERRORS = (ValueError, TypeError, OSError, KeyError, IndexError, EOFError, pickle.UnpicklingError)


def _parser() -> argparse.ArgumentParser:
    width = max(map(len, _ALL))
    lines = [f"  {name:<{width}}  {summary}" for name, (_, summary, _) in COMMANDS.items()]
    lines += ["", "maintainer commands:"]
    lines += [f"  {name:<{width}}  {summary}" for name, (_, summary, _) in MAINTAINER_COMMANDS.items()]
    examples = [f"  {example}" for _, _, example in COMMANDS.values()]
    p = argparse.ArgumentParser(
        prog="grmpn",
        usage="grmpn [-h] [--quiet | --debug] <command> [args ...]",
        description="Graph-based Motion Planning Networks (GrMPN) as TorchRL components.\n\ncommands:\n"
        + "\n".join(lines),
        epilog="examples:\n" + "\n".join(examples) + "\n\n`grmpn <command> --help` describes a command.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("-q", "--quiet", action="store_true", help="warnings and results only: no progress bars")
    mode.add_argument("--debug", action="store_true", help="debug logging, and a traceback on errors")
    p.add_argument("command", choices=list(_ALL), metavar="<command>", help=argparse.SUPPRESS)
    return p


def _split_global(argv: list[str]) -> tuple[list[str], list[str]]:
    """The global options (wherever they are, before a ``--``) and the rest of ``argv``."""
    stop = argv.index("--") if "--" in argv else len(argv)
    flags = [a for a in argv[:stop] if a in ("-q", "--quiet", "--debug")]
    rest = [a for a in argv[:stop] if a not in flags] + argv[stop:]
    return flags, rest


def _configure_logging(quiet: bool, debug: bool) -> None:
    level = logging.DEBUG if debug else logging.WARNING if quiet else logging.INFO
    fmt = "%(asctime)s %(name)s %(levelname)s: %(message)s" if debug else "%(asctime)s %(message)s"
    logging.basicConfig(format=fmt, datefmt="%H:%M:%S")  # a no-op where the root logger has handlers already
    logging.getLogger().setLevel(level)
    quiet_libs = "DEBUG" if debug else "WARNING"
    os.environ.setdefault("RL_LOGGING_LEVEL", quiet_libs)  # torchrl sets its logger's level on import
    for name in ("torchrl", "matplotlib", "PIL"):  # their INFO lines are not the run's
        logging.getLogger(name).setLevel(quiet_libs)


def main(argv: Sequence[str] | None = None) -> int:
    """Dispatch ``grmpn <command> ...`` to the command's ``main(argv) -> int``."""
    flags, argv = _split_global(list(sys.argv[1:] if argv is None else argv))
    parser = _parser()
    if not argv or argv[0] in ("-h", "--help"):
        parser.print_help()
        return 0
    name, rest = argv[0], argv[1:]
    args = parser.parse_args([*flags, name])  # an unknown command: usage, one error line, exit status 2
    _configure_logging(args.quiet, args.debug)
    module, func = _ALL[name][0].split(":")
    redirect = contextlib.nullcontext() if args.quiet else logging_redirect_tqdm()
    try:
        with redirect:  # log lines print above a progress bar instead of through it
            return int(getattr(importlib.import_module(module), func)(rest) or 0)  # lazy: the command's module
    except USER_ERRORS as err:
        if args.debug:
            raise
        print(f"grmpn {name}: error: {command_error(err)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
