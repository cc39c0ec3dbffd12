"""The scale evaluation: step multiples of the hop eccentricity, resumable results, table and figure."""
from __future__ import annotations

import json

import torch

import torchrl_grmpn as tg
from torchrl_grmpn.report.experiments import scale
from torchrl_grmpn.report.experiments.scale import STEP_MULTIPLES, ScaleSet

TINY = {"tiny_delaunay": ScaleSet("Delaunay, 40 nodes", "delaunay", {"num_nodes": 40}, 2, 0.1, 0),
        "tiny_streets": ScaleSet("streets 5×5", "streets", {"size": 5}, 2, 0.1, 1)}


def test_evaluate_at_scale_runs_each_multiple_of_the_eccentricity_and_auto():
    torch.manual_seed(0)
    net = tg.modules.GrMPN(hidden=8, steps=3).eval()
    gb = scale.scale_batch(TINY["tiny_delaunay"])
    r = scale.evaluate_at_scale(net, gb, 0.1)
    ecc = r["eccentricity"]
    want = [max(1, round(m * ecc)) for m in STEP_MULTIPLES]
    assert ecc > 1 and [r["raw"][str(float(m))]["steps"] for m in STEP_MULTIPLES] == want
    assert ecc <= r["auto"]["steps"] <= 4 * ecc and ecc <= r["auto_anytime"]["steps"] <= 4 * ecc
    # the step counts read off one run equal separate runs at each count
    for m, k in zip(STEP_MULTIPLES, want):
        alone = tg.metrics.evaluate(net, gb, threshold=0.1, steps=k)
        assert alone["acc"] == r["raw"][str(float(m))]["acc"] and alone["succ"] == r["raw"][str(float(m))]["succ"]
    succ = [r["anytime"][str(float(m))]["succ"] for m in STEP_MULTIPLES]
    assert succ == sorted(succ)  # anytime: more steps never lower Succ


def test_run_scale_saves_after_each_pair_and_skips_what_is_there(tmp_path, monkeypatch):
    monkeypatch.setattr(scale, "SCALE_SETS", {**scale.SCALE_SETS, **TINY})
    torch.manual_seed(0)
    ckpt = tmp_path / "tiny.pt"
    net = tg.modules.GrMPN(hidden=8, steps=3)
    tg.trainers.save_model(ckpt, net, {"_target_": "torchrl_grmpn.modules.GrMPN", "hidden": 8, "steps": 3})
    out = tmp_path / "scale.json"
    models = {str(ckpt): ("nothing", tuple(TINY))}
    first = scale.run_scale(out, models)
    assert set(first[str(ckpt)]["sets"]) == set(TINY) and json.loads(out.read_text()) == json.loads(
        json.dumps(first, default=float))
    calls = []
    monkeypatch.setattr(scale, "evaluate_at_scale", lambda *a, **k: calls.append(a))
    scale.run_scale(out, models)
    assert calls == []  # every pair was already there
    table = scale.scale_markdown(first)
    assert table.count("\n") == 1 + len(TINY) and "streets 5×5" in table
    assert scale.scale_figure(first, tmp_path / "scale.png").stat().st_size > 0


def test_drop_is_the_succ_lost_past_the_eccentricity():
    row = {"raw": {"0.5": {"succ": 0.2}, "1.0": {"succ": 0.9}, "2.0": {"succ": 0.8}, "4.0": {"succ": 0.85}}}
    assert abs(scale.drop(row) - 10.0) < 1e-9
    row["raw"]["2.0"]["succ"] = 0.95
    row["raw"]["4.0"]["succ"] = 0.95
    assert scale.drop(row) == 0.0


def test_targets_judge_each_checkpoint_as_it_is_shipped(monkeypatch):
    def row(raw, anytime):  # Succ at 0.5x, 1x, 2x, 4x
        at = lambda v: {str(m): {"succ": x} for m, x in zip((0.5, 1.0, 2.0, 4.0), v)}
        return {"raw": at(raw), "anytime": at(anytime), "auto_anytime": {"succ": raw[-1]}}

    results = {"drifts": {"sets": {"knn2000": row((0.5, 0.9, 0.6, 0.5), (0.5, 0.9, 0.9, 0.95))}},
               "converges": {"sets": {"knn2000": row((0.5, 1.0, 1.0, 1.0), (0.5, 1.0, 1.0, 1.0))}}}
    monkeypatch.setattr(scale, "_shipped_modes", lambda: {"drifts": "anytime", "converges": "raw"})
    lines = scale.targets_markdown(results).splitlines()
    assert ("as the planner is: largest drop 40.0 (`drifts`" in lines[-3]
            and lines[-3].endswith("missed by 39.5 points."))
    assert "anytime: largest drop 0.0" in lines[-2] and lines[-2].endswith("met.")
    assert "as shipped" in lines[-1] and "largest drop 0.0" in lines[-1] and lines[-1].endswith("met.")


def test_write_section_replaces_only_its_block(tmp_path):
    results = {"m": {"trained_on": "x", "sets": {}}}
    md = tmp_path / "results.md"
    md.write_text("# Results\n\ntext\n")
    scale.write_section(results, md, "figures/scale.png")
    once = md.read_text()
    assert once.startswith("# Results\n\ntext\n") and once.count(scale.MARKER) == 2 and "## Planning at scale" in once
    md.write_text(once + "\n## After\n")
    scale.write_section(results, md, "figures/scale.png")
    assert md.read_text() == once + "\n## After\n"
