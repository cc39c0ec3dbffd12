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

import inspect
import pathlib
from dataclasses import dataclass, field, make_dataclass
from typing import Any, List, Optional, Sequence

from hydra import compose as hydra_compose
from hydra import initialize_config_dir
from hydra.core.config_store import ConfigStore
from hydra.core.global_hydra import GlobalHydra
from omegaconf import MISSING, DictConfig, OmegaConf
from torchrl.trainers.algorithms.configs.trainers import TrainerConfig  # noqa: F401  (registers TorchRL's)

from torchrl_grmpn.modules import GPPN, GVIN, VIN, BellmanGrMPN, GrMPN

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
    "model_config",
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


#: annotation parts a config field can hold (OmegaConf's primitive types); others (a module instance) are dropped
_PRIMITIVE = {"int": int, "float": float, "str": str, "bool": bool}


def _field_type(annotation: Any) -> Any:
    """The OmegaConf type of a constructor parameter: its primitive type, ``Optional`` of it, else ``Any``."""
    if not isinstance(annotation, str):
        annotation = getattr(annotation, "__name__", str(annotation))
    parts = [t.strip() for t in annotation.split("|")]
    kinds = [_PRIMITIVE[t] for t in parts if t in _PRIMITIVE]
    if len(kinds) != 1:
        return Any  # e.g. ``int | str`` (steps: an int or "auto")
    return Optional[kinds[0]] if "None" in parts else kinds[0]


def model_config(cls: type, doc: str) -> type:
    """The config dataclass of model class ``cls``, generated from its constructor's signature.

    Its fields are ``_target_`` (``"torchrl_grmpn.modules.<Name>"``) and every keyword parameter of
    ``cls.__init__`` with its default, so that the module's constructor is the one source of its
    arguments and their defaults.

    Examples:
        >>> from torchrl_grmpn.modules import VIN
        >>> cfg = model_config(VIN, "VIN")()
        >>> cfg._target_, cfg.steps, cfg.kernel
        ('torchrl_grmpn.modules.VIN', 40, 3)
    """
    fields: list[tuple[str, Any, Any]] = [("_target_", str, field(default=f"torchrl_grmpn.modules.{cls.__name__}"))]
    for name, param in inspect.signature(cls.__init__).parameters.items():
        if name == "self" or param.kind in (param.VAR_POSITIONAL, param.VAR_KEYWORD):
            continue
        if param.default is inspect.Parameter.empty:
            raise TypeError(f"{cls.__name__}.__init__ parameter {name!r} has no default: a config needs one")
        fields.append((name, _field_type(param.annotation), field(default=param.default)))
    return make_dataclass(f"{cls.__name__}Config", fields, namespace={"__doc__": doc, "__module__": __name__})


GrMPNConfig = model_config(
    GrMPN, ":class:`torchrl_grmpn.modules.GrMPN` (paper: 16 hidden, 32 on 20x20; k = 10/15/20/20).")
BellmanGrMPNConfig = model_config(
    BellmanGrMPN, ":class:`torchrl_grmpn.modules.BellmanGrMPN` (GrMPN-BF, ours): value iteration over learned edge "
    "costs; ``steps=\"auto\"`` runs to the fixed point.")
VINConfig = model_config(
    VIN, ":class:`torchrl_grmpn.modules.VIN` on lattice graphs (VIN's recurrence k = 40 on mazes): ``l_h`` hidden "
    "channels of the reward CNN, ``l_q`` Q channels, ``kernel`` the transition kernel.")
GPPNConfig = model_config(
    GPPN, ":class:`torchrl_grmpn.modules.GPPN` on lattice graphs (LSTM planner, kernel 7 as in GPPN).")
GVINConfig = model_config(
    GVIN, ":class:`torchrl_grmpn.modules.GVIN` (graph VIN; k = 40 on mazes, 200 in GVIN's irregular setting).")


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
    value_weight: float = 0.0  # > 0: also teach the values the expert's cost-to-go in mean-edge units
    value_scale: str = "edge"  # "free": the cost-to-go up to a factor per graph (GrMPN-BF's costs have no unit)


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
    test_anytime: Optional[bool] = None  # the test splits and test sets run anytime (None: the model's default)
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
    +sampler=without_replacement +logger=csv`` (Hydra's ``+``: they are not in the defaults list); when set they
    are instantiated instead of the trainer's defaults. ``paper`` holds a preset's reference numbers (used by
    ``grmpn reproduce``); ``paper.test_splits`` names the splits of ``env`` evaluated after training
    (default ``[test]``).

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
