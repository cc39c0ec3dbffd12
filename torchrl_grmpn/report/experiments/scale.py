r"""Planning at scale: shipped planners evaluated zero-shot on graphs far larger than their training graphs.

Every planner runs on test sets of 4x to 64x its training node count and on graph families no training
set holds (:mod:`torchrl_grmpn.domains.families`), at a number of processing steps tied to the test
batch's goal hop eccentricity :math:`\bar h` (:func:`~torchrl_grmpn.modules.steps.hop_eccentricity`):

.. math::
    k_m = \max(1, \operatorname{round}(m\, \bar h)), \qquad m \in \{0.5, 1, 2, 4\},

and at ``steps="auto"`` (:class:`~torchrl_grmpn.modules.steps.AutoSteps`), each as the planner is and
with ``anytime=True`` (:mod:`~torchrl_grmpn.modules.anytime`). A value-iteration planner should improve
up to :math:`m = 1` and stay put after it; the *drop* column is
:math:`\max(\mathrm{Succ}(k_1) - \min(\mathrm{Succ}(k_2), \mathrm{Succ}(k_4)), 0)` in points, the number the
project's target bounds at 0.5.

``grmpn scale`` (or ``grmpn reproduce scale``) evaluates every pair of
:data:`SCALE_MODELS` x its test sets, saving ``docs/scale.json`` after each pair (a rerun skips the pairs
already there), then writes the results section and ``docs/figures/scale.png``. Each test set is
generated in memory from its seed: the same seed gives the same graphs.
"""
from __future__ import annotations

import functools
import json
import logging
import pathlib
import time
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
import torch
from matplotlib.lines import Line2D
from tensordict import TensorDict

import torchrl_grmpn as tg
from torchrl_grmpn import metrics
from torchrl_grmpn.data.atomic import atomic_path
from torchrl_grmpn.data.atomic import write_text_atomic
from torchrl_grmpn.data.collate import collate
from torchrl_grmpn.domains import get_generator
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.report.sections import write_marked_block
from torchrl_grmpn.modules.steps import hop_eccentricity
from torchrl_grmpn.pretrained import pretrained_index

__all__ = ["ScaleSet", "SCALE_SETS", "SCALE_MODELS", "STEP_MULTIPLES", "MARKER", "scale_batch", "evaluate_at_scale",
           "run_scale", "drop", "scale_markdown", "targets_markdown", "scale_figure", "write_section", "TARGETS",
           "LEARNED_TARGETS"]

log = logging.getLogger(__name__)

#: the step counts, as multiples of the test batch's hop eccentricity
STEP_MULTIPLES = (0.5, 1.0, 2.0, 4.0)


@dataclass(frozen=True)
class ScaleSet:
    """A test set of the scale evaluation: ``num`` graphs of ``generator(**params)`` from ``seed``."""

    label: str
    generator: str
    params: Mapping[str, Any]
    num: int
    threshold: float
    seed: int
    note: str = ""


def _sparse(n: int) -> dict:
    # the Sparse preset's threshold scaled with n keeps its mean degree (theta ~ n for a fixed degree)
    return {"num_nodes": n, "kind": "sparse", "theta": 97.0 * n / 100}


#: the test sets, by name
SCALE_SETS: dict[str, ScaleSet] = {
    "maze32": ScaleSet("maze 32×32", "maze", {"size": 32}, 16, 3.0, 32),
    "maze64": ScaleSet("maze 64×64", "maze", {"size": 64}, 4, 3.0, 64),
    "maze128": ScaleSet("maze 128×128", "maze", {"size": 128}, 1, 3.0, 128),
    "sparse1000": ScaleSet("Sparse, 1,000 nodes", "irregular", _sparse(1000), 4, 0.1, 1000, "θ × 10"),
    "sparse5000": ScaleSet("Sparse, 5,000 nodes", "irregular", _sparse(5000), 1, 0.1, 5000, "θ × 50"),
    "prm2000": ScaleSet("PRM*, 2,000 nodes", "prm2d", {"num_nodes": 2000}, 2, 0.1, 2000),
    "delaunay2000": ScaleSet("Delaunay, 2,000 nodes", "delaunay", {"num_nodes": 2000}, 2, 0.1, 2001),
    "streets48": ScaleSet("streets 48×48", "streets", {"size": 48}, 2, 0.1, 48),
    "knn2000": ScaleSet("k-NN (k = 6), 2,000 nodes", "knn", {"num_nodes": 2000, "k": 6}, 2, 0.1, 2002),
    "geometric2000": ScaleSet("geometric (degree 8), 2,000 nodes", "geometric", {"num_nodes": 2000}, 2, 0.1, 2003),
}

_GRAPHS = ("sparse1000", "sparse5000", "prm2000", "delaunay2000", "streets48", "knn2000", "geometric2000")

#: shipped checkpoint -> (what it was trained on, its test sets), in the order they are evaluated
SCALE_MODELS: dict[str, tuple[str, tuple[str, ...]]] = {
    "grmpn-gat-maze16": ("16×16 mazes (≈150 nodes)", ("maze32", "maze64", "maze128")),
    "grmpn-general": ("a mix of ≤ 200-node graphs (trainers.generalist)", (*_GRAPHS, "maze32", "maze64", "maze128")),
    "grmpn-gat-prm2d": ("PRM*, 200 nodes", _GRAPHS),
    "grmpn-gat-irregular-treelike": ("Tree-like, 50 nodes", _GRAPHS),
    "grmpn-gn-maze16": ("16×16 mazes (≈150 nodes)", ("maze32", "maze64", "maze128")),
    "grmpn-bf-maze16": ("16×16 mazes (≈150 nodes)", ("maze32", "maze64", "maze128")),
    "grmpn-bf-general": ("a mix of ≤ 200-node graphs (trainers.generalist --recipe bf)",
                         (*_GRAPHS, "maze32", "maze64", "maze128")),
    "grmpn-gn-maze16-deep": ("16×16 mazes (≈150 nodes), deep recipe", ("maze32", "maze64", "maze128")),
    "grmpn-gat-maze16-deep": ("16×16 mazes (≈150 nodes), deep recipe", ("maze32", "maze64", "maze128")),
    "grmpn-gn-general-deep": ("a mix of ≤ 200-node graphs (trainers.generalist --recipe gn-deep)",
                              (*_GRAPHS, "maze32", "maze64", "maze128")),
}


def scale_batch(spec: ScaleSet) -> TensorDict:
    """The labelled graph batch of a test set (generated in memory, seeded by ``spec.seed``).

    Examples:
        >>> gb = scale_batch(ScaleSet("tiny", "delaunay", {"num_nodes": 30}, 2, 0.1, 0))
        >>> gb.batch_size, gb["graph", "pos"].shape[1]
        (torch.Size([2]), 30)
    """

    rng = np.random.default_rng(spec.seed)
    gen = get_generator(spec.generator)
    return collate([gen(rng, **dict(spec.params)) for _ in range(spec.num)])


def evaluate_at_scale(net, gb: TensorDict, threshold: float,
                      multiples: Sequence[float] = STEP_MULTIPLES) -> dict[str, Any]:
    """Metrics of ``net`` on ``gb`` at every step multiple of the hop eccentricity, and at ``"auto"``,
    both as the planner is and with ``anytime=True`` (:mod:`~torchrl_grmpn.modules.anytime`).

    The step counts of one mode are read off one run (``history=`` the step numbers). Returns
    ``{"eccentricity", "nodes", "raw": {"0.5": metrics, ...}, "anytime": {...}, "auto": metrics,
    "auto_anytime": metrics}``, each metrics dict from :func:`torchrl_grmpn.metrics.evaluate` with its
    ``"steps"`` (and ``"seconds"`` for a whole run).
    """

    ecc = hop_eccentricity(gb.get(K.NBR), gb.get(K.NBR_MASK), gb.get(K.NODE_MASK), gb.get(K.GOAL))
    out: dict[str, Any] = {"eccentricity": ecc, "nodes": float(gb.get(K.NODE_MASK).sum(-1).float().mean())}
    ks = {float(m): max(1, round(m * ecc)) for m in multiples}
    kept = sorted(set(ks.values()))
    td = gb.exclude(K.EXPERT, "demo")
    for mode, anytime in (("raw", False), ("anytime", True)):
        t = time.perf_counter()
        with torch.no_grad():
            step_logits = net(td.copy(), steps=kept[-1], history=tuple(kept), anytime=anytime).get(K.STEP_LOGITS)
        seconds = time.perf_counter() - t
        out[mode] = {}
        for m, k in ks.items():
            r = metrics.evaluate(step_logits[:, kept.index(k)], gb, threshold=threshold)
            out[mode][str(m)] = {**r, "steps": k, "seconds": seconds}
        t = time.perf_counter()
        r = metrics.evaluate(net, gb, threshold=threshold, steps="auto", anytime=anytime)
        out["auto" if mode == "raw" else "auto_anytime"] = {**r, "seconds": time.perf_counter() - t}
    return out


def _load(name: str):
    path = pathlib.Path(name)
    return tg.trainers.load_model(path) if path.suffix == ".pt" else tg.load_pretrained(name)


def _available(name: str) -> bool:
    return pathlib.Path(name).suffix == ".pt" and pathlib.Path(name).is_file() or name in tg.list_pretrained()


def run_scale(
    out: str | pathlib.Path = "docs/scale.json", models: Mapping[str, tuple[str, Sequence[str]]] | None = None,
    *, only: Sequence[str] | None = None,
) -> dict:
    """Evaluate every (model, test set) pair not yet in ``out``; save ``out`` after each pair."""
    out = pathlib.Path(out)
    models = SCALE_MODELS if models is None else models
    results = json.loads(out.read_text()) if out.exists() else {}
    batches: dict[str, TensorDict] = {}
    torch.manual_seed(0)
    for name, (trained_on, sets) in models.items():
        if only and name not in only:
            continue
        if not _available(name):
            log.warning("scale: %s is not shipped here, skipped", name)
            continue
        net = None
        for set_name in sets:
            if set_name in results.get(name, {}).get("sets", {}):
                continue
            net = _load(name).eval() if net is None else net
            if set_name not in batches:
                batches = {set_name: scale_batch(SCALE_SETS[set_name])}  # one batch in memory at a time
            log.info("scale: %s on %s", name, set_name)
            r = evaluate_at_scale(net, batches[set_name], SCALE_SETS[set_name].threshold)
            results.setdefault(name, {"trained_on": trained_on, "sets": {}})["sets"][set_name] = r
            write_text_atomic(out, json.dumps(results, indent=1, sort_keys=True, default=float) + "\n")
    return results


def _pct(x) -> str:
    return "-" if x is None or x != x else f"{100 * x:.1f}"


def drop(row: Mapping[str, Any], mode: str = "raw") -> float:
    """Points of Succ lost past the hop eccentricity: ``max(Succ(1x) - min(Succ(2x), Succ(4x)), 0)``."""
    at = row[mode]
    return max(100 * (at["1.0"]["succ"] - min(at["2.0"]["succ"], at["4.0"]["succ"])), 0.0)


def scale_markdown(results: Mapping[str, Any]) -> str:
    """The results table: one row per (model, test set)."""
    head = ("| model | trained on | test set | nodes | hop ecc. | Acc / Succ / Diff at 1× "
            "| Succ at 0.5× · 1× · 2× · 4× "
            "| drop past 1× | anytime: Succ at 0.5× · 1× · 2× · 4× | auto + anytime: k, Acc / Succ / Diff |\n"
            "|---|---|---|---|---|---|---|---|---|---|")
    lines = [head]
    for name, entry in results.items():
        for set_name, r in entry["sets"].items():
            one, auto = r["raw"]["1.0"], r["auto_anytime"]
            succ = {mode: " · ".join(_pct(r[mode][str(float(m))]["succ"]) for m in STEP_MULTIPLES)
                    for mode in ("raw", "anytime")}
            lines.append(
                f"| `{name}` | {entry['trained_on']} | {SCALE_SETS[set_name].label} | {r['nodes']:,.0f} | "
                f"{r['eccentricity']} | {_pct(one['acc'])} / {_pct(one['succ'])} / {one['diff_grmpn']:.3f} | "
                f"{succ['raw']} | {drop(r):.1f} | {succ['anytime']} | {auto['steps']}, {_pct(auto['acc'])} / "
                f"{_pct(auto['succ'])} / {auto['diff_grmpn']:.3f} |")
    return "\n".join(lines)


def scale_figure(results: Mapping[str, Any], path: str | pathlib.Path = "docs/figures/scale.png") -> pathlib.Path:
    """Succ against the step multiple, one panel per model, one colour per test set (dashed: anytime)."""


    names = list(results)
    cols = min(3, len(names))
    rows = -(-len(names) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.0 * cols, 3.0 * rows + 0.9), sharey=True, squeeze=False)
    order = list(SCALE_SETS)
    shown = []
    for ax, name in zip(axes.flat, names):
        for set_name, r in results[name]["sets"].items():
            color = f"C{order.index(set_name) % 10}"
            ax.plot(STEP_MULTIPLES, [100 * r["raw"][str(float(m))]["succ"] for m in STEP_MULTIPLES], marker="o",
                    ms=3, color=color)
            ax.plot(STEP_MULTIPLES, [100 * r["anytime"][str(float(m))]["succ"] for m in STEP_MULTIPLES], ls="--",
                    color=color)
            if set_name not in shown:
                shown.append(set_name)
        ax.set_xscale("log", base=2)
        ax.set_xticks(STEP_MULTIPLES, [f"{m:g}×" for m in STEP_MULTIPLES])
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("steps / hop eccentricity", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(names):]:
        ax.set_visible(False)
    for row in axes:
        row[0].set_ylabel("Succ (%)")
    handles = [Line2D([], [], color=f"C{order.index(n) % 10}", marker="o", ms=3, label=SCALE_SETS[n].label)
               for n in sorted(shown, key=order.index)]
    handles += [Line2D([], [], color="k", marker="o", ms=3, label="as the planner is"),
                Line2D([], [], color="k", ls="--", label="anytime")]
    fig.legend(handles=handles, loc="lower center", ncol=min(6, len(handles)), fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.12 if rows == 1 else 0.07, 1, 1))
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


#: the markers of the scale section in docs/results.md
MARKER = "<!-- scale -->"

#: the targets of the scale evaluation: (what, test sets, models trained on what, least Succ in %)
TARGETS = (
    ("trained on 16×16 mazes, Succ on 64×64", ("maze64",), "maze", 95.0),
    ("trained on 16×16 mazes, Succ on 128×128", ("maze128",), "maze", 90.0),
    ("trained on ≤ 500-node graphs, Succ on 2,000-node PRM* roadmaps", ("prm2000",), "graph", 95.0),
    ("trained on ≤ 500-node graphs, Succ on 5,000-node irregular graphs", ("sparse5000",), "graph", 95.0),
)


#: the targets of the paper's learned updates (GrMPN-GAT, GrMPN-GN; not GrMPN-BF), as the planner is at
#: ``steps="auto"``: (what, test set, models trained on what, least Succ in %)
LEARNED_TARGETS = (
    ("trained on 16×16 mazes, Succ on 64×64", "maze64", "maze", 95.0),
    ("trained on 16×16 mazes, Succ on 128×128", "maze128", "maze", 90.0),
    ("trained on ≤ 500-node graphs, Succ on Sparse 5,000", "sparse5000", "graph", 95.0),
    ("trained on ≤ 500-node graphs, Succ on geometric 2,000", "geometric2000", "graph", 95.0),
)


@functools.lru_cache(maxsize=None)
def _learned(name: str) -> bool:
    """Whether the shipped planner ``name`` iterates a learned update (GrMPN-GAT / GN), not a Bellman fixed point."""
    return not getattr(tg.load_pretrained(name).module, "converges", False)


def _shipped_modes() -> dict[str, str]:
    """``{checkpoint: "anytime" | "raw"}``: how each shipped checkpoint loads (its index entry's ``anytime``)."""

    return {name: "anytime" if entry.get("anytime") else "raw" for name, entry in pretrained_index().items()}


def targets_markdown(results: Mapping[str, Any]) -> str:
    """One line per target: the best planner's Succ (at ``steps="auto"``, anytime) against it, and the drop rule."""
    lines = []
    for what, sets, kind, least in TARGETS:
        best = None
        for name, entry in results.items():
            for set_name in sets:
                r = entry["sets"].get(set_name)
                if r is not None and (kind == "maze") == set_name.startswith("maze"):
                    succ = 100 * r["auto_anytime"]["succ"]
                    best = max(best or (succ, name), (succ, name))
        if best is None:
            lines.append(f"- {what} ≥ {least:g}: not evaluated.")
            continue
        verdict = "met" if best[0] >= least else f"missed by {least - best[0]:.1f} points"
        lines.append(f"- {what} ≥ {least:g}: {best[0]:.1f} (`{best[1]}`, auto + anytime), {verdict}.")
    for what, set_name, kind, least in LEARNED_TARGETS:
        best = max(((100 * e["sets"][set_name]["auto"]["succ"], name) for name, e in results.items()
                    if set_name in e["sets"] and (kind == "maze") == ("maze" in name) and _learned(name)), default=None)
        if best is None:
            lines.append(f"- the paper's learned updates, {what} ≥ {least:g}, as the planner is: not evaluated.")
            continue
        verdict = "met" if best[0] >= least else f"missed by {least - best[0]:.1f} points"
        lines.append(f"- the paper's learned updates, {what} ≥ {least:g}, as the planner is: {best[0]:.1f} "
                     f"(`{best[1]}`, auto), {verdict}.")
    shipped = _shipped_modes()
    for mode, label in (("raw", "as the planner is"), ("anytime", "anytime"),
                        (None, "as shipped (each checkpoint with the `anytime` its index entry loads it with)")):
        worst = max(((drop(r, mode or shipped.get(name, "raw")), name, set_name)
                     for name, e in results.items() for set_name, r in e["sets"].items()), default=None)
        if worst is not None:
            ok = "met" if worst[0] <= 0.5 else f"missed by {worst[0] - 0.5:.1f} points"
            lines.append(f"- Succ at 2× and 4× the hop eccentricity at most 0.5 below 1×, {label}: largest drop "
                         f"{worst[0]:.1f} (`{worst[1]}` on {SCALE_SETS[worst[2]].label}), {ok}.")
    return "\n".join(lines)


def write_section(results: Mapping[str, Any], path: str | pathlib.Path, figure: str) -> pathlib.Path:
    """Rewrite the block between the :data:`MARKER` lines of ``path`` (appended at the end if absent)."""
    block = (f"{targets_markdown(results)}\n\n{scale_markdown(results)}\n\n"
             f"![Succ against the number of steps, solid as the planner is, dashed anytime]({figure})\n\n"
             f"Written by `grmpn reproduce scale` from docs/scale.json.")
    return write_marked_block(path, MARKER, block, "Planning at scale")
