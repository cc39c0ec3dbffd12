"""Loss targets without the given cost: soft targets in the expert's hidden cost, and demonstrated moves."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from tensordict.nn import TensorDictModule

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.objectives import BELLMAN_LOSS, GrMPNImitationLoss

from tests.helpers import fit
from tests.modules.conftest import one_thread, random_graph  # noqa: F401 (a fixture)


class SlotScores(torch.nn.Module):
    """One learned score per slot, shared by every node."""

    def __init__(self, k: int):
        super().__init__()
        self.w = torch.nn.Parameter(torch.zeros(k))

    def forward(self, nbr_mask):
        return self.w.expand(nbr_mask.shape).masked_fill(~nbr_mask, float("-inf"))


def _net(k: int):
    return TensorDictModule(SlotScores(k), in_keys=[K.NBR_MASK], out_keys=[K.LOGITS])


def _triangle(expert: bool):
    kw = {"expert_cost": [1.0, 1.0, 5.0]} if expert else {}
    return tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 1.0], goal=2, **kw)


def test_soft_targets_are_boltzmann_over_the_expert_cost():
    loss = GrMPNImitationLoss(_net(2), nodes="all", deep_supervision=False, target_temperature=1.0)
    hidden = tg.graphs.with_expert(_triangle(expert=True))
    p = loss.soft_targets(hidden)[0, 0]
    # expert excess costs at node 0: via 1 -> 0, direct -> 5 - 2 = 3
    want = torch.softmax(torch.tensor([0.0, -3.0]), -1)
    assert torch.allclose(p, want)
    plain = loss.soft_targets(tg.graphs.with_expert(_triangle(expert=False)))[0, 0]
    assert torch.allclose(plain, torch.softmax(torch.tensor([-1.0, 0.0]), -1))  # the given cost: direct is best
    # the "edge" unit is the mean of the expert's costs (7 / 3), not of the given ones (1)
    edge = GrMPNImitationLoss(_net(2), nodes="all", **BELLMAN_LOSS).soft_targets(hidden)[0, 0]
    tau = 0.05 * 7.0 / 3.0
    assert torch.allclose(edge, torch.softmax(torch.tensor([0.0, -3.0 / tau]), -1))


def test_demo_target_is_the_cross_entropy_of_the_demonstrated_slot():
    g = tg.graphs.from_edge_list([[0, 1], [0, 2], [1, 2], [1, 0]], cost=[1.0] * 4, goal=2)
    g = tg.graphs.from_paths(g, [[0, 1, 2]])  # no expert label at all
    assert not any(k[0] == "expert" for k in g.keys(True, True) if isinstance(k, tuple))
    net = _net(2)
    with torch.no_grad():
        net.module.w.copy_(torch.tensor([1.0, 0.0]))
    loss = GrMPNImitationLoss(net, target="demo", deep_supervision=False)
    out = loss(g)
    # node 0: slots (1, 2), target slot 0 -> -log softmax(1, 0)_0; node 1: slots (0, 2), target slot 1
    logp = torch.log_softmax(torch.tensor([1.0, 0.0]), -1)
    want = -(logp[0] + logp[1]) / 2
    assert torch.allclose(out["loss_imitation"], want)
    assert int(out["num_targets"]) == 2 and float(out["accuracy"]) == 0.5
    out["loss_imitation"].backward()
    assert net.module.w.grad is not None
    assert set(loss.in_keys) >= {K.DEMO_NEXT, K.NBR, K.NBR_MASK} and K.EXPERT_ACTION not in loss.in_keys


def test_demo_target_refuses_what_it_cannot_do():
    with pytest.raises(ValueError, match="needs nodes='demo'"):
        GrMPNImitationLoss(_net(2), target="demo", nodes="all")
    with pytest.raises(ValueError, match="two kinds of target"):
        GrMPNImitationLoss(_net(2), target="demo", target_temperature=0.1)
    with pytest.raises(ValueError, match="horizon_mask"):
        GrMPNImitationLoss(_net(2), target="demo", horizon_mask=True)
    with pytest.raises(ValueError, match="'expert', 'optimal' or 'demo'"):
        GrMPNImitationLoss(_net(2), target="routes")
    with pytest.raises(KeyError, match="from_paths"):
        GrMPNImitationLoss(_net(2), target="demo", deep_supervision=False)(_triangle(expert=False))


def _swamp_batch(seed: int, num: int, n: int = 14):
    """Random geometric graphs whose nodes are swamp (x = 1) or dry (x = 0); the expert pays 4x to enter a
    swamp. Recorded routes: the expert's from every node; the given cost is the length."""
    rng = np.random.default_rng(seed)
    graphs = []
    for _ in range(num):
        g = random_graph(rng, n, k=4)
        swamp = torch.as_tensor(rng.random(n) < 0.4)
        swamp[g.get(K.GOAL)] = False
        head = torch.gather(swamp[None].expand(n, -1), 1, g.get(K.NBR)[0])
        g.set(K.EXPERT_COST, (g.get(K.EDGE_COST)[0] * (1 + 3 * head.float()) * g.get(K.NBR_MASK)[0])[None])
        g.set(K.NODE_X, swamp.float()[None, :, None])
        labelled = tg.graphs.with_expert(g.clone())
        routes = [tg.graphs.shortest_path(labelled, s) for s in range(n) if s != int(g.get(K.GOAL))]
        graphs.append(tg.graphs.from_paths(g, [r for r in routes if r is not None]))
    return tg.graphs.stack(graphs)


def test_a_planner_trained_on_routes_alone_learns_the_moves(one_thread):
    torch.manual_seed(0)
    train, test = _swamp_batch(0, 48), _swamp_batch(1, 16)
    train = train.exclude(K.EXPERT_COST)  # nothing but the graph, x and the routes
    net = tg.modules.BellmanGrMPN(hidden=16, steps=14, node_features=1, feature_inputs="node", cost_init="random")
    before = tg.metrics.route_match(net, test)["move_match"]
    fit(GrMPNImitationLoss(net, target="demo", deep_supervision=False), train, updates=150, batch=8, lr=1e-2)
    after = tg.metrics.route_match(net, test)
    given = test.exclude(K.EXPERT_COST)  # Dijkstra on the given cost (the lengths)
    q = tg.graphs.cost_through_slots(given.get(K.EDGE_COST), given.get(K.NBR), given.get(K.NBR_MASK),
                                     tg.graphs.cost_to_go(given))
    naive = tg.metrics.route_match(-q.float(), test)
    assert after["move_match"] > 0.9 and after["move_match"] > naive["move_match"] + 0.05, (before, after, naive)
    # and it plans in the expert's cost, which it never saw
    m = tg.metrics.evaluate(net, test, threshold=0.1)
    assert m["succ"] > 0.9 and not math.isnan(m["acc"])
