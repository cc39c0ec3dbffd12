import pytest

import torchrl_grmpn as tg
from torchrl_grmpn.report.plots.figures import value_maps
from torchrl_grmpn.report.paper.presets import preset_text
from torchrl_grmpn.report.paper.recipes import (BASELINE_LOSS, BASELINE_TRAINER, GRMPN_RECIPE, GVIN_DENSE_GRAPH_RECIPE,
                                                WEIGHTED_GRAPH_RECIPE)
from torchrl_grmpn.report.paper.tables import rows
from torchrl_grmpn.trainers.config import CONFIG_DIR, compose


def test_every_row_has_a_shipped_preset_matching_the_spec():
    for table in ("table1", "table2", "table3", "table4", "table5", "table7"):
        for row in rows(table):
            path = CONFIG_DIR / "trainer" / f"{row.preset}.yaml"
            assert path.read_text() == preset_text(row), f"regenerate {path} with write_presets"


def test_preset_composes_with_paper_hyperparameters():
    """Paper sizes and k everywhere; GrMPN rows add our recipe, the baselines keep RMSProp at 1e-3."""
    cfg = compose(["trainer=t1_grmpn_gn_1000_maze20"])
    assert (cfg.model.variant, cfg.model.hidden, cfg.model.steps) == ("gn", 32, 20)
    assert cfg.model.state_update == GRMPN_RECIPE["model"]["state_update"]
    assert (cfg.trainer.optimizer, cfg.trainer.lr, cfg.trainer.lr_schedule) == (
        "rmsprop", GRMPN_RECIPE["trainer"]["lr"], GRMPN_RECIPE["trainer"]["lr_schedule"])
    assert cfg.env.name == "maze20_1000" and cfg.paper.numbers["20x20"].acc == pytest.approx(96.07)
    assert cfg.model.readout == "value"  # unit-cost lattices: a neighbour's value ranks its move
    for preset in ("t2_grmpn_gat_dense10", "t4_grmpn_gn_prm2d", "t5_mlp_grmpn_gat_baxter", "t7_grmpn_gn_treelike"):
        assert compose([f"trainer={preset}"]).model.readout == WEIGHTED_GRAPH_RECIPE["readout"], preset
    # GVIN on Dense graphs: a kernel that discounts each edge, and the edge's share of the backup
    for preset in ("t2_gvin_dense10", "t2_gvin_dense100"):
        model = compose([f"trainer={preset}"]).model
        assert {k: model[k] for k in GVIN_DENSE_GRAPH_RECIPE} == GVIN_DENSE_GRAPH_RECIPE, preset
    for preset in ("t1_gvin_200_maze12", "t3_gvin_sparse10", "t4_gvin_prm2d", "t7_gvin_treelike"):  # GVIN's own
        model = compose([f"trainer={preset}"]).model
        assert (model.kernel_norm, model.readout) == ("softmax", "value"), preset
    # a forest has one path per pair: the value readout is exact there (analysis.value_readout_ceiling)
    assert compose(["trainer=t4_grmpn_gat_forest"]).model.readout == "value"
    cfg = compose(["trainer=t1_gppn_200_maze12"])
    assert (cfg.trainer.optimizer, cfg.trainer.lr, cfg.trainer.lr_schedule) == ("rmsprop", 1e-3, "none")
    cfg = compose(["trainer=t1_vin_200_maze12"])  # VIN: clipped, at 5e-3, on its last step (BASELINE_*)
    assert (cfg.trainer.lr, cfg.trainer.clip_norm, cfg.loss.deep_supervision) == (
        BASELINE_TRAINER["vin"]["lr"], BASELINE_TRAINER["vin"]["clip_norm"], BASELINE_LOSS["vin"]["deep_supervision"])


def test_value_maps_on_a_lattice(tmp_path):
    g = tg.graphs.from_edge_list([[0, 1], [1, 2], [2, 3]], pos=[[0, 0], [0, 1], [1, 1], [2, 1]], goal=3,
                                 directed=False)
    p = value_maps(tg.modules.GrMPN(hidden=8, steps=3), g, tmp_path / "v.png")
    assert p.stat().st_size > 1000


def test_table4_and_table5_presets_compose():
    cfg = compose(["trainer=t4_grmpn_gat_t"])
    assert cfg.env.name == "treelike50" and cfg.paper.train_from == "t7_grmpn_gat_treelike"
    assert cfg.test_sets.prm2d_500.env == "prm2d_500" and cfg.test_sets.prm2d_500.steps == 80
    cfg = compose(["trainer=t5_gn_grmpn_gn_baxter"])
    assert (cfg.env.name, cfg.model.variant, cfg.model.node_encoder, cfg.model.pos_dim, cfg.model.hidden) == (
        "baxter", "gn", "gn", 7, 32)
    net = tg.trainers.build_model({k: v for k, v in cfg.model.items()})
    assert isinstance(net, tg.modules.GrMPN)


def test_baseline_model_presets_match_the_modules():
    for name, params in {"vin": {"steps": 40, "l_h": 150, "l_q": 10, "kernel": 3},
                         "gppn": {"steps": 20, "l_h": 150, "kernel": 7, "l_i": 1},
                         "gvin": {"steps": 20, "channels": 8, "hidden": 32, "pos_dim": 2, "gamma": 0.99}}.items():
        cfg = compose([f"model={name}"])
        assert {k: cfg.model[k] for k in params} == params
        net = tg.trainers.build_model(dict(cfg.model))
        assert type(net).__name__ == name.upper() and net.steps == params["steps"]
