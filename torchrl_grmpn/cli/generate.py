"""``grmpn generate``: write a dataset from a generator's parameters or from an env preset.

Usage::

    grmpn generate maze --size 16 --num 1000 --out data/maze16 [--workers 2 --seed 0]
    grmpn generate irregular --kind sparse --num-nodes 10 --splits train=8571,test=1429 \\
        --split-param test.num_nodes=100 --out data/sparse10
    grmpn generate --preset maze16_1000 [--out DIR] [--workers 2]
    grmpn generate --list

Any ``--name value`` the command does not know is a generator parameter (``--num-nodes`` ->
``num_nodes``; values are parsed as JSON when they parse, else kept as strings).
"""
from __future__ import annotations

import json
import logging
import sys
from typing import Sequence

from torchrl_grmpn.cli.common import command_parser
from torchrl_grmpn.data.presets import generate_preset, list_presets
from torchrl_grmpn.data.writer import generate
from torchrl_grmpn.domains import list_generators

__all__ = ["main"]

log = logging.getLogger(__name__)


def _value(text: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def _extra_params(rest: list[str]) -> dict:
    params, i = {}, 0
    while i < len(rest):
        tok = rest[i]
        if not tok.startswith("--") or len(tok) < 3:
            raise ValueError(f"unexpected argument {tok!r}; generator parameters are given as --name value")
        name = tok[2:]
        if "=" in name:
            name, val = name.split("=", 1)
            i += 1
        elif i + 1 < len(rest) and not rest[i + 1].startswith("--"):
            val = rest[i + 1]
            i += 2
        else:
            val = "true"
            i += 1
        params[name.replace("-", "_")] = _value(val)
    return params


def _splits(text: str) -> dict:
    out = {}
    for part in text.split(","):
        name, _, n = part.partition("=")
        if not n:
            raise ValueError(f"--splits expects name=count[,name=count...], got {text!r}")
        out[name.strip()] = int(n)
    return out


def _split_params(items: list[str]) -> dict:
    out: dict = {}
    for item in items or []:
        key, _, val = item.partition("=")
        split, _, name = key.partition(".")
        if not name or not val:
            raise ValueError(f"--split-param expects split.name=value, got {item!r}")
        out.setdefault(split, {})[name.replace("-", "_")] = _value(val)
    return out


def main(argv: Sequence[str]) -> int:
    """Entry point of ``grmpn generate``; returns the exit code."""

    p = command_parser(
        "grmpn generate",
        "Generate a dataset (memmapped graph batches with Dijkstra's labels and a sha256 manifest) from a "
        "registered generator and its parameters, or from an env preset. Any --name value the command does not "
        "know is a generator parameter (--num-nodes 10 -> num_nodes=10; values parse as JSON when they can).",
        ["grmpn generate maze --size 16 --num 1000 --out data/maze16 --workers 2",
         "grmpn generate irregular --kind sparse --num-nodes 10 --splits train=8571,test=1429 "
         "--split-param test.num_nodes=100 --out data/sparse10",
         "grmpn generate --preset maze16_1000", "grmpn generate --list"])
    p.add_argument("generator", nargs="?", help="registered generator name")
    p.add_argument("--preset", help="env preset name (torchrl_grmpn/configs/env/<name>.yaml)")
    p.add_argument("--list", action="store_true", help="list generators and presets")
    p.add_argument("--out", help="output directory (default for presets: the preset's root)")
    p.add_argument("--num", type=int, help="number of problems (one 'train' split)")
    p.add_argument("--splits", type=_splits, help="name=count,... e.g. train=1000,val=200,test=1000")
    p.add_argument("--split-param", action="append", default=[], help="split.name=value override (repeatable)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--overwrite", action="store_true")
    p.add_argument("--no-progress", action="store_true")
    try:
        args, rest = p.parse_known_args(list(argv))
        if args.list:
            print("generators:", " ".join(list_generators()))
            print("presets:", " ".join(list_presets()))
            return 0
        if args.preset:
            if args.generator or rest or args.num or args.splits:
                raise ValueError("--preset takes only --out, --workers, --overwrite and --no-progress")
            path = generate_preset(
                args.preset, out=args.out, workers=args.workers, progress=not args.no_progress, overwrite=args.overwrite
            )
        else:
            if not args.generator or not args.out:
                raise ValueError("give a generator and --out (or --preset NAME); see grmpn generate --help")
            path = generate(
                args.generator,
                args.out,
                splits=args.splits,
                num=args.num,
                seed=args.seed,
                workers=args.workers,
                split_params=_split_params(args.split_param),
                progress=not args.no_progress,
                overwrite=args.overwrite,
                **_extra_params(rest),
            )
    except (ValueError, TypeError, FileExistsError) as err:
        print(f"grmpn generate: error: {err}", file=sys.stderr)
        return 2
    print(path)
    return 0
