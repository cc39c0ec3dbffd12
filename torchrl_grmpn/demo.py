"""``grmpn demo`` / ``make demo``: 16x16 mazes -> GrMPN-GAT -> Acc/Succ/Diff table -> value-map figure.

Generates a small 16x16 maze set (GPPN generator, 7 demonstrations per maze), trains GrMPN-GAT
(16 hidden units, the paper's k = 15; our recipe: residual node state, RMSProp lr 3e-3 with a
cosine schedule, k drawn from 15..30 per batch, step t supervised only within t hops of the goal) on
the demonstration nodes, selects the best epoch on the validation split at k = 30, evaluates it on the
test split at k = 30, writes the metrics table
(``<out>/metrics.md``), the value maps of a test maze per processing step with the greedy and the
optimal path (``<out>/value_maps.png``) and the learning curves (``<out>/curves.png``).
A few minutes on 2 CPU cores; a second run resumes from ``<out>/checkpoints``. The console shows one
progress bar per stage and one line per epoch; every metric is in the CSV log under ``<out>/logs``.
"""
from __future__ import annotations

import logging
import pathlib
import time

from torchrl_grmpn import data
from torchrl_grmpn.objectives import GrMPNImitationLoss
from torchrl_grmpn.report.paper.recipes import GRMPN_RECIPE, steps_range_recipe
from torchrl_grmpn.report.plots.figures import learning_curves
from torchrl_grmpn.report.plots.figures import value_maps
from torchrl_grmpn.trainers import ImitationTrainer, build_model, load_model, seed_everything
from torchrl_grmpn.trainers.run import evaluate_with_progress

__all__ = ["run_demo"]

log = logging.getLogger(__name__)


def run_demo(out: str | pathlib.Path = "demo_out", *, train: int = 300, val: int = 50, test: int = 200,
             epochs: int = 20, batch_size: int = 16, seed: int = 0, workers: int = 1,
             progress: bool | None = None) -> dict:
    """Run the demo pipeline into ``out``; returns ``{"metrics", "figure", "curves", "checkpoint", "seconds"}``.

    ``progress`` (default: whether this module logs at INFO) shows the generation, training and
    evaluation bars.
    """

    t0 = time.time()
    progress = log.isEnabledFor(logging.INFO) if progress is None else bool(progress)
    out = pathlib.Path(out)
    ds_path = out / "data" / "maze16"
    if not ds_path.exists():
        data.generate("maze", str(ds_path), splits={"train": train, "val": val, "test": test}, seed=seed,
                      workers=workers, size=16, cost="gppn", num_demos=7, progress=progress)
    ds = data.load(str(ds_path))
    k = 15
    spec = {"_target_": "torchrl_grmpn.modules.GrMPN", "variant": "gat", "hidden": 16, "steps": k,
            **GRMPN_RECIPE["model"]}
    seed_everything(seed)  # before building: the initial weights follow from the seed too
    net = build_model(spec)
    steps_range = steps_range_recipe(k)
    test_k = steps_range["trainer"]["eval_steps"]
    trainer = ImitationTrainer(
        GrMPNImitationLoss(net, nodes="demo", **steps_range["loss"]), ds.split("train"), ds.split("val"),
        epochs=epochs, batch_size=batch_size, **GRMPN_RECIPE["trainer"], eval_kwargs={"steps": test_k},
        logger="csv", log_dir=out / "logs", exp_name="demo", checkpoint_dir=out / "checkpoints",
        model_spec=spec, seed=seed, progress_bar=progress,
    )
    trainer.resume()
    trainer.train()
    best = load_model(out / "checkpoints" / "best.pt")
    test_gb = ds.split("test")[0 : len(ds.split("test"))]
    metrics = evaluate_with_progress(best, test_gb, threshold=3.0, steps=test_k, desc="test")
    fig = value_maps(best, test_gb[:1], out / "value_maps.png", steps=test_k,
                     title="GrMPN-GAT on a 16x16 test maze: values per processing step, greedy and optimal path")
    curves = learning_curves(out / "logs" / "demo", out / "curves.png")
    return {"metrics": metrics, "figure": fig, "curves": curves, "checkpoint": out / "checkpoints" / "best.pt",
            "seconds": time.time() - t0}
