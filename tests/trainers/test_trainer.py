import pathlib

import networkx as nx
import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.objectives import GrMPNImitationLoss
from torchrl_grmpn.trainers import ImitationTrainer, load_model, read_model_file
from torchrl_grmpn.cli.plan import main as plan_main
from torchrl_grmpn.trainers.config import compose
from torchrl_grmpn.trainers.build import build_trainer

from tests.helpers import maze_batch


def _spec(**kw):
    return {"_target_": "torchrl_grmpn.modules.GrMPN", "variant": "gat", "hidden": 8, "steps": 4, **kw}


def test_training_improves_validation_and_keeps_best(tmp_path):
    gb = maze_batch(16, seed=2)
    net = tg.trainers.build_model(_spec())
    tr = ImitationTrainer(GrMPNImitationLoss(net, nodes="all"), gb[:12], gb[12:], epochs=6, batch_size=4,
                          lr=1e-2, logger="csv", log_dir=tmp_path / "logs", checkpoint_dir=tmp_path / "ck",
                          model_spec=_spec(), progress_bar=False, optimizer="adam", clip_norm=1.0)
    tr.train()
    hist = [h["acc"] for h in tr.validation.history]
    assert len(hist) == 6 and max(hist) > hist[0]
    best = read_model_file(tmp_path / "ck" / "best.pt")
    assert best["meta"]["epoch"] == tr.validation.best_epoch
    assert best["meta"]["val_acc"] == pytest.approx(max(hist))
    reloaded = load_model(tmp_path / "ck" / "best.pt")
    m = tg.trainers.evaluate_planner(reloaded, gb[12:])
    assert m["acc"] == pytest.approx(max(hist))  # the best model is the one that scored best on val
    assert (tmp_path / "logs" / "grmpn" / "scalars" / "loss_imitation.csv").exists()


def test_early_stopping_and_target(tmp_path):
    gb = maze_batch(8, seed=3)
    net = tg.trainers.build_model(_spec())
    tr = ImitationTrainer(GrMPNImitationLoss(net, nodes="all"), gb[:6], gb[6:], epochs=50, batch_size=6,
                          lr=0.0, patience=2, logger="none", progress_bar=False)
    tr.train()  # lr 0: no improvement after the first evaluation
    assert tr.epoch == 3 and tr.validation.stopped and tr.done
    tr2 = ImitationTrainer(GrMPNImitationLoss(tg.trainers.build_model(_spec()), nodes="all"), gb[:6], gb[6:],
                           epochs=50, batch_size=6, target=0.0, logger="none", progress_bar=False)
    tr2.train()
    assert tr2.epoch == 1


def test_bad_arguments():
    gb = maze_batch(4)
    loss = GrMPNImitationLoss(tg.trainers.build_model(_spec()), nodes="all")
    with pytest.raises(ValueError, match="optimizer"):
        ImitationTrainer(loss, gb, optimizer="sgdx", logger="none")
    with pytest.raises(TypeError, match="train_data"):
        ImitationTrainer(loss, [1, 2], logger="none")
    with pytest.raises(TypeError, match="loss_module"):
        ImitationTrainer(object(), gb, logger="none")


def test_hydra_config_with_torchrl_entries_trains_one_epoch(tmp_path):
    gb = maze_batch(10, seed=4)
    cfg = compose([
        "env=graph_dataset", "env.name=tiny", "env.generator=maze",
        "model=grmpn_gat", "model.hidden=8", "model.steps=3", "loss.nodes=demo",
        "trainer.epochs=1", "trainer.batch_size=4", f"trainer.checkpoint_dir={tmp_path / 'ck'}",
        "trainer.progress_bar=false",
        "+replay_buffer=tensordict", "+storage=lazy_tensor", "+sampler=without_replacement",
        "+logger=csv", "logger.exp_name=hydra", f"logger.log_dir={tmp_path / 'logs'}",
    ])
    tr = build_trainer(cfg, gb[:8], gb[8:])
    rb = tr._modules["minibatch_sampler"].replay_buffer
    assert type(rb).__name__ == "TensorDictReplayBuffer" and type(rb._storage).__name__ == "LazyTensorStorage"
    assert type(tr.logger).__name__ == "CSVLogger" and isinstance(tr.optimizer, torch.optim.RMSprop)
    tr.train()
    assert tr.epoch == 1 and (tmp_path / "ck" / "best.pt").exists()
    assert read_model_file(tmp_path / "ck" / "best.pt")["model"]["steps"] == 3
    assert isinstance(load_model(tmp_path / "ck" / "best.pt"), tg.modules.GrMPN)


def test_plan_cli_on_networkx_graphml(tmp_path, capsys):
    gb = maze_batch(12, seed=5)
    net = tg.trainers.build_model(_spec())
    tr = ImitationTrainer(GrMPNImitationLoss(net, nodes="all"), gb, None, epochs=2, batch_size=4,
                          lr=1e-2, logger="none", model_spec=_spec(), progress_bar=False)
    tr.train()
    model = tr.save_model(tmp_path / "m.pt")
    G = nx.grid_2d_graph(4, 4)
    G = nx.convert_node_labels_to_integers(G, label_attribute="rc")
    for n in G:
        r, c = G.nodes[n].pop("rc")
        G.nodes[n]["x"], G.nodes[n]["y"] = float(r), float(c)
    nx.write_graphml(G, tmp_path / "g.graphml")
    rc = plan_main(["--checkpoint", str(model), "--graph", str(tmp_path / "g.graphml"), "--start", "0",
                    "--goal", "15", "--json"])
    import json

    res = json.loads(capsys.readouterr().out)
    assert res["optimal_cost"] == pytest.approx(6.0)  # 6 unit steps on a 4x4 4-connected grid
    path = [int(v) for v in res["path"]]
    assert path[0] == 0 and all(G.has_edge(u, v) for u, v in zip(path, path[1:]))
    if res["reached"]:
        assert rc == 0 and path[-1] == 15 and res["cost"] >= res["optimal_cost"] - 1e-6


def _legacy_run(tmp_path, monkeypatch):
    """A 1-epoch run checkpointed as before checkpoints carried the clock; returns a factory of trainers on it."""
    from torchrl_grmpn.trainers import hooks

    gb = maze_batch(8, seed=1)

    def trainer(epochs):
        net = tg.trainers.build_model(_spec())
        return ImitationTrainer(GrMPNImitationLoss(net, nodes="demo"), gb[:6], gb[6:], epochs=epochs, batch_size=3,
                                logger="none", checkpoint_dir=tmp_path, progress_bar=False)

    with monkeypatch.context() as m:
        m.setattr(hooks.TrainingClock, "register", lambda self, trainer, name="clock": None)
        trainer(1).train()
    return trainer


def test_resume_from_a_checkpoint_without_the_clock_marks_the_wall_time_incomplete(tmp_path, monkeypatch):
    trainer = _legacy_run(tmp_path, monkeypatch)
    old = trainer(2)
    assert old.resume() and old.epoch == 1
    assert not old.clock.complete and old.clock.earlier_s == 0
    old.train()
    later = trainer(3)
    assert later.resume() and later.epoch == 2
    assert not later.clock.complete and later.clock.earlier_s > 0  # still incomplete, and says so


def test_a_checkpoint_without_the_clock_takes_the_earlier_time_from_its_runs_metrics(tmp_path, monkeypatch):
    import json

    from torchrl_grmpn.trainers.run import carry_recorded_wall_time

    trainer = _legacy_run(tmp_path, monkeypatch)
    metrics = tmp_path / "metrics.json"

    def recorded(**protocol):
        metrics.write_text(json.dumps({"protocol": {"epochs_run": 1, "wall_time_s": 40.0, "resumed": False,
                                                    **protocol}}))
        later = trainer(2)
        assert later.resume() and not later.clock.complete
        return carry_recorded_wall_time(later, metrics), later.clock

    carried, clock = recorded()
    assert carried and clock.complete and clock.earlier_s == 40.0 and clock.elapsed_s >= 40.0
    assert recorded(epochs_run=2)[0] is False  # that metrics.json describes another checkpoint
    assert recorded(wall_time_complete=False)[0] is False  # its own time was incomplete
    assert recorded(resumed=True)[0] is False  # an older file of a resumed run: its time covered its last process
    recorded(epochs_run=0)  # a file that would fit a fresh trainer's epoch 0
    assert not carry_recorded_wall_time(trainer(2), metrics)  # not resumed: its own clock is complete
