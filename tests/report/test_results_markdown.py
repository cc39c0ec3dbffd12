"""The results section's markdown: paper beside ours, kept rows, the status and recipe columns."""
from torchrl_grmpn.report.paper.merge import write_results
from torchrl_grmpn.report.paper.results import _recipe, results_markdown
from torchrl_grmpn.report.paper.tables import columns, rows


def test_results_markdown_both_diff_conventions_and_missing_rows():
    r = rows("table4")[4]  # GrMPN-GAT on 200-node roadmaps
    done = {r.preset: {"prm2d_200": {"acc": 0.9, "succ": 0.8, "diff_grmpn": 0.2, "diff_gvin": 0.05, "succ_grmpn": 0.85,
                                     "acc_clear": 0.95, "steps": 20.0},
                       "prm2d_500": {"acc": 0.7, "succ": 0.6, "diff_grmpn": 0.5, "diff_gvin": 0.1, "steps": 40.0},
                       "protocol": {"epochs_run": 3, "epochs_budget": 5, "steps": 20, "seed": 0,
                                    "wall_time_s": 12.5, "resumed": True}}}
    text = results_markdown("table4", done)
    assert "| 0 | 12.5 (since resume) |" in text  # resumed from a checkpoint without the clock: last process only
    done[r.preset]["protocol"]["wall_time_complete"] = True  # the clock carried the earlier processes' time
    assert "| 0 | 12.5 |" in results_markdown("table4", done)
    line = next(ln for ln in text.splitlines() if ln.startswith("| GrMPN-GAT |"))
    # Diff under both conventions, Succ under the GrMPN code's rule, Acc on the nodes without a near-tie ('-': a run
    # that did not record it)
    assert line.startswith("| GrMPN-GAT | 82.2 | 90.00 | 84.4 | 80.00 | 0.164 | 0.2000 | 0.0500 | 85.00 | 95.00 |"
                           " 62.3 | 70.00 |")
    assert line.endswith("| 0.1000 | - | - |")
    assert "200 configurations Acc, no near-tie (ours)" in text
    assert "GrMPN-GAT, 200 configurations Succ 80.00 (paper 84.4; 85.00 under the GrMPN code's rule)" in text
    assert "| GrMPN-GN | 82.7 | not run |" in text
    assert "20; prm2d_200: 20 anytime; prm2d_500: 40 anytime" in text and "| 3 / 5 |" in text
    assert f"| done under an earlier budget (preset: {r.epochs} epochs, patience {r.patience}) | 3 / 5 |" in text
    done[r.preset]["protocol"].update(epochs_budget=r.epochs, patience=r.patience)
    assert f"| {r.preset} | done | 3 / {r.epochs} |" in results_markdown("table4", done)
    # a run whose loss the preset now sets otherwise is marked (reproduce would train it again)
    done[r.preset]["config"] = {"loss": {"_target_": "torchrl_grmpn.objectives.GrMPNImitationLoss", **r.loss_params,
                                         "nodes": r.loss_nodes, "deep_supervision": False}}
    assert (f"| {r.preset} | done under an earlier recipe (preset changed: loss.deep_supervision) | 3 / {r.epochs} |"
            in results_markdown("table4", done))
    assert [c[1] for c in columns(r)] == ["prm2d_200", "prm2d_500", "prm2d_200_path", "prm2d_500_path",
                                          "prm2d_500_auto"]
    heads = [ln for ln in text.splitlines() if ln.startswith("| row |")]  # paper vs ours, ours only, protocol
    assert "500 configurations Acc (paper)" in heads[0] and "expert-path" not in heads[0]
    assert heads[1].startswith("| row | 200 configurations, expert-path nodes Acc | 200 configurations, expert-path")
    assert "(paper)" not in heads[1] and "preset" in heads[2]
    # the same rows on basic-PRM (forest) roadmaps, against the same paper numbers
    forest = {x.label: x for x in rows("table4")}["GrMPN-GAT (basic PRM)"]
    assert forest.paper == r.paper and forest.env == "prm2d_200_forest"
    assert forest.test_splits == ("prm2d_200_forest", "prm2d_500_forest")
    assert "| GrMPN-GAT (basic PRM) | 82.2 | not run |" in text


def test_rows_without_a_run_keep_what_the_results_file_shows(tmp_path):
    results = tmp_path / "results.md"
    gat12, gat16 = "t1_grmpn_gat_200_maze12", "t1_grmpn_gat_200_maze16"
    proto = {"epochs_run": 3, "epochs_budget": 120, "patience": 120, "seed": 0}
    write_results(results, "table1", {gat12: {"test": {"acc": 0.9, "succ": 0.8}, "protocol": proto}},
                  root=str(tmp_path))
    # another machine, another row: the 12x12 cells and protocol line stay, the 16x16 ones are new
    write_results(results, "table1", {gat16: {"test": {"acc": 0.7, "succ": 0.6}, "protocol": proto}},
                  root=str(tmp_path))
    text = results.read_text()
    line = next(ln for ln in text.splitlines() if ln.startswith("| GrMPN-GAT-200 |"))
    assert line.startswith("| GrMPN-GAT-200 | 94.9 | 90.00 | 94.92 | 80.00 | 95.72 | 70.00 | 95.74 | 60.00 "
                           "| 95.67 | not run |")
    assert f"| {gat12} | done | 3 / 120 |" in text and f"| {gat16} | done | 3 / 120 |" in text
    assert "1 of the 45 rows were kept" in text and text.count("<!-- table1 -->") == 2
    write_results(results, "table1", {}, root=str(tmp_path))  # both kept, the note written once
    again = results.read_text()
    assert "2 of the 45 rows were kept" in again and again.count("rows were kept") == 1
    assert next(ln for ln in again.splitlines() if ln.startswith("| GrMPN-GAT-200 |")) == line
    write_results(results, "table1", {gat16: {"test": {"acc": 0.7, "succ": 0.6}, "protocol": proto}},
                  root=str(tmp_path), keep_previous=False)
    text = results.read_text()
    assert "| GrMPN-GAT-200 | 94.9 | not run |" in text and f"| {gat12} | not run |" in text
    assert "were kept" not in text


def test_a_row_kept_from_before_the_code_rule_column_shows_a_dash_there(tmp_path):
    results = tmp_path / "results.md"
    gat, gn = "t3_grmpn_gat_sparse10", "t3_grmpn_gn_sparse10"
    proto = {"epochs_run": 8, "epochs_budget": 8, "patience": 8, "seed": 0}
    write_results(results, "table3", {gat: {"test": {"acc": 0.75, "succ": 0.88, "diff_grmpn": 0.03, "diff_gvin": 0.01},
                                            "protocol": proto}}, root=str(tmp_path))
    old = results.read_text()
    table = [ln.strip("|").split("|") for ln in old.splitlines()]
    head = next(cells for cells in table if cells[0].strip() == "row")
    cut = [c.strip() for c in head].index("Sparse (100 nodes) Succ, GrMPN code's rule (ours)")
    # the section as it was written before the column existed: that column dropped from the table's lines
    lines = ["|" + "|".join(c for i, c in enumerate(cells) if i != cut) + "|" if len(cells) == len(head) else ln
             for ln, cells in zip(old.splitlines(), table)]
    results.write_text("\n".join(lines) + "\n")
    write_results(results, "table3", {gn: {"test": {"acc": 0.7, "succ": 0.8, "diff_grmpn": 0.05, "diff_gvin": 0.02,
                                                    "succ_grmpn": 0.86}, "protocol": proto}}, root=str(tmp_path))
    text = results.read_text()
    kept = next(ln for ln in text.splitlines() if ln.startswith("| GrMPN-GAT-10 |"))
    assert kept == "| GrMPN-GAT-10 | 61.7 | 75.00 | 91.2 | 88.00 | 0.048 | 0.0300 | 0.0100 | - |"
    assert next(ln for ln in text.splitlines() if ln.startswith("| GrMPN-GN-10 |")).endswith("| 0.0200 | 86.00 |")
    assert "GrMPN-GN-10, Sparse (100 nodes) Succ 80.00 (paper 85.1; 86.00 under the GrMPN code's rule)" in text
    assert "GrMPN-GAT-10, Sparse (100 nodes) Succ 88.00 (paper 91.2);" in text  # its '-' is not quoted


def test_the_status_says_when_a_zero_shot_row_evaluated_an_older_model(tmp_path):
    source = tmp_path / "table7" / "t7_grmpn_gat_treelike"
    source.mkdir(parents=True)
    (source / "final.pt").write_bytes(b"a retrained model")
    from torchrl_grmpn.data.manifest import sha256_file

    res = {"prm2d_200": {"acc": 0.5, "succ": 0.9}, "protocol": {
        "trained_by": "t7_grmpn_gat_treelike", "checkpoint_sha256": "0" * 64, "epochs_budget": 8, "patience": 8}}
    text = results_markdown("table4", {"t4_grmpn_gat_t": res}, root=str(tmp_path))
    assert ("| t4_grmpn_gat_t | done (zero-shot, model of t7_grmpn_gat_treelike) under an earlier model of "
            "t7_grmpn_gat_treelike (retrained since) |") in text
    res["protocol"]["checkpoint_sha256"] = sha256_file(source / "final.pt")
    text = results_markdown("table4", {"t4_grmpn_gat_t": res}, root=str(tmp_path))
    assert "| t4_grmpn_gat_t | done (zero-shot, model of t7_grmpn_gat_treelike) |" in text


def test_recipe_column_names_every_model_option_a_run_set():
    """The protocol's recipe column reads the run's own record: optimiser, loss steps and GrMPN's options."""
    run = {"config": {"trainer": {"optimizer": "rmsprop", "lr": 0.003, "lr_schedule": "cosine"},
                      "model": {"_target_": "torchrl_grmpn.modules.GrMPN", "variant": "gat", "readout": "q",
                                "state_update": "residual", "attention_scale": "log_degree"}},
           "protocol": {"horizon_mask": True, "train_steps": [20, 40]}}
    assert _recipe(run) == ("rmsprop 0.003, cosine, horizon-masked steps, k drawn from 20..40; residual update, "
                            "Q readout, log-degree attention")
    run["config"]["model"]["attention_scale"] = "none"
    assert _recipe(run).endswith("; residual update, Q readout")
    run["protocol"]["target_temperature"] = 0.02
    assert "k drawn from 20..40, soft targets (tau 0.02); residual" in _recipe(run)
