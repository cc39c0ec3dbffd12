"""``grmpn train [--config-dir DIR] [HYDRA_OVERRIDE ...]``: train a planner from a composed config."""
from __future__ import annotations

from typing import Sequence

import torch.distributed as dist
from hydra.errors import HydraException
from omegaconf.errors import OmegaConfBaseException

from torchrl_grmpn.cli.common import command_error
from torchrl_grmpn.report.plots.figures import write_run_curves
from torchrl_grmpn.trainers.config import compose
from torchrl_grmpn.trainers.run import format_metrics, init_distributed, is_distributed, run_training

__all__ = ["main", "TRAIN_USAGE"]

TRAIN_USAGE = """usage: grmpn train [--config-dir DIR] [HYDRA_OVERRIDE ...]

Train a planner by imitation of Dijkstra's expert. The config is composed with Hydra from the groups
env (a dataset preset), model, loss and trainer (a paper-table row preset); missing datasets are
generated first. The run directory (trainer.checkpoint_dir) gets best.pt, final.pt, metrics.json
and curves.png; the CSV log goes to trainer.log_dir/trainer.exp_name.

examples:
  grmpn train env=maze16_1000 model=grmpn_gat trainer.epochs=30
  grmpn train trainer=t1_grmpn_gat_200_maze16          # one row of the paper's Table 1
  grmpn train env=maze16_1000 model=grmpn_gn trainer.checkpoint_dir=runs/gn16 trainer.logger=tensorboard
  torchrun --standalone --nproc_per_node 2 -m torchrl_grmpn.cli train trainer=t1_grmpn_gat_1000_maze16

TorchRL groups: +replay_buffer=tensordict +storage=lazy_tensor +logger=tensorboard
Presets: grmpn generate --list (env), torchrl_grmpn/configs/trainer/*.yaml (trainer)."""


def main(argv: Sequence[str]) -> int:
    """``grmpn train [overrides...]``: e.g. ``grmpn train env=maze16 model=grmpn_gat trainer.epochs=5``."""
    if any(a in ("-h", "--help") for a in argv):
        print(TRAIN_USAGE)
        return 0
    argv = list(argv)
    config_dir = None
    if "--config-dir" in argv:
        i = argv.index("--config-dir")
        if i + 1 >= len(argv):
            raise ValueError("--config-dir needs a directory")
        config_dir = argv[i + 1]
        del argv[i : i + 2]
    try:
        cfg = compose(argv, config_dir=config_dir)
    except (HydraException, OmegaConfBaseException) as err:  # an unknown preset or key, a malformed override
        raise ValueError(f"overrides {' '.join(argv)!r}: {command_error(err)}") from err
    init_distributed()  # under torchrun: one process group, each rank its shard of every minibatch
    result = run_training(cfg, on_written=write_run_curves)
    if is_distributed():
        dist.destroy_process_group()
    if "test" in result:
        print(format_metrics({f"{cfg.env.name} / {cfg.model._target_.rsplit('.', 1)[-1]}": result["test"]}))
    if cfg.trainer.checkpoint_dir is not None:
        print(f"run directory: {cfg.trainer.checkpoint_dir}")
    return 0
