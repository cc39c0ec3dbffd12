"""The VIN and GPPN rows of the hidden-cost table: scored at the fixed k they were trained with, on test sets that
exist."""
from __future__ import annotations

import pytest

from torchrl_grmpn.report.experiments.hidden import HIDDEN_ROWS
from torchrl_grmpn.trainers.config import compose

IMAGE_ROWS = [row for row in HIDDEN_ROWS if row.planner in ("VIN", "GPPN")]


def test_every_image_planner_has_a_row_per_lattice_domain():
    assert sorted((row.planner, row.preset) for row in IMAGE_ROWS) == [
        ("GPPN", "hidden_gppn_terrain"), ("GPPN", "hidden_gppn_terrain_types"),
        ("VIN", "hidden_vin_terrain"), ("VIN", "hidden_vin_terrain_types")]


@pytest.mark.parametrize("row", IMAGE_ROWS, ids=lambda r: r.preset)
def test_an_image_row_is_scored_at_its_training_k_on_its_env_splits(row):
    cfg = compose([f"trainer={row.preset}"])
    assert row.steps == cfg.model.steps and row.anytime is None
    assert {split for _, split in row.sets} <= set(cfg.env.splits) and row.figure_split in set(cfg.env.splits)
    assert all(t.steps == cfg.model.steps for t in cfg.test_sets.values())
