"""Property-based fuzzing of the metrics on arbitrary logits: bounds, and the exact planner scores 1."""
from __future__ import annotations

import math

import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from tests.fuzzing import fuzz_settings, graph_batches, runs

LOGIT = st.one_of(st.floats(-1e6, 1e6, allow_nan=False, width=32), st.just(-math.inf), st.sampled_from([0.0, 1.0]))


def _rates(m):
    return {k: m[k] for k in ("acc", "succ", "succ_grmpn", "opt", "gppn_succ")}


@pytest.mark.parametrize("examples", runs(300))
def test_metrics_are_bounded_on_arbitrary_logits(examples):
    @fuzz_settings(examples)
    @given(graph_batches(max_graphs=3, max_nodes=8), st.data(), st.sampled_from([0.0, 0.1, 3.0]))
    def prop(case, data, threshold):
        _, gb = case
        shape = gb.get(K.NBR).shape
        values = data.draw(st.lists(LOGIT, min_size=shape.numel(), max_size=shape.numel()))
        logits = torch.tensor(values, dtype=torch.float32).reshape(shape)
        m = tg.metrics.evaluate(logits, gb, threshold=threshold)
        for name, rate in _rates(m).items():
            assert math.isnan(rate) or 0.0 <= rate <= 1.0, (name, rate)
        for name in ("diff", "diff_grmpn", "diff_gvin"):
            assert math.isnan(m[name]) or m[name] >= 0.0, (name, m[name])
        assert 0 <= m["num_success"] <= m["num_starts"]
        # no node counted -> the rates are NaN, never a made-up number
        assert math.isnan(m["acc"]) == (m["num_nodes"] == 0)
        assert math.isnan(m["succ"]) == (m["num_starts"] == 0)

    prop()


@pytest.mark.parametrize("examples", runs(300))
def test_the_exact_planner_scores_one(examples):
    """The expert's policy scores Acc = Succ = %Opt = 1, Diff = 0; so does greedy on the exact
    Q-values c_ij + d(j) where every cost is positive (with zero-cost ties greedy may loop: a -> b -> a
    at cost 0, which Succ rightly counts as a failure, "loops" reports, and Acc counts wrong on the cycle)."""

    @fuzz_settings(examples)
    @given(graph_batches(max_graphs=3, max_nodes=8), st.sampled_from([0.0, 0.1, 3.0]))
    def prop(case, threshold):
        _, gb = case
        gb = tg.graphs.with_expert(gb)
        mask, action, optimal = gb.get(K.NBR_MASK), gb.get(K.EXPERT_ACTION), gb.get(K.EXPERT_OPTIMAL)
        dist = tg.graphs.cost_to_go(gb)
        through = tg.graphs.cost_through_slots(gb.get(K.EDGE_COST), gb.get(K.NBR), gb.get(K.NBR_MASK), dist)
        q = (-through).masked_fill(torch.isinf(through), -1e6).masked_fill(~mask, -math.inf)  # float64: exact ties
        expert = torch.where(optimal, 1.0, -1.0).masked_fill(~mask, -math.inf)
        expert.scatter_add_(-1, action.clamp(min=0).unsqueeze(-1), (action >= 0).unsqueeze(-1).float())
        positive = bool((gb.get(K.EDGE_COST)[mask] > 0).all())
        # the metrics read float32 logits: where that rounding ties a worse slot with the best, greedy on q
        # may take it (an excess of ~1e-7 relative, beyond the 1e-9 tie tolerance), so q is not exact there
        top32 = q.float() == q.float().max(-1, keepdim=True).values
        merged = bool((top32 & (q < q.max(-1, keepdim=True).values)).any())
        for name, logits in (("expert", expert), ("q", q)):
            if name == "q" and merged:
                continue
            m = tg.metrics.evaluate(logits, gb, threshold=threshold)
            if not m["num_nodes"]:
                continue
            assert m["loops"] == 0.0 or (name == "q" and not positive), (name, m)
            assert (m["acc"] == 1.0) == (m["loops"] == 0.0), (name, m)  # every move optimal: only cycles are wrong
            if name == "expert" or positive:
                assert m["succ"] == 1.0 and m["opt"] == 1.0, (name, m)
                assert m["diff_grmpn"] == pytest.approx(0.0, abs=1e-5), name
                assert m["diff_gvin"] == pytest.approx(0.0, abs=1e-5), name

    prop()
