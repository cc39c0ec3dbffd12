"""The console of a training run: one short line an epoch; the full metrics in the logger and the run directory."""
import logging

import torchrl_grmpn as tg
from torchrl_grmpn.objectives import GrMPNImitationLoss
from torchrl_grmpn.report.plots.figures import value_maps
from torchrl_grmpn.trainers import ImitationTrainer


def _maze_batch(n=6):
    import numpy as np

    from torchrl_grmpn.domains import get_generator

    gen = get_generator("maze")
    samples = [gen(np.random.default_rng(i), size=8) for i in range(n)]
    return tg.graphs.with_expert(tg.graphs.stack([
        tg.graphs.from_edge_list(s.edges, len(s.pos), goal=s.goal, cost=s.cost, pos=s.pos) for s in samples]))


def test_one_short_info_line_per_epoch_and_every_metric_in_the_csv_log(tmp_path, caplog):
    gb = _maze_batch()
    net = tg.modules.GrMPN(hidden=8, steps=4)
    trainer = ImitationTrainer(GrMPNImitationLoss(net, nodes="all"), gb, gb, epochs=2, batch_size=3, logger="csv",
                               log_dir=tmp_path / "logs", exp_name="run", checkpoint_dir=tmp_path / "ckpt")
    with caplog.at_level(logging.INFO, logger="torchrl_grmpn.trainers.hooks"):
        trainer.train()
    lines = [r.getMessage() for r in caplog.records if r.name == "torchrl_grmpn.trainers.hooks"
             and r.levelno == logging.INFO]
    assert [ln.split(":")[0] for ln in lines] == ["epoch 1/2", "epoch 2/2"]
    assert all(len(ln) < 80 and "val Acc" in ln and "val Succ" in ln and "loss" in ln for ln in lines), lines
    scalars = {p.relative_to(tmp_path / "logs" / "run" / "scalars").as_posix()
               for p in (tmp_path / "logs" / "run" / "scalars").rglob("*.csv")}
    assert {"loss_imitation.csv", "val/acc.csv", "val/succ.csv", "val/diff_gvin.csv", "val/num_nodes.csv"} <= scalars
    assert trainer.progress.bar is None  # closed at the end of the run

    from omegaconf import OmegaConf

    from torchrl_grmpn.report.plots.figures import write_learning_curves

    cfg = OmegaConf.create({"log_dir": str(tmp_path / "logs"), "exp_name": "run"})
    assert write_learning_curves(cfg, tmp_path / "ckpt" / "curves.png").stat().st_size > 5000


def test_value_maps_carry_a_colour_bar_start_goal_and_both_paths():
    gb = _maze_batch(1)
    fig = value_maps(tg.modules.GrMPN(hidden=8, steps=4), gb, None)
    labels = fig.legends[0].get_texts()
    names = {t.get_text().split(",")[0] for t in labels}
    assert {"optimal (Dijkstra)", "greedy (planner)", "start", "goal"} <= names
    assert any(ax.get_label() == "<colorbar>" for ax in fig.axes)
    import matplotlib.pyplot as plt

    plt.close(fig)
