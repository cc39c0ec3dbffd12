"""The markdown of a paper table's results section: the paper's numbers beside ours, and the protocol.

:func:`results_markdown` renders a section from ``{preset: metrics.json}``;
:func:`~torchrl_grmpn.report.paper.merge.write_results` puts it into ``docs/results.md``, keeping the old
section's cells for rows not run on this machine; :mod:`~torchrl_grmpn.report.paper.summary` reads the
sections back into the summary table of README.md.
"""
from __future__ import annotations

from collections.abc import Sequence

from torchrl_grmpn.report.paper.runs import find_row, row_config, run_changes
from torchrl_grmpn.report.paper.tables import Row, columns, rows

__all__ = ["results_markdown", "table_cells", "CODE_RULE"]


def table_cells(line: str) -> list[str]:
    """The cells of a markdown table line.

    Examples:
        >>> table_cells("| a | b |")
        ['a', 'b']
    """
    return [c.strip() for c in line.strip().strip("|").split("|")]


_NAMES = {"acc": "Acc", "succ": "Succ", "diff": "Diff", "acc_clear": "Acc, no near-tie"}
#: header suffix of our Succ under the GrMPN code's rule (``metrics`` module: ``succ_grmpn``)
CODE_RULE = ", GrMPN code's rule"


def _ours_cell(res: dict | None, key: str, metric: str, kept: str | None = None) -> str:
    """Our cell of ``metric`` ("acc", "succ", "succ_grmpn", "diff" (GrMPN convention) or "diff_gvin") on ``key``.

    A row without a result shows ``kept`` (what an earlier results section showed), else "not run".
    """
    if res is None:
        return kept or "not run"
    if "error" in res:
        return "error"
    m = res.get(key)
    if not isinstance(m, dict):
        return "-"
    v = m.get("diff_grmpn" if metric == "diff" else metric)
    if v is None or v != v:
        return "-"
    return f"{v:.4f}" if metric.startswith("diff") else f"{100 * v:.2f}"


def _paper(nums: dict, metric: str) -> str:
    v = nums.get(metric)
    return "-" if v is None else str(v)


def _recipe(res: dict) -> str:
    """Optimiser, learning rate, schedule, clipping, loss steps and (GrMPN) model options of a finished run.

    Read from the run's protocol (a zero-shot row carries the protocol of the run that trained it),
    else from its config (runs written before the protocol recorded them).
    """
    cfg = res.get("config", {})
    t, m, p = cfg.get("trainer", {}), cfg.get("model", {}), res.get("protocol", {})
    if not t and not p:
        return "-"

    def get(key: str, default):
        value = p.get(key)
        return value if value is not None else t.get(key, m.get(key, default))

    text = f"{get('optimizer', '-')} {get('lr', '-')}, {get('lr_schedule', 'none')}"
    if get("clip_norm", None) is not None:
        text += f", clip {get('clip_norm', None)}"
    if p.get("deep_supervision") is False:
        text += ", last-step loss"
    if p.get("horizon_mask"):
        text += ", horizon-masked steps"
    if p.get("train_steps"):
        lo, hi = p["train_steps"]
        text += f", k drawn from {lo}..{hi}"
    if p.get("target_temperature") is not None:
        unit = " mean edge" if p.get("temperature_unit") == "edge" else ""
        text += f", soft targets (tau {p['target_temperature']}{unit})"
    if p.get("target") == "optimal":
        text += ", any optimal move"
    if "GVIN" in str(m.get("_target_", "")):
        text += f"; {m.get('kernel_norm', 'degree')} kernel"  # runs before the option had the degree kernel
        if m.get("readout") == "q":
            text += ", Q readout"
    if "BellmanGrMPN" in str(m.get("_target_", "")):
        text += "; value iteration over learned edge costs, to its fixed point"
    elif "GrMPN" in str(m.get("_target_", "")):
        text += f"; {get('state_update', 'mlp')} update"
        if m.get("variant") == "gn":
            text += f", {get('aggregate', 'sum')} aggregation"
        if m.get("readout") == "q":
            text += ", Q readout"
        if m.get("attention_scale", "none") != "none":
            text += f", {m['attention_scale'].replace('_', '-')} attention"
    return text


def _metrics_table(groups: dict, cols: list, metrics: tuple, *, with_paper: bool, done: dict,
                   kept: dict, ours_metrics: tuple = ()) -> list[str]:
    """Markdown lines of one metrics table: a line per label, per column its metrics (paper beside ours), then
    ``ours_metrics`` (``Row.ours_metrics``: ours only, e.g. ``"acc_clear"``).

    ``kept`` maps (column header, label) to the cell an earlier results section shows: it fills the
    cells of the rows with no result in ``done``.
    """
    has_diff = "diff" in metrics
    ours = " (ours)" if with_paper else ""
    head = ["row"]
    for c in cols:
        for m in metrics:
            head += [f"{c} {_NAMES[m]} (paper)", f"{c} {_NAMES[m]}{ours}"] if with_paper else [f"{c} {_NAMES[m]}"]
        if has_diff:
            head += [f"{c} Diff GVIN conv.{ours}", f"{c} Succ{CODE_RULE}{ours}"]
        head += [f"{c} {_NAMES[m]}{ours}" for m in ours_metrics]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for label, grp in groups.items():
        cells = [label]
        for c in cols:
            hit = next(((r, key, nums) for r in grp for cc, key, nums in columns(r) if cc == c), None)
            if hit is None:  # the row's presets report nothing in this column
                cells += ["-"] * (len(metrics) * (2 if with_paper else 1) + 2 * has_diff + len(ours_metrics))
                continue
            res = done.get(hit[0].preset)
            # a row kept from an earlier section shows '-' in the columns that section did not have
            was_kept = any((f"{c} {_NAMES[m]}{ours}", label) in kept for m in metrics)

            def ours_cell(metric: str, header: str) -> str:
                return _ours_cell(res, hit[1], metric, kept.get((header, label), "-" if was_kept else None))

            for m in metrics:
                if with_paper:
                    cells.append(_paper(hit[2], m))
                cells.append(ours_cell(m, f"{c} {_NAMES[m]}{ours}"))
            if has_diff:
                cells += [ours_cell("diff_gvin", f"{c} Diff GVIN conv.{ours}"),
                          ours_cell("succ_grmpn", f"{c} Succ{CODE_RULE}{ours}")]
            cells += [ours_cell(m, f"{c} {_NAMES[m]}{ours}") for m in ours_metrics]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _code_rule(head: list[str], cells: list[str], name: str) -> str:
    """``"; <x> under the GrMPN code's rule"`` when the table has a numeric such cell for ``name``, else ``""``."""
    header = f"{name}{CODE_RULE} (ours)"
    at = head.index(header) if header in head else len(cells)
    cell = cells[at] if at < len(cells) else ""
    try:
        float(cell)
    except ValueError:
        return ""
    return f"; {cell} under the GrMPN code's rule"


def _below_paper(table_lines: list[str]) -> str:
    """One sentence naming every GrMPN cell of a paper-beside-ours table that is worse than the paper's.

    Acc and Succ are worse when lower, Diff when higher; cells without two numbers are skipped.

    Examples:
        >>> lines = ["| row | A Acc (paper) | A Acc (ours) | A Diff (paper) | A Diff (ours) |", "|---|---|---|---|---|",
        ...          "| GVIN | 50.0 | 40.00 | 0.1 | 0.2 |", "| GrMPN-GN | 80.0 | 79.50 | 0.1 | 0.05 |"]
        >>> _below_paper(lines)
        'GrMPN cells below the paper: GrMPN-GN, A Acc 79.50 (paper 80.0).'
        >>> _below_paper(lines[:3] + ["| GrMPN-GAT | 80.0 | 80.00 | 0.1 | 0.10 |"])
        'Every GrMPN cell is at or above the paper.'
        >>> _below_paper(lines[:3] + ["| GrMPN-GAT | 80.0 | not run | 0.1 | not run |"])
        'No GrMPN cell has a result yet.'
    """
    head = table_cells(table_lines[0])
    worse, compared = [], 0
    for line in table_lines[2:]:
        cells, row = table_cells(line), []
        if "GrMPN" not in cells[0]:
            continue
        for i, name in enumerate(head):
            if not name.endswith(" (paper)") or i + 1 >= len(cells) or head[i + 1] != name[:-8] + " (ours)":
                continue
            try:
                paper, ours = float(cells[i]), float(cells[i + 1])
            except ValueError:
                continue
            compared += 1
            if (ours > paper) if name[:-8].endswith("Diff") else (ours < paper):
                row.append(f"{name[:-8]} {cells[i + 1]} (paper {cells[i]}{_code_rule(head, cells, name[:-8])})")
        if row:
            worse.append(f"{cells[0]}, " + ", ".join(row))
    if worse:
        return "GrMPN cells below the paper: " + "; ".join(worse) + "."
    return "Every GrMPN cell is at or above the paper." if compared else "No GrMPN cell has a result yet."


def results_markdown(
    table: str, done: dict, *, quick: bool = False, only_done: bool = False, root: str = "runs",
    previous: dict | None = None, figures: Sequence[tuple[str, str]] = (),
) -> str:
    """The markdown section of ``table``: every row, the paper's numbers beside ours, and the protocol.

    ``previous`` (from :func:`previous_results`) fills in the rows that have no result in ``done``. Their
    status is the one written then; it is not checked against the presets again. ``root`` is where the
    runs are, for the status column (which presets changed since a run, which zero-shot sources were
    retrained). ``figures``: ``(caption, path)`` of each figure of the rows' learning curves (validation Acc and
    training loss against optimizer updates; :func:`~torchrl_grmpn.report.paper.curves.curves_figures`), linked
    after the protocol table.

    Rates are percentages; "ours Diff" uses the GrMPN convention (total excess over successes,
    the original code's), and a column gives ours under GVIN's (mean excess over successes); another
    gives our Succ under the GrMPN code's rule (``succ_grmpn``), which the sentence naming the cells
    below the paper quotes beside a Succ it names.

    Examples:
        >>> text = results_markdown("table7", {})
        >>> text.count("not run") >= 9, "| GrMPN-GAT | 88.2 | not run |" in text
        (True, True)
        >>> "| GrMPN-GAT | t7_grmpn_gat_treelike | not run | - / 8 | 8 |" in text  # the preset's budget
        True
        >>> "No GrMPN cell has a result yet." in text
        True
        >>> done = {"t7_grmpn_gn_treelike": {"test": {"acc": 0.9, "succ": 0.95, "diff": 0.03}}}
        >>> text = results_markdown("table7", done, only_done=True)
        >>> "| GrMPN-GN | 87.1 | 90.00 |" in text, "GrMPN-GAT" in text
        (True, False)
        >>> "Every GrMPN cell is at or above the paper." in text
        True
        >>> done["t7_grmpn_gn_treelike"]["test"]["diff_grmpn"] = 0.05  # Diff: lower is better
        >>> "below the paper: GrMPN-GN, Tree-like (150 nodes) Diff 0.0500 (paper 0.032)." in results_markdown("table7", done)
        True
    """
    previous = previous or {"cells": {}, "protocol": {}}
    kept = [r.preset for r in rows(table) if r.preset not in done and r.preset in previous["protocol"]]
    table_rows = rows(table)
    if only_done:  # the rows that have a result, or the whole table when none has
        table_rows = [r for r in table_rows if r.preset in done or r.preset in kept] or table_rows
    # one line per label (Table 1 spreads a label over the maze-size columns of three presets)
    groups: dict[str, list[Row]] = {}
    for r in table_rows:
        groups.setdefault(r.label, []).append(r)
    metrics: tuple = table_rows[0].metrics
    ours_metrics = tuple(dict.fromkeys(m for r in table_rows for m in r.ours_metrics))
    has_diff = "diff" in metrics
    paper_cols: list[str] = []  # in order of first appearance
    ours_cols: list[str] = []
    for r in table_rows:
        for i, (c, _, _) in enumerate(columns(r)):
            cols = paper_cols if i < len(r.paper) else ours_cols
            if c not in cols:
                cols.append(c)
    title = f"## {table}{' (--quick: pipeline check, not a reproduction)' if quick else ''}"
    lines = [title, "",
             "Rates in %. Paper numbers from the paper's table; ours from the model selected on the "
             "validation split, metrics pooled over every node of each test set. "
             + ("Ours Diff: GrMPN convention (total excess cost over all starts / successes); the GVIN "
                "convention (mean excess over successes) in its own column. " if has_diff else "")
             + "'not run': no result yet; '-': not reported / not evaluated.", ""]
    if kept:
        lines[-1:-1] = ["", f"{len(kept)} of the {len(rows(table))} rows were kept from the earlier version of this "
                        "section: their run directories were not on the machine that wrote this one "
                        "(`grmpn reproduce --fresh` shows them as 'not run')."]
    paper_table = _metrics_table(groups, paper_cols, metrics, with_paper=True, done=done, kept=previous["cells"],
                                 ours_metrics=ours_metrics)
    lines += paper_table + ["", _below_paper(paper_table)]
    if ours_cols:
        lines += ["", "Ours only (test sets the paper does not report):", ""]
        lines += _metrics_table(groups, ours_cols, metrics, with_paper=False, done=done, kept=previous["cells"],
                                ours_metrics=ours_metrics)
    lines += ["", "Protocol of our runs:", "",
              "| row | preset | status | epochs run / budget | patience | train graphs | supervision | "
              "recipe | best val epoch | k (train; per test set) | seed | wall time (s) |", "|" + "---|" * 12]
    fixed = dict(quick=False, root=root, data_root="data", epochs=None, patience=None)
    for r in table_rows:
        res = done.get(r.preset)
        if res is None and r.preset in kept:
            lines.append(previous["protocol"][r.preset])
            continue
        if res is None:
            lines.append(f"| {r.label} | {r.preset} | not run | - / {r.epochs} | {r.patience} | - | - | - | - | {r.steps} | - | - |")
            continue
        if "error" in res:
            lines.append(f"| {r.label} | {r.preset} | {res['error'][:80]} | - / {r.epochs} | {r.patience} | - | - | - | - | "
                         f"{r.steps} | - | - |")
            continue
        p = res.get("protocol", {})
        k = str(p.get("steps", r.steps)) + (f"; val/test: {p['eval_steps']}" if p.get("eval_steps") else "") + (
            "; test anytime" if p.get("test_anytime") else "") + "".join(
            f"; {name}: {int(res[name]['steps'])}" + (" anytime" if r.test_sets[name].get("anytime") else "")
            for name in r.test_sets
            if isinstance(res.get(name), dict) and res[name].get("steps") == res[name].get("steps")
            and res[name].get("steps") is not None)
        status = "done" + (f" (zero-shot, model of {p['trained_by']})" if p.get("trained_by") else "")
        if not quick:  # what reproduce would train or evaluate again
            source = None if r.train_from is None else row_config(find_row(r.train_from), **fixed)
            changes = run_changes(res, row_config(r, **fixed), source)
            if changes:
                status += " under " + " and ".join(changes.values())
        # a run resumed from a checkpoint without the training clock knows its later processes' time only
        wall = p.get("wall_time_s", "-")
        if p.get("resumed") and "wall_time_s" in p and not p.get("wall_time_complete", False):
            wall = f"{wall} (since resume)"
        lines.append(
            f"| {r.label} | {r.preset} | {status} | {p.get('epochs_run', res.get('epochs_run', '-'))} / "
            f"{p.get('epochs_budget', '-')} | {p.get('patience', '-')} | {p.get('train_size', '-')} | "
            f"{p.get('supervision', '-')} | {_recipe(res)} | {p.get('best_epoch', res.get('best_epoch', '-'))} | "
            f"{k} | {p.get('seed', '-')} | {wall} |"
        )
    lines += ["", "Model selection: the best validation Acc; the test sets are never used for selection."]
    if figures:
        lines += ["", "Learning curves of the rows trained for this table (validation Acc and training loss against "
                  "optimizer updates):"]
        for caption, figure in figures:
            lines += ["", *([f"{caption}:", ""] if caption else []),
                      f"![{table} learning curves{', ' + caption if caption else ''}]({figure})"]
    return "\n".join(lines)
