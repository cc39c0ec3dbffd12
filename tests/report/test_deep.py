"""The learned updates past their training size: each remedy row undoes one choice of the deep recipe, and the
section reads its targets off the results."""
from __future__ import annotations

from omegaconf import OmegaConf

from torchrl_grmpn.report.experiments import deep


def _recipe(cfg):
    return {**{f"model.{k}": v for k, v in OmegaConf.to_container(cfg.model).items()},
            **{f"loss.{k}": v for k, v in OmegaConf.to_container(cfg.loss).items()}}


def test_every_remedy_row_differs_from_the_deep_recipe_in_what_it_names_and_runs_apart(tmp_path):
    base = _recipe(deep.row_config(next(r for r in deep.DEEP_ROWS if r.key == "deep_gn"), str(tmp_path)))
    assert base["model.norm"] == "spectral" and base["model.absorbing_goal"] and base["loss.value_weight"] > 0
    dirs = set()
    for row in deep.DEEP_ROWS:
        if row.checkpoint is not None:
            continue
        cfg = deep.row_config(row, str(tmp_path))
        dirs.add(cfg.trainer.checkpoint_dir)
        changed = {k for k, v in _recipe(cfg).items() if base.get(k) != v}
        named = {o.split("=")[0] for o in row.overrides if not o.startswith("model=")}
        if row.key.startswith("gn_"):
            assert changed == named, row.key
    assert len(dirs) == sum(r.checkpoint is None for r in deep.DEEP_ROWS)


def _entry(succ_1x, succ_2x, succ_4x, auto):
    raw = {"1.0": {"succ": succ_1x}, "2.0": {"succ": succ_2x}, "4.0": {"succ": succ_4x}}
    return {"raw": raw, "anytime": raw, "auto": {"succ": auto}, "auto_anytime": {"succ": auto}}


def test_the_targets_and_tables_are_read_off_the_results():
    results = {"deep_gn": {"remedy": "deep", "updates": 320, "val_best": 1.0,
                           "sets": {"maze64": _entry(0.99, 1.0, 1.0, 1.0), "maze128": _entry(0.93, 0.89, 0.95, 0.88)}}}
    text = deep.targets_markdown(results)
    assert "64×64 ≥ 95, as the planner is at `\"auto\"`: 100.0, met" in text
    assert "128×128 ≥ 90, as the planner is at `\"auto\"`: 88.0, missed by 2.0 points" in text
    assert "largest drop 4.0 (maze 128×128), missed by 3.5 points" in text
    table = deep.deep_markdown(results)
    assert "| 320 | 100.0 | - | 99.0 · 100.0 · 100.0 · 100.0 | 93.0 · 89.0 · 95.0 · 88.0 | - |" in table
    assert deep.targets_markdown({}) == "- `deep_gn`: not evaluated."
