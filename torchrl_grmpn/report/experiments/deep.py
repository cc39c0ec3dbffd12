r"""The paper's learned updates past their training size: why their values fade, and the remedies, one row each.

GrMPN-GAT and GrMPN-GN learn their update, and trained on 16x16 mazes the paper's recipe plans a 128x128 maze
at 3.7% Succ. :func:`value_profile` measures where the value stops carrying: the learned value, the true
cost-to-go :math:`d_i` and the move's accuracy against the hop distance :math:`h_i` from the goal, and how much
the latent state :math:`s^{(t)}` still changes per step,

.. math::
    \Delta^{(t)} = \frac{1}{|V|} \sum_{i \in V} \big\lVert s^{(t)}_i - s^{(t-1)}_i \big\rVert_2 .

Each row of :data:`DEEP_ROWS` is one remedy: the deep recipe (``deep_grmpn_gn_maze16``) with one of its
choices undone, or GrMPN-GAT under it. Every row trains on the 16x16 mazes of ``maze16_deep`` with the same
budget, is selected on its 32x32 validation mazes, and is scored zero-shot on the mazes and Sparse graphs of
:data:`DEEP_SETS` (:mod:`~torchrl_grmpn.report.experiments.scale`'s sets and seeds) at 0.5x to 4x the hop
eccentricity and at ``steps="auto"``, as the planner is and anytime (:func:`~torchrl_grmpn.report.experiments.
scale.evaluate_at_scale`). ``grmpn reproduce deep`` trains what is not trained, saves ``docs/deep.json`` after each
pair (a rerun skips the pairs already there; two runs on other rows can share the file) and rewrites the section
of docs/results.md and the figure of docs/design.md.
"""
from __future__ import annotations

import json
import logging
import os
import pathlib
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
import torch
from tensordict import TensorDictBase

import torchrl_grmpn as tg
from torchrl_grmpn.data.atomic import write_text_atomic
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.hops import goal_hops
from torchrl_grmpn.modules.steps import hop_eccentricity
from torchrl_grmpn.report.experiments.scale import SCALE_SETS, evaluate_at_scale, scale_batch
from torchrl_grmpn.report.paper.runs import finished_run, selected_model
from torchrl_grmpn.report.plots.figures import save_figure
from torchrl_grmpn.report.sections import write_marked_block
from torchrl_grmpn.trainers.config import compose
from torchrl_grmpn.trainers.run import run_training

__all__ = ["DeepRow", "DEEP_ROWS", "DEEP_SETS", "BASE_PRESET", "MARKER", "row_config", "run_deep", "deep_markdown",
           "targets_markdown", "value_profile", "profile_models", "profile_figure", "write_section"]

log = logging.getLogger(__name__)

#: the test sets of every row (:data:`~torchrl_grmpn.report.experiments.scale.SCALE_SETS`)
DEEP_SETS = ("maze32", "maze64", "maze128", "sparse5000")
#: the markers of the section in docs/results.md
MARKER = "<!-- deep -->"
#: the preset every trained row starts from
BASE_PRESET = "deep_grmpn_gn_maze16"


@dataclass(frozen=True)
class DeepRow:
    """One remedy: ``preset`` with Hydra ``overrides``, or a shipped ``checkpoint`` (the paper's recipe)."""

    key: str
    remedy: str
    overrides: tuple[str, ...] = ()
    preset: str = BASE_PRESET
    checkpoint: str | None = None
    sets: tuple[str, ...] = field(default=DEEP_SETS)


DEEP_ROWS = (
    DeepRow("paper_gat", "GrMPN-GAT, the paper's recipe (LayerNorm, residual state, offset to the goal, k 15–30)",
            checkpoint="grmpn-gat-maze16", sets=DEEP_SETS[:3]),
    DeepRow("paper_gn", "GrMPN-GN, the paper's recipe with max aggregation", checkpoint="grmpn-gn-maze16",
            sets=DEEP_SETS[:3]),
    DeepRow("deep_gn", "GrMPN-GN, deep recipe: max, spectral norm, no edge state, γ 1, absorbing goal, the step's "
            "output as the state, goal flag, k 20–60, value loss"),
    DeepRow("gn_no_value_loss", "… without the value loss (ranking alone)", ("loss.value_weight=0.0",)),
    DeepRow("gn_layer_norm", "… with the paper's LayerNorm in place of the spectral norm", ("model.norm=layer",)),
    DeepRow("gn_no_spectral", "… without the spectral norm (MLPs free)", ("model.norm=none",)),
    DeepRow("gn_edge_state", "… with the edge state of Algorithm 1", ("model.edge_state=true",)),
    DeepRow("gn_goal_backs_up", "… with a goal that backs up its neighbours (not absorbing)",
            ("model.absorbing_goal=false",)),
    DeepRow("gn_sum", "… with the paper's sum aggregation", ("model.aggregate=sum",)),
    DeepRow("gn_fixed_k", "… with k fixed at 30 (no step range)", ("loss.train_steps=[30,30]",)),
    DeepRow("gn_progressive", "… with the progressive loss (0–40 steps without gradient, then 10–30 with it)",
            ("loss.warmup_steps=[0,40]", "loss.train_steps=[10,30]")),
    DeepRow("deep_gat", "GrMPN-GAT, deep recipe (attention in place of max; no edge state to drop)",
            preset="deep_grmpn_gat_maze16"),
)


def row_config(row: DeepRow, root: str = "runs"):
    """The row's training config: ``preset`` and ``overrides``, its run under ``<root>/deep/<key>``."""
    if row.checkpoint is not None:
        raise ValueError(f"row {row.key!r} evaluates the shipped {row.checkpoint!r}; it has no training config")
    run = pathlib.Path(root, "deep", row.key)
    return compose([f"trainer={row.preset}", *row.overrides, f"trainer.exp_name={row.key}",
                    f"trainer.checkpoint_dir={run}", f"trainer.log_dir={run / 'logs'}"])


def _row_model(row: DeepRow, root: str, workers: int):
    if row.checkpoint is not None:
        return tg.load_pretrained(row.checkpoint), {}
    cfg = row_config(row, root)
    res = finished_run(cfg)
    if res is None:
        log.info("deep: training %s", row.key)
        res = run_training(cfg, evaluate_test=False, workers=workers)
    proto = res.get("protocol") or {}
    updates = None
    if proto.get("train_size") and proto.get("batch_size"):
        updates = int(proto["epochs_run"]) * -(-int(proto["train_size"]) // int(proto["batch_size"]))
    return selected_model(cfg), {"val_best": res.get("val_best"), "updates": updates,
                                 "best_epoch": res.get("best_epoch"), "epochs": proto.get("epochs_run")}


def _merge(out: pathlib.Path, key: str, entry: Mapping[str, Any]) -> dict:
    """Re-read ``out``, set ``key`` and write it back atomically (another run may have added its rows)."""
    results = json.loads(out.read_text()) if out.exists() else {}
    results[key] = entry
    write_text_atomic(out, json.dumps(results, indent=1, sort_keys=True, default=float) + "\n")
    return results


def run_deep(out: str | os.PathLike = "docs/deep.json", *, root: str = "runs", only: Sequence[str] | None = None,
             rows: Sequence[DeepRow] = DEEP_ROWS, workers: int = 1) -> dict[str, Any]:
    """Train the rows without a finished run and evaluate every (row, set) pair not yet in ``out``."""
    out = pathlib.Path(out)
    torch.manual_seed(0)
    for row in rows:
        if only and row.key not in only:
            continue
        done = (json.loads(out.read_text()) if out.exists() else {}).get(row.key, {})
        if all(s in done.get("sets", {}) for s in row.sets):
            continue
        net, run = _row_model(row, root, workers)
        net = net.eval()
        entry = {"remedy": row.remedy, "overrides": list(row.overrides), "checkpoint": row.checkpoint, **run,
                 "sets": dict(done.get("sets", {}))}
        for set_name in row.sets:
            if set_name in entry["sets"]:
                continue
            log.info("deep: %s on %s", row.key, set_name)
            spec = SCALE_SETS[set_name]
            entry["sets"][set_name] = evaluate_at_scale(net, scale_batch(spec), spec.threshold)
            _merge(out, row.key, entry)
    return json.loads(out.read_text()) if out.exists() else {}


def _pct(x) -> str:
    return "-" if x is None or x != x else f"{100 * x:.1f}"


def _cells(r: Mapping[str, Any] | None, mode: str) -> str:
    if r is None:
        return "-"
    auto = r["auto" if mode == "raw" else "auto_anytime"]
    return " · ".join([*(_pct(r[mode][str(m)]["succ"]) for m in (1.0, 2.0, 4.0)), _pct(auto["succ"])])


def deep_markdown(results: Mapping[str, Any], rows: Sequence[DeepRow] = DEEP_ROWS) -> str:
    """Two tables, as the planner is and anytime: Succ at 1× · 2× · 4× the hop eccentricity · ``"auto"``."""
    names = [SCALE_SETS[s].label for s in DEEP_SETS]
    blocks = []
    for mode, title in (("raw", "As the planner is (no anytime)"), ("anytime", "Anytime")):
        lines = [f"{title}, Succ at 1× · 2× · 4× the hop eccentricity · `\"auto\"`:", "",
                 "| remedy | updates | val Acc (96×96) | " + " | ".join(names) + " |",
                 "|---|---|---|" + "---|" * len(names)]
        for row in rows:
            e = results.get(row.key)
            if e is None:
                continue
            val = "-" if e.get("val_best") is None else f"{100 * e['val_best']:.1f}"
            updates = "paper run" if row.checkpoint else str(e.get("updates") or "-")
            label = f"{row.remedy} (`{row.checkpoint}`)" if row.checkpoint else row.remedy
            lines.append(f"| {label} | {updates} | {val} | "
                         + " | ".join(_cells(e["sets"].get(s), mode) for s in DEEP_SETS) + " |")
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)


def _drop(r: Mapping[str, Any]) -> float:
    at = r["raw"]
    return max(100 * (at["1.0"]["succ"] - min(at["2.0"]["succ"], at["4.0"]["succ"])), 0.0)


def targets_markdown(results: Mapping[str, Any], shipped: str = "deep_gn") -> str:
    """The issue's targets for a learned update trained on mazes of at most 20x20, as the planner is, for the row
    that ships (``shipped``)."""
    sets = results.get(shipped, {}).get("sets", {})
    if not sets:
        return f"- `{shipped}`: not evaluated."
    lines = []
    for set_name, least in (("maze64", 95.0), ("maze128", 90.0)):
        if set_name in sets:
            succ = 100 * sets[set_name]["auto"]["succ"]
            ok = "met" if succ >= least else f"missed by {least - succ:.1f} points"
            lines.append(f"- `{shipped}`, Succ on {SCALE_SETS[set_name].label} ≥ {least:g}, as the planner is at "
                         f"`\"auto\"`: {succ:.1f}, {ok}.")
    worst = max((_drop(sets[s]), s) for s in sets)
    ok = "met" if worst[0] <= 0.5 else f"missed by {worst[0] - 0.5:.1f} points"
    lines.append(f"- `{shipped}`, Succ at 2× and 4× at most 0.5 below 1× on every set, as the planner is: largest "
                 f"drop {worst[0]:.1f} ({SCALE_SETS[worst[1]].label}), {ok}.")
    return "\n".join(lines)


def value_profile(net, gb: TensorDictBase, steps: int, bins: Sequence[int] = (0, 10, 20, 40, 80, 160, 320, 640)
                  ) -> dict[str, Any]:
    r"""Where a planner's value stops carrying, on the first graph of ``gb`` after ``steps`` steps.

    Returns ``{"hops", "dist", "value"}`` (one entry per reachable non-goal node: hop distance from the goal,
    true cost-to-go and learned value), ``"bins"`` (per hop range: nodes, Acc of the greedy move, mean value)
    and ``"latent_change"`` (:math:`\Delta^{(t)}`, ``t = 2..steps``, from the state the processing step
    writes: its output, or the running sum for ``state_update="residual"``).

    Examples:
        >>> gb = scale_batch(SCALE_SETS["maze32"])[:1]
        >>> p = value_profile(tg.modules.GrMPN("gn", steps=4), gb, steps=4)
        >>> len(p["latent_change"]), p["bins"][0]["hops"]
        (3, '1–10')
    """
    one = gb[:1]
    core = net.module
    states: list[torch.Tensor] = []
    hook = core.step.register_forward_hook(lambda mod, args, out: states.append(out[0].detach()))
    try:
        with torch.no_grad():
            out = net(one.exclude(K.EXPERT, "demo").copy(), steps=steps, history=False, anytime=False)
    finally:
        hook.remove()
    s = torch.stack(states)[:, 0]
    if getattr(core, "state_update", "mlp") == "residual":
        s = s.cumsum(0)
    dist, hops = one.get(K.EXPERT_DIST)[0], goal_hops(one)[0]
    node = one.get(K.NODE_MASK)[0] & torch.isfinite(dist) & (dist > 0)
    change = (s[1:] - s[:-1]).norm(dim=-1)[:, node].mean(-1)
    move = out.get(K.LOGITS)[0].argmax(-1)
    correct = one.get(K.EXPERT_OPTIMAL)[0].gather(-1, move.unsqueeze(-1)).squeeze(-1)
    value = out.get(K.VALUE)[0]
    rows = []
    for lo, hi in zip(bins[:-1], (*bins[1:-1], 10 ** 9)):
        m = node & (hops > lo) & (hops <= hi)
        if m.any():
            rows.append({"hops": f"{lo + 1}–{hi}" if hi < 10 ** 9 else f"> {lo}", "nodes": int(m.sum()),
                         "acc": float(correct[m].float().mean()), "value": float(value[m].mean())})
    return {"steps": int(steps), "hops": hops[node].tolist(), "dist": dist[node].tolist(),
            "value": value[node].tolist(), "bins": rows, "latent_change": change.tolist()}


def profile_figure(profiles: Mapping[str, Mapping[str, Any]], path: str | os.PathLike) -> pathlib.Path:
    """Value against true cost-to-go (coloured by hop distance), Acc by hop distance, latent change per step."""
    fig, axes = plt.subplots(1, len(profiles) + 2, figsize=(3.6 * (len(profiles) + 2), 3.3))
    rng = np.random.default_rng(0)
    for ax, (name, p) in zip(axes, profiles.items()):
        idx = rng.permutation(len(p["dist"]))[:3000]
        sc = ax.scatter(np.asarray(p["dist"])[idx], np.asarray(p["value"])[idx], c=np.asarray(p["hops"])[idx], s=2,
                        cmap="viridis")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("true cost-to-go", fontsize=8)
        ax.set_ylabel("learned value", fontsize=8)
        fig.colorbar(sc, ax=ax).set_label("hops from the goal", fontsize=7)
    acc_ax, change_ax = axes[-2], axes[-1]
    for name, p in profiles.items():
        acc_ax.plot([b["hops"] for b in p["bins"]], [100 * b["acc"] for b in p["bins"]], marker="o", ms=3, label=name)
        change_ax.plot(range(2, len(p["latent_change"]) + 2), p["latent_change"], label=name)
    acc_ax.set_ylabel("Acc of the move (%)", fontsize=8)
    acc_ax.set_xlabel("hops from the goal", fontsize=8)
    acc_ax.tick_params(axis="x", labelrotation=45, labelsize=7)
    change_ax.set_yscale("log")
    change_ax.set_xlabel("step t", fontsize=8)
    change_ax.set_ylabel("mean ‖s(t) − s(t−1)‖", fontsize=8)
    for ax in (acc_ax, change_ax):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def profile_models(models: Mapping[str, Any], set_name: str = "maze128", multiple: float = 1.5) -> dict[str, Any]:
    """:func:`value_profile` of every ``{label: planner}`` on the first graph of a scale set, at ``multiple`` x its
    hop eccentricity."""
    gb = scale_batch(SCALE_SETS[set_name])[:1]
    ecc = hop_eccentricity(gb.get(K.NBR), gb.get(K.NBR_MASK), gb.get(K.NODE_MASK), gb.get(K.GOAL))
    return {label: value_profile(net.eval(), gb, max(1, round(multiple * ecc))) for label, net in models.items()}


def write_section(results: Mapping[str, Any], path: str | os.PathLike) -> pathlib.Path:
    """Rewrite the block between the :data:`MARKER` lines of ``path`` (appended at the end if absent)."""
    block = (f"{targets_markdown(results)}\n\n{deep_markdown(results)}\n\n"
             f"Written by `grmpn reproduce deep` from docs/deep.json.")
    return write_marked_block(path, MARKER, block, "The learned updates past their training size")
