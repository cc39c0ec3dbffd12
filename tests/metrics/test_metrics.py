"""Metrics equal hand-computed values on small hand-built graphs (issue 2, "Must show")."""
import math

import numpy as np
import pytest
import torch
from tensordict.nn import TensorDictModule

import torchrl_grmpn as tg
from torchrl_grmpn.data.collate import collate
from torchrl_grmpn.domains.maze import maze
from torchrl_grmpn.graphs import keys as K

NINF = float("-inf")


def graph_a():
    """Goal 4; d = [2, 1, 2, 1, 0]. Slots: 0:[1, 4]  1:[4]  2:[3, 4]  3:[2, 4]."""
    edges = [[0, 1], [1, 4], [0, 4], [2, 3], [3, 2], [3, 4], [2, 4]]
    return tg.graphs.from_edge_list(edges, cost=[1.0, 1.0, 5.0, 1.0, 1.0, 1.0, 10.0], goal=4)


# node 0 -> 4 directly (excess 3), node 1 optimal, node 2 -> 3 (optimal), node 3 -> 2 (loops 2 <-> 3)
LOGITS_A = torch.tensor([[[0.0, 1.0], [1.0, NINF], [1.0, 0.0], [1.0, 0.0], [NINF, NINF]]])


def test_hand_computed_threshold_3():
    m = tg.metrics.evaluate(LOGITS_A, graph_a(), threshold=3.0, max_steps=20)
    assert m["num_nodes"] == 4 and m["num_starts"] == 4
    assert m["acc"] == 0.5  # nodes 1 and 2
    assert m["succ"] == 0.5  # starts 0 (excess 3 <= 3) and 1
    assert m["diff_gvin"] == 1.5  # (3 + 0) / 2
    # failed starts 2 and 3 are abandoned when the walked excess first passes 3: both at 4
    assert m["diff_grmpn"] == 5.5  # (3 + 0 + 4 + 4) / 2
    assert m["diff"] == m["diff_grmpn"]
    assert m["opt"] == 0.25  # only start 1 is at optimal cost
    assert m["gppn_succ"] == 0.5


def test_hand_computed_threshold_below_excess():
    m = tg.metrics.evaluate(LOGITS_A, graph_a(), convention="gvin", threshold=2.9, max_steps=20)
    assert m["succ"] == 0.25  # start 0 now fails (excess 3 > 2.9)
    assert m["diff_gvin"] == 0.0 and m["diff"] == 0.0
    # failures: start 0 abandoned at excess 3, start 3 at 3 (walked 4 - 1), start 2 at 3 (walked 5 - 2)
    assert m["diff_grmpn"] == 9.0
    assert m["gppn_succ"] == 0.5  # GPPN's success ignores the threshold


def test_step_cap_failure_contributes_its_walked_excess():
    # with 5 steps start 2 walks 2-3-2-3-2-3 = 5 (excess 3, not past 3): contributes 3
    m = tg.metrics.evaluate(LOGITS_A, graph_a(), threshold=3.0, max_steps=5)
    assert m["diff_grmpn"] == (3 + 0 + 3 + 4) / 2


def test_stuck_rollout_fails():
    logits = LOGITS_A.clone()
    logits[0, 1] = NINF  # node 1 has no usable slot
    m = tg.metrics.evaluate(logits, graph_a(), max_steps=20)
    roll = tg.metrics.greedy_rollout(logits, graph_a(), max_steps=20)
    assert not roll["reached"][0, 1]
    assert m["succ"] == 0.25 and m["acc"] == 0.25


def test_pooled_over_nodes_not_mean_of_means():
    b = tg.graphs.from_edge_list([[0, 1]], cost=[1.0], goal=1)
    gb = tg.graphs.stack([graph_a(), b])
    logits = torch.full((2, 5, 2), NINF)
    logits[0] = LOGITS_A[0]
    logits[1, 0, 0] = 0.0
    m = tg.metrics.evaluate(logits, gb, max_steps=20)
    assert m["acc"] == 3 / 5  # a mean of per-graph means would be 0.75
    assert m["succ"] == 3 / 5
    assert m["diff_grmpn"] == 11 / 3


def test_values_are_turned_into_neighbour_logits():
    # with unit costs, the values -d make the neighbour-value policy optimal everywhere
    edges = [[0, 1], [1, 4], [0, 2], [2, 3], [3, 2], [3, 4], [2, 4]]
    g = tg.graphs.from_edge_list(edges, num_nodes=6, cost=[1.0] * 7, goal=4)
    values = -tg.graphs.cost_to_go(g).float()
    values[~torch.isfinite(values)] = -100.0
    assert values_to_logits_ok(values, g)
    m = tg.metrics.evaluate(values, g)
    assert m["num_starts"] == 4
    assert m["acc"] == 1.0 and m["succ"] == 1.0 and m["opt"] == 1.0
    assert m["diff_grmpn"] == 0.0 and m["diff_gvin"] == 0.0


def values_to_logits_ok(values, g):
    logits = tg.metrics.values_to_logits(values, g)
    expected = torch.where(g.get(K.NBR_MASK), values[0][g.get(K.NBR)], torch.tensor(NINF))
    return torch.equal(logits, expected)


def test_neighbour_values_ignore_edge_costs():
    # the paper's action rule scores a slot by the neighbour's value only: node 0 prefers the goal
    values = -tg.graphs.cost_to_go(graph_a()).float()
    m = tg.metrics.evaluate(values, graph_a())
    assert m["acc"] == 0.5  # node 0 (jumps to the goal at cost 5) and node 2 (same, cost 10) are wrong
    assert m["succ"] == 0.75  # start 2 fails: 10 - 2 = 8 > 3
    assert m["diff_gvin"] == 1.0  # (3 + 0 + 0) / 3
    assert m["diff_grmpn"] == pytest.approx((3 + 0 + 0 + 8) / 3)


def test_policy_callable_without_expert_keys():
    g = tg.graphs.with_expert(graph_a())
    seen = {}

    def logits_fn(nbr):
        return LOGITS_A.expand(nbr.shape)

    module = TensorDictModule(logits_fn, in_keys=[K.NBR], out_keys=[K.LOGITS])

    def policy(td, **kw):
        seen["keys"] = set(td.keys())
        seen["kw"] = kw
        return module(td)

    m = tg.metrics.evaluate(policy, g, max_steps=20, steps=7)
    assert "expert" not in seen["keys"] and seen["kw"] == {"steps": 7}
    assert m["acc"] == 0.5 and m["diff_grmpn"] == 5.5


def test_demo_nodes_option():
    g = graph_a()
    g.set(K.DEMO_MASK, torch.tensor([[True, False, False, True, True]]))
    m = tg.metrics.evaluate(LOGITS_A, g, nodes="demo", max_steps=20)
    assert m["num_nodes"] == 2 and m["acc"] == 0.0  # nodes 0 and 3 are both wrong; goal not counted
    assert m["num_starts"] == 4  # rollouts still start everywhere
    with pytest.raises(ValueError, match="needs the"):
        tg.metrics.evaluate(LOGITS_A, graph_a(), nodes="demo")


def test_demo_starts_option_rolls_out_from_the_demonstration_path_only():
    g = graph_a()
    g.set(K.DEMO_MASK, torch.tensor([[True, True, False, False, True]]))  # the path 0 -> 1 -> 4
    m = tg.metrics.evaluate(LOGITS_A, g, nodes="demo", starts="demo", threshold=3.0, max_steps=20)
    assert m["num_nodes"] == 2 and m["acc"] == 0.5  # node 1 right, node 0 wrong
    assert m["num_starts"] == 2 and m["succ"] == 1.0  # start 0: excess 3 <= 3; start 1: optimal
    assert m["diff_gvin"] == 1.5 and m["diff_grmpn"] == 1.5 and m["opt"] == 0.5
    every = tg.metrics.evaluate(LOGITS_A, g, nodes="demo", threshold=3.0, max_steps=20)
    assert every["acc"] == m["acc"] and every["num_starts"] == 4 and every["succ"] == 0.5
    roll = tg.metrics.greedy_rollout(LOGITS_A, g, starts=g.get(K.DEMO_MASK), max_steps=20)
    assert roll["start"].tolist() == [[True, True, False, False, False]]  # the goal never starts
    with pytest.raises(ValueError, match="needs the"):
        tg.metrics.evaluate(LOGITS_A, graph_a(), starts="demo")
    with pytest.raises(ValueError, match="starts must be 'all' or 'demo'"):
        tg.metrics.evaluate(LOGITS_A, g, starts="path")
    with pytest.raises(TypeError, match="starts must be a bool tensor"):
        tg.metrics.greedy_rollout(LOGITS_A, g, starts=torch.ones(1, 5))
    with pytest.raises(ValueError, match=r"starts must have shape \(1, 5\)"):
        tg.metrics.greedy_rollout(LOGITS_A, g, starts=torch.ones(1, 4, dtype=torch.bool))


def test_ties_count_as_correct_and_unreachable_nodes_are_skipped():
    g = tg.graphs.from_edge_list([[0, 1], [0, 2], [1, 3], [2, 3], [4, 0]], num_nodes=6,
                                 cost=[1.0, 1.0, 1.0, 1.0, 1.0], goal=3)
    logits = torch.tensor([[[0.0, 1.0], [0.0, NINF], [0.0, NINF], [NINF, NINF], [0.0, NINF], [NINF, NINF]]])
    m = tg.metrics.evaluate(logits, g)
    assert m["acc"] == 1.0 and m["num_nodes"] == 4  # node 5 cannot reach the goal
    assert m["num_starts"] == 4


def test_bad_arguments():
    with pytest.raises(ValueError, match="convention must be one of"):
        tg.metrics.evaluate(LOGITS_A, graph_a(), convention="mean")
    with pytest.raises(ValueError, match="logits must have shape"):
        tg.metrics.evaluate(torch.zeros(1, 5, 3), graph_a())
    with pytest.raises(TypeError, match="policy_or_logits must be a callable"):
        tg.metrics.evaluate(3, graph_a())
    with pytest.raises(ValueError, match="threshold must be a number"):
        tg.metrics.evaluate(LOGITS_A, graph_a(), threshold=-1.0)


def test_no_success_gives_nan_diff():
    logits = LOGITS_A.clone()
    logits[0, :4] = NINF
    m = tg.metrics.evaluate(logits, graph_a())
    assert m["succ"] == 0.0 and math.isnan(m["diff"]) and math.isnan(m["diff_gvin"])


def test_grmpn_code_rule_counts_the_step_that_reaches_the_goal():
    # start 0 takes the 5.0 edge straight to the goal (d = 2): excess 3 on arrival, -2 before the step
    strict = tg.metrics.evaluate(LOGITS_A, graph_a(), threshold=2.9, max_steps=20)
    assert strict["succ"] == 0.25  # start 1 only
    assert strict["succ_grmpn"] == 0.5  # the original code also counts start 0
    roll = tg.metrics.greedy_rollout(LOGITS_A, graph_a(), threshold=2.9, max_steps=20)
    assert roll["reached_open"].tolist() == [[True, True, False, False, False]]
    # at threshold 0 both still count: the excess walked before their last step is -2 and -1
    assert tg.metrics.evaluate(LOGITS_A, graph_a(), threshold=0.0, max_steps=20)["succ_grmpn"] == 0.5
    never = tg.metrics.greedy_rollout(LOGITS_A, graph_a(), threshold=-3.0, max_steps=20)
    assert not never["reached_open"].any() and never["reached"][0, :2].all()


def test_grmpn_code_rule_equals_succ_on_unit_cost_lattices():
    # random policies on GPPN mazes (every move costs 1): the two rules agree at integer thresholds
    samples = [maze(np.random.default_rng(i), size=8, cost="gppn") for i in range(4)]
    gb = collate(samples)
    logits = torch.randn(gb.get(K.NBR).shape, generator=torch.Generator().manual_seed(0))
    for tau in (1.0, 3.0, 6.0):
        m = tg.metrics.evaluate(logits, gb, threshold=tau)
        assert 0 < m["succ"] < 1 and m["succ_grmpn"] == m["succ"]
    # with VIN's sqrt(2) diagonals the code's rule can count more
    vin = collate([maze(np.random.default_rng(i), size=8, cost="vin") for i in range(4)])
    m = tg.metrics.evaluate(logits, vin, threshold=3.0)
    assert m["succ_grmpn"] >= m["succ"]


def test_a_percentage_threshold_is_a_share_of_each_starts_optimal_cost():
    # 0 -> 2 costs 10 directly (optimal 10 via 1: 5 + 5) ... the walk 0 -> 2 pays 10.5, 5% over the optimum
    g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[5.0, 5.0, 10.5], goal=2)
    direct = torch.tensor([[[0.0, 1.0], [1.0, 0.0], [0.0, 0.0]]])  # node 0 takes slot 1: straight to the goal
    assert tg.metrics.evaluate(direct, g, threshold="5%")["succ"] == 1.0  # 0.5 excess <= 5% of 10
    assert tg.metrics.evaluate(direct, g, threshold="4%")["succ"] == 0.5  # 0.5 > 0.4
    assert tg.metrics.evaluate(direct, g, threshold=0.4)["succ"] == 0.5  # the same in absolute units
    for bad in ("5", "x%", "-1%", -0.1):
        with pytest.raises(ValueError, match="threshold"):
            tg.metrics.evaluate(direct, g, threshold=bad)


def test_acc_without_near_ties_hand_computed():
    """Goal 3. Node 0: through 1 costs 2, through 2 costs 2.01 (a near-tie, the planner takes it: wrong);
    node 1 and node 2 have one move each (no runner-up: clear, both right). Acc 2/3, without near-ties 2/2."""
    g = tg.graphs.from_edge_list([[0, 1], [0, 2], [1, 3], [2, 3]], cost=[1.0, 1.01, 1.0, 1.0], goal=3)
    logits = torch.tensor([[[0.0, 1.0], [1.0, NINF], [1.0, NINF], [NINF, NINF]]])
    m = tg.metrics.evaluate(logits, g, threshold=0.1)
    assert m["acc"] == pytest.approx(2 / 3) and m["acc_clear"] == 1.0 and m["clear_share"] == pytest.approx(2 / 3)
    assert m["succ"] == 1.0  # the runner-up is 0.01 worse: within the threshold
    gap = tg.metrics.runner_up_gap(g)[0]
    assert gap[0].item() == pytest.approx(0.005) and math.isinf(gap[1].item()) and math.isinf(gap[2].item())
    # a 10% runner-up is no near-tie: the wrong move now counts in both
    far = tg.graphs.from_edge_list([[0, 1], [0, 2], [1, 3], [2, 3]], cost=[1.0, 1.2, 1.0, 1.0], goal=3)
    m = tg.metrics.evaluate(logits, far, threshold=0.1)
    assert m["acc"] == m["acc_clear"] == pytest.approx(2 / 3) and m["clear_share"] == 1.0
