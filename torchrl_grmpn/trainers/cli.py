"""``grmpn train | eval | plan | plan-arm``: train a planner, evaluate it on a dataset, plan on a graph file,
plan a Baxter arm motion in a scene."""
from __future__ import annotations

import argparse
import json
import logging
import os
import pathlib
import sys
import time
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import torch.distributed as dist

from torchrl_grmpn.cli import command_error, command_parser
from torchrl_grmpn.data.atomic import write_json_atomic

if TYPE_CHECKING:
    from torchrl_grmpn.trainers.imitation import ImitationTrainer

__all__ = ["train_main", "eval_main", "plan_main", "plan_arm_main", "format_metrics", "run_training", "protocol", "init_distributed",
           "write_json", "carry_recorded_wall_time", "evaluate_with_progress", "write_learning_curves", "TRAIN_USAGE"]

log = logging.getLogger(__name__)

_COLUMNS = (("acc", "Acc", 100), ("succ", "Succ", 100), ("succ_grmpn", "Succ (GrMPN code)", 100),
            ("diff_grmpn", "Diff (GrMPN)", 1),
            ("diff_gvin", "Diff (GVIN)", 1), ("opt", "%Opt", 100), ("gppn_succ", "GPPN %Succ", 100))


def format_metrics(rows: Mapping[str, Mapping[str, float]]) -> str:
    """A markdown table of metric dicts (rates as percentages), one row per name.

    Examples:
        >>> print(format_metrics({"run": {"acc": 0.9, "succ": 1.0}}))
        | model | Acc | Succ |
        |---|---|---|
        | run | 90.00 | 100.00 |
    """
    cols = [c for c in _COLUMNS if any(c[0] in r for r in rows.values())]
    lines = ["| model | " + " | ".join(c[1] for c in cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for name, r in rows.items():
        cells = []
        for key, _, scale in cols:
            v = r.get(key)
            cells.append("-" if v is None else (f"{v * scale:.2f}" if scale != 1 else f"{v:.4f}"))
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _supervision(nodes: str) -> str:
    return {"demo": "demonstration nodes (paper protocol)", "all": "every reachable node (full policy)"}.get(
        nodes, str(nodes))


def protocol(cfg, trainer, *, train_size: int, val_size: int, resumed: bool) -> dict[str, Any]:
    """The protocol a run actually used, as written to ``metrics.json`` and docs/results.md.

    ``wall_time_s`` is the run's wall time so far, over every process that trained it
    (``trainer.clock``); ``wall_time_complete`` is ``False`` when the run resumed from a checkpoint
    that did not carry the clock and no ``metrics.json`` gave the earlier time
    (:func:`carry_recorded_wall_time`), so that ``wall_time_s`` covers the later processes only.
    """
    t = cfg.trainer
    return {
        "epochs_budget": int(t.epochs),
        "epochs_run": int(trainer.epoch),
        "patience": t.patience,
        "batch_size": int(t.batch_size),
        "optimizer": str(t.optimizer),
        "lr": float(t.lr),
        "lr_schedule": str(t.get("lr_schedule", "none")),
        "clip_norm": t.get("clip_norm"),
        "state_update": cfg.model.get("state_update"),
        "aggregate": cfg.model.get("aggregate"),
        "train_size": int(train_size),
        "val_size": int(val_size),
        "supervision": _supervision(str(cfg.loss.nodes)),
        "deep_supervision": bool(cfg.loss.get("deep_supervision", True)),
        "horizon_mask": bool(cfg.loss.get("horizon_mask", False)),
        "train_steps": None if cfg.loss.get("train_steps") is None else [int(v) for v in cfg.loss.train_steps],
        "warmup_steps": None if cfg.loss.get("warmup_steps") is None else [int(v) for v in cfg.loss.warmup_steps],
        "target_temperature": cfg.loss.get("target_temperature"),
        "temperature_unit": cfg.loss.get("temperature_unit", "cost"),
        "target": cfg.loss.get("target", "expert"),
        "selection": f"best validation {t.eval_metric} ({t.eval_mode}); the test split is never used for selection",
        "best_epoch": None if trainer.validation is None else trainer.validation.best_epoch,
        "steps": cfg.model.get("steps"),
        "eval_steps": t.get("eval_steps"),
        "threshold": t.threshold,
        "seed": int(t.seed),
        "world_size": int(dist.get_world_size()) if _distributed() else 1,
        "wall_time_s": round(float(trainer.clock.elapsed_s), 2),
        "wall_time_complete": bool(trainer.clock.complete),
        "resumed": bool(resumed),
    }


def _distributed() -> bool:
    return dist.is_available() and dist.is_initialized() and dist.get_world_size() > 1


def init_distributed() -> bool:
    """Initialise ``torch.distributed`` from ``torchrun``'s environment (``WORLD_SIZE`` > 1).

    Uses the NCCL backend when CUDA is available, gloo otherwise; returns whether a process group
    of more than one rank is active.
    """
    if _distributed():
        return True
    if int(os.environ.get("WORLD_SIZE", "1")) <= 1 or not dist.is_available():
        return False
    import torch

    dist.init_process_group("nccl" if torch.cuda.is_available() else "gloo")
    log.info("rank %d of %d", dist.get_rank(), dist.get_world_size())
    return True


def write_json(path: pathlib.Path, obj: Mapping[str, Any]) -> pathlib.Path:
    """Write ``obj`` as JSON atomically (temporary file, then rename)."""
    write_json_atomic(path, obj, sort_keys=False, default=float)
    return pathlib.Path(path)


def carry_recorded_wall_time(trainer: ImitationTrainer, metrics_path: str | os.PathLike) -> bool:
    """Take a resumed run's earlier wall time from its ``metrics.json`` when the checkpoint lacks the clock.

    A checkpoint written before checkpoints carried :class:`~torchrl_grmpn.trainers.hooks.TrainingClock`
    leaves the clock incomplete. The ``metrics.json`` that run wrote at its end knows the time, if it
    describes the very checkpoint resumed from (its ``epochs_run`` is the epoch resumed at) and its own
    wall time was complete; the clock then carries that time and is complete again. Returns whether it did.
    """
    path = pathlib.Path(metrics_path)
    if trainer.clock.complete or not path.exists():
        return False
    p = json.loads(path.read_text()).get("protocol") or {}
    complete = p.get("wall_time_complete", not p.get("resumed", True))  # older files: complete unless resumed
    if p.get("epochs_run") != trainer.epoch or "wall_time_s" not in p or not complete:
        return False
    trainer.clock.earlier_s, trainer.clock.complete = float(p["wall_time_s"]), True
    log.info("wall time carried from %s: %.1f s", path, float(p["wall_time_s"]))
    return True


def run_training(cfg, *, evaluate_test: bool = True, workers: int = 1) -> dict[str, Any]:
    """Train (resuming when ``trainer.resume``), then evaluate the best model on the test split(s).

    The splits named by ``paper.test_splits`` (default ``[test]``) of the training env and every
    entry of ``test_sets`` (other datasets, see :mod:`torchrl_grmpn.trainers.testsets`) are
    evaluated with the model selected on validation. Writes ``<checkpoint_dir>/final.pt``,
    ``best.pt`` and ``metrics.json`` (metrics, the config, and the protocol actually used: epochs,
    train size, supervision, selection, seed, wall time); returns the metrics. Under ``torchrun``
    rank 0 generates missing data, writes files and evaluates; the other ranks only train.
    """
    from omegaconf import OmegaConf

    from torchrl_grmpn.trainers.build import build_trainer, eval_kwargs, load_splits
    from torchrl_grmpn.trainers.checkpoints import load_model
    from torchrl_grmpn.trainers.evaluation import evaluate_planner
    from torchrl_grmpn.trainers.imitation import as_graph_batch
    from torchrl_grmpn.trainers.testsets import evaluate_test_sets

    start = time.perf_counter()
    own = (cfg.get("paper") or {}).get("test_splits")
    test_splits = (["test"] if own is None else list(own)) if evaluate_test else []
    distributed = _distributed()
    main = not distributed or dist.get_rank() == 0
    if distributed and not main:
        dist.barrier()  # rank 0 generates missing data first
    splits = load_splits(cfg.env, ("train", "val", *test_splits), workers=workers)
    if distributed and main:
        dist.barrier()
    trainer = build_trainer(cfg, splits["train"], splits["val"], clock_start=start)
    resumed = bool(cfg.trainer.resume and trainer.checkpoint_dir is not None and trainer.resume())
    if resumed:
        carry_recorded_wall_time(trainer, trainer.checkpoint_dir / "metrics.json")
    trainer.train()
    result: dict[str, Any] = {"epochs_run": trainer.epoch, "config": OmegaConf.to_container(cfg, resolve=True)}
    if trainer.validation is not None:
        result["val_best"] = trainer.validation.best
        result["best_epoch"] = trainer.validation.best_epoch
    if trainer.checkpoint_dir is not None and trainer.is_main:
        final = trainer.save_model(trainer.checkpoint_dir / "final.pt")
        best = trainer.checkpoint_dir / "best.pt"
        net = load_model(best if best.exists() else final)
        if evaluate_test:
            kw = eval_kwargs(cfg.trainer)
            for name in test_splits:  # each result holds diff_grmpn and diff_gvin
                result[name] = evaluate_planner(net, as_graph_batch(splits[name], name), **kw)
            result.update(evaluate_test_sets(net, cfg, workers=workers))
        result["protocol"] = protocol(cfg, trainer, train_size=len(splits["train"]), val_size=len(splits["val"]),
                                      resumed=resumed)
        write_json(trainer.checkpoint_dir / "metrics.json", result)
        write_learning_curves(cfg.trainer, trainer.checkpoint_dir / "curves.png")
    return result


def write_learning_curves(trainer_cfg, path: str | os.PathLike) -> pathlib.Path | None:
    """Draw the run's learning curves (loss, validation Acc and Succ) from its CSV log into ``path``.

    Returns the figure's path, or ``None`` (with a log line) when the run logged no CSV scalars
    (another logger, or ``logger=none``).
    """
    from torchrl_grmpn.report.figures import learning_curves

    log_dir = pathlib.Path(str(trainer_cfg.log_dir)) / str(trainer_cfg.exp_name)
    try:
        out = learning_curves(log_dir, path)
    except FileNotFoundError:
        log.info("no CSV log under %s: no learning curves", log_dir)
        return None
    log.info("learning curves: %s", out)
    return out


def steps_arg(text: str) -> int | str:
    """``--steps``: a positive int or ``auto`` (the planner picks its steps from each graph)."""
    if text == "auto":
        return "auto"
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive int or 'auto', got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive int or 'auto', got {text!r}")
    return value


def evaluate_with_progress(net, graphs, *, batch_size: int = 64, steps=None, anytime=None, desc: str = "evaluate",
                           **kwargs) -> dict[str, float]:
    """:func:`~torchrl_grmpn.trainers.evaluation.evaluate_planner` with a tqdm bar over its forward passes.

    The bar shows when this module's logger is enabled for INFO (``grmpn --quiet`` hides it) and the
    graphs take more than one pass; the metrics are those of ``evaluate_planner`` (pooled over every node).
    """
    from torchrl_grmpn.trainers.evaluation import evaluate_planner

    n = graphs.batch_size[0]
    if not log.isEnabledFor(logging.INFO) or n <= batch_size:
        return evaluate_planner(net, graphs, batch_size=batch_size, steps=steps, anytime=anytime, **kwargs)
    import torch
    from tqdm.auto import tqdm

    from torchrl_grmpn import metrics
    from torchrl_grmpn.trainers.evaluation import planner_logits

    for name in ("nodes", "starts"):
        if kwargs.get(name, "all") not in ("all", "demo"):
            raise ValueError(f"{name} must be 'all' or 'demo', got {kwargs[name]!r}")
    with tqdm(total=n, desc=desc, unit="graph", dynamic_ncols=True) as bar:
        parts = []
        for lo in range(0, n, batch_size):
            chunk = graphs[lo : lo + batch_size]
            parts.append(planner_logits(net, chunk, batch_size=batch_size, steps=steps, anytime=anytime))
            bar.update(chunk.batch_size[0])
    out = metrics.evaluate(torch.cat(parts, 0), graphs, **kwargs)
    return {k: float(v) for k, v in out.items()}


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


def train_main(argv: Sequence[str]) -> int:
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
    from torchrl_grmpn.trainers.config import compose

    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    try:
        cfg = compose(argv, config_dir=config_dir)
    except (HydraException, OmegaConfBaseException) as err:  # an unknown preset or key, a malformed override
        raise ValueError(f"overrides {' '.join(argv)!r}: {command_error(err)}") from err
    init_distributed()  # under torchrun: one process group, each rank its shard of every minibatch
    result = run_training(cfg)
    if _distributed():
        dist.destroy_process_group()
    if "test" in result:
        print(format_metrics({f"{cfg.env.name} / {cfg.model._target_.rsplit('.', 1)[-1]}": result["test"]}))
    if cfg.trainer.checkpoint_dir is not None:
        print(f"run directory: {cfg.trainer.checkpoint_dir}")
    return 0


def eval_main(argv: Sequence[str]) -> int:
    """``grmpn eval --checkpoint model.pt --data data/maze16 [--split test]``: the metrics table."""
    p = command_parser("grmpn eval", "Evaluate a model file (or a shipped checkpoint) on a dataset split: Acc, Succ, Diff.",
                ["grmpn eval --checkpoint grmpn-gat-maze16 --data data/maze16",
                 "grmpn eval --checkpoint runs/table1/t1_grmpn_gat_200_maze16/best.pt --data data/maze16 --steps 30",
                 "grmpn eval --checkpoint grmpn-gat-irregular-dense --data data/dense10 --threshold 0.1 --json"])
    p.add_argument("--checkpoint", required=True, help="a model file (best.pt / final.pt) or a pretrained name")
    p.add_argument("--data", required=True, help="dataset directory (tg.data.load)")
    p.add_argument("--split", default="test")
    p.add_argument("--threshold", type=float, default=3.0, help="Succ threshold: 3.0 lattices, 0.1 irregular")
    p.add_argument("--steps", type=steps_arg, default=None,
                   help="processing steps at test time: an int, or auto (chosen from each graph)")
    p.add_argument("--anytime", action="store_true",
                   help="keep at every node the best move any step found (more steps never hurt)")
    p.add_argument("--nodes", choices=("all", "demo"), default="all",
                   help="Acc on every reachable node, or on the demonstration paths' nodes")
    p.add_argument("--starts", choices=("all", "demo"), default="all",
                   help="Succ / Diff rollouts from every reachable node, or from the demonstration paths' nodes")
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    a = p.parse_args(list(argv))
    from torchrl_grmpn import data
    from torchrl_grmpn.trainers.imitation import as_graph_batch

    net = _load_net(a.checkpoint)
    try:
        split = data.load(a.data).split(a.split)
    except (OSError, ValueError, KeyError) as err:
        raise ValueError(f"--data {a.data!r} / --split {a.split!r}: {command_error(err)}") from err
    gb = as_graph_batch(split, a.split)
    m = evaluate_with_progress(net, gb, batch_size=a.batch_size, steps=a.steps, anytime=a.anytime or None,
                               threshold=a.threshold,
                               nodes=a.nodes, starts=a.starts)
    print(json.dumps(m, indent=2) if a.json else format_metrics({pathlib.Path(a.checkpoint).name: m}))
    return 0


def _load_net(name: str):
    """The planner of a model file, or of a shipped checkpoint's name; a ``ValueError`` naming ``--checkpoint``."""
    import pickle

    path = pathlib.Path(name)
    if path.is_file():
        from torchrl_grmpn.trainers.checkpoints import load_model

        try:
            return load_model(path)
        except (RuntimeError, EOFError, pickle.UnpicklingError, KeyError, ValueError, TypeError) as err:
                raise ValueError(f"--checkpoint {name!r}: cannot load it as a model file ({command_error(err)})") from err
    from torchrl_grmpn.pretrained import list_pretrained, load_pretrained

    if name not in list_pretrained():
        raise ValueError(f"--checkpoint {name!r}: no such file, and no shipped checkpoint of that name "
                         f"(shipped: {', '.join(list_pretrained()) or 'none'})")
    return load_pretrained(name)


def _graph_node(graph, text: str, arg: str):
    """The node of ``graph`` named ``text`` (as :func:`~torchrl_grmpn.trainers.planning.plan` matches it)."""
    for cand in (text, str(text)):
        if cand in graph:
            return cand
    try:
        if int(text) in graph:
            return int(text)
    except (TypeError, ValueError):
        pass
    nodes = list(graph.nodes)
    shown = ", ".join(map(str, nodes[:5])) + (", ..." if len(nodes) > 5 else "")
    raise ValueError(f"{arg} {text}: not a node of the graph ({len(nodes)} nodes: {shown})")


def _read_graph(path: str):
    """:func:`~torchrl_grmpn.trainers.planning.read_graph_file`, any failure as a ``ValueError`` naming ``--graph``."""
    import xml.etree.ElementTree as ET

    import networkx as nx

    from torchrl_grmpn.trainers.planning import read_graph_file

    try:
        graph = read_graph_file(path)
    except (OSError, ValueError, TypeError, KeyError, IndexError, ET.ParseError, nx.NetworkXError) as err:
        raise ValueError(f"--graph {path!r}: cannot read it ({command_error(err)})") from err
    if graph.number_of_nodes() == 0:
        raise ValueError(f"--graph {path!r}: the graph has no nodes")
    return graph


def _optimal_cost(graph, start, goal) -> float:
    """Dijkstra's cost from ``start`` to ``goal`` (``inf``: unreachable), from the expert labels of the graph batch.

    The graph is converted as :func:`~torchrl_grmpn.trainers.planning.plan` converts it (unit costs for a graph
    with neither positions nor weights).
    """
    import networkx as nx

    from torchrl_grmpn import graphs as G
    from torchrl_grmpn.graphs import keys as K

    has_pos = bool(nx.get_node_attributes(graph, "pos"))
    if not has_pos and not all("weight" in d for *_, d in graph.edges(data=True)):
        graph = graph.copy()
        for *_, d in graph.edges(data=True):
            d.setdefault("weight", 1.0)
    td = G.with_expert(G.from_networkx(graph, goal=goal, pos="pos" if has_pos else None, weight="weight"))
    return float(td.get(K.EXPERT_DIST)[0, list(graph.nodes).index(start)])


def plan_main(argv: Sequence[str]) -> int:
    """``grmpn plan --checkpoint m.pt --graph g.graphml --start 0 --goal 7``: path and cost beside Dijkstra's."""
    p = command_parser("grmpn plan", "Plan from --start to --goal on a graph file with a trained planner; print its path "
                "and cost beside Dijkstra's. Exit status 0: goal reached, 1: the planner missed it, 2: an error "
                "(no path from start to goal, unknown node, unreadable file or checkpoint).",
                ["grmpn plan --checkpoint grmpn-gat-irregular-dense --graph g.graphml --start 0 --goal 7",
                 "grmpn plan --checkpoint runs/table1/t1_grmpn_gat_200_maze16/best.pt --graph maze.npz "
                 "--start 3 --goal 40 --json"])
    p.add_argument("--checkpoint", required=True, help="a model file or a pretrained name")
    p.add_argument("--graph", required=True, help="GraphML, GML, NPZ or edge-list file")
    p.add_argument("--start", required=True, help="start node (its label in the file)")
    p.add_argument("--goal", required=True, help="goal node (its label in the file)")
    p.add_argument("--steps", type=steps_arg, default=None,
                   help="processing steps: an int, or auto (chosen from the graph); default: the model's")
    p.add_argument("--anytime", action="store_true",
                   help="keep at every node the best move any step found (more steps never hurt)")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(list(argv))
    import math

    from torchrl_grmpn.trainers.planning import plan

    net = _load_net(a.checkpoint)
    graph = _read_graph(a.graph)
    start, goal = _graph_node(graph, a.start, "--start"), _graph_node(graph, a.goal, "--goal")
    if not math.isfinite(_optimal_cost(graph, start, goal)):
        raise ValueError(f"no path from {a.start} to {a.goal} (--goal cannot be reached from --start)")
    res = plan(net, graph, start, goal, steps=a.steps, anytime=a.anytime or None)
    if a.json:
        print(json.dumps(res, default=str))
    else:
        print(f"planner : {' -> '.join(map(str, res['path']))}  cost {res['cost']:.4f}"
              f"{'' if res['reached'] else '  (goal not reached)'}")
        print(f"dijkstra: {' -> '.join(map(str, res['optimal_path'] or []))}  cost {res['optimal_cost']:.4f}")
    return 0 if res["reached"] else 1


def _joint_angles(text: str, arg: str) -> list[float] | None:
    """``--start`` / ``--goal``: 7 comma-separated joint angles (radians), or ``random`` (``None``)."""
    if text.strip().lower() == "random":
        return None
    parts = [t for t in text.replace(" ", ",").split(",") if t]
    try:
        values = [float(t) for t in parts]
    except ValueError:
        raise ValueError(f"{arg} {text!r}: expected 7 comma-separated joint angles in radians, or random") from None
    if len(values) != 7:
        raise ValueError(f"{arg} {text!r}: expected 7 comma-separated joint angles, got {len(values)}")
    return values


def _positive_float(text: str) -> float:
    import math

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def plan_arm_main(argv: Sequence[str]) -> int:
    """``grmpn plan-arm --checkpoint m.pt [--scene s.json | --scene-seed 0] [--start q --goal q]``: one arm motion."""
    p = command_parser(
        "grmpn plan-arm",
        "Plan a Baxter right-arm motion with a trained planner: build a PRM* roadmap holding --start and --goal "
        "in a scene, follow the planner's greedy policy, check the motion with FCL at the edge resolution, and "
        "print its cost and time beside Dijkstra on the same roadmap and OMPL's PRM* on the same query (a "
        "wall-time budget). Joint angles are in radians, right_s0 ... right_w2. Exit status 0: a collision-free "
        "motion reaching the goal (the planner's, or Dijkstra's with --fallback dijkstra); 1: the planner missed "
        "the goal or its motion collides; 2: an error (bad joint angles, start or goal in collision, start and "
        "goal not connected in the roadmap, unreadable scene or checkpoint).",
        ["grmpn plan-arm --checkpoint runs/baxter/best.pt --scene-seed 3 --start random --goal random",
         "grmpn plan-arm --checkpoint runs/baxter/best.pt --scene scene.json "
         "--start 0,-0.5,0,1,0,0.5,0 --goal 0.8,-0.3,0,1.2,0,0.4,0 --nodes 1200 --ompl-time 10 --gif arm.gif",
         "grmpn plan-arm --checkpoint runs/baxter/best.pt --scene-seed 0 --save-scene scene.json --no-ompl --json"])
    p.add_argument("--checkpoint", required=True, help="a model file (best.pt / final.pt) or a pretrained name")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scene", metavar="FILE.json", help="a scene file (written by --save-scene)")
    where.add_argument("--scene-seed", type=int, default=0, metavar="S",
                       help="draw a random scene with this seed (default 0) when no --scene is given")
    p.add_argument("--tables", type=int, choices=(1, 2), default=2, help="tables of a random scene")
    p.add_argument("--start", default="random", help="7 comma-separated joint angles, or random (default)")
    p.add_argument("--goal", default="random", help="7 comma-separated joint angles, or random (default)")
    p.add_argument("--seed", type=int, default=0, help="seed of the roadmap, random start / goal and OMPL")
    p.add_argument("--nodes", type=int, default=1200, help="roadmap nodes, start and goal included (default 1200)")
    p.add_argument("--steps", type=steps_arg, default="auto",
                   help="processing steps: an int, or auto (chosen from the roadmap; default)")
    p.add_argument("--no-anytime", action="store_true",
                   help="use the last step's moves only (default: keep at every node the best move any step found)")
    p.add_argument("--fallback", choices=("dijkstra",), default=None,
                   help="return Dijkstra's motion (flagged) when the planner's misses the goal or collides")
    ompl = p.add_mutually_exclusive_group()
    ompl.add_argument("--ompl-time", type=_positive_float, default=10.0, metavar="SECONDS",
                      help="OMPL PRM*'s wall-time budget on the same query (default 10)")
    ompl.add_argument("--no-ompl", action="store_true", help="skip the OMPL comparison")
    p.add_argument("--device", default="cpu", help="device of the torch collision checker")
    p.add_argument("--figure", metavar="OUT.png", help="draw the scene and the arm along the motion")
    p.add_argument("--gif", metavar="OUT.gif", help="write an animated GIF of the arm along the motion")
    p.add_argument("--frames", type=int, default=40, help="GIF frames, evenly spaced along the motion (default 40)")
    p.add_argument("--save-scene", metavar="FILE.json", help="write the scene used (to plan in it again)")
    p.add_argument("--json", action="store_true", help="print JSON (the result's scalars, start, goal, path)")
    argv, merged = list(argv), []
    while argv:  # "--start -0.5,..." would read as an option: keep a value with its flag
        arg = argv.pop(0)
        merged.append(f"{arg}={argv.pop(0)}" if arg in ("--start", "--goal") and argv else arg)
    a = p.parse_args(merged)
    import numpy as np

    from torchrl_grmpn.domains.baxter.scene import random_scene
    from torchrl_grmpn.trainers.arm_planning import (format_arm_plan, load_scene, plan_arm_motion,
                                                     random_free_configuration, save_scene)

    if a.nodes < 2:
        raise ValueError(f"--nodes {a.nodes}: a roadmap needs at least 2 nodes (the start and the goal)")
    if a.frames < 1:
        raise ValueError(f"--frames {a.frames}: expected a positive number of frames")
    start, goal = _joint_angles(a.start, "--start"), _joint_angles(a.goal, "--goal")
    net = _load_net(a.checkpoint)
    if a.scene is not None:
        try:
            scene = load_scene(a.scene)
        except (OSError, ValueError) as err:
            raise ValueError(f"--scene {a.scene!r}: {command_error(err)}") from err
    else:
        scene = random_scene(np.random.default_rng(a.scene_seed), n_tables=a.tables)
    rng = np.random.default_rng(a.seed)
    for name, value in (("--start", start), ("--goal", goal)):
        if value is None:
            q = random_free_configuration(scene, rng, device=a.device)
            log.info("%s random: %s", name, ",".join(f"{v:.4f}" for v in q))
            if name == "--start":
                start = q
            else:
                goal = q
    if a.save_scene:
        log.info("scene: %s", save_scene(scene, a.save_scene))
    try:
        res = plan_arm_motion(net, scene, start, goal, num_nodes=a.nodes, seed=rng, steps=a.steps,
                              anytime=not a.no_anytime, ompl=not a.no_ompl, ompl_time=a.ompl_time,
                              fallback=a.fallback, device=a.device)
    except ValueError as err:  # the library names its arguments; --nodes is num_nodes
        raise ValueError(str(err).replace("num_nodes=", "--nodes ")) from err
    title = ("Dijkstra's motion (the planner's failed)" if res.fallback else
             f"planner's motion, cost {res.cost:.3f} (Dijkstra {res.dijkstra_cost:.3f})")
    if a.figure:
        from torchrl_grmpn.report.baxter_plot import plot_arm_motion
        from torchrl_grmpn.report.figures import save_figure

        ax = plot_arm_motion(scene, res.path, optimal=res.dijkstra_path, title=title,
                             kind="optimal" if res.fallback else "greedy")
        log.info("figure: %s", save_figure(ax.figure, a.figure))
    if a.gif:
        from torchrl_grmpn.report.baxter_plot import write_arm_gif

        log.info("animation: %s", write_arm_gif(scene, res.path, a.gif, frames=a.frames, title=title,
                                                optimal=None if res.fallback else res.dijkstra_path))
    if a.json:
        out = {**res.summary(), "start": [float(v) for v in np.asarray(start)],
               "goal": [float(v) for v in np.asarray(goal)], "path": res.path.tolist()}
        print(json.dumps(out, default=float))
    else:
        print(format_arm_plan(res))
        print(f"motion: {len(res.path)} configurations, {res.checked_states} states checked with FCL"
              + (f"; figure {a.figure}" if a.figure else "") + (f"; animation {a.gif}" if a.gif else ""))
    return 0 if res.success else 1


if __name__ == "__main__":
    sys.exit(train_main(sys.argv[1:]))
