"""Evaluation on extra test datasets (Table 4's 200/500-node test sets): fixed k, k chosen per test set."""
import json

import pytest
from omegaconf import OmegaConf

import torchrl_grmpn as tg
from torchrl_grmpn.modules.steps import suggest_steps
from torchrl_grmpn.trainers.build import load_splits
from torchrl_grmpn.trainers.run import run_training
from torchrl_grmpn.trainers.config import compose
from torchrl_grmpn.trainers.imitation import as_graph_batch
from torchrl_grmpn.trainers.testsets import collect_test_sets, evaluate_test_sets


def _maze_env(tmp_path, name, size, splits):
    return {"name": name, "generator": "maze", "params": {"size": size, "cost": "gppn", "num_demos": 7},
            "splits": splits, "split_params": {}, "seed": 1, "root": str(tmp_path / name)}


def test_fixed_and_auto_steps_on_another_dataset(tmp_path):
    big = _maze_env(tmp_path, "big", 12, {"test": 3})
    cfg = {"trainer": {"threshold": 3.0, "eval_batch_size": 2},
           "test_sets": {"k5": {"env": big, "steps": 5}, "auto": {"env": big, "steps": "auto", "threshold": 1.0}}}
    net = tg.modules.GrMPN(hidden=8, steps=3)
    res = evaluate_test_sets(net, cfg)
    gb = as_graph_batch(load_splits(big, ("test",))["test"])
    assert res["k5"]["steps"] == 5 and res["k5"]["num_graphs"] == 3
    assert res["auto"]["steps"] == suggest_steps(gb, minimum=3) > 5  # long maze corridors need more than 5
    m = tg.trainers.evaluate_planner(net, gb, steps=5)
    assert res["k5"]["acc"] == pytest.approx(m["acc"]) and res["k5"]["succ"] == pytest.approx(m["succ"])
    assert net.steps == 3  # the model's own k is untouched


def test_auto_steps_are_left_to_a_model_whose_own_k_is_auto(tmp_path):
    """GrMPN-BF runs to its fixed point: a test set at "auto" calls it so, and records no fixed k."""
    big = _maze_env(tmp_path, "big", 12, {"test": 3})
    net = tg.modules.BellmanGrMPN()
    res = evaluate_test_sets(net, {"trainer": {"threshold": 3.0}, "test_sets": {"auto": {"env": big, "steps": "auto"}}})
    assert res["auto"]["acc"] == 1.0 and res["auto"]["steps"] != res["auto"]["steps"]  # NaN: the model chose
    assert net.steps == "auto"


def test_bad_test_set_specs():
    with pytest.raises(ValueError, match="test_sets.x"):
        collect_test_sets({"test_sets": {"x": {"split": "test"}}})
    with pytest.raises(ValueError, match="steps"):
        collect_test_sets({"test_sets": {"x": {"env": {"name": "a"}, "steps": "many"}}})
    with pytest.raises(ValueError, match="unknown env preset"):
        collect_test_sets({"test_sets": {"x": {"env": "no_such_preset"}}})


def test_run_training_writes_test_set_metrics(tmp_path):
    cfg = compose(["model=grmpn_gat", "model.hidden=8", "model.steps=3", "trainer.epochs=1", "trainer.batch_size=4",
                   "trainer.logger=none", "trainer.progress_bar=false", f"trainer.checkpoint_dir={tmp_path / 'ck'}",
                   "+paper.test_splits=[]"])
    OmegaConf.update(cfg, "env", _maze_env(tmp_path, "small", 8, {"train": 4, "val": 2}), merge=False)
    OmegaConf.update(cfg, "test_sets", {"larger": {"env": _maze_env(tmp_path, "larger", 10, {"test": 2}),
                                                   "steps": 6}}, merge=False)
    run_training(cfg)
    saved = json.loads((tmp_path / "ck" / "metrics.json").read_text())
    assert "test" not in saved and saved["larger"]["steps"] == 6 and 0 <= saved["larger"]["acc"] <= 1


def test_a_test_set_runs_anytime_when_asked(tmp_path):
    big = _maze_env(tmp_path, "big", 10, {"test": 2})
    net = tg.modules.GrMPN(hidden=8, steps=3)
    res = evaluate_test_sets(net, {"trainer": {"threshold": 3.0},
                                   "test_sets": {"any": {"env": big, "steps": 12, "anytime": True}}})
    gb = as_graph_batch(load_splits(big, ("test",))["test"])
    m = tg.trainers.evaluate_planner(net, gb, steps=12, anytime=True)
    assert res["any"]["acc"] == pytest.approx(m["acc"]) and res["any"]["succ"] == pytest.approx(m["succ"])
    assert res["any"]["succ"] >= tg.trainers.evaluate_planner(net, gb, steps=3, anytime=True)["succ"]  # never worse
    assert net.anytime is False  # the model's own default is untouched
    with pytest.raises(ValueError, match="test_sets.x.anytime"):
        collect_test_sets({"test_sets": {"x": {"env": big, "anytime": "yes"}}})
