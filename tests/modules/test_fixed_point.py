"""GrMPN-BF's fixed point solved at once (Dijkstra on its learned costs) against the iteration it replaces."""
from __future__ import annotations

import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K

from tests.modules.conftest import lattice_batch, random_batch
from tests.zero_costs import tie_batch


def _both(net, gb):
    with torch.no_grad():
        solved = net(gb.clone(), steps="auto", history=False)
        solved_steps = net.last_steps
        iterated = net(gb.clone(), steps="auto", history=True)  # history=True: the iteration runs
    return solved, solved_steps, iterated, net.last_steps


def test_the_solved_fixed_point_is_the_iterations_and_its_greedy_policy_reaches_the_goal():
    torch.manual_seed(0)
    net = tg.modules.BellmanGrMPN(cost_init="random")
    for gb in (random_batch(0, 4, n=30), lattice_batch(1, 3, size=9)):
        solved, steps, iterated, it_steps = _both(net, gb)
        torch.testing.assert_close(solved["value"], iterated["value"], rtol=1e-5, atol=1e-5)
        assert 1 <= steps <= it_steps + 1 and it_steps <= steps + 1  # the tree depth, give or take a tie
        m = tg.metrics.evaluate(solved["logits"], gb, threshold=0.0)
        # the learned costs are random, so moves need not be the expert's, but every walk arrives
        assert m["gppn_succ"] == 1.0 and m["loops"] == 0.0
        # the same greedy moves as the iteration wherever the iteration's best move is not tied
        lg = iterated["logits"]
        top2 = lg.topk(2, -1).values
        clear = (top2[..., 0] - top2[..., 1] > 1e-3) & torch.isfinite(top2[..., 1])
        assert torch.equal(solved["logits"].argmax(-1)[clear], lg.argmax(-1)[clear])


def test_on_graphs_full_of_zero_costs_and_twin_points_the_solved_policy_never_circles():
    net = tg.load_pretrained("grmpn-bf-general")
    for gb in (tie_batch("irregular", {"num_nodes": 60, "kind": "sparse"}, 3, 5, "split"),
               tie_batch("prm2d", {"num_nodes": 80}, 2, 6, "zero")):
        with torch.no_grad():
            logits = net(gb.clone(), steps="auto", history=False)["logits"]
        m = tg.metrics.evaluate(logits, gb, threshold=0.1)
        assert m["loops"] == 0.0 and m["succ"] == 1.0


def test_training_and_per_step_outputs_still_iterate():
    net = tg.modules.BellmanGrMPN()
    gb = random_batch(2, 2, n=12)
    out = net(gb.clone(), steps="auto", history=False)  # with gradient: the iteration, differentiable
    assert out["value"].requires_grad
    with torch.no_grad():
        assert net(gb.clone(), steps="auto")["values"].shape[1] == net.last_steps  # history wants every step
