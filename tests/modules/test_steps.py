"""How many steps a planner runs, and what it keeps: ``steps="auto"``, ``history=False``, ``warmup``."""
from __future__ import annotations

import itertools

import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules.steps import AutoSteps, hop_eccentricity

GRAPH_MODELS = {
    "grmpn_gat": lambda: tg.modules.GrMPN(variant="gat", hidden=8, steps=6),
    "grmpn_gn": lambda: tg.modules.GrMPN(variant="gn", hidden=8, steps=6, readout="q"),
    "grmpn_gru": lambda: tg.modules.GrMPN(variant="gat", hidden=8, steps=6, state_update="gru"),
    "gvin": lambda: tg.modules.GVIN(steps=6, channels=3, hidden=8),
}
IMAGE_MODELS = {
    "vin": lambda: tg.modules.VIN(steps=6, l_h=8, l_q=4),
    "gppn": lambda: tg.modules.GPPN(steps=6, l_h=8, kernel=3),
}
OUTS = (K.VALUE, K.VALUES, K.LOGITS, K.STEP_LOGITS)


def _batch(name, graphs, lattices):
    return (graphs if name in GRAPH_MODELS else lattices).clone()


def _path(n: int):
    """The path 0 - 1 - ... - (n-1), goal at the end, unit costs."""
    return tg.graphs.from_edge_list([[i, i + 1] for i in range(n - 1)], cost=[1.0] * (n - 1),
                                    pos=[[float(i), 0.0] for i in range(n)], goal=n - 1, directed=False)


@pytest.mark.parametrize("name", [*GRAPH_MODELS, *IMAGE_MODELS])
def test_last_step_only_forward_equals_the_last_step_of_the_full_forward(name, graphs, lattices):
    torch.manual_seed(0)
    net = {**GRAPH_MODELS, **IMAGE_MODELS}[name]().eval()
    gb = _batch(name, graphs, lattices)
    full = net(gb.clone(), steps=7)
    with torch.no_grad():
        last = net(gb.clone(), steps=7, history=False)
    assert last[K.VALUES].shape[1] == last[K.STEP_LOGITS].shape[1] == 1 and net.last_steps == 7
    torch.testing.assert_close(last[K.VALUE], full[K.VALUE])
    torch.testing.assert_close(last[K.LOGITS], full[K.LOGITS])
    torch.testing.assert_close(last[K.VALUES][:, 0], full[K.VALUES][:, -1])
    torch.testing.assert_close(last[K.STEP_LOGITS][:, 0], full[K.STEP_LOGITS][:, -1])


@pytest.mark.parametrize("name", [*GRAPH_MODELS, *IMAGE_MODELS])
def test_warmup_returns_the_steps_after_it_without_gradient_through_it(name, graphs, lattices):
    torch.manual_seed(0)
    net = {**GRAPH_MODELS, **IMAGE_MODELS}[name]()
    gb = _batch(name, graphs, lattices)
    full = net(gb.clone(), steps=9)
    late = net(gb.clone(), steps=4, warmup=5)
    torch.testing.assert_close(late[K.STEP_LOGITS], full[K.STEP_LOGITS][:, 5:])
    torch.testing.assert_close(late[K.VALUES], full[K.VALUES][:, 5:])
    # the warm-up steps carry no gradient, but every parameter the full run trains (encoders
    # included) still gets one through the steps after them, except GPPN's initial LSTM state,
    # which acts only before the warm-up
    def trained(out):
        net.zero_grad(set_to_none=True)
        out[K.STEP_LOGITS].clamp_min(-1e4).sum().backward()
        return {n for n, p in net.named_parameters() if p.grad is not None and p.grad.abs().sum() > 0}

    late_trained, full_trained = trained(late), trained(full)
    assert late_trained <= full_trained
    assert all(n.startswith(("module.h0.", "module.c0.")) for n in full_trained - late_trained)
    assert any(n.startswith(("module.encode_node.", "module.kernel.", "module.h.", "module.eta."))
               for n in late_trained)


def test_auto_steps_cover_the_hop_count_of_a_path():
    torch.manual_seed(0)
    for n in (5, 17, 40):
        g = _path(n)
        net = tg.modules.GrMPN(variant="gat", hidden=8, steps="auto")
        net(g)
        k0, cap, _ = AutoSteps().bounds(n - 1)
        assert k0 == n - 1 and k0 <= net.last_steps <= cap
        m = tg.metrics.evaluate(net, tg.graphs.with_expert(g))
        assert k0 <= m["steps"] <= cap


def test_auto_steps_stop_once_the_policy_settles():
    """A planner whose greedy policy never changes stops at the hop eccentricity plus the patience."""
    class Fixed(tg.modules.PlannerCore):
        def _iterate(self, pos, node_mask, nbr, nbr_mask, edge_cost, goal):
            value = -pos[..., 0]
            return iter(lambda: (value, tg.modules.ops.slot_logits(value, nbr, nbr_mask)), None)

    core = Fixed("auto")
    g = _path(21)
    core(*(g.get(k) for k in tg.modules.base.GRAPH_IN_KEYS))
    k0, _, patience = AutoSteps().bounds(20)
    assert core.last_steps == max(k0, patience + 1) == 20


def test_auto_steps_are_capped_when_the_policy_never_settles():
    class Flipping(tg.modules.PlannerCore):
        def _iterate(self, pos, node_mask, nbr, nbr_mask, edge_cost, goal):
            signs = itertools.cycle((-1.0, 1.0))
            return ((pos[..., 0] * s, tg.modules.ops.slot_logits(pos[..., 0] * s, nbr, nbr_mask)) for s in signs)

    core = Flipping("auto", auto=AutoSteps(cap=2.5))
    core(*(_path(9).get(k) for k in tg.modules.base.GRAPH_IN_KEYS))
    assert core.last_steps == 20


def test_hop_eccentricity_ignores_unreachable_nodes():
    g = tg.graphs.from_edge_list([[0, 1], [1, 2], [3, 4]], cost=[1.0] * 3, goal=2, num_nodes=5, directed=False)
    assert hop_eccentricity(g.get(K.NBR), g.get(K.NBR_MASK), g.get(K.NODE_MASK), g.get(K.GOAL)) == 2


@pytest.mark.parametrize("kwargs, error", [
    ({"steps": "many"}, ValueError), ({"steps": 0}, ValueError), ({"steps": 2.5}, TypeError),
    ({"warmup": -1}, ValueError), ({"warmup": 1.0}, TypeError), ({"history": "no"}, TypeError),
])
def test_bad_step_arguments_name_themselves(kwargs, error, graphs):
    net = tg.modules.GrMPN(hidden=8, steps=3)
    with pytest.raises(error, match=next(iter(kwargs))):
        net(graphs.clone(), **kwargs)


def test_auto_rule_rejects_bad_bounds():
    with pytest.raises(ValueError, match="cap"):
        AutoSteps(cap=0.5)
    with pytest.raises(ValueError, match="patience"):
        AutoSteps(patience=0)


@pytest.mark.parametrize("name", ["grmpn_gat", "grmpn_gn", "gvin", "vin"])
def test_anytime_cost_of_the_greedy_walk_never_rises_with_more_steps(name, graphs, lattices):
    from torchrl_grmpn.graphs.hops import policy_cost

    torch.manual_seed(1)
    net = {**GRAPH_MODELS, **IMAGE_MODELS}[name]().eval()
    gb = _batch(name, graphs, lattices)
    args = [gb.get(k) for k in (K.NBR, K.NBR_MASK, K.EDGE_COST, K.GOAL)]
    with torch.no_grad():
        full = net(gb.clone(), steps=12, anytime=True)[K.STEP_LOGITS]
        costs = [policy_cost(*args, full[:, t].argmax(-1)) for t in range(12)]
        for t in range(11):
            assert (costs[t + 1] <= costs[t]).all()  # at every node, inf included
        # the kept move at k steps is no costlier than the plain step-k move, and one call equals the history
        plain = net(gb.clone(), steps=12)[K.LOGITS]
        assert (costs[-1] <= policy_cost(*args, plain.argmax(-1))).all()
        torch.testing.assert_close(net(gb.clone(), steps=12, anytime=True, history=False)[K.LOGITS], full[:, -1])
        m = [tg.metrics.evaluate(net, gb, threshold=0.1, steps=k, anytime=True)["succ"] for k in (2, 6, 12)]
        assert m[0] <= m[1] <= m[2]


def test_policy_cost_matches_walking_the_policy(graphs):
    from torchrl_grmpn.graphs.hops import policy_cost

    torch.manual_seed(0)
    logits = torch.randn(graphs.get(K.NBR).shape).masked_fill(~graphs.get(K.NBR_MASK), float("-inf"))
    action = logits.argmax(-1)
    cost = policy_cost(graphs.get(K.NBR), graphs.get(K.NBR_MASK), graphs.get(K.EDGE_COST), graphs.get(K.GOAL), action)
    nbr, ec = graphs.get(K.NBR), graphs.get(K.EDGE_COST)
    for b in range(graphs.batch_size[0]):
        goal = int(graphs.get(K.GOAL)[b])
        for i in range(int(graphs.get(K.NODE_MASK)[b].sum())):
            node, walked, seen = i, 0.0, set()
            while node != goal and node not in seen:
                seen.add(node)
                walked += float(ec[b, node, action[b, node]])
                node = int(nbr[b, node, action[b, node]])
            want = walked if node == goal else float("inf")
            assert cost[b, i].item() == pytest.approx(want, rel=1e-6)


def test_history_of_chosen_steps_reads_them_off_one_run(graphs):
    torch.manual_seed(0)
    net = GRAPH_MODELS["grmpn_gat"]().eval()
    with torch.no_grad():
        full = net(graphs.clone(), steps=9)
        some = net(graphs.clone(), steps=9, history=(2, 5, 9))
    torch.testing.assert_close(some[K.STEP_LOGITS], full[K.STEP_LOGITS][:, [1, 4, 8]])
    torch.testing.assert_close(some[K.LOGITS], full[K.LOGITS])
    for bad, err in (((0, 3), ValueError), ((3, 12), ValueError), ((), ValueError), ("1", TypeError)):
        with pytest.raises(err, match="history"):
            net(graphs.clone(), steps=9, history=bad)


def test_anytime_scores_on_the_anytime_cost_when_given(graphs):
    """On a hidden-cost task anytime scores on a cost the caller passes, not on the given one."""
    from torchrl_grmpn.graphs.hops import policy_cost

    # 0 -> 2 through 1 (slot 0) or directly (slot 1); step 1 proposes the detour, step 2 the direct edge
    g = tg.graphs.from_edge_list([[0, 2], [0, 1], [1, 2]], cost=[1.0, 1.0, 1.0], goal=2, num_nodes=3)
    assert g.get(K.NBR)[0, 0].tolist() == [1, 2]

    class Alternating(tg.modules.PlannerCore):
        def _iterate(self, pos, node_mask, nbr, nbr_mask, edge_cost, goal):
            for prefer in itertools.cycle((0, 1)):
                logits = torch.zeros(nbr.shape).masked_fill(~nbr_mask, float("-inf"))
                logits[:, 0, prefer] = 1.0
                yield torch.zeros(nbr.shape[:2]), logits

    tensors = [g.get(k) for k in tg.modules.base.GRAPH_IN_KEYS]
    hidden = torch.tensor([[1.0, 10.0], [1.0, 0.0], [0.0, 0.0]]).unsqueeze(0)  # the direct edge is dear here
    core = Alternating(2)
    assert core(*tensors, anytime=True)[2][0, 0].argmax().item() == 1        # given: direct, 1 < 2
    assert core(*tensors, anytime_cost=hidden)[2][0, 0].argmax().item() == 0  # hidden: the detour, 2 < 10
    # and on random graphs the kept walk's cost in the passed cost never rises
    torch.manual_seed(2)
    net = tg.modules.GrMPN(hidden=8, steps=10).eval()
    mask = graphs.get(K.NBR_MASK)
    other = (torch.rand(mask.shape) * 5 + 0.1).masked_fill(~mask, 0.0)
    args = [graphs.get(K.NBR), mask, other, graphs.get(K.GOAL)]
    with torch.no_grad():
        full = net(graphs.clone(), anytime_cost=other)[K.STEP_LOGITS]
        costs = [policy_cost(*args, full[:, t].argmax(-1)) for t in range(10)]
        assert all((costs[t + 1] <= costs[t]).all() for t in range(9))
        via = tg.trainers.evaluation.planner_logits(net, graphs, batch_size=2, anytime_cost=other)
        torch.testing.assert_close(via, full[:, -1])


@pytest.mark.parametrize("kwargs, error, match", [
    ({"anytime_cost": "cheap"}, TypeError, "anytime_cost"),
    ({"anytime_cost": torch.ones(1, 2, 3)}, ValueError, "shape"),
    ({"anytime": False, "anytime_cost": None}, None, None),
])
def test_bad_anytime_cost_names_itself(kwargs, error, match, graphs):
    net = tg.modules.GrMPN(hidden=8, steps=3)
    if error is None:
        net(graphs.clone(), **kwargs)
        return
    with pytest.raises(error, match=match):
        net(graphs.clone(), **kwargs)
    with pytest.raises(ValueError, match="anytime=False"):
        net(graphs.clone(), anytime=False, anytime_cost=torch.ones(graphs.get(K.NBR).shape))
    with pytest.raises(ValueError, match="finite"):
        net(graphs.clone(), anytime_cost=torch.full(graphs.get(K.NBR).shape, -1.0))
