"""GrMPN-BF: it runs to a fixed point, never gets worse with more steps, starts as Dijkstra on the given costs,
and learns costs that the edge inputs do not give, on graphs 4x larger than its training graphs."""
from __future__ import annotations

import numpy as np
import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from tests.helpers import fit
from tests.modules.conftest import random_batch, random_graph


def test_auto_runs_to_the_fixed_point_and_more_steps_change_nothing():
    torch.manual_seed(0)
    gb = random_batch(0, 4, n=20)
    net = tg.modules.BellmanGrMPN(cost_init="random")
    with torch.no_grad():
        out = net(gb)
        k = net.last_steps
        later = net(gb, steps=k + 25)
    assert 1 < k <= int(gb.get(K.NODE_MASK).sum(-1).max()) + 1
    torch.testing.assert_close(later["value"], out["value"], rtol=0, atol=0)
    torch.testing.assert_close(later["logits"], out["logits"], rtol=0, atol=0)
    values = later["values"]  # every node's value only rises, step after step
    assert (values[:, 1:] >= values[:, :-1]).all()


def test_untrained_it_is_dijkstra_on_the_given_costs():
    torch.manual_seed(0)
    gb = random_batch(1, 6, n=25)
    net = tg.modules.BellmanGrMPN()  # cost_init="given": the learned correction starts at zero
    with torch.no_grad():
        out = net(gb)
    dist, reach = gb.get(K.EXPERT_DIST), torch.isfinite(gb.get(K.EXPERT_DIST)) & gb.get(K.NODE_MASK)
    torch.testing.assert_close(-out["value"][reach], dist[reach].float(), rtol=1e-5, atol=1e-5)
    moving = reach & (gb.get(K.EXPERT_ACTION) >= 0)
    hit = gb.get(K.EXPERT_OPTIMAL).gather(-1, out["logits"].argmax(-1, keepdim=True)).squeeze(-1)
    assert hit[moving].all()
    learned = tg.modules.learned_edge_costs(net, gb)
    mask = gb.get(K.NBR_MASK)
    torch.testing.assert_close(learned[mask], gb.get(K.EDGE_COST)[mask].float(), rtol=1e-5, atol=1e-6)


def _swamp(rng: np.random.Generator, n: int):
    """A random graph whose true cost is the edge's length, times 4 into the right half of the square.

    The edge input is the plain length, so the expert's costs must be learned from the node positions.
    """
    g = random_graph(rng, n)
    pos, nbr, mask = g.get(K.POS)[0], g.get(K.NBR)[0], g.get(K.NBR_MASK)[0]
    swamp = 1.0 + 3.0 * (pos[nbr][..., 0] > 0.5).float()
    g.set(K.EDGE_COST, (g.get(K.EDGE_COST)[0] * swamp).masked_fill(~mask, 0.0).unsqueeze(0))
    true = tg.graphs.with_expert(g.clone())
    g.set(K.EDGE_COST, (true.get(K.EDGE_COST)[0] / swamp).masked_fill(~mask, 0.0).unsqueeze(0))
    g.set("expert", true.get("expert"))
    return g


def test_learns_costs_the_inputs_do_not_give_and_plans_with_them_on_4x_larger_graphs(one_thread):
    from torchrl_grmpn.objectives import GrMPNImitationLoss

    rng = np.random.default_rng(0)
    train = tg.graphs.stack([_swamp(rng, 15) for _ in range(48)])
    test = tg.graphs.stack([_swamp(rng, 60) for _ in range(8)])
    torch.manual_seed(0)
    net = tg.modules.BellmanGrMPN(hidden=16, node_inputs="position", edge_inputs="cost")
    # any optimal move: BELLMAN_LOSS's Boltzmann targets need the true edge costs, which the batch does not hold
    loss_fn = GrMPNImitationLoss(net, nodes="all", target="optimal", deep_supervision=False)

    def acc(steps):  # against the stored (swamp) labels: tg.metrics would relabel from the plain costs
        with torch.no_grad():
            move = net(test.clone(), steps=steps)["logits"].argmax(-1, keepdim=True)
        hit = test.get(K.EXPERT_OPTIMAL).gather(-1, move).squeeze(-1)
        return float(hit[test.get(K.EXPERT_ACTION) >= 0].float().mean())

    before = acc("auto")
    fit(loss_fn, train, 400, 16)
    net.eval()
    with torch.no_grad():
        net(test)
    k = net.last_steps
    after = {s: acc(s) for s in (k, 4 * k)}
    # +0.032 to +0.049 over 400-800 updates and machines: the margin leaves room for float differences
    assert after[k] > before + 0.025, (before, after)  # it learned the swamp, on graphs 4x larger ...
    assert after[4 * k] == after[k]  # ... and more steps change nothing


def test_a_model_that_reads_no_positions_plans_on_graphs_with_any_or_no_coordinates():
    torch.manual_seed(0)
    blind = tg.modules.BellmanGrMPN(edge_inputs="cost", cost_init="random")  # goal flag and edge cost only
    gb = random_batch(3, 2, n=12)
    bare = gb.clone()
    bare.set(K.POS, gb.get(K.POS)[..., :0])  # the same graphs without coordinates
    lifted = gb.clone()
    lifted.set(K.POS, torch.cat([gb.get(K.POS), torch.zeros_like(gb.get(K.POS))], -1))  # in 4-D
    with torch.no_grad():
        ref = blind(gb.clone())["logits"]
        for other in (bare, lifted):
            torch.testing.assert_close(blind(other)["logits"], ref)
    with pytest.raises(ValueError, match="pos_dim=2"):
        tg.modules.BellmanGrMPN()(bare)  # edge_inputs="cost_rel" reads the positions
