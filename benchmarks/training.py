"""Wall time to train GrMPN-GAT on 16x16 mazes (1000 training mazes) to validation Acc 95.7 (target <= 3 min, 2 cores).

Usage: ``python benchmarks/training.py [--quick] [--threads 2] [--recipe ours|fixed-k|paper] [--epochs 12]``.
``--recipe ours`` (default) trains with the recipe of the Table 1 preset ``t1_grmpn_gat_1000_maze16``:
residual node-state update, RMSProp 3e-3, cosine schedule over ``--epochs``, k drawn from 15..30 per
minibatch with horizon-masked deep supervision, validation at k = 30. ``--recipe fixed-k`` is the same
at a fixed k = 15 with plain deep supervision (the presets before horizon masking); ``--recipe paper``
the paper's (plain update, RMSProp 1e-3, no schedule, k = 15). Training stops once validation Acc
reaches the target. ``--quick`` uses 100 training mazes,
2 epochs and no target, to check that the script runs. Dataset generation is not timed.
"""
import argparse
import pathlib
import tempfile
import time

if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("--quick", action="store_true")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--epochs", type=int, default=12)
    p.add_argument("--recipe", choices=("ours", "fixed-k", "paper"), default="ours")
    p.add_argument("--target", type=float, default=0.957)
    p.add_argument("--data", default=None, help="existing maze16 dataset (default: generate into a temp dir)")
    a = p.parse_args()
    import torch

    import torchrl_grmpn as tg
    from torchrl_grmpn.report.paper.recipes import GRMPN_RECIPE, steps_range_recipe
    from torchrl_grmpn.objectives import GrMPNImitationLoss
    from torchrl_grmpn.trainers import ImitationTrainer, seed_everything

    torch.set_num_threads(a.threads)
    ntrain, epochs = (100, 2) if a.quick else (1000, a.epochs)
    with tempfile.TemporaryDirectory() as d:
        data = a.data or str(pathlib.Path(d) / "maze16")
        if a.data is None:
            tg.data.generate("maze", data, splits={"train": ntrain, "val": 100}, seed=0, workers=a.threads,
                             size=16, cost="gppn", num_demos=7, progress=False)
        ds = tg.data.load(data)
        recipe = {"model": {}, "trainer": {"lr": 1e-3}} if a.recipe == "paper" else GRMPN_RECIPE
        k = 15
        spec = {"_target_": "torchrl_grmpn.modules.GrMPN", "variant": "gat", "hidden": 16, "steps": k,
                **recipe["model"]}
        seed_everything(0)  # the initial weights too: the trainer seeds only what follows
        net = tg.trainers.build_model(spec)
        # as the Table 1 presets: k..2k, horizon-masked, validated at 2k
        steps_range = steps_range_recipe(k) if a.recipe == "ours" else {"loss": {}, "trainer": {"eval_steps": k}}
        loss = GrMPNImitationLoss(net, nodes="demo", **steps_range["loss"])
        tr = ImitationTrainer(loss, ds.split("train"), ds.split("val"), epochs=epochs, batch_size=32,
                              **recipe["trainer"], logger="none", progress_bar=False,
                              eval_kwargs={"steps": steps_range["trainer"]["eval_steps"]},
                              target=None if a.quick else a.target, seed=0)
        t0 = time.perf_counter()
        tr.train()
        dt = time.perf_counter() - t0
    best = tr.validation.best
    print(f"training.py: maze16 GrMPN-GAT train={ntrain} epochs_run={tr.epoch} best_val_acc={best:.4f} "
          f"target={'-' if a.quick else a.target} reached={best is not None and best >= a.target} "
          f"recipe={a.recipe} wall={dt:.1f}s threads={a.threads} (target <= 180 s)")
