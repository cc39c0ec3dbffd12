r"""The generalist planner: one GrMPN trained on a mix of graph families and sizes, for a user's own graph.

The training mix (:data:`TRAIN_MIX`) holds small graphs (at most 200 nodes) of six families: 12x12 and
16x16 mazes, Sparse and Tree-like irregular graphs, PRM roadmaps (8 nearest neighbours, which keeps the
slot count low; the PRM* roadmaps of the scale evaluation join about 25) and Delaunay triangulations. The
street grids, k-nearest-neighbour and random geometric graphs of :mod:`torchrl_grmpn.domains.families`
are held out: the scale evaluation (:mod:`torchrl_grmpn.report.experiments.scale`) tests on them zero-shot.
Validation (:data:`VAL_MIX`) uses larger graphs of the training families, at ``steps="auto"`` with
``anytime=True``, as the planner is used (the raw policy of a long run says little about what it plans).

The recipe (:data:`GENERALIST_MODEL`, :data:`GENERALIST_LOSS`) is GrMPN-GAT with the Q readout, a residual
state and the offset to the goal as node input (inputs free of the graph's scale, ``length_scale="edge"``
and ``node_inputs="direction"``, validated lower: docs/design.md), and trains over a range of steps: each
minibatch runs :math:`k \sim \mathcal U\{15..30\}` steps and supervises every step at every node within
its hop horizon. It plans with ``steps="auto"`` and ``anytime=True`` (docs/design.md, "Planning at scale").

``--recipe bf`` trains GrMPN-BF (ours, :mod:`torchrl_grmpn.modules.bellman`) on the same mix instead: value
iteration over learned edge costs, run to its fixed point, with the loss of
:data:`torchrl_grmpn.objectives.BELLMAN_LOSS` (:data:`RECIPES`). It ships as ``grmpn-bf-general``, the default
planner for a user's graph.

``--recipe gn-deep`` trains GrMPN-GN under the deep recipe of ``trainer=deep_grmpn_gn_maze16`` (max aggregation,
spectral norm, no edge state, an absorbing goal, the value loss; docs/design.md, "Why the learned values fade"),
in units of the mean edge cost, validated and shipped as the planner is (no anytime): ``grmpn-gn-general-deep``.

``grmpn generalist --out runs/generalist [--recipe bf|gn-deep]`` trains it (resumable);
``... --ship`` copies its selected model into the package as ``grmpn-general`` (``grmpn-bf-general``)
(:func:`ship_generalist`).
"""
from __future__ import annotations

import json
import logging
import pathlib
import shutil
import tempfile
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
from tensordict import TensorDict

from torchrl_grmpn.checkpoints import build_model
from torchrl_grmpn.checkpoints import read_model_file
from torchrl_grmpn.data.collate import collate
from torchrl_grmpn.domains import get_generator
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs import stack
from torchrl_grmpn.objectives import GrMPNImitationLoss
from torchrl_grmpn.objectives.imitation import BELLMAN_LOSS
from torchrl_grmpn.pretrained import PRETRAINED_DIR, publish
from torchrl_grmpn.trainers.imitation import ImitationTrainer, seed_everything

__all__ = ["TRAIN_MIX", "VAL_MIX", "GENERALIST_MODEL", "GENERALIST_LOSS", "GENERALIST_TRAINER", "SHIPPED_NAME",
           "Recipe", "RECIPES",
           "mixed_batch", "train_generalist", "ship_generalist", ]

log = logging.getLogger(__name__)

#: (generator, params, number of graphs) of the training graphs
TRAIN_MIX: tuple[tuple[str, Mapping[str, Any], int], ...] = (
    ("maze", {"size": 12}, 200),
    ("maze", {"size": 16}, 200),
    ("irregular", {"num_nodes": 100, "kind": "sparse"}, 200),
    ("irregular", {"num_nodes": 50, "kind": "tree"}, 200),
    ("prm2d", {"num_nodes": 200, "k": 8}, 200),
    ("delaunay", {"num_nodes": 150}, 200),
)
#: the validation graphs: the training families, larger
VAL_MIX: tuple[tuple[str, Mapping[str, Any], int], ...] = (
    ("maze", {"size": 24}, 8),
    ("irregular", {"num_nodes": 300, "kind": "sparse", "theta": 291.0}, 8),
    ("prm2d", {"num_nodes": 500, "k": 8}, 8),
    ("delaunay", {"num_nodes": 500}, 8),
)
GENERALIST_MODEL = {"_target_": "torchrl_grmpn.modules.GrMPN", "variant": "gat", "hidden": 16, "steps": "auto",
                    "node_inputs": "relative", "readout": "q", "state_update": "residual"}
GENERALIST_LOSS = {"nodes": "all", "train_steps": (15, 30), "horizon_mask": True}
GENERALIST_TRAINER = {"optimizer": "rmsprop", "lr": 3e-3, "lr_schedule": "cosine", "batch_size": 32, "epochs": 12,
                      "clip_norm": 10.0}


@dataclass(frozen=True)
class Recipe:
    """What a generalist is: its model, loss and trainer settings, and the name it ships under."""

    model: Mapping[str, Any]
    loss: Mapping[str, Any]
    trainer: Mapping[str, Any]
    name: str
    anytime: bool = True  # validated, shipped and loaded with anytime=True (False: as the planner is)


#: the generalists: GrMPN-GAT (``"gat"``) and GrMPN-BF (``"bf"``, ours: value iteration over learned costs,
#: run to its fixed point, so every training graph is planned to convergence and no step range is sampled)
RECIPES: dict[str, Recipe] = {
    "gat": Recipe(GENERALIST_MODEL, GENERALIST_LOSS, GENERALIST_TRAINER, "grmpn-general"),
    "bf": Recipe({"_target_": "torchrl_grmpn.modules.BellmanGrMPN", "hidden": 16, "steps": "auto",
                  "edge_inputs": "cost"},  # reads no positions: plans on graphs with or without coordinates
                 {"nodes": "all", **BELLMAN_LOSS},
                 {"optimizer": "adam", "lr": 3e-3, "lr_schedule": "cosine", "batch_size": 32, "epochs": 6,
                  "clip_norm": 10.0}, "grmpn-bf-general", anytime=False),  # it converges: anytime would only slow it
    "gn-deep": Recipe({"_target_": "torchrl_grmpn.modules.GrMPN", "variant": "gn", "hidden": 16, "steps": "auto",
                       "aggregate": "max", "norm": "spectral", "gamma": 1.0, "edge_state": False,
                       "state_update": "mlp", "node_inputs": "goal", "absorbing_goal": True,
                       "length_scale": "edge"},  # the deep recipe (trainer=deep_grmpn_gn_maze16), in edge units
                      {"nodes": "all", "train_steps": (20, 60), "horizon_mask": True, "value_weight": 1.0},
                      {"optimizer": "adam", "lr": 1e-3, "lr_schedule": "cosine", "batch_size": 32, "epochs": 8,
                       "clip_norm": 1.0}, "grmpn-gn-general-deep", anytime=False),
}


def mixed_batch(mix: Sequence[tuple[str, Mapping[str, Any], int]], seed: int) -> TensorDict:
    """One padded, labelled graph batch of every ``(generator, params, num)`` of ``mix`` (graph keys only).

    Examples:
        >>> gb = mixed_batch([("delaunay", {"num_nodes": 20}, 2), ("maze", {"size": 5}, 1)], seed=0)
        >>> gb.batch_size, sorted(gb.keys())
        (torch.Size([3]), ['demo', 'expert', 'goal', 'graph'])
    """

    parts = []
    for i, (name, params, num) in enumerate(mix):
        rng = np.random.default_rng([seed, i])
        gen = get_generator(name)
        td = collate([gen(rng, **dict(params)) for _ in range(num)])
        parts.append(td.select(K.GRAPH, K.GOAL, K.EXPERT, K.DEMO_MASK))
    return stack(parts)


def _cached(path: pathlib.Path, mix, seed: int) -> TensorDict:
    """:func:`mixed_batch`, memmapped under ``path`` on the first call (written to a temporary directory, then
    renamed, so that an interrupted write leaves nothing that loads) and loaded from there afterwards."""

    if path.is_dir():
        return TensorDict.load_memmap(path)
    td = mixed_batch(mix, seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = pathlib.Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}."))
    try:
        td.memmap(tmp)
        tmp.rename(path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return TensorDict.load_memmap(path)


def _recipe(recipe: str) -> Recipe:
    if recipe not in RECIPES:
        raise ValueError(f"recipe must be one of {sorted(RECIPES)}, got {recipe!r}")
    return RECIPES[recipe]


def train_generalist(out: str | pathlib.Path = "runs/generalist", *, seed: int = 0, epochs: int | None = None,
                     train_mix=TRAIN_MIX, val_mix=VAL_MIX, progress_bar: bool = True,
                     model: Mapping[str, Any] | None = None, recipe: str = "gat"):
    """Train the generalist of ``recipe`` (:data:`RECIPES`) into ``out`` (resuming from its checkpoints);
    return the trainer.

    ``model`` overrides entries of the recipe's model (an ablation).
    """
    chosen = _recipe(recipe)

    out = pathlib.Path(out)
    train, val = _cached(out / "data" / "train", train_mix, seed), _cached(out / "data" / "val", val_mix, seed + 1)
    log.info("generalist: %d training graphs (N = %d, K = %d), %d validation graphs", train.batch_size[0],
             *train.get(K.NBR).shape[1:], val.batch_size[0])
    seed_everything(seed)
    spec = {**chosen.model, **dict(model or {})}
    net = build_model(spec)
    kw = {**chosen.trainer, **({} if epochs is None else {"epochs": int(epochs)})}
    trainer = ImitationTrainer(
        GrMPNImitationLoss(net, **chosen.loss), train, val,
        eval_kwargs={"steps": "auto", "anytime": chosen.anytime, "threshold": 0.1}, logger="csv",
        log_dir=out / "logs", exp_name="generalist", checkpoint_dir=out, model_spec=spec, seed=seed,
        progress_bar=progress_bar, **kw)
    trainer.resume()
    trainer.train()
    return trainer


#: the name the generalist ships under
SHIPPED_NAME = RECIPES["gat"].name


def ship_generalist(run: str | pathlib.Path = "runs/generalist", scale: str | pathlib.Path | None = "docs/scale.json",
                    target: str | pathlib.Path | None = None, recipe: str = "gat") -> dict:
    """Copy the run's ``best.pt`` into the pretrained directory under its recipe's name (:data:`SHIPPED_NAME`
    for ``"gat"``); return its index entry.

    The entry records the selection (best validation epoch and its metrics), that the planner loads with
    ``steps="auto"`` and ``anytime=True``, and, when ``scale`` holds its results
    (:mod:`torchrl_grmpn.report.experiments.scale`), its Acc / Succ / Diff at ``"auto"`` on every scale test set.
    """
    chosen = _recipe(recipe)
    name = chosen.name
    best = pathlib.Path(run) / "best.pt"
    meta = read_model_file(best)["meta"]
    mode = "auto_anytime" if chosen.anytime else "auto"
    entry = {"anytime": chosen.anytime, "steps": "auto",
             "env": "mix: " + ", ".join(f"{g} {dict(p)}" for g, p, _ in TRAIN_MIX),
             "best_val_epoch": int(meta["epoch"]), "validation": {k[4:]: round(float(meta[k]), 4) for k in
                                                               ("val_acc", "val_succ", "val_diff_grmpn")},
             "trained_by": f"grmpn generalist --recipe {recipe}"}
    results = json.loads(pathlib.Path(scale).read_text()) if scale and pathlib.Path(scale).is_file() else {}
    sets = results.get(name, {}).get("sets", {})
    if sets:
        entry["test"] = {name: {m: round(float(r[mode][m]), 4) for m in ("acc", "succ", "diff_grmpn")}
                         for name, r in sets.items()}
    return publish(best, name, entry, target=PRETRAINED_DIR if target is None else target)
