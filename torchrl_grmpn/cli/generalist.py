"""``grmpn generalist``: train (or ``--ship``) a generalist planner (:mod:`torchrl_grmpn.trainers.generalist`)."""
from __future__ import annotations

import json
from typing import Sequence

from torchrl_grmpn.cli.common import command_parser
from torchrl_grmpn.trainers.generalist import RECIPES, ship_generalist, train_generalist

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """``grmpn generalist [--out DIR] [--recipe gat|bf] [--ship]``: train a generalist, or ship its selected model."""
    p = command_parser("grmpn generalist", "Train the generalist planner of a recipe on a mix of graph families "
                       "and sizes (resumable), or with --ship copy its selected model into the package.",
                       ["grmpn generalist --out runs/generalist",
                        "grmpn generalist --recipe bf --out runs/generalist_bf",
                        "grmpn generalist --recipe bf --out runs/generalist_bf --ship"])
    p.add_argument("--out", default="runs/generalist")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--epochs", type=int, default=None)
    p.add_argument("--model", type=json.loads, default=None, metavar="JSON",
                   help='overrides of the model, e.g. \'{"length_scale": "none"}\' (an ablation)')
    p.add_argument("--recipe", choices=sorted(RECIPES), default="gat",
                   help="gat: GrMPN-GAT (grmpn-general); bf: GrMPN-BF, ours (grmpn-bf-general); gn-deep: GrMPN-GN past "
                        "its training size (grmpn-gn-general-deep)")
    p.add_argument("--ship", action="store_true",
                   help="train nothing: ship OUT/best.pt under the recipe's name (with its docs/scale.json results)")
    a = p.parse_args(argv)
    if a.ship:
        print(json.dumps(ship_generalist(a.out, recipe=a.recipe), indent=1))
    else:
        train_generalist(a.out, seed=a.seed, epochs=a.epochs, model=a.model, recipe=a.recipe)
    return 0
