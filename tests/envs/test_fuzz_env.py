"""Property-based fuzzing of ``GraphPlanningEnv``: reset and step with arbitrary actions and partial resets.

Properties, on random banks and batch shapes (extra batch dimensions included): a reset puts every
episode on a real node other than the goal that can reach it; a legal action moves to that neighbour
and pays its cost, an in-range padded slot is a no-op, an out-of-range action is a ``ValueError``
naming ``action``; terminated is exactly "at the goal or no out-edge"; a partial reset renews only the
masked episodes.
"""
from __future__ import annotations

import pytest
import torch
from hypothesis import assume, given
from hypothesis import strategies as st

import torchrl_grmpn as tg
from torchrl_grmpn.envs.planning import GraphPlanningEnv
from torchrl_grmpn.graphs import keys as K
from tests.fuzzing import assert_names, fuzz_settings, graph_batches, runs


def _bank(gb):
    """Keep the graphs that have a start (a node other than the goal that reaches it)."""
    gb = tg.graphs.with_expert(gb)
    dist, goal = gb.get(K.EXPERT_DIST), gb.get(K.GOAL)
    N = dist.shape[1]
    ok = (torch.isfinite(dist) & (torch.arange(N) != goal[:, None]) & gb.get(K.NODE_MASK)).any(-1)
    return gb[ok] if ok.any() else None


def _check_state(td, env):
    node, goal = td.get("node"), td.get(K.GOAL)
    node_mask = td.get(K.NODE_MASK)
    assert node_mask.gather(-1, node.unsqueeze(-1)).all()
    assert torch.equal(td.get("action_mask"), torch.gather(
        td.get(K.NBR_MASK), -2, node[..., None, None].expand(*node.shape, 1, env.num_slots)).squeeze(-2))


BATCH_SHAPES = st.sampled_from([(1,), (3,), (2, 3), (1, 2, 2)])


@st.composite
def reset_envs(draw):
    """``(bank, env, shape, td)``: an env on a random bank of graphs that have a start, batch shape
    ``shape`` (extra batch dimensions included), just reset."""
    bank = _bank(draw(graph_batches(max_graphs=3, max_nodes=8, min_nodes=2))[1])
    assume(bank is not None)
    shape = draw(BATCH_SHAPES)
    env = GraphPlanningEnv(bank, batch_size=list(shape), seed=draw(st.integers(0, 2**16)))
    return bank, env, shape, env.reset()


@pytest.mark.parametrize("examples", runs(200))
def test_reset_and_step_with_arbitrary_actions(examples):
    @fuzz_settings(examples)
    @given(reset_envs(), st.data())
    def prop(case, data):
        bank, env, shape, td = case
        Kk = env.num_slots
        dist = bank.get(K.EXPERT_DIST)[td.get("graph_index")]
        node, goal = td.get("node"), td.get(K.GOAL)
        assert (node != goal).all()
        assert torch.isfinite(dist.gather(-1, node.unsqueeze(-1))).all()
        _check_state(td, env)
        for _ in range(data.draw(st.integers(1, 4))):
            action = torch.tensor(data.draw(st.lists(st.integers(0, Kk - 1), min_size=td.numel(),
                                                     max_size=td.numel()))).reshape(shape)
            td.set("action", action)
            before = td.get("node").clone()
            out = env.step(td)["next"]
            legal = td.get("action_mask").gather(-1, action.unsqueeze(-1)).squeeze(-1)
            target = td.get(K.NBR).gather(-2, before[..., None, None].expand(*shape, 1, Kk)).squeeze(-2)
            cost = td.get(K.EDGE_COST).gather(-2, before[..., None, None].expand(*shape, 1, Kk)).squeeze(-2)
            expect = torch.where(legal, target.gather(-1, action.unsqueeze(-1)).squeeze(-1), before)
            assert torch.equal(out.get("node"), expect)
            paid = torch.where(legal, cost.gather(-1, action.unsqueeze(-1)).squeeze(-1), torch.zeros(()))
            assert torch.equal(out.get("reward").squeeze(-1), -paid)
            stuck = ~out.get("action_mask").any(-1)
            assert torch.equal(out.get("terminated").squeeze(-1), (expect == td.get(K.GOAL)) | stuck)
            _check_state(out, env)
            td = out.clone()
            if out.get("done").all():
                break
        # an out-of-range or wrongly typed action is refused by name, before any indexing
        bad = data.draw(st.sampled_from(["big", "negative", "float", "shape"]))
        action = torch.zeros(shape, dtype=torch.long)
        flat = action.view(-1)
        if bad == "big":
            flat[data.draw(st.integers(0, flat.numel() - 1))] = Kk + data.draw(st.integers(0, 5))
        elif bad == "negative":
            flat[data.draw(st.integers(0, flat.numel() - 1))] = -data.draw(st.integers(1, 5))
        elif bad == "float":
            action = action.float()
        else:
            action = torch.zeros(*shape, Kk + 1, dtype=torch.long)
        td.set("action", action)  # a one-hot-like [*B, K + 1] action is a shape error
        with pytest.raises((ValueError, TypeError)) as info:
            env.step(td)
        assert_names(info.value, "action")

    prop()


@pytest.mark.parametrize("examples", runs(200))
def test_partial_resets_renew_only_the_masked_episodes(examples):
    @fuzz_settings(examples)
    @given(reset_envs(), st.data())
    def prop(case, data):
        bank, env, shape, td = case
        n = td.numel()
        mask = torch.tensor(data.draw(st.lists(st.booleans(), min_size=n, max_size=n))).reshape(*shape, 1)
        req = td.clone()
        req.set("_reset", mask)
        out = env.reset(req)
        keep = ~mask.squeeze(-1)
        for key in ("node", K.GOAL, "graph_index", "position", "action_mask"):
            assert torch.equal(out.get(key)[keep], td.get(key)[keep]), key
        renewed = mask.squeeze(-1)
        node, goal = out.get("node"), out.get(K.GOAL)
        assert (node[renewed] != goal[renewed]).all()
        dist = bank.get(K.EXPERT_DIST)[out.get("graph_index")]
        assert torch.isfinite(dist.gather(-1, node.unsqueeze(-1))).all()
        _check_state(out, env)

    prop()


def test_the_issue_case_an_action_beyond_the_slot_count():
    g = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 2.0], goal=2, directed=False)
    env = GraphPlanningEnv(g, batch_size=[2], seed=0)
    td = env.reset()
    td["action"] = torch.tensor([9, 0])
    with pytest.raises(ValueError, match=r"action must hold neighbour slots in \[0, 2\).*got 9 at batch index \[0\]"):
        env.step(td)
