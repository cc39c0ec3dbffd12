"""The summary table that README.md and docs/results.md open with, read back from the results sections
(:func:`summary_markdown`), and rewriting it between the files' summary markers (:func:`write_summary`).
"""
from __future__ import annotations

import pathlib
import re
from typing import NamedTuple

from torchrl_grmpn.data.atomic import write_text_atomic
from torchrl_grmpn.report.paper.results import results_markdown, table_cells
from torchrl_grmpn.report.paper.tables import ROADMAPS

__all__ = ["summary_markdown", "summary_block", "write_summary", "read_summary_block", "SUMMARY", "SUMMARY_MARKER",
           "SummaryLine"]


#: the marker around the summary table in README.md and docs/results.md (``write_summary`` rewrites it)
SUMMARY_MARKER = "<!-- summary -->"


class SummaryLine(NamedTuple):
    """One line of the summary: a paper table's column, and which of its rows compete."""

    table: str
    column: str  # the column of the table's paper-beside-ours table
    task: str  # what the line is about, for a reader
    include: str | None = None  # only rows whose label matches (re.search)
    exclude: str | None = None  # rows whose label matches are left out
    paper_label: str = ""  # a suffix the paper's row names lack (ours only: the roadmap kind)


def _roadmap_line(suffix: str, task: str) -> SummaryLine:
    """Table 4's line for one roadmap kind (:data:`~torchrl_grmpn.report.paper.tables.ROADMAPS`): its rows are those
    labelled with its suffix; the kind without one takes the rows no other kind's suffix labels."""
    others = "|".join(re.escape(r.label_suffix) for r in ROADMAPS if r.label_suffix)
    if suffix:
        return SummaryLine("table4", "200 configurations", f"{task}, 200 configurations", include=re.escape(suffix),
                           paper_label=suffix)
    return SummaryLine("table4", "200 configurations", f"{task}, 200 configurations", exclude=others or None)


#: one line per table of the paper (Table 4 once per roadmap kind, each against the paper's one); each on the
#: column a newcomer asks about first (the largest maze; the 100-node or 200-configuration test)
SUMMARY = (
    SummaryLine("table1", "20x20", "2D mazes, 20×20"),
    SummaryLine("table2", "Dense (100 nodes)", "Dense irregular graphs, 100 nodes"),
    SummaryLine("table3", "Sparse (100 nodes)", "Sparse irregular graphs, 100 nodes"),
    *(_roadmap_line(r.label_suffix, r.task) for r in ROADMAPS),
    SummaryLine("table5", "Baxter (~1200 configurations)", "7-DoF Baxter arm, ~1200 configurations"),
    SummaryLine("table7", "Tree-like (150 nodes)", "Tree-like graphs, 150 nodes (trained on 50)"),
)


def _section(text: str, table: str) -> str:
    parts = text.split(f"<!-- {table} -->")
    if len(parts) < 3:
        raise ValueError(f"the results file has no section {table!r} (run `grmpn reproduce {table} --collect`)")
    return parts[1]


def _paper_beside_ours(section: str) -> tuple[list[str], list[list[str]]]:
    """The header and the rows of a section's first table (the one with the paper's numbers beside ours)."""
    head, body = None, []
    for line in section.splitlines():
        if line.startswith("|"):
            if head is None:
                head = table_cells(line)
            elif not set(line.strip()) <= set("|-"):
                body.append(table_cells(line))
        elif head is not None:
            break
    if head is None:
        raise ValueError("the section has no table")
    return head, body


#: the label prefix of GrMPN-BF's rows of ours: they get their own summary columns, not the paper architecture's
_BELLMAN_PREFIX = "GrMPN-BF"


def _best(head: list[str], body: list[list[str]], line: SummaryLine, who: str,
          bellman: bool = False) -> tuple[str, str, str] | None:
    """(label, Acc, Succ) of the GrMPN row with the highest Acc of ``who`` ("paper" / "ours") in the line's column,
    among the paper's architectures (GrMPN-GAT, GrMPN-GN) or, with ``bellman``, among the GrMPN-BF rows."""
    acc, succ = (head.index(f"{line.column} {m} ({who})") for m in ("Acc", "Succ"))
    best = None
    for cells in body:
        label = cells[0]
        if "GrMPN" not in label or label.startswith(_BELLMAN_PREFIX) != bellman or (
                line.include and not re.search(line.include, label)) or (line.exclude and re.search(line.exclude, label)):
            continue
        try:
            value = float(cells[acc])
        except ValueError:  # not run, or not reported
            continue
        if best is None or value > best[0]:
            best = (value, label, cells[acc], cells[succ])
    return None if best is None else best[1:]


def summary_markdown(results_text: str) -> str:
    """The summary table of README.md and docs/results.md, from the sections of the results file.

    One line per :data:`SUMMARY` entry: the paper's best GrMPN row (highest Acc) in that column beside
    our best of the same architectures (GrMPN-GAT, GrMPN-GN) and our GrMPN-BF row, all read from the
    paper-beside-ours table that ``grmpn reproduce`` wrote into the table's section, so that no number is
    typed in by hand.

    Examples:
        >>> section = results_markdown("table7", {"t7_grmpn_gn_treelike": {"test": {"acc": 0.9, "succ": 0.95}}})
        >>> text = "<!-- table7 -->\\n" + section + "\\n<!-- table7 -->\\n"
        >>> summary_markdown(text).splitlines()[-1]
        '| [Table 7](#table7) | Tree-like graphs, 150 nodes (trained on 50) | GrMPN-GAT | 88.2 | 98.25 | GrMPN-GN | 90.00 | 95.00 | - | - |'
    """
    lines = ["Rates in %. Acc: the planner's move is optimal, over every reachable node of every test graph. "
             "Succ: its greedy walk reaches the goal within the excess-cost threshold. Per table of the paper, "
             "the best GrMPN row (highest Acc) in one column, the paper's beside ours of the same architectures "
             "(GrMPN-GAT, GrMPN-GN), then GrMPN-BF (ours: value iteration over learned edge costs); Table 4 once per "
             "roadmap kind of ours, each against the paper's one. Written by `grmpn reproduce --collect` "
             "from the tables of docs/results.md.", "",
             "| paper | task (test graphs) | paper's best GrMPN | Acc | Succ | our best GrMPN | Acc | Succ "
             "| GrMPN-BF (ours) Acc | Succ |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for line in SUMMARY:
        try:
            section = _section(results_text, line.table)
        except ValueError:
            continue
        head, body = _paper_beside_ours(section)
        paper, ours = _best(head, body, line, "paper"), _best(head, body, line, "ours")
        if paper is None:
            continue
        name = paper[0].replace(line.paper_label, "") if line.paper_label else paper[0]
        ours = ours or ("not run", "-", "-")
        bf = _best(head, body, line, "ours", bellman=True)
        bf = bf[1:] if bf else ("-", "-")  # no GrMPN-BF row in this table (or not run yet)
        lines.append(f"| [Table {line.table[5:]}](#{line.table}) | {line.task} | {name} | {paper[1]} | {paper[2]} | "
                     f"{ours[0]} | {ours[1]} | {ours[2]} | {bf[0]} | {bf[1]} |")
    return "\n".join(lines)


def _replace_block(text: str, block: str) -> str:
    parts = text.split(SUMMARY_MARKER)
    if len(parts) != 3:
        raise ValueError(f"expected two {SUMMARY_MARKER} markers, found {len(parts) - 1}")
    return parts[0] + SUMMARY_MARKER + "\n" + block + "\n" + SUMMARY_MARKER + parts[2]


def read_summary_block(path: str | pathlib.Path) -> str:
    """The text a file holds between its two summary markers."""
    parts = pathlib.Path(path).read_text().split(SUMMARY_MARKER)
    if len(parts) != 3:
        raise ValueError(f"{path}: expected two {SUMMARY_MARKER} markers, found {len(parts) - 1}")
    return parts[1].strip("\n")


def summary_block(path: str | pathlib.Path, results_text: str) -> str:
    """The text between the summary markers that :func:`write_summary` puts into ``path``.

    README.md links the tables of ``docs/results.md``; docs/results.md links its own sections.
    """
    summary = summary_markdown(results_text)
    prefix = "" if pathlib.Path(path).name == "results.md" else "docs/results.md"
    return summary.replace("](#", f"]({prefix}#") if prefix else summary


def write_summary(results: str | pathlib.Path, *others: str | pathlib.Path) -> list[pathlib.Path]:
    """Rewrite the summary block of ``results`` and of each of ``others`` that has the summary markers.

    Returns the files written; a file without the two markers is left alone.
    """
    results = pathlib.Path(results)
    text = results.read_text()
    written = []
    for path in (results, *map(pathlib.Path, others)):
        if not path.is_file():
            continue
        old = text if path == results else path.read_text()
        if old.count(SUMMARY_MARKER) != 2:
            continue
        new = _replace_block(old, summary_block(path, text))
        if new != old:
            write_text_atomic(path, new)
        written.append(path)
    return written
