"""GrMPN (GN, GAT and BF) and GVIN on graph batches: shapes, masking, padding, equivariance, gradients, k."""
from __future__ import annotations

import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from tests.fuzzing import permute_nodes

GRAPH_MODELS = {
    "grmpn-gat": lambda: tg.modules.GrMPN(variant="gat", hidden=16, steps=6, heads=3),
    "grmpn-gat-mean-learned-gamma": lambda: tg.modules.GrMPN(
        variant="gat", steps=6, heads=2, head_reduce="mean", learn_gamma=True, gamma=0.9
    ),
    "grmpn-gn": lambda: tg.modules.GrMPN(variant="gn", hidden=16, steps=6),
    "grmpn-gat-q-readout": lambda: tg.modules.GrMPN(variant="gat", hidden=16, steps=6, heads=2, readout="q"),
    "grmpn-gat-log-degree": lambda: tg.modules.GrMPN(variant="gat", steps=6, heads=2, attention_scale="log_degree"),
    "grmpn-gat-residual": lambda: tg.modules.GrMPN(variant="gat", steps=6, heads=2, state_update="residual"),
    "grmpn-gn-gru": lambda: tg.modules.GrMPN(variant="gn", steps=6, state_update="gru"),
    "grmpn-gn-max-residual": lambda: tg.modules.GrMPN(variant="gn", steps=6, aggregate="max", state_update="residual"),
    "grmpn-gn-deep": lambda: tg.modules.GrMPN(variant="gn", steps=6, aggregate="max", norm="none",
                                              node_inputs="goal", absorbing_goal=True),
    "grmpn-gn-spectral": lambda: tg.modules.GrMPN(variant="gn", steps=6, aggregate="max", norm="spectral",
                                                  gamma=1.0, edge_state=False, absorbing_goal=True),
    "grmpn-gat-deep": lambda: tg.modules.GrMPN(variant="gat", steps=6, heads=2, norm="none", absorbing_goal=True),
    "grmpn-gn-parity": lambda: tg.modules.GrMPN(variant="gn", steps=6, edge_parity=True, node_inputs="goal"),
    "grmpn-bf": lambda: tg.modules.BellmanGrMPN(hidden=16, steps=6, cost_init="random"),
    "gvin": lambda: tg.modules.GVIN(steps=6),
    "gvin-degree-kernel": lambda: tg.modules.GVIN(steps=6, kernel_norm="degree"),
    "gvin-discounted-kernel-q-readout": lambda: tg.modules.GVIN(steps=6, kernel_norm="discounted", readout="q"),
}


def _net(name):
    torch.manual_seed(0)
    return GRAPH_MODELS[name]()


@pytest.mark.parametrize("name", list(GRAPH_MODELS))
def test_shapes_and_masking(name, graphs):
    net = _net(name)
    out = net(graphs.clone())
    B, N, Kk = graphs.get(K.NBR).shape
    assert out["value"].shape == (B, N)
    assert out["values"].shape == (B, 6, N)
    assert out["logits"].shape == (B, N, Kk)
    assert out["step_logits"].shape == (B, 6, N, Kk)
    mask = graphs.get(K.NBR_MASK)
    assert torch.isneginf(out["logits"][~mask]).all()
    assert torch.isfinite(out["logits"][mask]).all()
    assert torch.equal(out["value"], out["values"][:, -1])
    assert torch.allclose(out["logits"], out["step_logits"][:, -1])


@pytest.mark.parametrize("name", ["grmpn-gat", "grmpn-gn"])
def test_logits_are_neighbour_values(name, graphs):
    out = _net(name)(graphs.clone())
    nbr, mask = graphs.get(K.NBR), graphs.get(K.NBR_MASK)
    b, i, k = mask.nonzero(as_tuple=True)
    assert torch.equal(out["logits"][b, i, k], out["value"][b, nbr[b, i, k]])


@pytest.mark.parametrize("name", list(GRAPH_MODELS))
def test_extra_padding_changes_nothing(name, graphs):
    net = _net(name)
    B, N, Kk = graphs.get(K.NBR).shape
    ref = net(graphs.clone())
    out = net(tg.graphs.pad(graphs.clone(), N + 5, Kk + 3))
    torch.testing.assert_close(out["values"][:, :, :N], ref["values"], atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(out["step_logits"][..., :N, :Kk], ref["step_logits"], atol=1e-5, rtol=1e-5)
    assert torch.isneginf(out["logits"][:, :, Kk:]).all()
    assert torch.isneginf(out["logits"][:, N:]).all()


@pytest.mark.parametrize("name", list(GRAPH_MODELS))
def test_permutation_equivariance(name, graphs):
    net = _net(name)
    ref = net(graphs.clone())
    perm, sigma, tau = permute_nodes(graphs, seed=1)
    out = net(perm)
    torch.testing.assert_close(out["values"], ref["values"][:, :, sigma], atol=1e-5, rtol=1e-5)
    B, N, Kk = graphs.get(K.NBR).shape
    expect = ref["step_logits"][:, :, sigma].gather(3, tau.expand(B, 6, N, Kk))
    torch.testing.assert_close(out["step_logits"], expect, atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize("name", list(GRAPH_MODELS))
def test_gradients_reach_every_parameter(name, graphs):
    net = _net(name)
    out = net(graphs.clone())
    finite = torch.isfinite(out["step_logits"])
    loss = (out["step_logits"][finite] * torch.linspace(-1, 1, int(finite.sum()))).sum() + out["values"].square().sum()
    loss.backward()
    for pname, p in net.named_parameters():
        assert p.grad is not None, pname
        assert torch.isfinite(p.grad).all(), pname
        assert p.grad.abs().sum() > 0, pname


@pytest.mark.parametrize("name", ["grmpn-gat", "grmpn-gn", "gvin"])
def test_steps_at_call_time_and_attribute(name, graphs):
    net = _net(name)
    assert net(graphs.clone(), steps=11)["values"].shape[1] == 11
    assert net.steps == 6
    short = net(graphs.clone(), steps=3)
    # the first steps do not depend on how many follow
    torch.testing.assert_close(short["values"], net(graphs.clone())["values"][:, :3])
    net.steps = 9
    assert net(graphs.clone())["step_logits"].shape[1] == 9
    with pytest.raises(ValueError, match="steps"):
        net(graphs.clone(), steps=0)


def test_extra_batch_dims_and_single_graph(graphs):
    net = _net("grmpn-gat")
    ref = net(graphs.clone())
    two = net(graphs.clone().reshape(2, 2))
    assert two["values"].shape[:2] == (2, 2)
    torch.testing.assert_close(two["value"].reshape(4, -1), ref["value"])
    one = net(graphs[0].clone())
    torch.testing.assert_close(one["value"], ref["value"][0], atol=1e-6, rtol=1e-6)


def test_edge_costs_matter_unless_parity(graphs):
    torch.manual_seed(0)
    net = tg.modules.GrMPN(variant="gn", steps=4)
    scaled = graphs.clone()
    scaled.set(K.EDGE_COST, graphs.get(K.EDGE_COST) * 3.0)
    assert not torch.allclose(net(graphs.clone())["value"], net(scaled)["value"])
    torch.manual_seed(0)
    parity = tg.modules.GrMPN(variant="gn", steps=4, edge_parity=True, edge_inputs="cost")
    torch.testing.assert_close(parity(graphs.clone())["value"], parity(scaled)["value"])


def test_bad_arguments(graphs):
    with pytest.raises(ValueError, match="variant"):
        tg.modules.GrMPN(variant="gcn")
    with pytest.raises(ValueError, match="node_inputs"):
        tg.modules.GrMPN(node_inputs="xyz")
    with pytest.raises(ValueError, match="head_reduce"):
        tg.modules.GrMPN(head_reduce="max")
    with pytest.raises(ValueError, match="pos_dim"):
        tg.modules.GrMPN(pos_dim=3)(graphs.clone())
    with pytest.raises(TypeError, match="steps"):
        tg.modules.GrMPN(steps=2.5)
    with pytest.raises(ValueError, match="gamma"):
        tg.modules.GrMPN(gamma=1.5)


def test_q_readout_ranks_edges_of_different_cost():
    """With ``readout="q"`` the slot logits depend on the edge taken, not only on the neighbour."""
    g = tg.graphs.from_edge_list([[0, 1], [2, 1]], cost=[1.0, 5.0], pos=[[0, 0], [1, 0], [0, 5]], goal=1)
    net = tg.modules.GrMPN(variant="gn", steps=2, readout="q")
    out = net(g)
    value_only = out["value"][0, 1]
    assert not torch.allclose(out["logits"][0, 0, 0], out["logits"][0, 2, 0])
    assert torch.isfinite(out["logits"][0, 0, 0]) and value_only.isfinite()
    with pytest.raises(ValueError, match="readout"):
        tg.modules.GrMPN(readout="max")


@pytest.mark.parametrize("state_update", ["residual", "gru"])
def test_state_update_keeps_the_previous_state(state_update):
    """A residual or gated update reads the previous node state: one step from a state differs from the plain update."""
    g = tg.graphs.from_edge_list([[0, 1], [1, 2]], pos=[[0, 0], [1, 0], [2, 0]], goal=2, directed=False)
    torch.manual_seed(0)
    net = tg.modules.GrMPN(variant="gn", steps=3, state_update=state_update)
    v_prev, update = torch.randn(1, 3, 16), torch.randn(1, 3, 16)
    new = net.module._update_state(v_prev, update)
    assert new.shape == v_prev.shape and not torch.allclose(new, update)
    if state_update == "residual":
        torch.testing.assert_close(new, v_prev + update)
    assert net(g)["values"].shape == (1, 3, 3)
    with pytest.raises(ValueError, match="state_update"):
        tg.modules.GrMPN(state_update="lstm")


def test_gn_max_aggregation_is_the_max_over_real_slots():
    """``aggregate="max"`` takes the element-wise max over real out-neighbours; no neighbours give zeros."""
    from torchrl_grmpn.modules.gn import GNStep
    from torchrl_grmpn.modules.ops import flat_index

    torch.manual_seed(0)
    step = GNStep(4, aggregate="max")
    nbr = torch.tensor([[[1, 2], [0, 0], [0, 0]]])
    mask = torch.tensor([[[True, True], [True, False], [False, False]]])
    x, e = torch.randn(1, 3, 4), torch.randn(1, 3, 2, 4)
    backup = x[0][nbr[0]].unsqueeze(0)  # r = x, v = 0: the backup of slot k is x of its neighbour
    edges = step.edge_update(torch.cat([backup, e, e], -1))
    seen = {}
    step.node_update.register_forward_hook(lambda mod, args, out: seen.setdefault("m", args[0][..., :4]))
    step(x, x, torch.zeros_like(x), e, step.prepare_edges(e), flat_index(nbr), mask, torch.tensor(0.99))
    m = seen["m"][0]
    torch.testing.assert_close(m[0], edges[0, 0].amax(0))
    torch.testing.assert_close(m[1], edges[0, 1, 0])
    assert torch.equal(m[2], torch.zeros(4))
    with pytest.raises(ValueError, match="aggregate"):
        GNStep(4, aggregate="mean")
    with pytest.raises(ValueError, match="aggregate"):
        tg.modules.GrMPN(variant="gat", aggregate="max")


@pytest.mark.parametrize("variant", ["gn", "gat"])
def test_norm_none_lets_the_decoded_value_grow_with_the_latent(variant):
    """With ``norm="layer"`` (paper) the decoder saturates: along a ray of latents its output tends to a
    constant. With ``norm="none"`` the step's MLPs and the decoder hold no LayerNorm, so the decoder is
    piecewise linear and, far along the ray, exactly affine: equal steps of the latent add equal values."""
    torch.manual_seed(0)
    layer = tg.modules.GrMPN(variant=variant, hidden=8, steps=3, norm="layer").module
    plain = tg.modules.GrMPN(variant=variant, hidden=8, steps=3, norm="none").module
    assert any(isinstance(m, torch.nn.LayerNorm) for m in layer.step.modules())
    assert not any(isinstance(m, torch.nn.LayerNorm) for m in (*plain.step.modules(), *plain.decode.modules()))
    x = torch.randn(8)
    ray = torch.tensor([1e3, 2e3, 3e3]).view(3, 1) * x
    with torch.no_grad():
        v_layer, v_plain = layer.decode(ray).squeeze(-1), plain.decode(ray).squeeze(-1)
    assert (v_layer[2] - v_layer[1]).abs() < 1e-2 * (v_layer[1] - v_layer[0]).abs() + 1e-3  # saturated
    torch.testing.assert_close(v_plain[2] - v_plain[1], v_plain[1] - v_plain[0], rtol=1e-4, atol=1e-2)  # affine
    assert (v_plain[1] - v_plain[0]).abs() > 1.0
    with pytest.raises(ValueError, match="norm"):
        tg.modules.GrMPN(norm="batch")


def test_spectral_norm_makes_the_step_mlps_non_expansive_and_edge_state_false_drops_the_edge_recurrence():
    """``norm="spectral"``: every MLP of the step is 1-Lipschitz (its linear layers at spectral norm 1, ReLU);
    ``edge_state=False``: the GN step's output does not depend on the previous edge state."""
    from torchrl_grmpn.modules.ops import flat_index

    torch.manual_seed(0)
    core = tg.modules.GrMPN(variant="gn", hidden=8, steps=3, aggregate="max", norm="spectral", gamma=1.0,
                            edge_state=False).module
    for mlp in (core.step.edge_update, core.step.node_update):
        x = torch.randn(256, mlp[0].in_features) * 10
        y = x + torch.randn_like(x)
        with torch.no_grad():
            ratio = (mlp(x) - mlp(y)).norm(dim=-1) / (x - y).norm(dim=-1)
        assert ratio.max() <= 1.0 + 1e-3
    big = tg.modules.GrMPN(variant="gn", hidden=8, steps=3, norm="spectral").module.step.node_update[0]
    with torch.no_grad():
        big.parametrizations.weight.original.mul_(50.0)  # a trained weight may grow: its use stays at norm 1
    torch.testing.assert_close(torch.linalg.matrix_norm(big.weight, ord=2), torch.tensor(1.0))
    nbr = torch.tensor([[[1, 2], [0, 2], [0, 1]]]); mask = torch.ones(1, 3, 2, dtype=torch.bool)
    h, e_hat = torch.randn(1, 3, 8), torch.randn(1, 3, 2, 8)
    edges = core.step.prepare_edges(e_hat)
    with torch.no_grad():
        one = core.step(h, h, h, torch.randn(1, 3, 2, 8), edges, flat_index(nbr), mask, torch.tensor(1.0))[0]
        two = core.step(h, h, h, torch.randn(1, 3, 2, 8), edges, flat_index(nbr), mask, torch.tensor(1.0))[0]
    torch.testing.assert_close(one, two)
    with pytest.raises(ValueError, match="edge_state"):
        tg.modules.GrMPN(variant="gat", edge_state=False)


@pytest.mark.parametrize("variant", ["gn", "gat"])
def test_an_absorbing_goal_keeps_its_value_whatever_its_neighbours_hold(variant, graphs):
    """``absorbing_goal=True``: the goal backs up nothing, so its value is the same at every step and does not
    move when every edge cost of the graph does; the other nodes' values do."""
    torch.manual_seed(0)
    net = tg.modules.GrMPN(variant=variant, steps=5, norm="none", absorbing_goal=True, node_inputs="goal")
    gb = graphs.clone()
    goal = gb.get(K.GOAL)
    rows = torch.arange(gb.batch_size[0])
    with torch.no_grad():
        values = net(gb.clone())["values"]
        heavier = gb.clone()
        heavier.set(K.EDGE_COST, heavier.get(K.EDGE_COST) * 3 + 1)
        moved = net(heavier)["values"]
    at_goal = values[rows, :, goal]
    assert torch.allclose(at_goal, at_goal[:, :1].expand_as(at_goal))
    torch.testing.assert_close(moved[rows, :, goal], at_goal)
    assert not torch.allclose(moved[:, -1], values[:, -1])
    paper = tg.modules.GrMPN(variant=variant, steps=5, norm="none", node_inputs="goal")
    with torch.no_grad():
        v = paper(gb.clone())["values"][rows, :, goal]
    assert not torch.allclose(v, v[:, :1].expand_as(v))  # without it the goal's value moves with its neighbours
    with pytest.raises(TypeError, match="absorbing_goal"):
        tg.modules.GrMPN(absorbing_goal="yes")


def test_gat_log_degree_attention_is_the_paper_attention_sharpened_by_the_degree():
    """On a graph whose nodes all have out-degree d, ``attention_scale="log_degree"`` equals the plain
    attention with its score vectors multiplied by log(1 + d) (the LeakyReLU is positively homogeneous)."""
    from torchrl_grmpn.modules.gat import GATStep
    from torchrl_grmpn.modules.ops import flat_index

    torch.manual_seed(0)
    scaled = GATStep(8, heads=2, attention_scale="log_degree")
    plain = GATStep(8, heads=2)
    plain.load_state_dict(scaled.state_dict())
    nbr = torch.tensor([[[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]]])  # K4: every out-degree 3
    mask = torch.ones(1, 4, 3, dtype=torch.bool)
    x, e = torch.randn(1, 4, 8), torch.randn(1, 4, 3, 8)
    with torch.no_grad():
        for p in (plain.att_src, plain.att_dst, plain.att_edge):
            p.mul_(torch.log1p(torch.tensor(3.0)))
    args = (x, x, x, None)
    out_scaled, _ = scaled(*args, scaled.prepare_edges(e), flat_index(nbr), mask, torch.tensor(0.9))
    out_plain, _ = plain(*args, plain.prepare_edges(e), flat_index(nbr), mask, torch.tensor(0.9))
    torch.testing.assert_close(out_scaled, out_plain)
    plain.load_state_dict(scaled.state_dict())  # the same weights unscaled give another output
    out_unscaled, _ = plain(*args, plain.prepare_edges(e), flat_index(nbr), mask, torch.tensor(0.9))
    assert not torch.allclose(out_unscaled, out_scaled)
    with pytest.raises(ValueError, match="attention_scale"):
        GATStep(8, attention_scale="sqrt")
    with pytest.raises(ValueError, match="attention_scale"):
        tg.modules.GrMPN(variant="gn", attention_scale="log_degree")


def test_gat_slot_contraction_paths_agree():
    """Few slots use a broadcast product, many slots a batched matmul: padding across the switch changes nothing."""
    from torchrl_grmpn.modules.gat import _BROADCAST_MAX_SLOTS

    g = tg.graphs.from_edge_list([[0, 1], [1, 2], [2, 3], [0, 3]], pos=[[0, 0], [1, 0], [1, 1], [0, 1]], goal=3,
                                 directed=False)
    net = tg.modules.GrMPN(variant="gat", steps=4, heads=2)
    small = net(g.clone())
    wide = net(tg.graphs.pad(g.clone(), 4, _BROADCAST_MAX_SLOTS + 3))
    torch.testing.assert_close(wide["values"], small["values"], atol=1e-6, rtol=1e-6)


def _grid_with_raw_coordinates(n=20, goal=45):
    cell = [(r, c) for r in range(n) for c in range(n)]  # raw (row, col) coordinates, as maze graphs have
    edges = [[i, r * n + c + 1] for i, (r, c) in enumerate(cell) if c + 1 < n]
    edges += [[i, (r + 1) * n + c] for i, (r, c) in enumerate(cell) if r + 1 < n]
    return tg.graphs.from_edge_list(edges, pos=cell, goal=goal, directed=False)


@pytest.mark.parametrize("kernel_norm", ["softmax", "discounted"])
def test_gvin_normalised_kernels_keep_values_bounded_on_large_coordinates(kernel_norm):
    """Both normalised kernels are (sub-)stochastic: |V| <= |R| / (1 - gamma) after any number of steps."""
    g = _grid_with_raw_coordinates()
    torch.manual_seed(0)
    net = tg.modules.GVIN(steps=40, kernel_norm=kernel_norm)
    with torch.no_grad():
        net.module.kernel[-1].weight.mul_(50.0)  # large kernel scores
    values = net(g.copy())["values"]
    assert torch.isfinite(values).all() and values.abs().max() <= 1.0 / (1 - 0.99) + 1e-4


def test_gvin_degree_kernel_values_grow_geometrically():
    g = _grid_with_raw_coordinates()
    torch.manual_seed(0)
    degree = tg.modules.GVIN(steps=40, kernel_norm="degree")(g.copy())["values"]  # already at initialisation
    assert degree.abs().max() > 1e3
    with pytest.raises(ValueError, match="kernel_norm must be one of"):
        tg.modules.GVIN(kernel_norm="sum")


def test_gvin_discounted_kernel_discounts_each_edge_by_its_learned_score():
    """A distribution's values count hops; the discounted kernel can shrink them faster, per edge.

    On a path 0 - 1 - 2 with the goal at 2 and every score ``s``, node 1's one weight towards the goal is
    ``e^s / (1 + 2 e^s)`` (two neighbours), against 1/2 under the softmax kernel.
    """
    g = tg.graphs.from_edge_list([[0, 1], [1, 2]], pos=[[0, 0], [1, 0], [2, 0]], goal=2, directed=False)
    values = {}
    for norm in ("softmax", "discounted"):
        net = tg.modules.GVIN(steps=8, channels=1, kernel_norm=norm)
        with torch.no_grad():
            net.module.kernel[-1].weight.zero_()
            net.module.kernel[-1].bias.fill_(-2.0)
        values[norm] = net(g.copy())["values"][0]  # [k, N]
    e = torch.exp(torch.tensor(-2.0))
    # node 0's one neighbour is node 1, whose reward is 0: V_0 = P_01 * gamma * V_1 of the step before
    assert torch.isclose(values["discounted"][-1, 0], e / (1 + e) * 0.99 * values["discounted"][-2, 1])
    assert torch.isclose(values["softmax"][-1, 0], 0.99 * values["softmax"][-2, 1])
    assert values["discounted"][-1, 0] < values["softmax"][-1, 0]


def test_gvin_q_readout_scores_a_move_by_the_edge_share_of_the_backup():
    g = tg.graphs.from_edge_list([[0, 1], [1, 2]], pos=[[0, 0], [1, 0], [2, 0]], goal=2, directed=False)
    net = tg.modules.GVIN(steps=8, channels=1, kernel_norm="discounted", readout="q")
    with torch.no_grad():
        net.module.kernel[-1].weight.zero_()
        net.module.kernel[-1].bias.fill_(-2.0)
    out = net(g.copy())
    e = torch.exp(torch.tensor(-2.0))
    # node 0's one move (to node 1): its weight e^-2 / (1 + e^-2) times node 1's backed-up value
    torch.testing.assert_close(out["logits"][0, 0, 0], e / (1 + e) * 0.99 * out["values"][0, -1, 1])
    with pytest.raises(ValueError, match="readout must be one of"):
        tg.modules.GVIN(readout="policy")


def test_length_scale_edge_makes_the_planner_blind_to_the_drawing_scale():
    """With ``length_scale="edge"`` a graph drawn 7x larger (positions and costs) plans the same."""
    from tests.modules.conftest import random_batch

    gb = random_batch(5, 3, n=14)
    big = gb.clone()
    big.set(("graph", "pos"), gb.get(("graph", "pos")) * 7.0)
    big.set(("graph", "edge_cost"), gb.get(("graph", "edge_cost")) * 7.0)
    torch.manual_seed(0)
    net = tg.modules.GrMPN(variant="gat", hidden=8, steps=4, length_scale="edge", readout="q")
    torch.testing.assert_close(net(gb.clone())["logits"], net(big)["logits"])
    plain = tg.modules.GrMPN(variant="gat", hidden=8, steps=4)
    assert not torch.allclose(plain(gb.clone())["logits"], plain(big.clone())["logits"])
    with pytest.raises(ValueError, match="length_scale"):
        tg.modules.GrMPN(length_scale="graph")
