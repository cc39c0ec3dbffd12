"""Config dataclasses of the project, registered in TorchRL's Hydra ConfigStore.

Importing this module registers (next to TorchRL's own entries of
:mod:`torchrl.trainers.algorithms.configs`, e.g. ``replay_buffer``, ``storage``, ``sampler``,
``logger``):

==========  =====================  ==========================================================
group       name                   node
==========  =====================  ==========================================================
env         graph_dataset          :class:`GraphDatasetConfig` (a dataset / env preset)
model       grmpn                  :class:`GrMPNConfig` (``grmpn_gat``, ``grmpn_gn`` presets)
model       grmpn_bf_base          :class:`BellmanGrMPNConfig` (``grmpn_bf`` preset; ours)
model       vin_base, gppn_base,   :class:`VINConfig`, :class:`GPPNConfig`, :class:`GVINConfig`
            gvin_base              (``vin``, ``gppn``, ``gvin`` presets)
loss        grmpn_imitation        :class:`ImitationLossConfig`
trainer     grmpn_imitation        :class:`ImitationTrainerConfig`
(primary)   grmpn_train            :class:`TrainConfig`: env + model + loss + trainer
==========  =====================  ==========================================================

The YAML presets of ``torchrl_grmpn/configs/{env,model,trainer}`` (one trainer preset per row of
the paper's Tables 1, 2, 3 and 7) extend these nodes; :func:`compose` builds a config from them
with Hydra's compose API.
"""
from __future__ import annotations

import pathlib
from dataclasses import dataclass, field
from typing import Any, List, Optional, Sequence

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf
from torchrl.trainers.algorithms.configs.trainers import TrainerConfig  # noqa: F401  (registers TorchRL's)

__all__ = [
    "GraphDatasetConfig",
    "GrMPNConfig",
    "BellmanGrMPNConfig",
    "VINConfig",
    "GPPNConfig",
    "GVINConfig",
    "ImitationLossConfig",
    "ImitationTrainerConfig",
    "TrainConfig",
    "CONFIG_DIR",
    "register_configs",
    "compose",
]

#: the shipped YAML presets (``env/``, ``model/``, ``trainer/``)
CONFIG_DIR = pathlib.Path(__file__).resolve().parent.parent / "configs"


@dataclass
class GraphDatasetConfig:
    """A dataset (and the env over it): what :func:`torchrl_grmpn.data.generate` needs to make it.

    Attributes:
        name: preset name (``maze16``, ``dense100``, ...).
        generator: registered generator (``maze``, ``irregular``, ``prm2d``, ``baxter``).
        params: generator keyword arguments.
        splits: graphs per split, e.g. ``{train: 1000, val: 200, test: 1000}``.
        split_params: per-split overrides of ``params`` (e.g. larger test graphs).
        seed: generation seed.
        root: the dataset directory (e.g. ``data/maze16``).
    """

    name: str = MISSING
    generator: str = MISSING
    params: dict = field(default_factory=dict)
    splits: dict = field(default_factory=dict)
    split_params: dict = field(default_factory=dict)
    seed: int = 0
    root: str = "data/dataset"


@dataclass
class GrMPNConfig:
    """:class:`torchrl_grmpn.modules.GrMPN` (paper: 16 hidden, 32 on 20x20; k = 10/15/20/20)."""

    _target_: str = "torchrl_grmpn.modules.GrMPN"
    variant: str = "gat"
    hidden: int = 16
    steps: Any = 20  # a positive int or "auto"
    heads: int = 4
    layers: int = 2
    activation: str = "relu"
    pos_dim: int = 2
    node_inputs: str = "relative"
    edge_inputs: str = "cost_rel"
    edge_parity: bool = False
    node_encoder: Optional[str] = None
    gamma: float = 0.99
    learn_gamma: bool = False
    head_reduce: str = "sum"
    readout: str = "value"
    state_update: str = "mlp"
    aggregate: str = "sum"
    attention_scale: str = "none"
    length_scale: str = "none"
    node_features: int = 0  # width of ("graph", "x") read (0: none)
    edge_features: int = 0  # width of ("graph", "edge_attr") read (0: none)
    feature_inputs: str = "node"  # "node", "diff", "rate", joined with "+"


@dataclass
class BellmanGrMPNConfig:
    """:class:`torchrl_grmpn.modules.BellmanGrMPN` (GrMPN-BF, ours): value iteration over learned edge costs."""

    _target_: str = "torchrl_grmpn.modules.BellmanGrMPN"
    hidden: int = 16
    steps: Any = "auto"  # "auto" runs to the fixed point; or a positive int
    layers: int = 2
    activation: str = "relu"
    pos_dim: int = 2
    node_inputs: str = "goal"
    edge_inputs: str = "cost_rel"
    cost_range: Optional[float] = 2.0  # None: an unbounded log-factor (costs that extrapolate)
    temperature: float = 0.5
    cost_init: str = "given"  # "random": the cost correction starts at PyTorch's default init (an ablation)
    node_features: int = 0  # width of ("graph", "x") read (0: none)
    edge_features: int = 0  # width of ("graph", "edge_attr") read (0: none)
    feature_inputs: str = "node"  # "node", "diff", "rate", joined with "+"
    perception_layers: int = 0  # neighbourhood rounds over the node encodings before the cost MLP


@dataclass
class VINConfig:
    """:class:`torchrl_grmpn.modules.VIN` on lattice graphs (VIN's recurrence k = 40 on mazes).

    ``l_h`` hidden channels of the reward CNN, ``l_q`` Q channels, ``kernel`` the transition kernel.
    """

    _target_: str = "torchrl_grmpn.modules.VIN"
    steps: int = 40
    l_h: int = 150
    l_q: int = 10
    kernel: int = 3


@dataclass
class GPPNConfig:
    """:class:`torchrl_grmpn.modules.GPPN` on lattice graphs (LSTM planner, kernel 7 as in GPPN)."""

    _target_: str = "torchrl_grmpn.modules.GPPN"
    steps: int = 20
    l_h: int = 150
    kernel: int = 7
    l_i: int = 1


@dataclass
class GVINConfig:
    """:class:`torchrl_grmpn.modules.GVIN` (graph VIN; k = 40 on mazes, 200 in GVIN's irregular setting)."""

    _target_: str = "torchrl_grmpn.modules.GVIN"
    steps: int = 20
    channels: int = 8
    hidden: int = 32
    pos_dim: int = 2
    gamma: float = 0.99
    learn_gamma: bool = False
    activation: str = "relu"
    kernel_norm: str = "softmax"


@dataclass
class ImitationLossConfig:
    """:class:`torchrl_grmpn.objectives.GrMPNImitationLoss` (partial: the planner is given at build time)."""

    _target_: str = "torchrl_grmpn.objectives.GrMPNImitationLoss"
    _partial_: bool = True
    nodes: str = "demo"
    deep_supervision: bool = True
    horizon_mask: bool = False  # step t supervises only nodes at most t expert hops from the goal
    train_steps: Optional[List[int]] = None  # [lo, hi]: draw each batch's number of steps from lo..hi
    target_temperature: Optional[float] = None  # tau > 0: Boltzmann targets over the expert's excess costs
    warmup_steps: Optional[List[int]] = None  # [lo, hi]: steps run without gradient before the supervised ones
    target: str = "expert"  # "optimal": the probability of any optimal move (ties cost nothing)
    temperature_unit: str = "cost"  # "edge": target_temperature in units of each graph's mean edge cost


@dataclass
class ImitationTrainerConfig:
    """:class:`torchrl_grmpn.trainers.ImitationTrainer` settings (paper: RMSProp, lr 1e-3)."""

    epochs: int = 100
    batch_size: int = 32
    optimizer: str = "rmsprop"
    lr: float = 1e-3
    weight_decay: float = 0.0
    clip_norm: Optional[float] = None
    lr_schedule: str = "none"
    lr_gamma: float = 0.5
    lr_step: int = 10
    eval_every: int = 1
    eval_metric: str = "acc"
    eval_mode: str = "max"
    eval_batch_size: int = 64
    eval_steps: Optional[int] = None
    eval_nodes: str = "all"  # validation Acc on "all" reachable nodes or on the "demo" paths' nodes
    eval_starts: str = "all"  # validation rollouts (Succ, Diff) from "all" reachable nodes or the "demo" paths
    threshold: Any = 3.0  # cost units, or a percentage of the optimal cost such as "5%"
    patience: Optional[int] = None
    min_delta: float = 0.0
    target: Optional[float] = None
    logger: str = "csv"
    log_dir: str = "runs"
    exp_name: str = "grmpn"
    checkpoint_dir: Optional[str] = "runs/checkpoints"
    keep_last: int = 2
    resume: bool = True
    seed: int = 0
    deterministic: bool = False
    progress_bar: bool = True


@dataclass
class TrainConfig:
    """The primary config of ``grmpn train``: one env, one model, the loss and the trainer.

    TorchRL's own groups may be added with ``+replay_buffer=tensordict +storage=lazy_tensor
    +sampler=without_replacement +logger=csv`` (Hydra's ``+``: they are not in the defaults list); when set they are instantiated instead of the
    trainer's defaults. ``paper`` holds a preset's reference numbers (used by ``grmpn reproduce``);
    ``paper.test_splits`` names the splits of ``env`` evaluated after training (default ``[test]``).

    ``test_sets`` adds evaluations on other datasets, ``{name: {env, split, steps, threshold, nodes}}``:
    ``env`` is an env preset name (``prm2d_500``) or an inline :class:`GraphDatasetConfig`;
    ``split`` defaults to ``test``; ``steps`` is an int, ``null`` (the model's own k) or ``"auto"``
    (:func:`torchrl_grmpn.modules.steps.suggest_steps` of each test set); ``threshold`` / ``nodes``
    default to the trainer's. The metrics land in ``metrics.json`` under ``name``.
    """

    defaults: list = field(
        default_factory=lambda: ["_self_", {"env": "maze16"}, {"model": "grmpn_gat"},
                                 {"loss": "grmpn_imitation"}, {"trainer": "grmpn_imitation"}]
    )
    env: Any = MISSING
    model: Any = MISSING
    loss: Any = MISSING
    trainer: Any = MISSING
    replay_buffer: Any = None
    storage: Any = None
    sampler: Any = None
    writer: Any = None
    logger: Any = None
    test_sets: dict = field(default_factory=dict)
    paper: dict = field(default_factory=dict)


_REGISTERED = False


def register_configs() -> None:
    """Store the project's nodes in Hydra's ConfigStore (idempotent)."""
    global _REGISTERED
    if _REGISTERED:
        return
    cs = ConfigStore.instance()
    cs.store(group="env", name="graph_dataset", node=GraphDatasetConfig)
    cs.store(group="model", name="grmpn", node=GrMPNConfig)
    cs.store(group="model", name="grmpn_bf_base", node=BellmanGrMPNConfig)
    cs.store(group="model", name="vin_base", node=VINConfig)
    cs.store(group="model", name="gppn_base", node=GPPNConfig)
    cs.store(group="model", name="gvin_base", node=GVINConfig)
    cs.store(group="loss", name="grmpn_imitation", node=ImitationLossConfig)
    cs.store(group="trainer", name="grmpn_imitation", node=ImitationTrainerConfig)
    cs.store(name="grmpn_train", node=TrainConfig)
    _REGISTERED = True


def compose(
    overrides: Sequence[str] = (), *, config_dir: str | pathlib.Path | None = None, config_name: str = "grmpn_train"
) -> DictConfig:
    """Compose a training config with Hydra's compose API from the presets and ``overrides``.

    Args:
        overrides: Hydra overrides, e.g. ``["env=maze16", "model=grmpn_gat", "trainer.epochs=5"]``.
        config_dir: directory of ``env/``, ``model/``, ``trainer/`` presets (default the shipped
            :data:`CONFIG_DIR`); the ConfigStore entries are always searchable too.

    Examples:
        >>> cfg = compose(["model=grmpn_gn", "trainer.epochs=3", "env=graph_dataset",
        ...                "env.name=x", "env.generator=maze"])
        >>> cfg.model.variant, cfg.trainer.epochs, cfg.trainer.optimizer, cfg.trainer.lr
        ('gn', 3, 'rmsprop', 0.001)
    """
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    register_configs()
    config_dir = pathlib.Path(config_dir or CONFIG_DIR).resolve()
    if not config_dir.is_dir():
        raise ValueError(f"config_dir {str(config_dir)!r} is not a directory")
    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(config_dir), version_base=None):
        cfg = hydra_compose(config_name=config_name, overrides=list(overrides))
    OmegaConf.set_struct(cfg, False)
    return cfg


register_configs()
