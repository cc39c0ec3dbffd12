"""Property-based fuzzing of every planner's forward on random graphs and lattices.

Properties: real slots get finite logits and values, padded or missing slots ``-inf``; relabelling the
nodes (and reordering each node's slots) permutes the outputs the same way; extra padding changes
nothing.
"""
from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from tests.fuzzing import fuzz_settings, graph_batches, permute_nodes, runs
from tests.modules.conftest import lattice_graph

STEPS = 3
GRAPH_PLANNERS = {  # name -> builder of a small planner for positions of dimension pos_dim
    "grmpn-gat": lambda d: tg.modules.GrMPN(variant="gat", hidden=8, steps=STEPS, heads=2, pos_dim=d),
    "grmpn-gn": lambda d: tg.modules.GrMPN(variant="gn", hidden=8, steps=STEPS, pos_dim=d),
    "grmpn-gat-q": lambda d: tg.modules.GrMPN(variant="gat", hidden=8, steps=STEPS, heads=2, readout="q", pos_dim=d),
    "grmpn-gn-max-residual": lambda d: tg.modules.GrMPN(variant="gn", hidden=8, steps=STEPS, aggregate="max",
                                                        state_update="residual", pos_dim=d),
    "grmpn-bf": lambda d: tg.modules.BellmanGrMPN(hidden=8, steps=STEPS, pos_dim=d, cost_init="random"),
    "gvin": lambda d: tg.modules.GVIN(steps=STEPS, hidden=8, channels=2, pos_dim=d),
}
LATTICE_PLANNERS = {
    "vin": lambda: tg.modules.VIN(steps=STEPS, l_h=4, l_q=4),
    "gppn": lambda: tg.modules.GPPN(steps=STEPS, l_h=8),
}
_NETS: dict = {}


def _graph_net(name: str, pos_dim: int):
    if (name, pos_dim) not in _NETS:
        torch.manual_seed(0)
        _NETS[name, pos_dim] = GRAPH_PLANNERS[name](pos_dim).eval()
    return _NETS[name, pos_dim]


def _check_outputs(out, gb):
    mask = gb.get(K.NBR_MASK)
    node_mask = gb.get(K.NODE_MASK)
    logits = out["logits"]
    assert logits.shape == mask.shape
    assert torch.isneginf(logits[~mask]).all(), "a padded or missing slot is not -inf"
    assert torch.isfinite(logits[mask]).all(), "a real slot has a non-finite logit"
    assert torch.isfinite(out["value"][node_mask]).all(), "a real node has a non-finite value"


def _check_equivariant(net, gb, seed):
    """Finite, masked outputs that follow a permutation of the nodes and slots; returns the reference run."""
    ref = net(gb.clone())
    _check_outputs(ref, gb)
    perm, sigma, tau = permute_nodes(gb, seed)
    out = net(perm)
    _check_outputs(out, perm)
    B, N, Kk = gb.get(K.NBR).shape
    node_mask = gb.get(K.NODE_MASK)
    torch.testing.assert_close(out["value"][:, torch.argsort(sigma)][node_mask], ref["value"][node_mask],
                               atol=1e-4, rtol=1e-4)
    torch.testing.assert_close(out["logits"], ref["logits"][:, sigma].gather(2, tau.expand(B, N, Kk)),
                               atol=1e-4, rtol=1e-4)
    return ref


@pytest.mark.parametrize("examples", runs(200))
def test_graph_planners_are_finite_masked_and_permutation_equivariant(examples):
    @fuzz_settings(examples)
    @given(graph_batches(max_graphs=3, max_nodes=8, max_dim=2), st.integers(0, 2**16),
           st.sampled_from(sorted(GRAPH_PLANNERS)))
    def prop(case, seed, name):
        _, gb = case
        net = _graph_net(name, gb.get(K.POS).shape[-1])
        with torch.no_grad():
            ref = _check_equivariant(net, gb, seed)
            B, N, Kk = gb.get(K.NBR).shape
            padded = net(tg.graphs.pad(gb.clone(), N + 2, Kk + 1))
            torch.testing.assert_close(padded["logits"][:, :N, :Kk], ref["logits"], atol=1e-4, rtol=1e-4)
            assert torch.isneginf(padded["logits"][:, N:]).all() and torch.isneginf(padded["logits"][:, :, Kk:]).all()

    prop()


@st.composite
def lattice_batches(draw):
    graphs = []
    size = draw(st.integers(3, 6))
    for _ in range(draw(st.integers(1, 3))):
        free = np.asarray(draw(st.lists(st.booleans(), min_size=size * size, max_size=size * size))).reshape(size, size)
        free[0, 0] = True
        cells = np.argwhere(free)
        goal = tuple(cells[draw(st.integers(0, len(cells) - 1))])
        graphs.append(lattice_graph(free, goal_cell=(int(goal[0]), int(goal[1]))))
    return tg.graphs.stack(graphs)


@pytest.mark.parametrize("examples", runs(200))
def test_lattice_planners_are_finite_masked_and_node_order_free(examples):
    torch.manual_seed(0)
    nets = {name: make().eval() for name, make in LATTICE_PLANNERS.items()}

    @fuzz_settings(examples)
    @given(lattice_batches(), st.integers(0, 2**16), st.sampled_from(sorted(LATTICE_PLANNERS)))
    def prop(gb, seed, name):
        net = nets[name]
        with torch.no_grad():
            _check_equivariant(net, gb, seed)

    prop()
