"""The expert's cost ("expert", "cost") is hidden from every planner: changing it changes no output.

Every planner class that ``tg.modules`` exports must have a builder here (the first test fails when a new
one is added without), and each builder runs with and without ``anytime`` and on batches holding the
observed features it may read.
"""
from __future__ import annotations

import inspect

import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules.base import PlannerModule

from tests.modules.conftest import lattice_batch, random_batch

STEPS = 3
#: class name -> {variant: builder}; lattice planners plan on the lattice batch
BUILDERS = {
    "GrMPN": {
        "gat": lambda: tg.modules.GrMPN(variant="gat", hidden=8, steps=STEPS, heads=2),
        "gn-q": lambda: tg.modules.GrMPN(variant="gn", hidden=8, steps=STEPS, readout="q"),
        "gat-features": lambda: tg.modules.GrMPN(variant="gat", hidden=8, steps=STEPS, heads=2, node_features=3,
                                                 edge_features=2, feature_inputs="node+rate"),
    },
    "BellmanGrMPN": {
        "bf": lambda: tg.modules.BellmanGrMPN(hidden=8, steps=STEPS, cost_init="random"),
        "bf-features": lambda: tg.modules.BellmanGrMPN(hidden=8, steps=STEPS, cost_init="random", node_features=3,
                                                       edge_features=2, feature_inputs="node+diff+rate",
                                                       perception_layers=1),
    },
    "GVIN": {"gvin": lambda: tg.modules.GVIN(steps=STEPS, hidden=8, channels=2)},
    "VIN": {"vin": lambda: tg.modules.VIN(steps=STEPS, l_h=4, l_q=4)},
    "GPPN": {"gppn": lambda: tg.modules.GPPN(steps=STEPS, l_h=8)},
}
LATTICE = {"VIN", "GPPN"}
CASES = [(cls, variant) for cls, variants in BUILDERS.items() for variant in variants]


def _planner_classes() -> set[str]:
    return {name for name in tg.modules.__all__
            if inspect.isclass(obj := getattr(tg.modules, name)) and issubclass(obj, PlannerModule)
            and obj is not PlannerModule}


def test_every_planner_class_has_a_builder():
    missing = _planner_classes() - set(BUILDERS)
    assert not missing, f"add builders for {sorted(missing)} to BUILDERS"


def _batch(lattice: bool, seed: int):
    gb = lattice_batch(seed, 3) if lattice else random_batch(seed, 3)
    g = torch.Generator().manual_seed(seed)
    mask, node_mask = gb.get(K.NBR_MASK), gb.get(K.NODE_MASK)
    gb.set(K.NODE_X, torch.randn(*node_mask.shape, 3, generator=g) * node_mask[..., None])
    gb.set(K.EDGE_ATTR, torch.randn(*mask.shape, 2, generator=g) * mask[..., None])
    return gb


def _with_expert_cost(gb, seed: int):
    g = torch.Generator().manual_seed(seed)
    out = gb.clone()
    mask = gb.get(K.NBR_MASK)
    out.set(K.EXPERT_COST, gb.get(K.EDGE_COST) * (0.1 + 10 * torch.rand(mask.shape, generator=g)) * mask)
    return tg.graphs.with_expert(out)  # its labels change too


@pytest.mark.parametrize("cls, variant", CASES)
@pytest.mark.parametrize("anytime", [False, True])
def test_no_planner_output_changes_when_the_expert_cost_changes(cls, variant, anytime):
    torch.manual_seed(0)
    net = BUILDERS[cls][variant]().eval()
    assert type(net).__name__ == cls
    assert not any(isinstance(k, tuple) and k[0] in ("expert", "demo") for k in net.in_keys), net.in_keys
    gb = _batch(cls in LATTICE, 0)
    outs = []
    with torch.no_grad():
        for td in (gb, _with_expert_cost(gb, 1), _with_expert_cost(gb, 2)):
            assert tg.graphs.check_graph_batch(td) is td
            outs.append(net(td.clone(), anytime=anytime))
    for out in outs[1:]:
        for key in (K.VALUE, K.LOGITS, K.VALUES, K.STEP_LOGITS):
            assert torch.equal(out.get(key), outs[0].get(key)), key
    # and the metrics, which do read it, hand the planner the same inputs
    a = tg.metrics.optimal_moves(net, outs[1], anytime=anytime)
    b = tg.metrics.optimal_moves(outs[1].get(K.LOGITS), outs[1])
    assert torch.equal(a[0], b[0])
