"""The loop repair (issue 39): a learned planner's greedy walk that circles across zero-cost edges or
duplicate points is sent to the goal, and no node whose walk already arrived changes its move."""
from __future__ import annotations

import math

import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.hops import fewest_hops, policy_cost, policy_loops
from torchrl_grmpn.modules.anytime import repair_loops
from tests.fuzzing import fuzz_settings, graph_batches, runs
from tests.zero_costs import hand_built_loop, tie_batch


def _arrives(gb, logits):
    nbr, mask, goal = gb.get(K.NBR), gb.get(K.NBR_MASK), gb.get(K.GOAL)
    return torch.isfinite(policy_cost(nbr, mask, gb.get(K.EDGE_COST), goal, logits.argmax(-1)))


def _repair(gb, logits):
    return repair_loops(gb.get(K.NBR), gb.get(K.NBR_MASK), gb.get(K.GOAL), logits)


def _circling_logits(gb):
    """Learned-style logits on the hand-built graph: 0 -> 1, and 1 <-> 2 across the zero-length edge."""
    nbr, mask = gb.get(K.NBR), gb.get(K.NBR_MASK)
    want = {0: 1, 1: 2, 2: 1}
    logits = torch.randn(nbr.shape, generator=torch.Generator().manual_seed(0))
    for i, j in want.items():
        logits[0, i, (nbr[0, i] == j) & mask[0, i]] = 5.0
    return logits.masked_fill(~mask, -math.inf)


def test_the_repair_sends_a_circling_learned_policy_to_the_goal_and_changes_only_circling_nodes():
    gb = hand_built_loop()
    logits = _circling_logits(gb)
    nbr, mask, goal = gb.get(K.NBR), gb.get(K.NBR_MASK), gb.get(K.GOAL)
    looped, on_cycle = policy_loops(nbr, mask, goal, logits.argmax(-1))
    assert looped[0, :3].all() and on_cycle[0].tolist() == [False, True, True, False]
    fixed = _repair(gb, logits)
    assert _arrives(gb, fixed)[0].all() and not policy_loops(nbr, mask, goal, fixed.argmax(-1))[0].any()
    assert tg.metrics.greedy_rollout(fixed, gb)["reached"][0, :3].all()
    # only the cycle's nodes changed (the tail 0 -> 1 follows), each by one slot raised one ulp above its max
    changed = (fixed != logits) & mask
    assert changed.sum(-1).tolist() == [[0, 1, 1, 0]]
    top = logits.max(-1).values
    assert torch.equal(fixed[changed], torch.nextafter(top, torch.full_like(top, math.inf))[changed.any(-1)])
    assert torch.equal(fixed.argmax(-1)[0, 0], logits.argmax(-1)[0, 0])


def test_nodes_whose_walk_arrives_keep_their_logits_their_gradient_and_so_their_acc():
    gb = tie_batch("maze", {"size": 8}, 3, 5, "split")
    nbr, mask = gb.get(K.NBR), gb.get(K.NBR_MASK)
    torch.manual_seed(1)
    logits = torch.randn(nbr.shape).masked_fill(~mask, -math.inf).requires_grad_()
    before = _arrives(gb, logits.detach())
    assert not before[gb.get(K.NODE_MASK)].all()  # random moves circle somewhere
    fixed = _repair(gb, logits)
    assert torch.equal(fixed[before], logits[before])
    hit0, counted = tg.metrics.optimal_moves(logits.detach(), gb)
    hit1, _ = tg.metrics.optimal_moves(fixed.detach(), gb)
    assert torch.equal(hit0[before & counted], hit1[before & counted])
    reach = torch.isfinite(fewest_hops(nbr, mask, gb.get(K.NODE_MASK), gb.get(K.GOAL)))
    assert _arrives(gb, fixed.detach())[reach].all()
    fixed[before].sum().backward()
    assert (logits.grad[before] == 1).all()


@pytest.mark.parametrize("examples", runs(150))
def test_after_the_repair_no_walk_circles_on_any_graph_where_the_goal_is_reachable(examples):
    """For any non-negative costs and any logits: after the repair every node that can reach the goal does,
    no walk circles there, and the nodes whose walk arrived before keep their logits exactly."""

    @fuzz_settings(examples)
    @given(graph_batches(max_graphs=3, max_nodes=9, max_dim=2), st.integers(0, 2 ** 16), st.booleans())
    def prop(case, seed, ties):
        _, gb = case
        nbr, mask, goal = gb.get(K.NBR), gb.get(K.NBR_MASK), gb.get(K.GOAL)
        g = torch.Generator().manual_seed(seed)
        logits = torch.randn(nbr.shape, generator=g)
        if ties:  # few distinct values: exact ties everywhere
            logits = logits.round()
        logits = logits.masked_fill(~mask, -math.inf)
        before = _arrives(gb, logits)
        fixed = _repair(gb, logits)
        reach = torch.isfinite(fewest_hops(nbr, mask, gb.get(K.NODE_MASK), goal))
        looped, _ = policy_loops(nbr, mask, goal, fixed.argmax(-1))
        assert not looped[reach].any() and _arrives(gb, fixed)[reach].all()
        assert torch.equal(fixed[before], logits[before])
        assert torch.equal(fixed.argmax(-1)[before], logits.argmax(-1)[before])

    prop()


def test_planners_repair_on_request_with_and_without_anytime_and_the_repair_is_a_post_process():
    gb = tie_batch("maze", {"size": 8}, 2, 7, "split")
    torch.manual_seed(0)
    net = tg.modules.GrMPN(variant="gn", hidden=8, steps=3).eval()
    reach = torch.isfinite(fewest_hops(gb.get(K.NBR), gb.get(K.NBR_MASK), gb.get(K.NODE_MASK), gb.get(K.GOAL)))
    with torch.no_grad():
        raw = net(gb.clone(), anytime=False)[K.LOGITS]
        kept = net(gb.clone(), anytime=True)[K.LOGITS]
        outs = {a: net(gb.clone(), anytime=a, repair_loops=True) for a in (False, True)}
    assert not _arrives(gb, raw)[reach].all() and not _arrives(gb, kept)[reach].all()  # off by default
    for out in outs.values():
        assert all(_arrives(gb, lg)[reach].all() for lg in out[K.STEP_LOGITS].unbind(1))
        assert torch.equal(out[K.LOGITS], out[K.STEP_LOGITS][:, -1])
    # a post-process: the same steps, and the unrepaired outputs wherever the walk arrived
    with torch.no_grad():
        out, plain = (net(gb.clone(), steps="auto", anytime=True, repair_loops=True),
                      net(gb.clone(), steps="auto", anytime=True))
    arrived = _arrives(gb, plain[K.LOGITS])
    assert out[K.STEP_LOGITS].shape == plain[K.STEP_LOGITS].shape and not arrived[reach].all()
    assert torch.equal(out[K.LOGITS][arrived], plain[K.LOGITS][arrived])
    assert torch.equal(out[K.VALUE], plain[K.VALUE])
    with pytest.raises(TypeError, match="repair_loops"):
        net(gb.clone(), repair_loops="yes")


@pytest.mark.parametrize("name,generator,params,anytime", [
    ("grmpn-general", "maze", {"size": 16}, True), ("grmpn-gn-maze16", "maze", {"size": 16}, False),
    ("grmpn-gat-prm2d", "irregular", {"num_nodes": 100, "kind": "sparse"}, True)])
def test_shipped_learned_planners_reach_the_goal_on_tie_graphs_with_the_repair(name, generator, params, anytime):
    """Issue 39's must-show for the learned planners: with ``repair_loops=True`` the greedy walk at
    ``steps="auto"`` reaches the goal from every node that can reach it; Acc over the nodes whose walk
    arrived without the repair is unchanged."""
    gb = tie_batch(generator, params, 4, 21, "split")
    net = tg.load_pretrained(name)
    with torch.no_grad():
        plain = net(gb.clone(), steps="auto", anytime=anytime)[K.LOGITS]
        fixed = net(gb.clone(), steps="auto", anytime=anytime, repair_loops=True)[K.LOGITS]
    reach = torch.isfinite(fewest_hops(gb.get(K.NBR), gb.get(K.NBR_MASK), gb.get(K.NODE_MASK), gb.get(K.GOAL)))
    before = _arrives(gb, plain)
    assert not before[reach].all() and _arrives(gb, fixed)[reach].all()
    assert tg.metrics.evaluate(fixed, gb, threshold=3.0)["loops"] == 0.0
    hit0, counted = tg.metrics.optimal_moves(plain, gb)
    hit1, _ = tg.metrics.optimal_moves(fixed, gb)
    assert torch.equal(hit0[before & counted], hit1[before & counted])
