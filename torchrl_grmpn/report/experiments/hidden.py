r"""Learning costs the graph does not give: planners trained where the expert's cost is hidden, and their baselines.

Each row of :data:`HIDDEN_ROWS` trains one planner preset on one hidden-cost domain
(:mod:`~torchrl_grmpn.domains.terrain`, :mod:`~torchrl_grmpn.domains.terrain_types`, the clearance roadmaps,
the swamp probe) and scores it on test splits at the training size and at 4× and 16× (and more) the nodes,
in the expert's cost. Beside every learned row stand two planners that learn nothing: Dijkstra on the
given cost (what a planner that trusts the graph walks) and Dijkstra on the true cost (the ceiling: it
reads the hidden cost).

For GrMPN-BF the learned edge costs :math:`\hat c` are compared with the true ones :math:`c^*`. A cost is
only defined up to a factor (a planner's choice does not change when every cost is doubled), so each
graph's costs are put on the true scale first,

.. math::
    s_b = \exp\big(\operatorname{median}_{ik}(\log c^*_{bik} - \log \hat c_{bik})\big), \qquad
    e_{bik} = \lvert s_b \hat c_{bik} - c^*_{bik} \rvert / c^*_{bik},

and the table gives the mean and the 90th percentile of :math:`e` over every real slot.

A learned update's row may run anytime (:mod:`~torchrl_grmpn.modules.anytime`), each step's policy scored on the
given cost (``anytime="given"``, the cost it was taught to distrust) or on the learned costs of its domain's
GrMPN-BF row (``anytime="learned"``, :func:`anytime_costs`).

``grmpn reproduce hidden`` trains the rows that have no finished run (under ``runs/``), evaluates every row,
saves ``docs/hidden.json`` after each, and rewrites the section of ``docs/results.md`` between the
:data:`MARKER` lines with its table and two figures (learned against true costs; a map with the naive,
learned and optimal routes).
"""
from __future__ import annotations

import json
import logging
import os
import pathlib
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
import torch
from tensordict import TensorDictBase

from torchrl_grmpn import metrics
from torchrl_grmpn.data.atomic import write_text_atomic
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.expert import with_expert
from torchrl_grmpn.graphs.walk import greedy_walk
from torchrl_grmpn.modules.bellman import BellmanGrMPN, learned_edge_costs
from torchrl_grmpn.report.paper.runs import finished_run, selected_model
from torchrl_grmpn.report.plots.figures import farthest_start, save_figure
from torchrl_grmpn.report.sections import write_marked_block
from torchrl_grmpn.report.plots.hidden_plot import plot_clearance, plot_swamp, plot_terrain, plot_terrain_types
from torchrl_grmpn.trainers.build import load_splits
from torchrl_grmpn.trainers.config import compose
from torchrl_grmpn.trainers.evaluation import planner_logits
from torchrl_grmpn.trainers.imitation import as_graph_batch
from torchrl_grmpn.trainers.run import run_training

__all__ = ["HiddenRow", "HIDDEN_ROWS", "MARKER", "row_config", "dijkstra_logits", "cost_error", "learned_cost_ratio",
           "ANYTIME_SCORES", "cost_model_row", "anytime_costs", "evaluate_row",
           "run_hidden", "hidden_markdown", "cost_figure", "route_figure", "write_section"]

log = logging.getLogger(__name__)

MARKER = "<!-- hidden -->"

#: torch.quantile's input limit: larger error sets are subsampled (seeded) for the 90th percentile
_QUANTILE_MAX = 2 ** 24

_PLOTS = {"terrain": plot_terrain, "terrain_types": plot_terrain_types, "prm2d_clearance": plot_clearance,
          "swamp": plot_swamp}


@dataclass(frozen=True)
class HiddenRow:
    """One trained planner on one hidden-cost domain, scored on ``sets`` (``(label, split)`` of its env)."""

    domain: str
    planner: str
    preset: str
    sets: tuple[tuple[str, str], ...]
    threshold: str = "5%"
    figure_split: str = "test"  # the split whose first graph the route figure draws
    #: evaluate with anytime, each step's policy scored on the ``"given"`` cost, or on the cost the domain's
    #: GrMPN-BF row ``"learned"`` (:func:`anytime_costs`); ``None``: no anytime
    anytime: str | None = None
    steps: int | str = "auto"  # processing steps at test time (VIN, GPPN: the fixed k they were trained with)

    def __post_init__(self) -> None:
        if self.anytime not in ANYTIME_SCORES:
            raise ValueError(f"anytime must be one of {ANYTIME_SCORES}, got {self.anytime!r}")

    @property
    def key(self) -> str:
        """The row's entry in the results file: its preset, and ``+anytime`` (given) or ``+anytime-learned``."""
        return self.preset + {None: "", "given": "+anytime", "learned": "+anytime-learned"}[self.anytime]


#: what a hidden-cost row's anytime scores on (``None``: no anytime)
ANYTIME_SCORES = (None, "given", "learned")


HIDDEN_ROWS = (
    HiddenRow("Terrain, Tobler hiking time", "GrMPN-BF", "hidden_grmpn_bf_terrain",
              (("16×16 (train)", "test"), ("32×32 (4×)", "test32"), ("64×64 (16×)", "test64"),
               ("128×128 (64×)", "test128"), ("256×256 (256×)", "test256"), ("64×64, steeper family", "steep64")),
              figure_split="test64"),
    HiddenRow("Terrain, Tobler hiking time", "GrMPN-GAT", "hidden_grmpn_gat_terrain",
              (("16×16 (train)", "test"), ("32×32 (4×)", "test32"), ("64×64 (16×)", "test64")), figure_split="test64"),
    HiddenRow("Terrain, Tobler hiking time", "GrMPN-GAT, anytime on the given cost", "hidden_grmpn_gat_terrain",
              (("16×16 (train)", "test"), ("32×32 (4×)", "test32")), figure_split="test32", anytime="given"),
    HiddenRow("Terrain, Tobler hiking time", "GrMPN-GAT, anytime on GrMPN-BF's learned cost",
              "hidden_grmpn_gat_terrain",
              (("16×16 (train)", "test"), ("32×32 (4×)", "test32")), figure_split="test32", anytime="learned"),
    HiddenRow("Terrain, Tobler hiking time", "GrMPN-GN", "hidden_grmpn_gn_terrain",
              (("16×16 (train)", "test"), ("32×32 (4×)", "test32"), ("64×64 (16×)", "test64")), figure_split="test64"),
    HiddenRow("Terrain, Tobler hiking time", "VIN", "hidden_vin_terrain",
              (("16×16 (train)", "test"), ("32×32 (4×)", "test32"), ("64×64 (16×)", "test64")), figure_split="test64",
              steps=32),
    HiddenRow("Terrain, Tobler hiking time", "GPPN", "hidden_gppn_terrain",
              (("16×16 (train)", "test"), ("32×32 (4×)", "test32"), ("64×64 (16×)", "test64")), figure_split="test64",
              steps=32),
    HiddenRow("Terrain types, noisy colours", "GrMPN-BF", "hidden_grmpn_bf_terrain_types",
              (("12×12 (train)", "test"), ("18×18", "test18"), ("24×24 (4×)", "test24"), ("30×30", "test30"),
               ("96×96 (64×)", "test96")), figure_split="test30"),
    HiddenRow("Terrain types, noisy colours", "GrMPN-GAT", "hidden_grmpn_gat_terrain_types",
              (("12×12 (train)", "test"), ("24×24 (4×)", "test24"), ("30×30", "test30"), ("96×96 (64×)", "test96")),
              figure_split="test30"),
    HiddenRow("Terrain types, noisy colours", "GrMPN-GAT, anytime on the given cost", "hidden_grmpn_gat_terrain_types",
              (("12×12 (train)", "test"), ("24×24 (4×)", "test24")), figure_split="test24", anytime="given"),
    HiddenRow("Terrain types, noisy colours", "GrMPN-GAT, anytime on GrMPN-BF's learned cost",
              "hidden_grmpn_gat_terrain_types", (("12×12 (train)", "test"), ("24×24 (4×)", "test24")),
              figure_split="test24", anytime="learned"),
    HiddenRow("Terrain types, noisy colours", "GrMPN-GN", "hidden_grmpn_gn_terrain_types",
              (("12×12 (train)", "test"), ("24×24 (4×)", "test24"), ("30×30", "test30"), ("96×96 (64×)", "test96")),
              figure_split="test30"),
    HiddenRow("Terrain types, noisy colours", "VIN", "hidden_vin_terrain_types",
              (("12×12 (train)", "test"), ("24×24 (4×)", "test24"), ("30×30", "test30"), ("96×96 (64×)", "test96")),
              figure_split="test30", steps=24),
    HiddenRow("Terrain types, noisy colours", "GPPN", "hidden_gppn_terrain_types",
              (("12×12 (train)", "test"), ("24×24 (4×)", "test24"), ("30×30", "test30"), ("96×96 (64×)", "test96")),
              figure_split="test30", steps=24),
    HiddenRow("Clearance from obstacles, 8 range readings", "GrMPN-BF", "hidden_grmpn_bf_clearance",
              (("200 nodes (train)", "test"), ("800 nodes (4×)", "test800")), figure_split="test"),
    HiddenRow("Clearance from obstacles, 8 range readings", "GrMPN-GAT", "hidden_grmpn_gat_clearance",
              (("200 nodes (train)", "test"), ("800 nodes (4×)", "test800")), figure_split="test"),
    HiddenRow("Clearance from obstacles, 8 range readings", "GrMPN-GAT, anytime on the given cost",
              "hidden_grmpn_gat_clearance",
              (("200 nodes (train)", "test"), ("800 nodes (4×)", "test800")), figure_split="test", anytime="given"),
    HiddenRow("Clearance from obstacles, 8 range readings", "GrMPN-GAT, anytime on GrMPN-BF's learned cost",
              "hidden_grmpn_gat_clearance", (("200 nodes (train)", "test"), ("800 nodes (4×)", "test800")),
              figure_split="test", anytime="learned"),
    HiddenRow("Clearance from obstacles, 8 range readings", "GrMPN-GN", "hidden_grmpn_gn_clearance",
              (("200 nodes (train)", "test"), ("800 nodes (4×)", "test800")), figure_split="test"),
    HiddenRow("Clearance from obstacles, 16 range readings", "GrMPN-BF", "hidden_grmpn_bf_clearance16",
              (("200 nodes (train)", "test"), ("800 nodes (4×)", "test800")), figure_split="test"),
    HiddenRow("Baxter arm kept clear of the tables, 4 proximity sensors", "GrMPN-BF",
              "hidden_grmpn_bf_baxter_clearance",
              (("300 nodes (train)", "test"), ("1200 nodes (4×)", "test1200")), figure_split="test"),
    HiddenRow("Swamp probe (4× cost in half the square)", "GrMPN-BF", "hidden_grmpn_bf_swamp",
              (("15 nodes (train)", "test"), ("60 nodes (4×)", "test60")), figure_split="test60"),
)


def row_config(row: HiddenRow, root: str = "runs"):
    """The row's training config, its run directory moved from ``runs/`` under ``root``."""
    cfg = compose([f"trainer={row.preset}"])
    for key in ("checkpoint_dir", "log_dir"):
        parts = pathlib.PurePosixPath(str(cfg.trainer[key])).parts
        if parts and parts[0] == "runs":
            cfg.trainer[key] = str(pathlib.Path(root, *parts[1:]))
    return cfg


def dijkstra_logits(gb: TensorDictBase, cost: str) -> torch.Tensor:
    """Slot logits ``[B, N, K]`` of Dijkstra's (acyclic) move on the ``"given"`` or the ``"true"`` (expert's) cost.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 1.5], goal=2,
        ...                              expert_cost=[1.0, 1.0, 5.0])
        >>> dijkstra_logits(g, "given").argmax(-1)[0, 0].item(), dijkstra_logits(g, "true").argmax(-1)[0, 0].item()
        (1, 0)
    """
    if cost not in ("given", "true"):
        raise ValueError(f"cost must be 'given' or 'true', got {cost!r}")
    graph = gb.exclude(K.EXPERT, "demo").clone(recurse=False)
    graph.set(K.GRAPH, gb.get(K.GRAPH).clone(recurse=False))  # a new ("graph") level: gb keeps its own costs
    if cost == "true":
        graph.set(K.EDGE_COST, gb.get(K.EXPERT_COST) if K.EXPERT_COST in gb.keys(True) else gb.get(K.EDGE_COST))
    action = with_expert(graph).get(K.EXPERT_ACTION)
    mask = gb.get(K.NBR_MASK)
    return torch.zeros(mask.shape).scatter(-1, action.clamp_min(0).unsqueeze(-1), 1.0).masked_fill(~mask, float("-inf"))


def cost_error(net: BellmanGrMPN, gb: TensorDictBase, batch_size: int = 16) -> dict[str, float]:
    """Relative error of GrMPN-BF's learned edge costs against the expert's, after a per-graph scale (module
    docstring)."""
    errors = []
    with torch.no_grad():
        for start in range(0, gb.batch_size[0], batch_size):
            chunk = gb[start:start + batch_size]
            learned = learned_edge_costs(net, chunk.exclude(K.EXPERT, "demo")).double()
            true = chunk.get(K.EXPERT_COST).double()
            for b in range(chunk.batch_size[0]):
                m = chunk.get(K.NBR_MASK)[b] & (true[b] > 0) & (learned[b] > 0)
                ratio = torch.log(true[b][m]) - torch.log(learned[b][m])
                scaled = learned[b][m] * torch.exp(ratio.median())
                errors.append(((scaled - true[b][m]).abs() / true[b][m]).float())
    e = torch.cat(errors)
    if e.numel() <= _QUANTILE_MAX:
        sample = e
    else:
        sample = e[torch.randperm(e.numel(), generator=torch.Generator().manual_seed(0))[:_QUANTILE_MAX]]
    return {"cost_err_mean": float(e.mean()), "cost_err_p90": float(sample.quantile(0.9))}


def learned_cost_ratio(net: BellmanGrMPN, gb: TensorDictBase, batch_size: int = 16) -> float | None:
    r"""Where the expert's cost is one of two multiples of the given cost (the swamp: 1× and 4×), the ratio of the
    median learned factors :math:`\hat c / c` of the dearer and the cheaper edges; ``None`` for other domains.

    The true answer is the ratio of the two multiples (4 for the swamp), whatever unit the learned costs have.
    """
    learned, factor = [], []
    with torch.no_grad():
        for start in range(0, gb.batch_size[0], batch_size):
            chunk = gb[start:start + batch_size]
            m = chunk.get(K.NBR_MASK) & (chunk.get(K.EDGE_COST) > 0)
            lc = learned_edge_costs(net, chunk.exclude(K.EXPERT, "demo")).double()[m]
            given = chunk.get(K.EDGE_COST).double()[m]
            learned.append(lc / given)
            factor.append(chunk.get(K.EXPERT_COST).double()[m] / given)
    learned, factor = torch.cat(learned), torch.cat(factor).round(decimals=3)
    levels = factor.unique()
    if len(levels) != 2:
        return None
    return float(learned[factor == levels[1]].median() / learned[factor == levels[0]].median())


def cost_model_row(row: HiddenRow, rows: Sequence[HiddenRow] = HIDDEN_ROWS) -> HiddenRow:
    """The GrMPN-BF row of ``row``'s domain: the learned cost a ``anytime="learned"`` row scores on."""
    for other in rows:
        if other.domain == row.domain and other.planner == "GrMPN-BF":
            return other
    raise ValueError(f"the domain {row.domain!r} has no GrMPN-BF row to learn a cost from")


def anytime_costs(cost_model: BellmanGrMPN, gb: TensorDictBase, batch_size: int = 16) -> torch.Tensor:
    """GrMPN-BF's learned edge costs on ``gb`` ``[B, N, K]``: what a learned planner's anytime scores on where the
    expert's cost is hidden (the given cost is the one it was taught to distrust)."""
    with torch.no_grad():
        return torch.cat([learned_edge_costs(cost_model, gb[s:s + batch_size].exclude(K.EXPERT, "demo"))
                          for s in range(0, gb.batch_size[0], batch_size)])


def evaluate_row(row: HiddenRow, net, splits: Mapping[str, TensorDictBase],
                 cost_model: BellmanGrMPN | None = None) -> dict[str, Any]:
    """Learned planner, Dijkstra on the given cost and Dijkstra on the true cost, on every set of ``row``.

    A row with ``anytime="learned"`` needs ``cost_model``, whose learned costs its anytime scores on.
    """
    if row.anytime == "learned" and cost_model is None:
        raise ValueError(f"the row {row.key} scores anytime on a learned cost: pass its GrMPN-BF as cost_model")
    out = {}
    for label, split in row.sets:
        gb = splits[split]
        call = ({"anytime_cost": anytime_costs(cost_model, gb)} if row.anytime == "learned"
                else {"anytime": row.anytime == "given"})
        logits = planner_logits(net, gb, steps=row.steps, batch_size=16, **call)
        learned = metrics.evaluate(logits, gb, threshold=row.threshold)
        entry = {"split": split, "nodes": int(gb.get(K.NODE_MASK).sum(1).max()), "graphs": gb.batch_size[0],
                 "learned": learned,
                 "given": metrics.evaluate(dijkstra_logits(gb, "given"), gb, threshold=row.threshold),
                 "true": metrics.evaluate(dijkstra_logits(gb, "true"), gb, threshold=row.threshold)}
        if isinstance(net, BellmanGrMPN):
            entry.update(cost_error(net, gb))
            entry["cost_ratio"] = learned_cost_ratio(net, gb)
        out[label] = entry
        log.info("%s / %s / %s: learned Acc %.4f Succ %.4f, given-cost Dijkstra Succ %.4f", row.domain, row.planner,
                 label, learned["acc"], learned["succ"], entry["given"]["succ"])
    return out


def run_hidden(out: str | os.PathLike = "docs/hidden.json", *, root: str = "runs", only: Sequence[str] | None = None,
               rows: Sequence[HiddenRow] = HIDDEN_ROWS, workers: int = 1) -> dict[str, Any]:
    """Train what is not trained, evaluate every row, save ``out`` after each row; returns the results."""
    out = pathlib.Path(out)
    results = json.loads(out.read_text()) if out.exists() else {}
    for row in rows:
        if only and row.preset not in only and row.key not in only:
            continue
        cfg = row_config(row, root)
        if finished_run(cfg) is None:
            log.info("training %s", row.preset)
            run_training(cfg, evaluate_test=False, workers=workers)
        net = selected_model(cfg)
        cost_model = None
        if row.anytime == "learned":
            source = row_config(cost_model_row(row, rows), root)
            if finished_run(source) is None:
                raise FileNotFoundError(f"{row.key} scores anytime on the costs of {source.trainer.exp_name}, which "
                                        "has no finished run: run its row first")
            cost_model = selected_model(source)
        names = sorted({split for _, split in row.sets})
        splits = {k: as_graph_batch(v, k) for k, v in load_splits(cfg.env, names, workers=workers).items()}
        entry = {"domain": row.domain, "planner": row.planner, "threshold": row.threshold,
                 "sets": evaluate_row(row, net, splits, cost_model)}
        # re-read before writing: several runs (one per row) may share the file
        results = {**(json.loads(out.read_text()) if out.exists() else {}), row.key: entry}
        write_text_atomic(out, json.dumps(results, indent=1))
    return results


def _pct(x: float) -> str:
    return "-" if x is None or x != x else f"{100 * x:.2f}"


def hidden_markdown(results: Mapping[str, Any]) -> str:
    """The results table: per row and test set, the learned planner beside the two Dijkstras.

    ``cost ratio`` is :func:`learned_cost_ratio` where the domain has two cost levels (the swamp: true 4).
    """
    lines = ["| domain | planner | test set | nodes | Acc | Succ | %Opt | Dijkstra, given cost: Acc / Succ | "
             "Dijkstra, true cost: Acc / Succ | learned cost error, mean / p90 | cost ratio |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    order = [row.key for row in HIDDEN_ROWS]
    for key in sorted(results, key=lambda k: order.index(k) if k in order else len(order)):
        r = results[key]
        row = next((row for row in HIDDEN_ROWS if row.key == key), None)
        labels = [label for label, _ in row.sets if label in r["sets"]] if row else list(r["sets"])
        for label in labels:
            e = r["sets"][label]
            err = f"{100 * e['cost_err_mean']:.1f}% / {100 * e['cost_err_p90']:.1f}%" if "cost_err_mean" in e else "-"
            m, g, t = e["learned"], e["given"], e["true"]
            ratio = "-" if e.get("cost_ratio") is None else f"{e['cost_ratio']:.2f}"
            lines.append(f"| {r['domain']} | {r['planner']} | {label} | {e['nodes']} | {_pct(m['acc'])} | "
                         f"{_pct(m['succ'])} | {_pct(m['opt'])} | {_pct(g['acc'])} / {_pct(g['succ'])} | "
                         f"{_pct(t['acc'])} / {_pct(t['succ'])} | {err} | {ratio} |")
    return "\n".join(lines)


def cost_figure(
    rows: Sequence[HiddenRow], path: str | os.PathLike, *, root: str = "runs", points: int = 4000
) -> pathlib.Path:
    """Learned against true edge costs on each GrMPN-BF row's training-size test split (log-log scatter)."""
    bf = [(row, row_config(row, root)) for row in rows]
    cols = min(2, len(bf))
    grid = (len(bf) + cols - 1) // cols
    fig, axes = plt.subplots(grid, cols, figsize=(5 * cols, 4.6 * grid), squeeze=False)
    for ax in axes.flat[len(bf):]:
        ax.set_visible(False)
    rng = np.random.default_rng(0)
    for ax, (row, cfg) in zip(axes.flat, bf):
        net = selected_model(cfg)
        split = row.sets[0][1]
        gb = as_graph_batch(load_splits(cfg.env, (split,))[split], split)[:32]
        with torch.no_grad():
            learned = learned_edge_costs(net, gb.exclude(K.EXPERT, "demo")).double()
        m = gb.get(K.NBR_MASK)
        true, lc = gb.get(K.EXPERT_COST).double()[m].numpy(), learned[m].numpy()
        scale = np.exp(np.median(np.log(true) - np.log(lc)))
        pick = rng.choice(len(true), size=min(points, len(true)), replace=False)
        ax.scatter(true[pick], scale * lc[pick], s=3, alpha=0.4)
        lo, hi = true.min(), true.max()
        ax.plot([lo, hi], [lo, hi], "k--", lw=1, label="learned = true")
        ax.set(xscale="log", yscale="log", xlabel="true edge cost", ylabel="learned edge cost (scaled)",
               title=f"{row.domain}\n{row.planner}, {row.sets[0][0]}")
        ax.title.set_fontsize(10)
        ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


def route_figure(rows: Sequence[HiddenRow], path: str | os.PathLike, *, root: str = "runs") -> pathlib.Path:
    """One map per row (the first graph of its ``figure_split``): the naive, learned and optimal routes.

    Rows whose domain has no map (the Baxter arm's joint space) are left out.
    """
    rows = [row for row in rows if row_config(row, root).env.generator in _PLOTS]
    cols = min(2, len(rows))
    lines = (len(rows) + cols - 1) // cols
    fig, axes = plt.subplots(lines, cols, figsize=(6.2 * cols, 5.6 * lines), squeeze=False)
    for ax in axes.flat[len(rows):]:
        ax.set_visible(False)
    for ax, row in zip(axes.flat, rows):
        cfg = row_config(row, root)
        net = selected_model(cfg)
        split = row.figure_split
        label = next((lab for lab, s in row.sets if s == split), split)
        gb = as_graph_batch(load_splits(cfg.env, (split,))[split], split)[:1]
        logits = planner_logits(net, gb, steps="auto")
        start = farthest_start(gb)
        _PLOTS[cfg.env.generator](gb, start, learned=greedy_walk(logits, gb, start).path, ax=ax)
        ax.set_title(f"{row.domain}\n{label}", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def write_section(results: Mapping[str, Any], path: str | os.PathLike, figures: Mapping[str, str]) -> pathlib.Path:
    """Rewrite the block between the :data:`MARKER` lines of ``path`` (appended as a new section if absent)."""
    block = (f"{hidden_markdown(results)}\n\n![Learned against true edge costs]({figures['costs']})\n\n"
             f"![Naive, learned and optimal routes]({figures['routes']})\n\n"
             f"Written by `grmpn reproduce hidden` from docs/hidden.json.")
    return write_marked_block(path, MARKER, block, "Learning costs the graph does not give")
