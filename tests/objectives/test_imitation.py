import pytest
import torch
from tensordict.nn import TensorDictModule

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.objectives import GrMPNImitationLoss, any_optimal_nll

from tests.helpers import maze_batch


class StepScores(torch.nn.Module):
    """Per-step learned slot scores: logits [B,N,K] and step_logits [B,k,N,K]."""

    def __init__(self, k=3, K_=8):
        super().__init__()
        self.w = torch.nn.Parameter(torch.randn(k, K_, generator=torch.Generator().manual_seed(0)))

    def forward(self, nbr_mask):
        steps = self.w[None, :, None, : nbr_mask.shape[-1]].expand(nbr_mask.shape[0], -1, nbr_mask.shape[1], -1)
        steps = steps.masked_fill(~nbr_mask[:, None], float("-inf"))
        return steps[:, -1], steps


def _net(k=3):
    return TensorDictModule(StepScores(k), in_keys=[K.NBR_MASK], out_keys=[K.LOGITS, K.STEP_LOGITS])


def _manual(gb, mask, logits):
    action = gb[K.EXPERT_ACTION]
    logp = torch.log_softmax(logits.clamp_min(-1e9), -1)
    nll = -logp.gather(-1, action.clamp_min(0)[..., None])[..., 0]
    return nll[mask].mean()


def test_matches_manual_cross_entropy_demo_and_all():
    gb = maze_batch(4)
    net = _net()
    for nodes in ("demo", "all"):
        loss = GrMPNImitationLoss(net, nodes=nodes, deep_supervision=False)
        out = loss(gb)
        mask = gb[K.NODE_MASK] & (gb[K.EXPERT_ACTION] >= 0)
        if nodes == "demo":
            mask = mask & gb[K.DEMO_MASK]
        td = net(gb.copy())
        assert torch.allclose(out["loss_imitation"], _manual(gb, mask, td[K.LOGITS]))
        assert int(out["num_targets"]) == int(mask.sum())
        assert torch.isfinite(out["loss_imitation"])


def test_deep_supervision_averages_every_step_and_falls_back():
    gb = maze_batch(3)
    net = _net(k=4)
    td = net(gb.copy())
    mask = gb[K.NODE_MASK] & (gb[K.EXPERT_ACTION] >= 0)
    want = torch.stack([_manual(gb, mask, td[K.STEP_LOGITS][:, t]) for t in range(4)]).mean()
    got = GrMPNImitationLoss(net, nodes="all")(gb)["loss_imitation"]
    assert torch.allclose(got, want, atol=1e-6)
    # a planner without step_logits: the last logits are used
    only_last = TensorDictModule(lambda m: StepScores(4)(m)[0], in_keys=[K.NBR_MASK], out_keys=[K.LOGITS])
    out = GrMPNImitationLoss(only_last, nodes="all")(gb)
    assert torch.isfinite(out["loss_imitation"])


def test_horizon_mask_supervises_step_t_only_within_t_expert_hops():
    gb = maze_batch(3)
    net = _net(k=4)
    td = net(gb.copy())
    mask = gb[K.NODE_MASK] & (gb[K.EXPERT_ACTION] >= 0)
    hops = tg.graphs.goal_hops(gb, "expert")
    assert (hops[mask] > 1).any() and (hops[mask] > 4).any()  # the test needs nodes beyond some steps
    nll_sum, count = 0.0, 0
    for t in range(4):
        within = mask & (hops <= t + 1)
        nll_sum = nll_sum + _manual(gb, within, td[K.STEP_LOGITS][:, t]) * within.sum()
        count += int(within.sum())
    got = GrMPNImitationLoss(net, nodes="all", horizon_mask=True)(gb)["loss_imitation"]
    assert torch.allclose(got, nll_sum / count, atol=1e-6)
    # logits shared by steps 1-3 get gradient only at nodes within 3 hops; step 4's only within 4
    early = td[K.STEP_LOGITS][:, 0].detach().requires_grad_(True)
    last = td[K.STEP_LOGITS][:, -1].detach().requires_grad_(True)
    probe = TensorDictModule(lambda a, b: (b, torch.stack([a, a, a, b], 1)), in_keys=["a", "b"],
                             out_keys=[K.LOGITS, K.STEP_LOGITS])
    probe_loss = GrMPNImitationLoss(probe, nodes="all", horizon_mask=True)
    probe_loss(gb.set("a", early).set("b", last))["loss_imitation"].backward()
    early_grad, last_grad = early.grad.abs().sum(-1), last.grad.abs().sum(-1)
    assert (early_grad[mask & (hops <= 3)] > 0).all() and (early_grad[mask & (hops > 3)] == 0).all()
    assert (last_grad[mask & (hops <= 4)] > 0).all() and (last_grad[mask & (hops > 4)] == 0).all()
    with pytest.raises(ValueError, match="deep_supervision"):
        GrMPNImitationLoss(net, horizon_mask=True, deep_supervision=False)
    only_last = TensorDictModule(lambda m: StepScores(4)(m)[0], in_keys=[K.NBR_MASK], out_keys=[K.LOGITS])
    with pytest.raises(KeyError, match="step_logits"):
        GrMPNImitationLoss(only_last, nodes="all", horizon_mask=True)(gb)


def test_accuracy_counts_ties_and_gradients_flow_and_are_finite():
    gb = maze_batch(3)
    net = _net()
    loss = GrMPNImitationLoss(net, nodes="all")
    out = loss(gb)
    out["loss_imitation"].backward()
    grads = [p.grad for p in loss.parameters()]
    assert all(g is not None and torch.isfinite(g).all() for g in grads)
    assert not out["accuracy"].requires_grad and 0 <= float(out["accuracy"]) <= 1
    # perfect logits from the expert's optimal slots give accuracy 1
    perfect = TensorDictModule(
        lambda opt, m: torch.where(opt, 0.0, -5.0).masked_fill(~m, float("-inf")),
        in_keys=[K.EXPERT_OPTIMAL, K.NBR_MASK], out_keys=[K.LOGITS],
    )
    assert float(GrMPNImitationLoss(perfect, nodes="all")(gb)["accuracy"]) == 1.0


def test_trains_grmpn_and_set_keys():
    gb = maze_batch(4)
    net = tg.modules.GrMPN(variant="gn", hidden=8, steps=3)
    loss = GrMPNImitationLoss(net, nodes="all")
    opt = torch.optim.Adam(loss.parameters(), lr=1e-2)
    first = None
    for _ in range(15):
        out = loss(gb)
        first = first if first is not None else float(out["loss_imitation"].detach())
        opt.zero_grad()
        out["loss_imitation"].backward()
        opt.step()
    assert float(out["loss_imitation"].detach()) < first
    loss.set_keys(demo_mask=("demo", "other"))
    assert ("demo", "other") not in loss.in_keys  # nodes="all" does not read the demo mask
    assert K.EXPERT_ACTION in loss.in_keys


def test_bad_arguments():
    with pytest.raises(ValueError, match="nodes"):
        GrMPNImitationLoss(_net(), nodes="some")
    gb = maze_batch(2).exclude(K.DEMO_MASK)
    with pytest.raises(KeyError, match="demo"):
        GrMPNImitationLoss(_net(), nodes="demo")(gb)


def test_train_steps_draws_each_calls_number_of_steps_from_the_range():
    gb = maze_batch(2)
    net = tg.modules.GrMPN(variant="gat", hidden=8, steps=3)
    loss = GrMPNImitationLoss(net, nodes="all", train_steps=(2, 5))
    seen = set()
    for seed in range(12):
        torch.manual_seed(seed)
        out = loss(gb)
        assert torch.isfinite(out["loss_imitation"])
        torch.manual_seed(seed)
        k = int(torch.randint(2, 6, ()))
        seen.add(k)
        want = GrMPNImitationLoss(net, nodes="all")
        net.steps = k  # the same loss with the planner's k fixed at the drawn value
        assert torch.allclose(out["loss_imitation"], want(gb)["loss_imitation"])
        net.steps = 3
    assert len(seen) > 1  # the seeds exercise several k, so a loss that ignored train_steps would differ
    assert net.steps == 3  # the planner's own k is left as it was


@pytest.mark.parametrize("bad, err", [((0, 3), ValueError), ((4, 2), ValueError), (5, TypeError),
                                      (("a", 2), TypeError)])
def test_train_steps_rejects_bad_ranges(bad, err):
    with pytest.raises(err, match="train_steps"):
        GrMPNImitationLoss(_net(), train_steps=bad)


def test_warmup_steps_supervise_the_steps_after_an_ungraded_warm_up_with_the_horizon_shifted():
    """Progressive training: the loss of a warm-up of n steps equals the horizon-masked loss of
    steps n+1..n+k of one full run, computed by hand."""
    from torchrl_grmpn.graphs.hops import expert_hops
    from torchrl_grmpn.objectives.imitation import masked_slot_nll

    gb = maze_batch(2)
    torch.manual_seed(0)
    net = tg.modules.GrMPN(variant="gat", hidden=8, steps=3)
    loss = GrMPNImitationLoss(net, nodes="all", horizon_mask=True, warmup_steps=(1, 6))
    seen = set()
    for seed in range(8):
        torch.manual_seed(seed)
        out = loss(gb)
        torch.manual_seed(seed)
        n = int(torch.randint(1, 7, ()))
        seen.add(n)
        logits = net(gb.copy(), steps=n + 3)[K.STEP_LOGITS][:, n:]
        action, mask = gb[K.EXPERT_ACTION], gb[K.NODE_MASK] & (gb[K.EXPERT_ACTION] >= 0)
        hops = expert_hops(gb[K.NBR], action, mask & torch.isfinite(gb[K.EXPERT_DIST]))
        step_mask = mask.unsqueeze(1) & (hops.unsqueeze(1) <= torch.arange(n + 1, n + 4).view(1, -1, 1))
        nll = masked_slot_nll(logits, action.unsqueeze(1).expand(logits.shape[:-1]))
        want = (nll * step_mask).sum() / step_mask.sum()
        assert torch.allclose(out["loss_imitation"], want, atol=1e-6)
    assert len(seen) > 1


@pytest.mark.parametrize("bad, err", [((-1, 3), ValueError), ((4, 2), ValueError), (5, TypeError)])
def test_warmup_steps_rejects_bad_ranges(bad, err):
    with pytest.raises(err, match="warmup_steps"):
        GrMPNImitationLoss(_net(), warmup_steps=bad)


def _diamond():
    """0 -> {1, 2} -> 3 (goal): via 1 costs 1 + 1, via 2 costs 1 + 1.5; 0 -> 3 directly costs 3."""
    edges = [[0, 1], [0, 2], [0, 3], [1, 3], [2, 3]]
    g = tg.graphs.from_edge_list(edges, goal=3, cost=[1.0, 1.0, 3.0, 1.0, 1.5])
    return tg.graphs.with_expert(tg.graphs.stack([g]))


def test_soft_targets_are_boltzmann_over_hand_computed_excess_costs():
    gb = _diamond()
    loss = GrMPNImitationLoss(_net(), nodes="all", target_temperature=0.5)
    p = loss.soft_targets(gb)[0]
    slots = gb[K.NBR][0, 0][gb[K.NBR_MASK][0, 0]].tolist()
    excess = {1: 0.0, 2: 0.5, 3: 1.0}  # d = [2, 1, 1.5, 0]
    want = torch.tensor([torch.exp(torch.tensor(-excess[j] / 0.5)).item() for j in slots])
    assert torch.allclose(p[0][gb[K.NBR_MASK][0, 0]], want / want.sum(), atol=1e-6)
    assert torch.allclose(p[1].sum(), torch.tensor(1.0)) and p[3].sum() == 0  # the goal has no target
    assert (p[~gb[K.NBR_MASK][0]] == 0).all()


def test_soft_target_loss_is_the_cross_entropy_against_them_and_tends_to_the_expert_slot():
    gb = _diamond()
    net = _net(k=2)
    td = net(gb.copy())
    mask = gb[K.NODE_MASK] & (gb[K.EXPERT_ACTION] >= 0)
    soft = GrMPNImitationLoss(net, nodes="all", target_temperature=0.5)
    p = soft.soft_targets(gb)
    logp = torch.log_softmax(td[K.STEP_LOGITS].clamp_min(-1e9), -1)
    want = (-(p.unsqueeze(1) * logp.masked_fill(p.unsqueeze(1) == 0, 0)).sum(-1))[:, :, mask[0]].mean()
    assert torch.allclose(soft(gb)["loss_imitation"], want, atol=1e-6)
    # no ties here: a cold temperature gives the expert slot's cross-entropy
    cold = GrMPNImitationLoss(net, nodes="all", target_temperature=1e-4)(gb)["loss_imitation"]
    hard = GrMPNImitationLoss(net, nodes="all")(gb)["loss_imitation"]
    assert torch.allclose(cold, hard, atol=1e-5)
    assert K.EDGE_COST in soft.in_keys and K.EXPERT_DIST in soft.in_keys


@pytest.mark.parametrize("bad, err", [(0.0, ValueError), (-1.0, ValueError), (float("inf"), ValueError),
                                      (True, TypeError), ("0.1", TypeError)])
def test_target_temperature_rejects_bad_values(bad, err):
    with pytest.raises(err, match="target_temperature"):
        GrMPNImitationLoss(_net(), target_temperature=bad)


def test_optimal_target_is_the_probability_of_any_optimal_slot():
    gb = _diamond()
    gb[K.EXPERT_OPTIMAL][0, 0] = gb[K.NBR_MASK][0, 0]  # pretend every move of node 0 is optimal
    net = _net(k=2)
    loss = GrMPNImitationLoss(net, nodes="all", target="optimal", deep_supervision=False)
    logits = net(gb.copy())[K.LOGITS]
    logp = torch.log_softmax(logits.clamp_min(-1e9), -1)
    mask = gb[K.NODE_MASK] & (gb[K.EXPERT_ACTION] >= 0)
    opt = gb[K.EXPERT_OPTIMAL]
    want = -torch.logsumexp(logp.masked_fill(~opt, float("-inf")), -1)[mask].mean()
    assert torch.allclose(loss(gb)["loss_imitation"], want, atol=1e-6)
    assert any_optimal_nll(logits, opt)[0, 0].abs() < 1e-6  # every move optimal: nothing to learn at node 0
    assert K.EXPERT_OPTIMAL in loss.in_keys
    with pytest.raises(ValueError, match="target must be"):
        GrMPNImitationLoss(net, target="best")
    with pytest.raises(ValueError, match="two kinds of target"):
        GrMPNImitationLoss(net, target="optimal", target_temperature=0.1)


def test_temperature_in_edge_units_scales_with_each_graphs_mean_edge_cost():
    gb = _diamond()
    mean = float(gb[K.EDGE_COST][gb[K.NBR_MASK]].mean())
    edge = GrMPNImitationLoss(_net(), nodes="all", target_temperature=0.5, temperature_unit="edge")
    cost = GrMPNImitationLoss(_net(), nodes="all", target_temperature=0.5 * mean)
    assert torch.allclose(edge.soft_targets(gb), cost.soft_targets(gb), atol=1e-6)
    big = gb.clone()
    big.set(K.EDGE_COST, gb[K.EDGE_COST] * 7.0)
    big.set(K.EXPERT_DIST, gb[K.EXPERT_DIST] * 7.0)  # the same graph drawn 7x larger: the same targets
    assert torch.allclose(edge.soft_targets(big), edge.soft_targets(gb), atol=1e-6)
    with pytest.raises(ValueError, match="temperature_unit"):
        GrMPNImitationLoss(_net(), temperature_unit="metres")


class DistanceValues(torch.nn.Module):
    """A planner whose values are ``scale`` times the negated cost-to-go (a test double reading the labels)."""

    def __init__(self, scale: float, k: int = 3):
        super().__init__()
        self.scale, self.k = torch.nn.Parameter(torch.tensor(float(scale))), k

    def forward(self, dist, nbr, nbr_mask):
        value = -self.scale * torch.where(torch.isfinite(dist), dist, torch.zeros_like(dist)) + 7.0  # any offset
        values = value.unsqueeze(1).expand(-1, self.k, -1)
        step_logits = tg.modules.ops.slot_logits(values, nbr, nbr_mask)
        return step_logits[:, -1], step_logits, values


def test_value_loss_is_zero_for_the_cost_to_go_in_edge_units_and_grows_with_a_wrong_scale():
    """``value_weight``: Huber of V_s - V_goal against -d_s / (mean edge cost), times the weight, as ``loss_value``."""
    gb = maze_batch(1)
    unit = float(tg.modules.ops.mean_edge_cost(gb[K.EDGE_COST], gb[K.NBR_MASK]))
    assert unit != 1.0  # diagonal moves: the unit is not the cost of a step

    def loss(scale, weight=2.0):
        net = TensorDictModule(DistanceValues(scale), in_keys=[K.EXPERT_DIST, K.NBR, K.NBR_MASK],
                               out_keys=[K.LOGITS, K.STEP_LOGITS, K.VALUES])
        return GrMPNImitationLoss(net, nodes="all", value_weight=weight)(gb)

    assert float(loss(1.0 / unit)["loss_value"].detach()) < 1e-10
    off = loss(1.2 / unit)
    assert float(off["loss_value"].detach()) > 1e-3
    torch.testing.assert_close(loss(1.2 / unit, weight=4.0)["loss_value"], 2 * off["loss_value"])
    off["loss_value"].backward()  # it trains the values
    net = TensorDictModule(DistanceValues(1.0), in_keys=[K.EXPERT_DIST, K.NBR, K.NBR_MASK],
                           out_keys=[K.LOGITS, K.STEP_LOGITS, K.VALUES])
    assert "loss_value" not in GrMPNImitationLoss(net, nodes="all")(gb).keys()
    with pytest.raises(ValueError, match="value_weight"):
        GrMPNImitationLoss(net, value_weight=-1.0)
    with pytest.raises(ValueError, match="value_weight"):
        GrMPNImitationLoss(net, value_weight=1.0, target="demo", nodes="demo")
    with pytest.raises(ValueError, match="value_scale"):
        GrMPNImitationLoss(net, value_weight=1.0, value_scale="metres")


def test_free_scale_value_loss_is_blind_to_a_factor_and_sees_a_wrong_shape():
    """``value_scale="free"``: the cost-to-go up to a factor per graph; without deep supervision, the last step's."""
    gb = maze_batch(2)

    def loss(scale, **kw):
        net = TensorDictModule(DistanceValues(scale), in_keys=[K.EXPERT_DIST, K.NBR, K.NBR_MASK],
                               out_keys=[K.LOGITS, K.STEP_LOGITS, K.VALUES])
        return GrMPNImitationLoss(net, nodes="all", value_weight=1.0, value_scale="free", **kw)(gb)

    for scale in (0.01, 1.0, 30.0):  # any factor is right
        assert float(loss(scale)["loss_value"].detach()) < 1e-10
        assert float(loss(scale, deep_supervision=False)["loss_value"].detach()) < 1e-10
    dist = gb[K.EXPERT_DIST]
    net = TensorDictModule(lambda d, nbr, m: DistanceValues(1.0)(d.sqrt(), nbr, m),  # values ~ sqrt(d): a wrong shape
                           in_keys=[K.EXPERT_DIST, K.NBR, K.NBR_MASK], out_keys=[K.LOGITS, K.STEP_LOGITS, K.VALUES])
    wrong = GrMPNImitationLoss(net, nodes="all", value_weight=1.0, value_scale="free")(gb)
    assert torch.isfinite(dist).any() and float(wrong["loss_value"].detach()) > 1e-3


def test_grmpn_bf_trains_on_the_free_scale_value_loss_at_its_fixed_point():
    """GrMPN-BF supervised at the fixed point only (``deep_supervision=False``) takes the free-scale value loss."""
    torch.manual_seed(0)
    gb = maze_batch(2)
    net = tg.modules.BellmanGrMPN(hidden=8, cost_init="random")
    out = GrMPNImitationLoss(net, nodes="all", deep_supervision=False, value_weight=1.0, value_scale="free")(gb)
    assert float(out["loss_value"].detach()) > 0
    out["loss_value"].backward()
    assert any(p.grad is not None and bool(p.grad.abs().sum() > 0) for p in net.parameters())
