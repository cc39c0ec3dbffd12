"""Reading a terrain-types map: boundaries, belief propagation, planning on a read map, the report and its command."""
from __future__ import annotations

import numpy as np
import pytest

import torchrl_grmpn as tg
from torchrl_grmpn.cli.analysis import main as analysis_main
from torchrl_grmpn.data.collate import collate
from torchrl_grmpn.domains.terrain_types import classify_cells, observe, terrain_types
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules import bellman
from torchrl_grmpn.report.experiments import type_reading as tr


def _map(seed: int = 0, size: int = 10, **kw):
    sample = terrain_types(np.random.default_rng(seed), size=size, patch_area=12.0, **kw)
    return tg.graphs.with_expert(collate([sample])), sample.extra["cell_type"]


def test_the_true_map_plans_every_walk_at_optimal_cost_and_a_misread_cheap_cell_costs_routes():
    gb, t = _map()
    assert tr.plan_on_types(gb, t) == pytest.approx({"acc": 1.0, "succ": 1.0, "opt": 1.0, "num_nodes": t.size - 1})
    wrong = np.zeros_like(t)  # every cell read as road: the plan of a planner that trusts the lengths
    assert tr.plan_on_types(gb, wrong)["opt"] < 1.0
    with pytest.raises(ValueError, match=r"one graph of 25 nodes .*\[1, 100, 8\]"):
        tr.plan_on_types(gb, np.zeros((5, 5), dtype=np.int64))
    with pytest.raises(ValueError, match=r"\[H, W\] integer type map"):
        tr.plan_on_types(gb, t.astype(float))


def test_belief_propagation_reads_far_better_than_a_cell_alone_and_checks_its_arguments():
    _, t = _map(1, size=16)
    x = observe(np.random.default_rng(2), t, noise=0.125)
    alone = (classify_cells(x).reshape(t.shape) != t).mean()
    read = tr.potts_belief_propagation(x, t.shape, noise=0.125)
    assert alone > 0.05 and (read != t).mean() < alone / 3
    clean = observe(np.random.default_rng(2), t, noise=1e-3)
    assert (tr.potts_belief_propagation(clean, t.shape, noise=0.05) == t).all()
    with pytest.raises(ValueError, match=r"x must have shape \[256, 3\]"):
        tr.potts_belief_propagation(x[:10], t.shape)
    with pytest.raises(ValueError, match="beta"):
        tr.potts_belief_propagation(x, t.shape, beta=-1.0)


def test_boundary_misreads_touch_boundary_cells_only_at_their_rate():
    _, t = _map(3, size=30)
    edge = tr.boundary_cells(t)
    assert (tr.misread_boundary(t, 0.0, np.random.default_rng(0)) == t).all()
    read = tr.misread_boundary(t, 0.5, np.random.default_rng(0))
    errors = tr.read_errors(read, t)
    assert errors["interior"] == (0, int((~edge).sum())) and errors["boundary"][1] == int(edge.sum())
    assert 0.4 < errors["boundary"][0] / errors["boundary"][1] < 0.6
    with pytest.raises(ValueError, match="rate"):
        tr.misread_boundary(t, 1.5, np.random.default_rng(0))


def test_a_planner_whose_costs_are_the_true_ones_up_to_a_scale_reads_every_cell(monkeypatch):
    gb, t = _map(4)
    monkeypatch.setattr(bellman, "learned_edge_costs", lambda net, g: 3.0 * gb.get(K.EXPERT_COST))
    assert (tr.planner_types(None, gb, t) == t).all()


def test_the_report_scores_each_reader_and_the_command_refuses_other_domains(tmp_path, capsys):
    graphs = [_map(s)[0] for s in range(2)]
    report = tr.reading_report(graphs, rates=(0.0,))
    assert set(report) == {"bp beta=1.5", "boundary misread r=0"}
    assert report["boundary misread r=0"]["opt"] == 1.0 and report["boundary misread r=0"]["boundary_error"] == 0.0
    maze = tg.data.generate("maze", tmp_path / "maze", num=2, size=6, progress=False)
    with pytest.raises(ValueError, match="terrain-types maps"):
        analysis_main(["types", "--data", str(maze), "--split", "train"])
    path = tg.data.generate("terrain_types", tmp_path / "tt", num=2, size=8, progress=False)
    assert analysis_main(["types", "--data", str(path), "--split", "train"]) == 0
    assert '"bp beta=1.5"' in capsys.readouterr().out
