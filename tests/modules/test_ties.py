"""Zero-cost edges, duplicate points and exact ties: planners stay finite, GrMPN-BF's greedy policy never
circles, Acc and Succ say what they do with ties, and the user-facing walks never return a circle."""
from __future__ import annotations

import logging

import networkx as nx
import numpy as np
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.hops import fewest_hops, policy_cost, policy_loops
from torchrl_grmpn.planning.graph import plan
from tests.fuzzing import fuzz_settings, graph_batches, runs
from tests.modules.test_fuzz_planners import GRAPH_PLANNERS
from tests.zero_costs import greedy_loops, hand_built_loop, tie_batch

#: the tie test sets: domain graphs with twins at one position (``split``) or zero-cost edges (``zero``)
TIE_SETS = {"maze-split": ("maze", {"size": 8}, 3, 1, "split", 3.0),
            "sparse-split": ("irregular", {"num_nodes": 40, "kind": "sparse"}, 3, 2, "split", 0.1),
            "prm-zero": ("prm2d", {"num_nodes": 80}, 2, 3, "zero", 0.1)}
_BATCHES: dict = {}


def _tie_batch(name):
    if name not in _BATCHES:
        _BATCHES[name] = tie_batch(*TIE_SETS[name][:5])
    return _BATCHES[name]


def _lowest_slot_logits(gb):
    """The exact Q-values -(c_ij + d(j)) in float32: every tie decided by the lowest slot (the old rule)."""
    through = tg.graphs.cost_through_slots(gb.get(K.EDGE_COST), gb.get(K.NBR), gb.get(K.NBR_MASK),
                                           tg.graphs.cost_to_go(gb))
    return (-through).float().masked_fill(torch.isinf(through), -1e6).masked_fill(~gb.get(K.NBR_MASK), -np.inf)


def _plain_acc(logits, gb):
    """Acc without the tie-cycle rule: the argmax slot is among the optimal ones."""
    dist = tg.graphs.cost_to_go(gb)
    hits, n = tg.metrics.accuracy(logits, tg.graphs.optimal_slots(gb, dist), tg.metrics.counted_nodes(gb, dist))
    return hits / n


def test_the_hand_built_case_loops_under_the_lowest_slot_rule_and_not_under_grmpn_bf():
    gb = hand_built_loop()
    old = _lowest_slot_logits(gb)
    assert greedy_loops(old, gb)[0, [1, 2]].all()  # 1 -> 2 -> 1: both moves optimal
    m_old = tg.metrics.evaluate(old, gb, threshold=0.1)
    assert (_plain_acc(old, gb) == 1.0 and m_old["acc"] == pytest.approx(1 / 3)
            and m_old["loops"] == 1.0)  # 0 walks into it
    for net in (tg.modules.BellmanGrMPN(), tg.load_pretrained("grmpn-bf-general")):
        m = tg.metrics.evaluate(net, gb, threshold=0.1, steps="auto")
        assert m["succ"] == 1.0 and m["loops"] == 0.0 and m["acc"] == 1.0, m


@pytest.mark.parametrize("name", sorted(TIE_SETS))
def test_grmpn_bf_reaches_the_goal_from_every_node_on_tie_graphs(name):
    gb, threshold = _tie_batch(name), TIE_SETS[name][5]
    assert bool((gb.get(K.EDGE_COST)[gb.get(K.NBR_MASK)] == 0).any())
    assert bool(greedy_loops(_lowest_slot_logits(gb), gb).any())  # the old rule circles on these graphs
    torch.manual_seed(0)
    nets = {"given": tg.modules.BellmanGrMPN(pos_dim=2),
            "random": tg.modules.BellmanGrMPN(pos_dim=2, cost_init="random"),
            "shipped": tg.load_pretrained("grmpn-bf-general")}
    for label, net in nets.items():
        with torch.no_grad():
            logits = net(gb.exclude(K.EXPERT), steps="auto")[K.LOGITS]
        m = tg.metrics.evaluate(logits, gb, threshold=threshold)
        assert m["gppn_succ"] == 1.0 and m["loops"] == 0.0, (label, m)  # every node that can reach the goal does
        assert m["acc"] == pytest.approx(_plain_acc(logits, gb)), label  # no optimal move of it closes a cycle
        if label != "random":  # the given costs (and the shipped model's): Dijkstra's plan
            assert m["succ"] == 1.0 and m["opt"] > 0.99, (label, m)


@pytest.mark.parametrize("name", ["grmpn-gat-maze16", "grmpn-gn-maze16"])
def test_shipped_maze_planners_reach_the_goal_on_mazes_with_twins(name):
    """The learned planners' tie rule is the anytime keeper (their default): exact policy costs, so a walk
    that circles (cost inf) gives way to any step's walk that reaches the goal, merges without a zero-cost cycle."""
    gb = tie_batch("maze", {"size": 16}, 4, 21, "split")
    net = tg.load_pretrained(name)
    raw = tg.metrics.evaluate(net, gb, threshold=3.0, steps="auto", anytime=False)
    kept = tg.metrics.evaluate(net, gb, threshold=3.0, steps="auto")
    assert raw["loops"] > 0.0  # without the keeper the walks circle across twins
    assert kept["gppn_succ"] == 1.0 and kept["loops"] == 0.0, kept


def test_the_keeper_keeps_progress_when_a_merge_closes_a_zero_cost_cycle():
    # 0 == 1 at cost 0, both one step from the goal 2; the kept moves go 0 -> 2 and 1 -> 0 -> 2 (cost 1 each)
    nbr = torch.tensor([[[1, 2, 3], [0, 2, 2], [2, 2, 2], [0, 2, 2]]])
    mask = torch.tensor([[[True, True, True], [True, True, False], [False] * 3, [True, True, False]]])
    cost = torch.tensor([[[0.0, 1.0, 1.0], [0.0, 1.0, 0.0], [0.0] * 3, [1.0, 5.0, 0.0]]])
    keeper = tg.modules.anytime.AnytimeKeeper(nbr, mask, cost, torch.tensor([2]))
    first = torch.tensor([[[0.0, 1.0, 0.0], [1.0, 0.0, -9.0], [0.0] * 3, [0.0, 1.0, -9.0]]])  # 3 -> 2 at 5
    keeper.update(torch.zeros(1, 4), first)
    # the proposal: 0 -> 1 (cost 0 + 1 via 1 -> 2 proposed), 1 -> 2, 3 -> 0: merged, 0 -> 1 -> 0 would circle
    second = torch.tensor([[[1.0, 0.0, 0.0], [0.0, 1.0, -9.0], [0.0] * 3, [1.0, 0.0, -9.0]]])
    _, logits, improved = keeper.update(torch.zeros(1, 4), second)
    assert improved and keeper.cost.tolist() == [[1.0, 1.0, 0.0, 2.0]]  # 3's progress is kept
    assert not policy_loops(nbr, mask, torch.tensor([2]), logits.argmax(-1))[0].any()


def test_units_survive_zero_and_denormal_mean_costs():
    tiny = tg.graphs.from_edge_list([[0, 0], [0, 2], [1, 3]], 4, cost=[0.0, 1.2e-38, 0.0],
                                    pos=[[0.0], [0.0], [1.0], [1.0]], goal=0, directed=False)
    zero = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[0.0, 0.0], pos=[[0.0], [0.0], [0.0]], goal=2,
                                    directed=False)
    for gb in (tiny, zero):
        unit = tg.modules.ops.mean_edge_cost(gb.get(K.EDGE_COST), gb.get(K.NBR_MASK))
        assert torch.isfinite(unit).all() and (unit >= tg.modules.ops.MIN_UNIT).all()
        for name, make in GRAPH_PLANNERS.items():
            torch.manual_seed(0)
            with torch.no_grad():
                out = make(1)(gb.clone())
            assert torch.isfinite(out["logits"][gb.get(K.NBR_MASK)]).all(), name
            assert torch.isfinite(out["value"][gb.get(K.NODE_MASK)]).all(), name
        scaled = tg.modules.GrMPN(variant="gn", hidden=8, steps=3, pos_dim=1, length_scale="edge")
        assert torch.isfinite(scaled(gb.clone())["logits"][gb.get(K.NBR_MASK)]).all()


@pytest.mark.parametrize("examples", runs(150))
def test_grmpn_bf_greedy_policy_is_acyclic_at_its_fixed_point(examples):
    """For any non-negative costs (zeros, exact ties, denormals), GrMPN-BF's greedy walk at its fixed point
    never circles and reaches the goal from every node that can reach it; so does, after t steps, the walk
    from every node that a path of at most t hops joins to the goal (the nodes Bellman-Ford has reached)."""
    torch.manual_seed(0)
    nets = {d: {init: tg.modules.BellmanGrMPN(hidden=8, pos_dim=d, cost_init=init).eval()
                for init in ("given", "random")}
            for d in (1, 2)}

    @fuzz_settings(examples)
    @given(graph_batches(max_graphs=3, max_nodes=9, max_dim=2), st.sampled_from(["given", "random"]))
    def prop(case, init):
        _, gb = case
        net = nets[gb.get(K.POS).shape[-1]][init]
        nbr, mask, goal = gb.get(K.NBR), gb.get(K.NBR_MASK), gb.get(K.GOAL)
        with torch.no_grad():
            out = net(gb.clone(), steps="auto")
        hops = fewest_hops(nbr, mask, gb.get(K.NODE_MASK), goal)
        for t, lg in enumerate(out[K.STEP_LOGITS].unbind(1), start=1):
            looped, _ = policy_loops(nbr, mask, goal, lg.argmax(-1))
            walk = policy_cost(nbr, mask, gb.get(K.EDGE_COST), goal, lg.argmax(-1))
            assert not looped[hops <= t].any() and torch.isfinite(walk[hops <= t]).all(), t
        # the fixed point: the last step, after every reachable node's hops, so the loop above covered them all
        assert torch.equal(out[K.LOGITS], out[K.STEP_LOGITS][:, -1])
        assert bool((hops[torch.isfinite(hops)] <= out[K.STEP_LOGITS].shape[1]).all())

    prop()


def test_plan_never_returns_a_circling_walk_and_falls_back_only_when_asked(caplog):
    g = nx.Graph()
    g.add_nodes_from([(0, {"pos": (0.0, 0.0)}), (1, {"pos": (1.0, 0.0)}), (2, {"pos": (1.0, 0.0)}),
                      (3, {"pos": (2.0, 0.0)})])
    g.add_weighted_edges_from([(0, 1, 1.0), (1, 2, 0.0), (1, 3, 1.0), (2, 3, 1.0), (0, 2, 1.0)])

    def circling(td, **_):  # a planner whose moves are optimal and tie into 1 -> 2 -> 1
        return td.set(K.LOGITS, _lowest_slot_logits(tg.graphs.with_expert(td.clone())))

    with caplog.at_level(logging.WARNING, logger="torchrl_grmpn.planning.graph"):
        res = plan(circling, g, 0, 3)
    assert res["looped"] and not res["reached"] and res["fallback"] is None
    assert len(set(res["path"])) == len(res["path"])  # stops before the repeat
    assert sum("loops" in r.getMessage() for r in caplog.records) == 1
    back = plan(circling, g, 0, 3, fallback="dijkstra")
    assert back["reached"] and back["looped"] and back["fallback"] == "dijkstra" and back["cost"] == 2.0
    assert back["path"] == back["optimal_path"]
    bf = plan(tg.load_pretrained("grmpn-bf-general"), g, 0, 3, steps="auto")
    assert bf["reached"] and not bf["looped"] and bf["fallback"] is None and bf["excess"] == 0.0
    with pytest.raises(ValueError, match="fallback"):
        plan(circling, g, 0, 3, fallback="astar")
