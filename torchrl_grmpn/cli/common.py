"""Helpers every ``grmpn`` command shares: its parser, its one-line errors, and the arguments that recur
(``--steps``, ``--checkpoint``, positive numbers)."""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import textwrap
from typing import Any, Callable, Sequence

from torchrl_grmpn.pretrained import load_planner

__all__ = ["command_parser", "command_error", "steps_arg", "positive_float", "load_net", "section_arguments",
           "section_results"]


def command_parser(prog: str, description: str, examples: Sequence[str]) -> argparse.ArgumentParser:
    """The parser of a ``grmpn`` command: a wrapped description and an ``examples:`` epilog.

    Examples:
        >>> p = command_parser("grmpn x", "Do x.", ["grmpn x --n 1"])
        >>> p.format_help().splitlines()[-1]
        '  grmpn x --n 1'
    """
    return argparse.ArgumentParser(
        prog=prog, description=textwrap.fill(description, 100),
        epilog="examples:\n" + "\n".join(f"  {e}" for e in examples),
        formatter_class=argparse.RawDescriptionHelpFormatter)


def command_error(err: BaseException) -> str:
    """The one-line message of a command's error.

    Examples:
        >>> command_error(KeyError("split 'x'"))
        "split 'x'"
        >>> command_error(FileNotFoundError(2, "No such file or directory", "g.graphml"))
        'No such file or directory: g.graphml'
    """
    if isinstance(err, KeyError) and err.args:
        text = str(err.args[0])
    elif isinstance(err, OSError) and err.strerror and err.filename:
        text = f"{err.strerror}: {err.filename}"
    else:
        text = str(err) or type(err).__name__
    return " ".join(text.split())  # one line


def steps_arg(text: str) -> int | str:
    """``--steps``: a positive int or ``auto`` (the planner picks its steps from each graph)."""
    if text == "auto":
        return "auto"
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive int or 'auto', got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive int or 'auto', got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite positive number, or an ``argparse`` error."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def load_net(name: str):
    """:func:`~torchrl_grmpn.pretrained.load_planner`, its ``ValueError`` naming ``--checkpoint``."""
    try:
        return load_planner(name)
    except ValueError as err:
        raise ValueError(f"--checkpoint {name!r}: {err}") from err


def section_arguments(p: argparse.ArgumentParser, out: str, root: bool = True, workers: bool = True) -> None:
    """The arguments of a ``grmpn reproduce`` command that runs rows into a results file and rewrites a section.

    ``--out`` (the results file, updated row by row), ``--results`` (the markdown file whose section to
    rewrite, ``''`` for none), ``--only``, ``--collect``, and where the command trains, ``--root`` and ``--workers``.

    Examples:
        >>> p = command_parser("grmpn reproduce x", "Run x.", [])
        >>> section_arguments(p, "docs/x.json")
        >>> a = p.parse_args(["--collect", "--only", "a", "b"])
        >>> a.out, a.results, a.only, a.collect, a.root
        ('docs/x.json', 'docs/results.md', ['a', 'b'], True, 'runs')
    """
    p.add_argument("--out", default=out, help="results file (updated row by row, resumed if present)")
    p.add_argument("--results", default="docs/results.md", help="markdown file whose section to rewrite ('' for none)")
    p.add_argument("--only", nargs="*", help="run only these rows")
    p.add_argument("--collect", action="store_true", help="run nothing: write the section from --out")
    if root:
        p.add_argument("--root", default="runs", help="where the runs (checkpoints, metrics.json) are")
    if workers:
        p.add_argument("--workers", type=int, default=1, help="processes for dataset generation")


def section_results(args: argparse.Namespace, run: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    """The results a section is written from: ``--out`` as it is with ``--collect``, else ``run()``'s."""
    return json.loads(pathlib.Path(args.out).read_text()) if args.collect else run()
