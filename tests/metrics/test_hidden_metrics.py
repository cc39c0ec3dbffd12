"""Metrics in the expert's cost (hand-computed where it disagrees with edge_cost) and against recorded routes."""
from __future__ import annotations

import math

import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from tests.modules.conftest import random_batch


def _triangle(expert: bool):
    """0 -> 1 -> 2 and 0 -> 2, every given cost 1; the expert pays 5 on the direct edge."""
    kw = {"expert_cost": [1.0, 1.0, 5.0]} if expert else {}
    return tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 1.0], goal=2, **kw)


# values of Dijkstra on the given cost (d = [1, 1, 0]): node 0 goes straight to the goal
NAIVE = torch.tensor([[-1.0, -1.0, 0.0]])
# slot logits of the expert (d = [2, 1, 0]): node 0 (slots to 1, 2) goes through node 1
EXPERT = torch.tensor([[[1.0, 0.0], [0.0, -math.inf], [-math.inf, -math.inf]]])


def test_evaluate_scores_in_the_expert_cost():
    g = _triangle(expert=True)
    naive = tg.metrics.evaluate(NAIVE, g, threshold=1.0)
    # node 0: the direct move costs 5 for the expert, d(0) = 2: excess 3 > 1, a failure; node 1: optimal
    assert naive["acc"] == 0.5 and naive["succ"] == 0.5 and naive["opt"] == 0.5
    assert naive["diff_gvin"] == 0.0 and naive["diff_grmpn"] == 3.0  # f_0 = 5 - 2 at the step that exceeds 1
    assert naive["gppn_succ"] == 1.0
    best = tg.metrics.evaluate(EXPERT, g, threshold=1.0)
    assert best["acc"] == best["succ"] == best["opt"] == 1.0 and best["diff_grmpn"] == 0.0
    # without the hidden cost, the naive planner is the expert
    plain = tg.metrics.evaluate(NAIVE, _triangle(expert=False), threshold=1.0)
    assert plain["acc"] == plain["succ"] == 1.0
    roll = tg.metrics.greedy_rollout(tg.metrics.values_to_logits(NAIVE, g), g)
    assert roll["cost"].tolist() == [[5.0, 1.0, 0.0]] and roll["excess"].tolist() == [[3.0, 0.0, 0.0]]
    hit, counted = tg.metrics.optimal_moves(NAIVE, g)
    assert hit.tolist() == [[False, True, False]] and counted.tolist() == [[True, True, False]]


def test_a_policy_never_sees_the_expert_cost_or_the_demonstrations():
    g = tg.graphs.from_paths(tg.graphs.with_expert(_triangle(expert=True)), [[0, 1, 2]])
    seen = []

    def policy(td):
        seen.append(set(td.keys(include_nested=True, leaves_only=True)))
        td.set("value", NAIVE.clone())
        return td

    tg.metrics.evaluate(policy, g)
    tg.metrics.route_match(policy, g)
    for keys in seen:
        assert not any(isinstance(k, tuple) and k[0] in ("expert", "demo") for k in keys), keys
        assert K.EDGE_COST in keys


def test_without_a_hidden_cost_every_metric_is_as_before():
    gb = random_batch(3, 4)
    torch.manual_seed(0)
    logits = torch.randn(gb.get(K.NBR).shape)
    same = gb.clone()
    same.set(K.EXPERT_COST, gb.get(K.EDGE_COST).clone())
    a, b = tg.metrics.evaluate(logits, gb, threshold=0.1), tg.metrics.evaluate(logits, same, threshold=0.1)
    assert a.keys() == b.keys()
    for k in a:
        assert a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])), k


def _two_routes():
    """Goal 4; routes 0 -> 1 -> 4 and 2 -> 3 -> 4; node 0 also joins 3, node 2 also joins 1."""
    g = tg.graphs.from_edge_list([[0, 1], [1, 4], [2, 3], [3, 4], [0, 3], [2, 1]], cost=[1.0] * 6, goal=4)
    return tg.graphs.from_paths(g, [[0, 1, 4], [2, 3, 4]])


def test_route_match_on_a_hand_computed_case():
    g = _two_routes()
    # greedy: 0 -> 3 (off the route), 1 -> 4, 2 -> 3, 3 -> 4: moves matched 3 of 4
    values = torch.tensor([[0.0, -1.0, 0.0, 0.0, 1.0]])
    m = tg.metrics.route_match(values, g)
    assert m["num_moves"] == 4 and m["num_routes"] == 2
    assert m["move_match"] == 0.75
    # route 0-1-4 vs walk 0-3-4: nodes {0, 4} of 3, edges none of 2; route 2-3-4: all of 3 nodes, 2 edges
    assert m["node_overlap"] == pytest.approx(5 / 6) and m["edge_overlap"] == 0.5
    assert m["reached"] == 1.0
    # a policy that stops at node 1 (no legal slot: all -inf) and never reaches the goal from route 0
    logits = tg.metrics.values_to_logits(values, g)
    logits[0, 0] = torch.tensor([0.0, -math.inf])  # 0 -> 1 now
    logits[0, 1] = -math.inf
    m = tg.metrics.route_match(logits, g)
    assert m["move_match"] == 0.75 and m["reached"] == 0.5  # 0 -> 1 right, 1 stuck
    assert m["node_overlap"] == pytest.approx(5 / 6) and m["edge_overlap"] == pytest.approx(3 / 4)
    # max_steps caps the walk
    assert tg.metrics.route_match(values, g, max_steps=1)["reached"] == 0.0


def test_route_match_needs_routes():
    with pytest.raises(ValueError, match=r"\('demo', 'next'\)"):
        tg.metrics.route_match(NAIVE, _triangle(expert=False))


def test_runner_up_gap_is_in_the_expert_cost():
    # given costs tie node 0's two moves (2 against 2: gap 0); the expert's do not (2 against 5: gap 1.5)
    g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 2.0], goal=2, expert_cost=[1.0, 1.0, 5.0])
    assert tg.metrics.runner_up_gap(g)[0, 0].item() == pytest.approx(1.5)
    assert tg.metrics.runner_up_gap(g.exclude(K.EXPERT_COST))[0, 0].item() == 0.0
