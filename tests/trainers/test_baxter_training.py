"""A tiny Table 5 run: the preset's model, loss and trainer on a few small Baxter roadmaps lower the loss."""
from __future__ import annotations

import torch
from hydra.utils import instantiate

import torchrl_grmpn as tg
from torchrl_grmpn.trainers import ImitationTrainer, seed_everything
from torchrl_grmpn.trainers.config import compose
from torchrl_grmpn.trainers.imitation import as_graph_batch


def test_a_tiny_baxter_run_lowers_the_loss(tmp_path):
    # coarse edge checks keep the generation fast; the roadmaps are real PRM* roadmaps in random scenes
    tg.data.generate("baxter", str(tmp_path / "baxter"), splits={"train": 8, "val": 2}, seed=0, num_nodes=40,
                     num_starts=5, resolution=0.05, progress=False)
    ds = tg.data.load(str(tmp_path / "baxter"))
    cfg = compose(["trainer=t5_mlp_grmpn_gat_baxter"])
    assert (cfg.model.pos_dim, cfg.model.node_encoder, cfg.loss.nodes) == (7, "mlp", "all")
    train = as_graph_batch(ds.split("train"), "train")
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        seed_everything(0)
        net = instantiate(cfg.model, _convert_="all")
        loss = instantiate(cfg.loss)(net)
        with torch.no_grad():
            before = float(loss(train.clone())["loss_imitation"])
        trainer = ImitationTrainer(loss, ds.split("train"), ds.split("val"), epochs=10, batch_size=2, lr=3e-3,
                                   clip_norm=1.0, eval_kwargs={"threshold": 0.1}, logger=None,
                                   checkpoint_dir=None, progress_bar=False)
        trainer.train()
        with torch.no_grad():
            after = float(loss(train.clone())["loss_imitation"])
    finally:
        torch.set_num_threads(n)
    assert after < 0.8 * before, (before, after)
