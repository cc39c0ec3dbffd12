"""``grmpn ship NAME PRESET``: ship a reproduced row's model (:mod:`torchrl_grmpn.report.paper.ship`)."""
from __future__ import annotations

import json
from typing import Sequence

from torchrl_grmpn.cli.common import command_parser
from torchrl_grmpn.report.paper.ship import ship_pretrained

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """``grmpn ship NAME PRESET [--root runs]``."""
    p = command_parser("grmpn ship", "Ship a reproduced row's selected model as a pretrained checkpoint: copy it "
                       "into the package and write its entry of pretrained/index.json.",
                       ["grmpn ship grmpn-gat-maze12 t1_grmpn_gat_5000_maze12 --root runs"])
    p.add_argument("name", help="checkpoint name, e.g. grmpn-gat-maze12")
    p.add_argument("preset", help="the table row whose run to ship, e.g. t1_grmpn_gat_5000_maze12")
    p.add_argument("--root", default="runs", help="where grmpn reproduce wrote the runs")
    a = p.parse_args(argv)
    print(json.dumps(ship_pretrained(a.name, a.preset, root=a.root), indent=1, sort_keys=True))
    return 0
