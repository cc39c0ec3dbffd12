"""The rows of the paper's Tables 1, 2, 3, 4, 5 and 7: their settings and the paper's numbers.

Table 4 (2D navigation on PRM roadmaps) evaluates every model on the 200- and 500-configuration
test sets (``test_sets`` of the preset; k = 20 and k = 40), scoring every reachable node as in the
other tables, on PRM* roadmaps, on LaValle's basic PRM (forest roadmaps, rows labelled "(basic PRM)") and
on OMPL PRM's default of 10 nearest neighbours (rows labelled "(PRM, 10 nearest)"; :data:`ROADMAPS`).
Ours-only columns score the nodes of the one Dijkstra path between a random start and goal that labels
each roadmap (Acc on them, Succ and Diff rolled out from them), and on 500 nodes choose k per test set
(:func:`torchrl_grmpn.modules.steps.suggest_steps`). Its ``-T`` rows are Table 7's Tree-like models
(``train_from``) evaluated zero-shot. Table 5 (Baxter) varies GrMPN's
node encoder over the 7-joint chain (MLP, GCN, GN). The paper prints "GCN-GrMPN-GAT" twice in Table 5; the second is
the GN-core row and is labelled ``GCN-GrMPN-GN`` here.

Each row becomes a trainer preset ``torchrl_grmpn/configs/trainer/<preset>.yaml`` (see
:func:`~torchrl_grmpn.report.paper.presets.write_presets`); ``grmpn reproduce`` trains them and writes ours beside the paper's.
Rates are percentages as printed in the paper. The training recipes the rows use are in
:mod:`~torchrl_grmpn.report.paper.recipes`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

from torchrl_grmpn.report.paper.recipes import (BAXTER_BUDGET, BAXTER_LOSS, BAXTER_STEPS, BAXTER_TEST, BAXTER_TRAINER,
                                                BELLMAN_LOSS, GVIN_DENSE_GRAPH_RECIPE, IRREGULAR_BUDGET, PRM_STAR_BUDGET,
                                                PRM_STAR_STEPS, ZERO_SHOT_STEPS,
                                                ROADMAP_BUDGET, SMALL_GRAPH_RECIPE, SOFT_TARGETS, T1_BUDGET,
                                                steps_range_entries)

__all__ = ["Row", "TABLES", "BELLMAN_LABEL", "Roadmap", "ROADMAPS", "roadmap_of", "rows", "columns"]

@dataclass(frozen=True)
class Row:
    table: str
    label: str
    preset: str
    env: str
    model: str
    steps: int | str  # "auto": the model runs to its fixed point (GrMPN-BF)
    hidden: int
    threshold: float
    loss_nodes: str
    paper: dict = field(default_factory=dict)  # {column: {"acc":..,"succ":..,"diff":..}}
    test_splits: tuple = ("test",)  # the result key of each paper column, in order
    model_params: dict = field(default_factory=dict)  # extra model keys of the preset
    test_sets: dict = field(default_factory=dict)  # extra evaluations {name: {env, split, steps}}
    train_from: str | None = None  # the preset whose trained model this row evaluates (-T rows)
    extra: tuple = ()  # (column label, result key) evaluated by us, not in the paper
    metrics: tuple = ("acc", "succ", "diff")  # the columns the paper's table prints
    loss_params: dict = field(default_factory=dict)  # extra loss keys of the preset
    trainer_params: dict = field(default_factory=dict)  # extra trainer keys of the preset
    epochs: int = IRREGULAR_BUDGET[0]  # the preset's epoch budget
    patience: int = IRREGULAR_BUDGET[1]  # the preset's early-stopping patience (epochs without a better val Acc)
    #: a neighbour's exact value alone ranks the moves on the training graphs (unit-cost lattices, forests with one
    #: path per pair); where it does not, GrMPN rows take :data:`WEIGHTED_GRAPH_RECIPE`
    value_ranks_moves: bool = False
    #: metrics of ours beside the paper's in every column (``"acc_clear"``: Acc on the nodes without a near-tie)
    ours_metrics: tuple = ()


_T1 = {  # label -> {maze: (acc, succ)}
    "VIN": {200: [(81.0, 86.9), (74.5, 82.1), (66.3, 74.5)], 1000: [(85.0, 87.6), (78.1, 83.8), (79.0, 84.0)],
            5000: [(93.8, 95.0), (90.9, 93.5), (90.2, 91.6)]},
    "GPPN": {200: [(80.1, 87.6), (75.6, 83.4), (69.7, 85.0)], 1000: [(85.8, 90.1), (85.0, 89.5), (84.1, 90.9)],
             5000: [(93.4, 95.7), (91.5, 94.5), (90.0, 94.4)]},
    "GVIN": {200: [(73.6, 77.7), (68.2, 74.3), (77.0, 80.3)], 1000: [(89.8, 91.0), (87.3, 89.2), (88.7, 90.3)],
             5000: [(92.8, 93.9), (93.7, 94.2), (90.1, 91.4)]},
    "GrMPN-GAT": {200: [(94.90, 94.92), (95.72, 95.74), (95.67, 95.68)],
                  1000: [(94.85, 94.88), (95.71, 95.72), (95.67, 95.68)],
                  5000: [(94.96, 94.99), (95.73, 95.75), (95.67, 95.68)]},
    "GrMPN-GN": {200: [(93.17, 93.50), (94.48, 94.77), (95.35, 95.42)],
                 1000: [(95.78, 95.87), (95.88, 95.89), (96.07, 96.12)],
                 5000: [(96.34, 96.46), (96.34, 96.39), (95.83, 95.84)]},
}
_BASELINE = {"VIN": {"l_h": 150, "l_q": 10, "kernel": 3}, "GPPN": {"l_h": 150, "kernel": 7, "l_i": 1},
             "GVIN": {"channels": 8, "hidden": 32}}
_MODEL = {"VIN": "vin", "GPPN": "gppn", "GVIN": "gvin", "GrMPN-GAT": "grmpn_gat", "GrMPN-GN": "grmpn_gn"}
_T2 = {"GVIN": {10: [(58.3, 99.9, 0.046), (53.4, 99.8, 0.042)], 100: [(56.6, 97.3, 0.064), (52.9, 99.2, 0.059)]},
       "GrMPN-GAT": {10: [(63.1, 99.2, 0.030), (58.4, 99.5, 0.028)], 100: [(62.7, 97.7, 0.032), (58.6, 98.8, 0.029)]},
       "GrMPN-GN": {10: [(55.8, 95.0, 0.057), (50.4, 94.4, 0.062)], 100: [(61.5, 97.7, 0.038), (56.6, 98.4, 0.037)]}}
_T3 = {"GVIN": {10: (57.9, 80.5, 0.053), 100: (60.3, 85.7, 0.053)},
       "GrMPN-GAT": {10: (61.7, 91.2, 0.048), 100: (74.5, 98.1, 0.027)},
       "GrMPN-GN": {10: (59.0, 85.1, 0.052), 100: (73.9, 98.3, 0.027)}}
_T7 = {"GVIN": (66.5, 44.67, 1.6263), "GrMPN-GAT": (88.2, 98.25, 0.0270), "GrMPN-GN": (87.1, 94.8, 0.032)}
_T4 = {"GVIN-T": [(62.2, 58.6, 0.210), None], "GrMPN-GAT-T": [(82.2, 83.8, 0.172), (61.3, 72.5, 0.523)],
       "GrMPN-GN-T": [(80.0, 79.6, 0.181), (57.1, 59.3, 0.650)], "GVIN": [(53.9, 40.6, 1.3260), None],
       "GrMPN-GAT": [(82.2, 84.4, 0.164), (62.3, 73.1, 0.504)], "GrMPN-GN": [(82.7, 81.2, 0.176), (61.0, 68.4, 0.575)]}
_T5 = {"MLP-GrMPN-GAT": (78.5, 89.1, 0.466), "GCN-GrMPN-GAT": (70.4, 83.4, 0.875),
       "GN-GrMPN-GAT": (77.4, 90.3, 0.561), "MLP-GrMPN-GN": (77.9, 89.0, 0.503),
       "GCN-GrMPN-GN": (67.7, 76.1, 1.024), "GN-GrMPN-GN": (76.6, 89.4, 0.552)}
_MET = ("acc", "succ", "diff")


class Roadmap(NamedTuple):
    """One roadmap kind of Table 4: how its rows and presets are named, and whether a value readout is exact on it."""

    label_suffix: str  # appended to the paper's row label
    env_suffix: str  # appended to the env preset (prm2d_200<suffix>)
    trained_suffix: str  # preset suffix of a row trained on these roadmaps
    zero_shot_suffix: str  # preset suffix of a -T row (Table 7's model evaluated on these roadmaps)
    value_ranks_moves: bool  # Row.value_ranks_moves of the rows trained on these roadmaps
    task: str  # what these roadmaps are, for a reader (the summary table's line)


#: Table 4's roadmaps. The paper's "standard PRM" has no stated connection rule; every row runs on PRM* (every
#: free edge to the k nearest), on LaValle's basic PRM (joins across components only: forest roadmaps, one
#: path per pair, so a value readout is exact) and on OMPL PRM's default rule (every free edge to the 10
#: nearest), the same scenes and milestones (docs/design.md)
ROADMAPS = (Roadmap("", "", "_prm2d", "_t", value_ranks_moves=False, task="2D PRM* roadmaps"),
            Roadmap(" (basic PRM)", "_forest", "_forest", "_t_forest", value_ranks_moves=True,
                    task="2D basic-PRM roadmaps (forests)"),
            Roadmap(" (PRM, 10 nearest)", "_k10", "_k10", "_t_k10", value_ranks_moves=False,
                    task="2D PRM roadmaps, 10 nearest (OMPL's default)"))


def roadmap_of(row: Row) -> Roadmap:
    """The roadmap kind of a Table 4 row: the kind whose label suffix ends the row's label, PRM* for the others.

    Examples:
        >>> [roadmap_of(r).env_suffix for r in rows("table4") if r.label.startswith("GrMPN-GAT-T")]
        ['', '_forest', '_k10']
    """
    if row.table != "table4":
        raise ValueError(f"row must be a Table 4 row, got one of {row.table!r} ({row.label!r})")
    labelled = [kind for kind in ROADMAPS if kind.label_suffix and row.label.endswith(kind.label_suffix)]
    return labelled[0] if labelled else next(kind for kind in ROADMAPS if not kind.label_suffix)


def _table4() -> list[Row]:
    rows_ = [_table4_row(label, c200, c500, roadmap) for roadmap in ROADMAPS for label, (c200, c500) in _T4.items()]
    return rows_ + [_table4_bellman()]


def _table4_bellman() -> Row:
    """GrMPN-BF (ours) on PRM* roadmaps, the paper's protocol (one demonstration per training roadmap), every test
    set at ``steps="auto"`` (its fixed point); its paper cells those of the paper's trained row with the best Succ."""
    best = max((label for label in _T4 if label.startswith("GrMPN") and not label.endswith("-T")),
               key=lambda label: _T4[label][0][1])
    c200, c500 = _T4[best]
    path = {"nodes": "demo", "starts": "demo"}
    sets = {f"prm2d_{n}{suffix}": {"env": f"prm2d_{n}", "split": "test", "steps": "auto", **extra}
            for n in (200, 500) for suffix, extra in (("", {}), ("_path", path))}
    return Row("table4", BELLMAN_LABEL, "t4_grmpn_bf_prm2d", "prm2d_200", "grmpn_bf", "auto", 16, 0.1, "demo",
               {"200 configurations": dict(zip(_MET, c200)), "500 configurations": dict(zip(_MET, c500))},
               ("prm2d_200", "prm2d_500"), test_sets=sets, loss_params=BELLMAN_LOSS,
               extra=(("200 configurations, expert-path nodes", "prm2d_200_path"),
                      ("500 configurations, expert-path nodes", "prm2d_500_path")),
               epochs=ROADMAP_BUDGET[0], patience=ROADMAP_BUDGET[1], ours_metrics=_T4_OURS)


def _table4_row(label: str, c200: tuple, c500: tuple | None, roadmap: Roadmap) -> Row:
    base = label[:-2] if label.endswith("-T") else label
    # GrMPN trained on PRM* roadmaps: soft targets on every node, tested anytime at k = 40 (recipes.SOFT_TARGETS)
    soft = base.startswith("GrMPN") and not label.endswith("-T") and not roadmap.value_ranks_moves
    # and the -T rows, Table 7's models trained on smaller graphs (recipes.SMALL_GRAPH_RECIPE): anytime at k = 80
    zero_shot = label.endswith("-T") and base.startswith("GrMPN")
    anytime = soft or zero_shot
    k = 200 if base == "GVIN" else 20
    if zero_shot:
        k200 = k500 = ZERO_SHOT_STEPS
    elif soft:
        k200 = k500 = PRM_STAR_STEPS
    else:
        k200, k500 = k, 40
    run = {"anytime": True} if anytime else {}
    e200, e500 = f"prm2d_200{roadmap.env_suffix}", f"prm2d_500{roadmap.env_suffix}"
    # ours only: the nodes of the one expert path per test roadmap (Acc on them, rollouts from them)
    path = {"nodes": "demo", "starts": "demo"}
    paper = {"200 configurations": dict(zip(_MET, c200))}
    sets = {e200: {"env": e200, "split": "test", "steps": k200, **run},
            f"{e200}_path": {"env": e200, "split": "test", "steps": k200, **path, **run}}
    splits: tuple = (e200,)
    extra: tuple = (("200 configurations, expert-path nodes", f"{e200}_path"),)
    if c500 is not None:
        paper["500 configurations"] = dict(zip(_MET, c500))
        sets[e500] = {"env": e500, "split": "test", "steps": k500, **run}
        sets[f"{e500}_path"] = {"env": e500, "split": "test", "steps": k500, **path, **run}
        sets[f"{e500}_auto"] = {"env": e500, "split": "test", "steps": "auto", **run}
        splits += (e500,)
        extra += (("500 configurations, expert-path nodes", f"{e500}_path"),
                  ("500 configurations, k auto", f"{e500}_auto"))
    slug = _slug(base)
    label_t4 = label + roadmap.label_suffix
    if label.endswith("-T"):  # Table 7's model and budget
        return Row("table4", label_t4, f"t4_{slug}{roadmap.zero_shot_suffix}", "treelike50", _MODEL[base], k, 16, 0.1,
                   "demo", paper, splits, test_sets=sets, train_from=f"t7_{slug}_treelike", extra=extra,
                   ours_metrics=_T4_OURS)
    budget = PRM_STAR_BUDGET if soft else ROADMAP_BUDGET
    return Row("table4", label_t4, f"t4_{slug}{roadmap.trained_suffix}", e200, _MODEL[base], k, 16, 0.1,
               "all" if soft else "demo", paper, splits, test_sets=sets, extra=extra, epochs=budget[0],
               patience=budget[1], value_ranks_moves=roadmap.value_ranks_moves,
               loss_params=SOFT_TARGETS if soft else {}, ours_metrics=_T4_OURS)


#: Table 4's metric of ours beside the paper's: Acc on the nodes whose runner-up move is more than 1% worse
_T4_OURS = ("acc_clear",)


def _table5() -> list[Row]:
    """The paper's six rows, then GrMPN-BF, ours. Every row supervises every node of a training roadmap (Dijkstra
    labels them all at no extra cost); the paper's rows with targets soft over the expert's excess costs
    (:data:`~torchrl_grmpn.report.paper.recipes.SOFT_TARGETS`, Table 4's recipe)."""
    out = []
    for label, c in _T5.items():
        enc, core = label.split("-", 1)
        out.append(Row("table5", label, f"t5_{enc.lower()}_{_slug(core)}_baxter", "baxter", _MODEL[core], BAXTER_STEPS,
                       32, 0.1, "all", {"Baxter (~1200 configurations)": dict(zip(_MET, c))},
                       model_params={"node_inputs": "config", "node_encoder": enc.lower(), "pos_dim": 7},
                       loss_params={**BAXTER_LOSS, **SOFT_TARGETS}, trainer_params={**BAXTER_TRAINER, **BAXTER_TEST},
                       epochs=BAXTER_BUDGET[0], patience=BAXTER_BUDGET[1]))
    best = max(_T5, key=lambda label: _T5[label][1])  # the paper's best Succ, the row GrMPN-BF is set against
    out.append(Row("table5", BELLMAN_LABEL, "t5_grmpn_bf_baxter_full", "baxter", "grmpn_bf", "auto", 16, 0.1, "all",
                   {"Baxter (~1200 configurations)": dict(zip(_MET, _T5[best]))}, model_params={"pos_dim": 7},
                   loss_params=BELLMAN_LOSS, trainer_params=BAXTER_TRAINER, epochs=BAXTER_BUDGET[0],
                   patience=BAXTER_BUDGET[1]))
    return out


#: the label of GrMPN-BF's rows (ours: value iteration over learned edge costs, :mod:`torchrl_grmpn.modules.bellman`),
#: in every graph table; in Table 5 its paper cells are those of the paper's row with the best Succ
BELLMAN_LABEL = "GrMPN-BF (ours)"


def _slug(label: str) -> str:
    return label.lower().replace("grmpn-", "grmpn_").replace("-", "_")


def _build() -> dict[str, list[Row]]:
    t1 = []
    for label, by_n in _T1.items():
        for n, cols in by_n.items():
            for (acc, succ), size, k in zip(cols, (12, 16, 20), (10, 15, 20)):
                baseline = not label.startswith("GrMPN")
                epochs, patience = T1_BUDGET["baseline" if baseline else "grmpn"][n]
                if label == "GPPN":  # as its code: every epoch of the budget, the best validation epoch kept
                    patience = epochs
                steps_range = steps_range_entries(_MODEL[label], f"maze{size}", k)
                test_k = steps_range.get("trainer_params", {}).get("eval_steps", k)
                env = f"maze{size}_{n}"
                # ours only: Acc on the demonstration paths' nodes and rollouts from them (VIN's test samples)
                demo = {"test_demo": {"env": env, "split": "test", "steps": 40 if baseline else test_k,
                                      "nodes": "demo", "starts": "demo"}}
                t1.append(Row("table1", f"{label}-{n}", f"t1_{_slug(label)}_{n}_maze{size}", env,
                              _MODEL[label], 40 if baseline else k, 32 if size == 20 else 16, 3.0,
                              "all" if label == "GPPN" else "demo", {f"{size}x{size}": {"acc": acc, "succ": succ}},
                              test_sets=demo, extra=((f"{size}x{size}, expert-path nodes", "test_demo"),),
                              model_params=_BASELINE.get(label, {}), metrics=("acc", "succ"),
                              **steps_range,
                              epochs=epochs, patience=patience, value_ranks_moves=True))
    # paper §4.2: on irregular graphs "the label for each graph is an optimal policy" (every node)
    t2 = [Row("table2", f"{label}-{n}", f"t2_{_slug(label)}_dense{n}", f"dense{n}", _MODEL[label],
              200 if label == "GVIN" else 20, 16, 0.1, "all",
              {"Dense (100 nodes)": dict(zip(("acc", "succ", "diff"), c[0])),
               "Dense (150 nodes)": dict(zip(("acc", "succ", "diff"), c[1]))}, ("test", "test150"),
              **_merge(steps_range_entries(_MODEL[label], f"dense{n}", 20), _small_graph_entries(label, n)),
              model_params=GVIN_DENSE_GRAPH_RECIPE if label == "GVIN" else {})
          for label, by_n in _T2.items() for n, c in by_n.items()]
    t3 = [Row("table3", f"{label}-{n}", f"t3_{_slug(label)}_sparse{n}", f"sparse{n}", _MODEL[label],
              200 if label == "GVIN" else 20, 16, 0.1, "all", {"Sparse (100 nodes)": dict(zip(("acc", "succ", "diff"), c))},
              **_merge(steps_range_entries(_MODEL[label], f"sparse{n}", 20), _small_graph_entries(label, n)))
          for label, by_n in _T3.items() for n, c in by_n.items()]
    t7 = [Row("table7", label, f"t7_{_slug(label)}_treelike", "treelike50", _MODEL[label],
              200 if label == "GVIN" else 20, 16, 0.1, "all", {"Tree-like (150 nodes)": dict(zip(("acc", "succ", "diff"), c))},
              **_merge(steps_range_entries(_MODEL[label], "treelike50", 20), _small_graph_entries(label, 50)))
          for label, c in _T7.items()]
    t2.append(_bellman_row("t2_grmpn_bf_dense100", "dense100", _T2, 100, ("test", "test150"),
                           ("Dense (100 nodes)", "Dense (150 nodes)")))
    t3.append(_bellman_row("t3_grmpn_bf_sparse100", "sparse100", {k: {100: [v[100]]} for k, v in _T3.items()}, 100,
                           ("test",), ("Sparse (100 nodes)",)))
    t7.append(_bellman_row("t7_grmpn_bf_treelike", "treelike50", {k: {None: [v]} for k, v in _T7.items()}, None,
                           ("test",), ("Tree-like (150 nodes)",)))
    return {"table1": t1, "table2": t2, "table3": t3, "table4": _table4(), "table5": _table5(), "table7": t7}


def _small_graph_entries(label: str, n: int | None) -> dict:
    """Row entries of :data:`~torchrl_grmpn.report.paper.recipes.SMALL_GRAPH_RECIPE` for GrMPN trained on graphs
    of ``n`` nodes, smaller than every test graph (10: Tables 2 and 3; 50: Table 7), else none."""
    return SMALL_GRAPH_RECIPE if label.startswith("GrMPN") and n in (10, 50) else {}


def _merge(*entries: dict) -> dict:
    """Row entries merged, their ``loss_params`` / ``trainer_params`` dicts key by key."""
    out: dict = {}
    for e in entries:
        for key, params in e.items():
            out[key] = {**out.get(key, {}), **params}
    return out


def _bellman_row(preset: str, env: str, paper: dict, n: int | None, splits: tuple, columns: tuple) -> Row:
    """GrMPN-BF's row of ours in an irregular-graph table, its paper cells those of the paper's GrMPN row with the
    best Succ on the first column (``paper``: label -> {n: [(acc, succ, diff) per column]})."""
    grmpn = {label: by_n[n] for label, by_n in paper.items() if label.startswith("GrMPN")}
    best = max(grmpn, key=lambda label: grmpn[label][0][1])
    label = BELLMAN_LABEL if n is None else f"GrMPN-BF-{n} (ours)"
    return Row(f"table{preset[1]}", label, preset, env, "grmpn_bf", "auto", 16, 0.1, "all",
               {col: dict(zip(_MET, c)) for col, c in zip(columns, grmpn[best])}, splits, loss_params=BELLMAN_LOSS)


TABLES: dict[str, list[Row]] = _build()


def rows(table: str) -> list[Row]:
    """The rows of ``table`` (``"table1"``, ``"table2"``, ``"table3"``, ``"table4"``, ``"table5"``, ``"table7"``).

    Examples:
        >>> [len(rows(t)) for t in ("table1", "table2", "table3", "table4", "table5", "table7")]
        [45, 7, 7, 19, 7, 4]
        >>> r = rows("table4")[1]; r.preset, r.train_from, r.test_sets["prm2d_500"]["steps"]
        ('t4_grmpn_gat_t', 't7_grmpn_gat_treelike', 80)
        >>> r = rows("table1")[-1]; r.preset, r.steps, r.hidden, r.epochs, r.patience
        ('t1_grmpn_gn_5000_maze20', 20, 32, 10, 10)
    """
    if table not in TABLES:
        raise ValueError(f"table must be one of {sorted(TABLES)}, got {table!r}")
    return TABLES[table]


def columns(row: Row) -> list[tuple[str, str, dict]]:
    """``(column label, result key, paper numbers)`` of a row: the paper's columns, then ours only.

    Examples:
        >>> [c[:2] for c in columns(rows("table2")[0])]
        [('Dense (100 nodes)', 'test'), ('Dense (150 nodes)', 'test150')]
    """
    out = [(col, key, nums) for (col, nums), key in zip(row.paper.items(), row.test_splits)]
    return out + [(label, key, {}) for label, key in row.extra]
