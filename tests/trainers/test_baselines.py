"""One epoch of each Table 1 baseline row (VIN, GPPN, GVIN) on a tiny maze split, from its shipped preset."""
import json

import pytest
import torch
from omegaconf import OmegaConf

import torchrl_grmpn as tg
from torchrl_grmpn.trainers import load_model, read_model_file
from torchrl_grmpn.trainers.build import build_trainer, load_splits
from torchrl_grmpn.trainers.run import run_training
from torchrl_grmpn.trainers.config import compose


@pytest.fixture(scope="module")
def tiny_maze(tmp_path_factory):
    root = tmp_path_factory.mktemp("maze") / "maze12_tiny"
    return {"name": "maze12_tiny", "generator": "maze", "params": {"size": 12, "cost": "gppn", "num_demos": 7},
            "splits": {"train": 4, "val": 2, "test": 2}, "split_params": {}, "seed": 0, "root": str(root)}


def _cfg(preset, env, tmp_path):
    cfg = compose([f"trainer={preset}", "trainer.epochs=1", "trainer.batch_size=2", "trainer.logger=none",
                   "trainer.progress_bar=false", f"trainer.checkpoint_dir={tmp_path / 'ck'}"])
    OmegaConf.update(cfg, "env", env, merge=False)
    for name in cfg.get("test_sets") or {}:  # the preset's extra test sets too: nothing written outside tmp
        OmegaConf.update(cfg, f"test_sets.{name}.env", env, merge=False)
    return cfg


@pytest.mark.parametrize("preset,cls,params", [
    ("t1_vin_200_maze12", "VIN", {"steps": 40, "l_h": 150, "l_q": 10, "kernel": 3}),
    ("t1_gppn_200_maze12", "GPPN", {"steps": 40, "l_h": 150, "kernel": 7, "l_i": 1}),
    ("t1_gvin_200_maze12", "GVIN", {"steps": 40, "channels": 8, "hidden": 32}),
])
def test_baseline_row_trains_one_epoch(preset, cls, params, tiny_maze, tmp_path):
    cfg = _cfg(preset, tiny_maze, tmp_path)
    assert {k: cfg.model[k] for k in params} == params  # the paper's hyper-parameters reach the module
    splits = load_splits(cfg.env, ("train", "val"))
    tr = build_trainer(cfg, splits["train"], splits["val"])
    assert type(tr.net).__name__ == cls and tr.net.steps == params["steps"]
    before = [p.detach().clone() for p in tr.net.parameters()]
    tr.train()
    assert tr.epoch == 1
    changed = [not torch.equal(a, b.detach()) for a, b in zip(before, tr.net.parameters())]
    assert any(changed) and all(torch.isfinite(p).all() for p in tr.net.parameters())
    assert type(load_model(tmp_path / "ck" / "best.pt")).__name__ == cls
    assert read_model_file(tmp_path / "ck" / "best.pt")["model"]["steps"] == params["steps"]


def test_gppn_row_uses_full_policy_supervision_and_records_protocol(tiny_maze, tmp_path):
    cfg = _cfg("t1_gppn_200_maze12", tiny_maze, tmp_path)
    assert cfg.loss.nodes == "all"
    OmegaConf.update(cfg, "model.steps", 3)  # keep the run short: the protocol is what is checked here
    res = run_training(cfg)
    saved = json.loads((tmp_path / "ck" / "metrics.json").read_text())
    proto = saved["protocol"]
    assert proto["supervision"].startswith("every reachable node")
    assert (proto["epochs_run"], proto["epochs_budget"], proto["train_size"], proto["seed"]) == (1, 1, 4, 0)
    assert proto["wall_time_s"] > 0 and "validation" in proto["selection"]
    assert 0.0 <= res["test"]["acc"] <= 1.0 and "diff_gvin" in res["test"] and "diff_grmpn" in res["test"]
