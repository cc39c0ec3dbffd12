"""``grmpn analysis hops|gaps|readout|scale|types``: measurements of a dataset or a planner
(:mod:`torchrl_grmpn.report.experiments.analysis`, :mod:`torchrl_grmpn.report.experiments.type_reading`),
printed as JSON."""
from __future__ import annotations

import json
from typing import Any, Sequence

from torchrl_grmpn import data
from torchrl_grmpn.checkpoints import load_model
from torchrl_grmpn.cli.common import command_parser
from torchrl_grmpn.report.experiments.analysis import (accuracy_by_gap, accuracy_by_hops, accuracy_under_scaling,
                                                       hop_profile, neighbour_gaps, value_readout_ceiling)
from torchrl_grmpn.report.experiments.type_reading import reading_report
from torchrl_grmpn.trainers.imitation import as_graph_batch

__all__ = ["main"]

DESCRIPTION = ("Where a planner's Acc comes from: Acc by hops to the goal (hops), how close the runner-up moves are "
               "(gaps), the Acc a value readout can reach (readout), Acc under a uniform length scaling (scale), "
               "and on terrain-types maps how well the cells' types are read and what each reading costs a route "
               "(types).")


def main(argv: Sequence[str] | None = None) -> int:
    """``grmpn analysis hops|gaps|readout|scale|types ...``: print the measurement as JSON."""
    p = command_parser("grmpn analysis", DESCRIPTION,
                       ["grmpn analysis hops --data data/treelike50 --split train --graphs 500",
                        "grmpn analysis gaps --data data/prm2d_200 --checkpoint runs/table4/t4_grmpn_gat_prm2d/best.pt",
                        "grmpn analysis readout --data data/prm2d_200",
                        "grmpn analysis scale --checkpoint best.pt --data data/treelike50 --factors 1,1.3,2",
                        "grmpn analysis types --data data/terrain_types12 --split val30 --checkpoint best.pt"])
    p.add_argument("what", choices=["hops", "gaps", "readout", "scale", "types"])
    p.add_argument("--data", required=True, help="dataset directory")
    p.add_argument("--split", default="test")
    p.add_argument("--graphs", type=int, default=200, help="the first N graphs of the split")
    p.add_argument("--checkpoint", help="model file (scale; hops: the model's Acc per hop band instead of the "
                   "hop profile; gaps: adds the model's Acc per gap band; types: adds a GrMPN-BF's reading)")
    p.add_argument("--steps", type=int, default=None, help="processing steps at test time (with --checkpoint)")
    p.add_argument("--factors", default="1,1.5,2", help="comma-separated length factors (scale)")
    a = p.parse_args(argv)
    if a.what == "scale" and a.checkpoint is None:
        p.error(f"{a.what} needs --checkpoint")
    factors: list[float] = []
    if a.what == "scale":
        try:
            factors = [float(c) for c in a.factors.split(",")]
        except ValueError:
            p.error(f"--factors must be comma-separated numbers, got {a.factors!r}")
    dataset = data.load(a.data)
    split = dataset.split(a.split)
    net = None
    if a.checkpoint is not None:
        net = load_model(a.checkpoint).eval()
    if a.what == "types":
        print(json.dumps(_types(dataset, a.split, split, a.graphs, net), indent=1))
        return 0
    gb = as_graph_batch(split[: min(a.graphs, len(split))], a.split)
    if a.what == "hops":  # without a checkpoint, how far the nodes are from their goal (labels only)
        result: Any = hop_profile(gb) if net is None else accuracy_by_hops(net, gb, steps=a.steps)
    elif a.what == "scale":
        result = {f"{c:g}": acc for c, acc in accuracy_under_scaling(net, gb, factors, steps=a.steps).items()}
    elif a.what == "gaps":  # with a checkpoint, also the planner's Acc per gap band
        result = neighbour_gaps(gb)
        if net is not None:
            result["acc_by_gap"] = accuracy_by_gap(net, gb, steps=a.steps)
    else:
        result = {"value_readout_ceiling": value_readout_ceiling(gb)}
    print(json.dumps(result, indent=1))
    return 0


def _types(dataset: Any, name: str, split: Any, graphs: int, net: Any) -> dict:
    """``types``: the readers of :func:`reading_report` on the first ``graphs`` maps, at the split's own noise."""
    if dataset.manifest.get("generator") != "terrain_types":
        raise ValueError(f"types reads terrain-types maps; {dataset.path} holds {dataset.manifest.get('generator')!r}")
    params = {**dataset.manifest.get("params", {}), **dataset.manifest.get("split_params", {}).get(name, {})}
    one_map = [as_graph_batch(split[i:i + 1], name) for i in range(min(graphs, len(split)))]
    kwargs = {"noise": float(params["noise"])} if isinstance(params.get("noise"), (int, float)) else {}
    return reading_report(one_map, net=net, **kwargs)
