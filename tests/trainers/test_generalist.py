"""The generalist: its mixed training batch, a tiny training run, and shipping it with its scale results."""
from __future__ import annotations

import json

import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.trainers import generalist


def test_mixed_batch_pads_every_family_into_one_labelled_batch():
    gb = generalist.mixed_batch([("maze", {"size": 6}, 2), ("delaunay", {"num_nodes": 30}, 3)], seed=0)
    assert gb.batch_size == torch.Size([5]) and gb.get(K.NBR).shape[1] >= 30
    again = generalist.mixed_batch([("maze", {"size": 6}, 2), ("delaunay", {"num_nodes": 30}, 3)], seed=0)
    assert (gb == again).all()  # seeded


@pytest.mark.parametrize("recipe, anytime", [("gat", True), ("bf", False), ("gn-deep", False)])
def test_a_tiny_generalist_trains_ships_and_loads_at_auto(tmp_path, recipe, anytime):
    mix = (("maze", {"size": 5}, 8), ("delaunay", {"num_nodes": 20}, 8))
    trainer = generalist.train_generalist(tmp_path / "run", epochs=2, train_mix=mix, val_mix=mix[:1],
                                          progress_bar=False, recipe=recipe)
    assert trainer.validation.best_epoch >= 1
    name = generalist.RECIPES[recipe].name
    target = tmp_path / "pretrained"
    scale = tmp_path / "scale.json"
    scale.write_text(json.dumps({name: {"sets": {"knn2000": {  # the entry records the mode the planner loads in
        "auto_anytime": {"acc": 0.5, "succ": 0.9, "diff_grmpn": 0.01},
        "auto": {"acc": 0.4, "succ": 0.8, "diff_grmpn": 0.02}}}}}))
    entry = generalist.ship_generalist(tmp_path / "run", scale, target, recipe=recipe)
    assert entry["anytime"] is anytime and entry["steps"] == "auto"
    assert entry["test"]["knn2000"]["succ"] == (0.9 if anytime else 0.8)
    assert json.loads((target / "index.json").read_text())[name] == entry
    net = tg.trainers.load_model(target / f"{name}.pt")
    assert net.steps == "auto"
    with pytest.raises(ValueError, match="recipe must be one of"):
        generalist.train_generalist(tmp_path / "x", recipe="vin")
