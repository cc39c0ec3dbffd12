"""The hidden-cost experiment's parts: the two Dijkstra baselines, the learned-cost scores and the table."""
from __future__ import annotations

import numpy as np
import pytest
import torch
from hydra.utils import instantiate

import torchrl_grmpn as tg
from torchrl_grmpn.domains.probes import swamp
from torchrl_grmpn.data.collate import collate
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.report.experiments.hidden import (HIDDEN_ROWS, HiddenRow, anytime_costs, cost_error,
                                                     cost_model_row, dijkstra_logits, evaluate_row, hidden_markdown,
                                                     learned_cost_ratio, row_config)


def _hand_case():
    # 0 -> 2 directly is shortest (1.5) but slow (5); 0 -> 1 -> 2 is the expert's way (2)
    return tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 1.5], goal=2, expert_cost=[1.0, 1.0, 5.0])


def test_the_two_dijkstras_plan_on_the_given_and_on_the_true_cost_and_leave_the_batch_alone():
    g = _hand_case()
    before = g.get(K.EDGE_COST).clone()
    given, true = dijkstra_logits(g, "given"), dijkstra_logits(g, "true")
    assert torch.equal(g.get(K.EDGE_COST), before)
    assert given.argmax(-1)[0, 0] == 1 and true.argmax(-1)[0, 0] == 0  # node 0's slots: [1, 2]
    assert tg.metrics.evaluate(true, g, threshold="5%")["succ"] == 1.0
    assert tg.metrics.evaluate(given, g, threshold="5%")["succ"] == 0.5  # node 0 pays 5 for an optimum of 2


def test_an_untrained_planner_has_the_given_costs_so_its_learned_ratio_is_one_and_its_error_the_swamp_s():
    rng = np.random.default_rng(0)
    gb = tg.graphs.with_expert(collate([swamp(rng, num_nodes=30) for _ in range(4)]))
    net = tg.modules.BellmanGrMPN(node_inputs="position", edge_inputs="cost")  # cost_init="given": the lengths
    assert abs(learned_cost_ratio(net, gb) - 1.0) < 1e-5  # the true answer would be 4
    err = cost_error(net, gb)
    assert 0.0 < err["cost_err_mean"] and err["cost_err_p90"] >= err["cost_err_mean"] * 0.5


def test_the_table_lists_rows_in_their_order_with_both_baselines():
    m = {"acc": 0.5, "succ": 0.25, "opt": 0.125}
    row = HIDDEN_ROWS[0]
    results = {row.key: {"domain": row.domain, "planner": row.planner, "threshold": "5%",
                            "sets": {label: {"split": split, "nodes": 10, "graphs": 1, "learned": m, "given": m,
                                             "true": m, "cost_err_mean": 0.1, "cost_err_p90": 0.2, "cost_ratio": None}
                                     for label, split in reversed(row.sets)}}}
    lines = hidden_markdown(results).splitlines()
    assert [line.split(" | ")[2] for line in lines[2:]] == [label for label, _ in row.sets]
    assert "| 50.00 | 25.00 | 12.50 | 50.00 / 25.00 | 50.00 / 25.00 | 10.0% / 20.0% | - |" in lines[2]


def test_every_row_s_preset_builds_a_planner_that_reads_its_domain_s_observations():
    """Each row's preset composes, and its planner reads ``x`` (and ``edge_attr``) exactly where its env has them."""
    for preset in dict.fromkeys(row.preset for row in HIDDEN_ROWS):
        cfg = row_config(next(r for r in HIDDEN_ROWS if r.preset == preset))
        net = instantiate(cfg.model)
        assert str(cfg.trainer.checkpoint_dir).endswith(preset), preset
        observes = cfg.env.generator != "swamp"
        assert (K.NODE_X in net.in_keys) == observes, preset
        assert (K.EDGE_ATTR in net.in_keys) == (cfg.env.generator == "prm2d_clearance"), preset
        assert getattr(net.module, "pos_dim", 2) == (7 if cfg.env.generator.startswith("baxter") else 2), preset
        if cfg.env.generator == "prm2d_clearance":  # one reading per ray
            assert cfg.model.node_features == cfg.env.params.num_rays, preset


def test_a_learned_anytime_row_scores_on_its_domain_s_grmpn_bf_costs():
    """``anytime="learned"``: each such row has a GrMPN-BF row in its domain, on the same env, and needs its model."""
    learned = [row for row in HIDDEN_ROWS if row.anytime == "learned"]
    assert {row.preset for row in learned} == {"hidden_grmpn_gat_terrain", "hidden_grmpn_gat_terrain_types",
                                               "hidden_grmpn_gat_clearance"}
    for row in learned:
        source = cost_model_row(row)
        assert source.planner == "GrMPN-BF" and source.domain == row.domain
        assert row_config(source).env.name == row_config(row).env.name, row.key
        assert row.key.endswith("+anytime-learned")
        with pytest.raises(ValueError, match="cost_model"):
            evaluate_row(row, None, {})
    with pytest.raises(ValueError, match="anytime"):
        HiddenRow("d", "p", "preset", (), anytime="always")


def test_anytime_costs_are_grmpn_bf_s_learned_costs_chunk_by_chunk():
    rng = np.random.default_rng(1)
    gb = tg.graphs.with_expert(collate([swamp(rng, num_nodes=20) for _ in range(5)]))
    net = tg.modules.BellmanGrMPN(node_inputs="position", edge_inputs="cost", cost_init="random")
    from torchrl_grmpn.modules.bellman import learned_edge_costs

    with torch.no_grad():
        whole = learned_edge_costs(net, gb.exclude(K.EXPERT, "demo"))
    torch.testing.assert_close(anytime_costs(net, gb, batch_size=2), whole)
