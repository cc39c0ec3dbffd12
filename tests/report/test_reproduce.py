"""`grmpn reproduce`: training and evaluating the rows of a table, resuming, row selection."""
import json

import pytest

from torchrl_grmpn.report.paper.tables import rows
from torchrl_grmpn.cli.reproduce import main
from torchrl_grmpn.report.paper.reproduce import select_rows


def test_quick_table1_writes_every_row_with_paper_beside_ours(tmp_path, capsys):
    results = tmp_path / "results.md"
    results.write_text("# Results\n\nkept text\n")
    rc = main(["table1", "--quick", "--rows", "GrMPN-GAT", "--root", str(tmp_path / "runs"),
               "--data-root", str(tmp_path / "data"), "--results", str(results), "--epochs", "1"])
    assert rc == 0
    text = results.read_text()
    assert "kept text" in text and text.count("<!-- table1-quick -->") == 2
    lines = {}  # the first line of each label: the results table (the protocol table follows)
    for ln in text.splitlines():
        if ln.startswith("| "):
            lines.setdefault(ln.split(" | ")[0].strip("| "), ln)
    for r in rows("table1"):  # every label in the results table and every preset in the protocol table
        assert r.label in lines and f"| {r.preset} |" in text
    assert "12x12 Acc (paper) | 12x12 Acc (ours) | 12x12 Succ (paper) | 12x12 Succ (ours)" in text
    assert lines["VIN-200"].startswith("| VIN-200 | 81.0 | not run | 86.9 | not run |")
    gat = lines["GrMPN-GAT-200"].split(" | ")
    assert gat[1] == "94.9" and gat[2] not in ("not run", "-") and 0 <= float(gat[2]) <= 100
    metrics = json.loads(
        (tmp_path / "runs" / "quick" / "table1" / "t1_grmpn_gat_200_maze12" / "metrics.json").read_text())
    proto = metrics["protocol"]
    assert proto["epochs_run"] == 1 and proto["train_size"] == 8 and proto["supervision"].startswith("demonstration")
    assert "| t1_grmpn_gat_200_maze12 | done | 1 / 1 |" in text
    # ours only: Acc on the demonstration paths' nodes, rollouts from them, at the row's test k
    assert metrics["test_demo"]["steps"] == 20 and metrics["test_demo"]["num_nodes"] < metrics["test"]["num_nodes"]
    assert "| row | 12x12, expert-path nodes Acc | 12x12, expert-path nodes Succ |" in text
    # a second run finds the finished row instead of training again
    main(["table1", "--quick", "--rows", "GrMPN-GAT-200", "--root", str(tmp_path / "runs"), "--data-root",
          str(tmp_path / "data"), "--results", str(results), "--epochs", "1"])
    assert json.loads((tmp_path / "runs" / "quick" / "table1" / "t1_grmpn_gat_200_maze12" / "metrics.json")
                      .read_text())["protocol"]["wall_time_s"] == proto["wall_time_s"]
    # a run whose preset now builds another model is set aside and the row trains again
    run = tmp_path / "runs" / "quick" / "table1" / "t1_grmpn_gat_200_maze12"
    metrics["config"]["model"]["readout"] = "q"
    (run / "metrics.json").write_text(json.dumps(metrics))
    main(["table1", "--quick", "--rows", "GrMPN-GAT-200", "--root", str(tmp_path / "runs"), "--data-root",
          str(tmp_path / "data"), "--results", str(results), "--epochs", "1"])
    assert json.loads((run.parent / f"{run.name}.previous-1" / "metrics.json").read_text()) == metrics
    assert json.loads((run / "metrics.json").read_text())["config"]["model"]["readout"] == "value"


def test_row_selection():
    assert [r.label for r in select_rows("table5", "^GN-")] == ["GN-GrMPN-GAT", "GN-GrMPN-GN"]
    assert len(select_rows("table1", "_5000_maze20$")) == 5
    with pytest.raises(ValueError, match="rows"):
        select_rows("table1", "(")


def test_table4_and_5_rows_carry_the_papers_numbers_and_test_sets():
    t4 = {r.label: r for r in rows("table4")}
    assert t4["GrMPN-GAT"].paper["200 configurations"] == {"acc": 82.2, "succ": 84.4, "diff": 0.164}
    assert t4["GrMPN-GAT-T"].paper["500 configurations"] == {"acc": 61.3, "succ": 72.5, "diff": 0.523}
    assert t4["GrMPN-GAT"].test_splits == ("prm2d_200", "prm2d_500")
    # ours only: the one expert path that labels each roadmap
    assert t4["GrMPN-GAT"].test_sets["prm2d_200_path"] == {"env": "prm2d_200", "split": "test", "steps": 40,
                                                          "nodes": "demo", "starts": "demo", "anytime": True}
    # GrMPN trained on PRM* roadmaps: soft targets on every node, anytime at k = 40 on both sizes; the paper's
    # protocol stays on the forests and in the zero-shot rows
    assert t4["GrMPN-GN"].loss_nodes == "all" and t4["GrMPN-GN"].loss_params["target_temperature"] == 0.05
    assert t4["GrMPN-GN (basic PRM)"].loss_nodes == "demo" and not t4["GrMPN-GN (basic PRM)"].loss_params
    assert t4["GrMPN-GAT (basic PRM)"].test_sets["prm2d_200_forest"] == {"env": "prm2d_200_forest", "split": "test",
                                                                        "steps": 20}
    assert all(r.ours_metrics == ("acc_clear",) for r in t4.values())
    assert t4["GrMPN-GN-T"].train_from == "t7_grmpn_gn_treelike" and t4["GVIN"].steps == 200
    assert t4["GrMPN-GN"].test_sets["prm2d_500"]["steps"] == 40
    assert t4["GrMPN-GN"].test_sets["prm2d_500_auto"]["steps"] == "auto"
    assert "500 configurations" not in t4["GVIN-T"].paper  # the paper reports no 500-node GVIN numbers
    # the third roadmap kind, OMPL PRM's 10 nearest: the same rows, the same paper numbers, its own test sets
    k10 = t4["GrMPN-GAT-T (PRM, 10 nearest)"]
    assert k10.train_from == "t7_grmpn_gat_treelike" and k10.paper == t4["GrMPN-GAT-T"].paper
    assert k10.test_splits == ("prm2d_200_k10", "prm2d_500_k10") and k10.test_sets["prm2d_500_k10"]["anytime"]
    gn_k10 = t4["GrMPN-GN (PRM, 10 nearest)"]
    assert gn_k10.loss_nodes == "all" and gn_k10.env == "prm2d_200_k10"
    t5 = {r.label: r for r in rows("table5")}
    assert t5["GCN-GrMPN-GN"].paper["Baxter (~1200 configurations)"]["acc"] == 67.7
    assert t5["MLP-GrMPN-GAT"].model_params == {"node_inputs": "config", "node_encoder": "mlp", "pos_dim": 7}
    assert t5["MLP-GrMPN-GAT"].hidden == 32
    # every Table 5 row: every node, soft targets, horizon-masked, tested anytime
    assert all(r.loss_nodes == "all" for r in t5.values())
    assert t5["GN-GrMPN-GN"].loss_params == {"horizon_mask": True, "target_temperature": 0.05,
                                             "temperature_unit": "edge"}
    assert t5["GN-GrMPN-GN"].trainer_params["test_anytime"] is True


def test_rows_trained_on_graphs_smaller_than_their_test_graphs_take_soft_targets_and_test_anytime():
    t2, t3, t7 = ({r.label: r for r in rows(t)} for t in ("table2", "table3", "table7"))
    t4 = {r.label: r for r in rows("table4")}
    for row in (t2["GrMPN-GAT-10"], t2["GrMPN-GN-10"], t3["GrMPN-GN-10"], t7["GrMPN-GAT"]):
        assert row.loss_params["target_temperature"] == 0.05 and row.trainer_params["test_anytime"] is True
    # trained at the first test set's size, or a baseline: as before
    for row in (t2["GrMPN-GAT-100"], t3["GVIN-10"], t7["GVIN"]):
        assert "target_temperature" not in row.loss_params and "test_anytime" not in row.trainer_params
    # Table 7's steps range is kept beside the soft targets
    assert t7["GrMPN-GN"].loss_params["train_steps"] == [20, 40] and t7["GrMPN-GN"].trainer_params["eval_steps"] == 40
    # the zero-shot rows evaluate Table 7's models anytime at k = 80 on both sizes; GVIN-T as before
    assert t4["GrMPN-GAT-T"].test_sets["prm2d_200"] == {"env": "prm2d_200", "split": "test", "steps": 80,
                                                       "anytime": True}
    assert t4["GVIN-T"].test_sets["prm2d_200"] == {"env": "prm2d_200", "split": "test", "steps": 200}


def test_a_done_row_gains_the_test_sets_added_to_its_preset_without_retraining(tmp_path):
    args = ["table4", "--quick", "--rows", "^GrMPN-GAT-T$", "--root", str(tmp_path / "runs"),
            "--data-root", str(tmp_path / "data"), "--results", str(tmp_path / "results.md")]
    assert main(args) == 0
    zero_shot = tmp_path / "runs" / "quick" / "table4" / "t4_grmpn_gat_t" / "metrics.json"
    trained = tmp_path / "runs" / "quick" / "table7" / "t7_grmpn_gat_treelike" / "metrics.json"
    first, source = json.loads(zero_shot.read_text()), trained.read_text()
    assert first["prm2d_200_path"]["num_starts"] < first["prm2d_200"]["num_starts"]  # the expert path's nodes only
    assert first["protocol"]["trained_by"] == "t7_grmpn_gat_treelike"
    # a results file written before the preset had the path test sets
    zero_shot.write_text(json.dumps({k: v for k, v in first.items() if not k.endswith("_path")}))
    assert main(args) == 0
    again = json.loads(zero_shot.read_text())
    assert again["prm2d_200_path"] == first["prm2d_200_path"] and again["prm2d_500"] == first["prm2d_500"]
    assert trained.read_text() == source  # the Tree-like model was not trained again
    assert "| GrMPN-GAT-T | 82.2 | " in (tmp_path / "results.md").read_text()
    # the Tree-like row is retrained (here: its selected checkpoint changes): the zero-shot row follows it
    import torch

    from torchrl_grmpn.checkpoints import content_digest

    best = trained.parent / "best.pt"
    ck = torch.load(best, weights_only=True)
    ck["state_dict"] = {k: v + 1.0 if v.is_floating_point() else v for k, v in ck["state_dict"].items()}
    ck["checksum"] = content_digest(ck)  # a new, valid model file (not a damaged one)
    torch.save(ck, best)
    assert main(args) == 0
    third = json.loads(zero_shot.read_text())
    assert third["protocol"]["checkpoint_sha256"] != again["protocol"]["checkpoint_sha256"]
    assert third["prm2d_200"] != again["prm2d_200"]
