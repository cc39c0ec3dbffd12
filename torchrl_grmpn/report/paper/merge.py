"""Merge a newly rendered results section into ``docs/results.md``: a row with no result on this machine keeps
the cells and protocol line the old section showed for it (:func:`previous_results`); :func:`write_results`
replaces the section between its markers, atomically.
"""
from __future__ import annotations

import pathlib
from collections.abc import Sequence

from torchrl_grmpn.data.atomic import write_text_atomic
from torchrl_grmpn.report.paper.results import results_markdown, table_cells

__all__ = ["previous_results", "write_results"]


def write_results(
    results: str | pathlib.Path, table: str, done: dict, *, quick: bool = False, only_done: bool = False,
    root: str = "runs", keep_previous: bool = True, figures: Sequence[tuple[str, str]] = (),
) -> pathlib.Path:
    """Replace (or append) ``table``'s section of the markdown file ``results``, atomically.

    With ``keep_previous``, a row that has no result in ``done`` keeps the cells and protocol line that
    the section being replaced shows for it (see :func:`previous_results`). ``figures`` (``(caption, path
    relative to results)`` pairs) are the rows' learning curves, shown after the protocol table.
    """
    path = pathlib.Path(results)
    path.parent.mkdir(parents=True, exist_ok=True)
    old = path.read_text() if path.exists() else "# Results: the paper vs ours\n"
    marker = f"<!-- {table}{'-quick' if quick else ''} -->"
    parts = old.split(marker)
    previous = previous_results(parts[1]) if keep_previous and len(parts) > 2 else None
    section = results_markdown(table, done, quick=quick, only_done=only_done, root=root, previous=previous,
                               figures=figures)
    text = parts[0].rstrip() + "\n\n" + marker + "\n" + section + "\n" + marker + (parts[2] if len(parts) > 2 else "\n")
    return write_text_atomic(path, text)


def previous_results(section: str) -> dict[str, dict]:
    """What a results section written earlier shows for each row: the cells of ours, and protocol lines.

    Returns ``{"cells": {(column header, row label): cell}, "protocol": {preset: line}}``, the rows
    marked "not run" left out. :func:`results_markdown` puts them back for the rows with no result.

    Examples:
        >>> section = results_markdown("table7", {"t7_grmpn_gn_treelike": {"test": {"acc": 0.9, "succ": 0.95}}})
        >>> kept = previous_results(section)
        >>> kept["cells"][("Tree-like (150 nodes) Acc (ours)", "GrMPN-GN")], list(kept["protocol"])
        ('90.00', ['t7_grmpn_gn_treelike'])
        >>> "| GrMPN-GN | 87.1 | 90.00 |" in results_markdown("table7", {}, previous=kept)
        True
    """
    cells: dict[tuple[str, str], str] = {}
    protocol: dict[str, str] = {}
    head: list[str] | None = None
    for line in section.splitlines():
        if not line.startswith("|"):
            head = None
            continue
        row = table_cells(line)
        if head is None:
            head = row
        elif set(line.strip()) <= set("|-"):
            continue
        elif head[:2] == ["row", "preset"]:
            if len(row) > 2 and row[2] != "not run":
                protocol[row[1]] = line
        else:
            cells.update({(h, row[0]): c for h, c in zip(head[1:], row[1:]) if c != "not run"})
    return {"cells": cells, "protocol": protocol}
