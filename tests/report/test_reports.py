import pytest

import torchrl_grmpn as tg
from torchrl_grmpn.report.figures import value_maps
from torchrl_grmpn.report.paper_tables import preset_text, rows
from torchrl_grmpn.trainers.config import CONFIG_DIR, compose


def test_every_row_has_a_shipped_preset_matching_the_spec():
    for table in ("table1", "table2", "table3", "table7"):
        for row in rows(table):
            path = CONFIG_DIR / "trainer" / f"{row.preset}.yaml"
            assert path.read_text() == preset_text(row), f"regenerate {path} with write_presets"


def test_preset_composes_with_paper_hyperparameters():
    cfg = compose(["trainer=t1_grmpn_gn_1000_maze20"])
    assert (cfg.model.variant, cfg.model.hidden, cfg.model.steps) == ("gn", 32, 20)
    assert (cfg.trainer.optimizer, cfg.trainer.lr) == ("rmsprop", 1e-3)
    assert cfg.env.name == "maze20_1000" and cfg.paper.numbers["20x20"].acc == pytest.approx(96.07)


def test_value_maps_on_a_lattice(tmp_path):
    g = tg.graphs.from_edge_list([[0, 1], [1, 2], [2, 3]], pos=[[0, 0], [0, 1], [1, 1], [2, 1]], goal=3,
                                 directed=False)
    p = value_maps(tg.modules.GrMPN(hidden=8, steps=3), g, tmp_path / "v.png")
    assert p.stat().st_size > 1000
