"""``grmpn eval --checkpoint model.pt --data data/maze16 [--split test]``: Acc / Succ / Diff of a planner."""
from __future__ import annotations

import json
import pathlib
from typing import Sequence

from torchrl_grmpn import data
from torchrl_grmpn.cli.common import command_error, command_parser, load_net, steps_arg
from torchrl_grmpn.trainers.imitation import as_graph_batch
from torchrl_grmpn.trainers.run import evaluate_with_progress, format_metrics

__all__ = ["main"]


def main(argv: Sequence[str]) -> int:
    """``grmpn eval --checkpoint model.pt --data data/maze16 [--split test]``: the metrics table."""
    p = command_parser("grmpn eval", "Evaluate a model file (or a shipped checkpoint) on a dataset split: "
                "Acc, Succ, Diff.",
                ["grmpn eval --checkpoint grmpn-gat-maze16 --data data/maze16",
                 "grmpn eval --checkpoint runs/table1/t1_grmpn_gat_200_maze16/best.pt --data data/maze16 --steps 30",
                 "grmpn eval --checkpoint grmpn-gat-irregular-dense --data data/dense10 --threshold 0.1 --json"])
    p.add_argument("--checkpoint", required=True, help="a model file (best.pt / final.pt) or a pretrained name")
    p.add_argument("--data", required=True, help="dataset directory (tg.data.load)")
    p.add_argument("--split", default="test")
    p.add_argument("--threshold", type=float, default=3.0, help="Succ threshold: 3.0 lattices, 0.1 irregular")
    p.add_argument("--steps", type=steps_arg, default=None,
                   help="processing steps at test time: an int, or auto (chosen from each graph)")
    p.add_argument("--anytime", action="store_true",
                   help="keep at every node the best move any step found (more steps never hurt)")
    p.add_argument("--nodes", choices=("all", "demo"), default="all",
                   help="Acc on every reachable node, or on the demonstration paths' nodes")
    p.add_argument("--starts", choices=("all", "demo"), default="all",
                   help="Succ / Diff rollouts from every reachable node, or from the demonstration paths' nodes")
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    a = p.parse_args(list(argv))
    net = load_net(a.checkpoint)
    try:
        split = data.load(a.data).split(a.split)
    except (OSError, ValueError, KeyError) as err:
        raise ValueError(f"--data {a.data!r} / --split {a.split!r}: {command_error(err)}") from err
    gb = as_graph_batch(split, a.split)
    m = evaluate_with_progress(net, gb, batch_size=a.batch_size, steps=a.steps, anytime=a.anytime or None,
                               threshold=a.threshold,
                               nodes=a.nodes, starts=a.starts)
    print(json.dumps(m, indent=2) if a.json else format_metrics({pathlib.Path(a.checkpoint).name: m}))
    return 0
