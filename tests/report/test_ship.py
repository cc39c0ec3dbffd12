"""Shipping a reproduced row's model as a pretrained checkpoint: the run must still be its preset's."""
import json

import pytest
from omegaconf import OmegaConf

from torchrl_grmpn.report.paper.runs import find_row, row_config
from torchrl_grmpn.report.paper.ship import ship_pretrained
from torchrl_grmpn.trainers import build_model
from torchrl_grmpn.checkpoints import load_model, save_model


def _finished_run(root, preset="t7_grmpn_gat_treelike"):
    cfg = row_config(find_row(preset), quick=False, root=str(root), data_root="data", epochs=None, patience=None)
    spec = OmegaConf.to_container(cfg.model, resolve=True)
    run = root / "table7" / preset
    run.mkdir(parents=True)
    save_model(run / "best.pt", build_model(spec), spec, {"epoch": 7})
    res = {"config": OmegaConf.to_container(cfg, resolve=True),
           "test": {"acc": 0.88912, "succ": 0.986, "diff_grmpn": 0.00911, "diff_gvin": 0.0074, "num_nodes": 9.0},
           "protocol": {"epochs_budget": int(cfg.trainer.epochs), "patience": cfg.trainer.patience, "epochs_run": 8,
                        "best_epoch": 7, "eval_steps": 40}}
    (run / "metrics.json").write_text(json.dumps(res))
    return run, res


def test_ship_copies_the_selected_model_and_writes_its_index_entry(tmp_path):
    run, _ = _finished_run(tmp_path / "runs")
    target = tmp_path / "pretrained"
    target.mkdir()
    (target / "index.json").write_text(json.dumps({"other": {"env": "x"}}))
    entry = ship_pretrained("grmpn-gat-irregular-treelike", "t7_grmpn_gat_treelike", root=str(tmp_path / "runs"),
                            target=target)
    assert entry == {"anytime": True, "best_val_epoch": 7, "env": "treelike50", "epochs_run": 8, "steps": 40,
                     "test": {"test": {"acc": 0.8891, "diff_grmpn": 0.0091, "diff_gvin": 0.0074, "succ": 0.986}},
                     "trained_by": "grmpn train trainer=t7_grmpn_gat_treelike"}
    text = (target / "index.json").read_text()
    assert text.endswith("}\n")  # a text file: it ends with a newline, as the committed index does
    index = json.loads(text)
    assert list(index) == ["grmpn-gat-irregular-treelike", "other"]  # other entries kept, names sorted
    assert (target / "grmpn-gat-irregular-treelike.pt").read_bytes() == (run / "best.pt").read_bytes()
    assert type(load_model(target / "grmpn-gat-irregular-treelike.pt")).__name__ == "GrMPN"
    assert sorted(p.name for p in target.iterdir()) == ["grmpn-gat-irregular-treelike.pt", "index.json"]


def test_ship_refuses_a_run_its_preset_no_longer_matches(tmp_path):
    run, res = _finished_run(tmp_path / "runs")
    res["config"]["loss"]["horizon_mask"] = False
    (run / "metrics.json").write_text(json.dumps(res))
    with pytest.raises(ValueError, match="earlier recipe.*loss.horizon_mask"):
        ship_pretrained("grmpn-gat-irregular-treelike", "t7_grmpn_gat_treelike", root=str(tmp_path / "runs"),
                        target=tmp_path / "pretrained")
    assert not (tmp_path / "pretrained" / "grmpn-gat-irregular-treelike.pt").exists()
    with pytest.raises(ValueError, match="no finished run"):
        ship_pretrained("grmpn-gn-irregular-treelike", "t7_grmpn_gn_treelike", root=str(tmp_path / "runs"))
    with pytest.raises(ValueError, match="zero-shot"):
        ship_pretrained("grmpn-gat-t", "t4_grmpn_gat_t", root=str(tmp_path / "runs"))
    with pytest.raises(ValueError, match="name must be"):
        ship_pretrained("Bad Name", "t7_grmpn_gat_treelike", root=str(tmp_path / "runs"))


def test_ship_takes_a_trainer_preset_of_no_table(tmp_path):
    """The scale evaluation's presets ship too; a planner that converges ships without anytime, at "auto"."""
    from torchrl_grmpn.trainers.config import compose

    cfg = compose(["trainer=scale_grmpn_bf_maze16"])
    spec = OmegaConf.to_container(cfg.model, resolve=True)
    run = tmp_path / "runs" / "scale" / "scale_grmpn_bf_maze16"
    run.mkdir(parents=True)
    save_model(run / "best.pt", build_model(spec), spec, {"epoch": 2})
    res = {"config": OmegaConf.to_container(cfg, resolve=True),
           "test": {"acc": 1.0, "succ": 1.0, "diff_grmpn": 0.0, "diff_gvin": 0.0},
           "test_demo": {"acc": 0.99991, "succ": 1.0, "diff_grmpn": 0.0, "diff_gvin": 0.0},
           "protocol": {"epochs_budget": int(cfg.trainer.epochs), "patience": cfg.trainer.patience, "epochs_run": 4,
                        "best_epoch": 2, "steps": "auto", "eval_steps": None}}
    (run / "metrics.json").write_text(json.dumps(res))
    entry = ship_pretrained("grmpn-bf-maze16", "scale_grmpn_bf_maze16", root=str(tmp_path / "runs"),
                            target=tmp_path / "pretrained")
    assert entry["anytime"] is False and entry["steps"] == "auto" and entry["env"] == "maze16_1000"
    assert (entry["test"]["test_demo"]["acc"] == 0.9999
            and entry["trained_by"] == "grmpn train trainer=scale_grmpn_bf_maze16")
    with pytest.raises(ValueError, match="no table row or trainer preset"):
        ship_pretrained("grmpn-x", "no_such_preset", root=str(tmp_path / "runs"))
