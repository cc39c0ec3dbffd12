"""The learning curves a results section shows: one figure per group of a table's rows (Table 4: per roadmap kind),
drawn from every row whose curves were ever recorded, not only from the rows run on this machine.

A row trained here has its CSV log, ``<trainer.log_dir>/<trainer.exp_name>``. Collecting its table copies the
scalars the figure draws (:data:`CURVE_SCALARS`) into ``<results dir>/figures/curves/<preset>/scalars/``, next to
the figure and committed with it; a later collect on a machine without that run draws the row from the copy. A
run here always replaces its copy. Zero-shot rows (``Row.train_from``) trained nothing of their own: their curves
are those of the row they evaluate, in that row's table.
"""
from __future__ import annotations

import os
import pathlib
import shutil
from typing import NamedTuple

from torchrl_grmpn.report.paper.runs import row_config
from torchrl_grmpn.report.paper.tables import ROADMAPS, Row, roadmap_of, rows
from torchrl_grmpn.report.plots.figures import rows_learning_curves

__all__ = ["CURVES_TABLES", "CURVE_SCALARS", "CurveGroup", "curve_groups", "store_curves", "curves_figures"]

#: tables whose section shows the learning curves of its rows
CURVES_TABLES = ("table4", "table5")

#: the CSV-logger scalars a learning-curve figure draws (validation Acc and training loss against updates)
CURVE_SCALARS = ("val/acc", "loss_imitation", "optim_steps")


class CurveGroup(NamedTuple):
    """The rows one learning-curve figure draws."""

    name: str  # the figure's file stem, ``<name>_curves.png``
    caption: str  # what the rows share, for the figure's caption ("" for a whole table)
    rows: tuple[Row, ...]


def curve_groups(table: str) -> list[CurveGroup]:
    """The figures of ``table``'s section: Table 4 one per roadmap kind (:data:`~.tables.ROADMAPS`), any other table
    one for all its rows; rows that trained nothing of their own (``train_from``) are left out.

    Examples:
        >>> [(g.name, g.caption, len(g.rows)) for g in curve_groups("table4")]
        [('table4', '2D PRM* roadmaps', 4), ('table4_forest', '2D basic-PRM roadmaps (forests)', 3), \
('table4_k10', "2D PRM roadmaps, 10 nearest (OMPL's default)", 3)]
        >>> [(g.name, g.caption) for g in curve_groups("table5")]
        [('table5', '')]
    """
    trained = [r for r in rows(table) if r.train_from is None]
    if table != "table4":
        return [CurveGroup(table, "", tuple(trained))]
    return [CurveGroup(f"table4{kind.env_suffix}", kind.task, tuple(r for r in trained if roadmap_of(r) == kind))
            for kind in ROADMAPS]


def store_curves(log_dir: str | os.PathLike, dest: str | os.PathLike) -> pathlib.Path | None:
    """Copy the :data:`CURVE_SCALARS` of the CSV log ``log_dir`` into ``<dest>/scalars/`` (replacing an earlier
    copy); ``dest``, or ``None`` when the log has none of them.

    Examples:
        >>> import tempfile
        >>> with tempfile.TemporaryDirectory() as d:
        ...     f = pathlib.Path(d, "log", "scalars", "val", "acc.csv")
        ...     f.parent.mkdir(parents=True)
        ...     _ = f.write_text("8,0.5\\n")
        ...     out = store_curves(f"{d}/log", f"{d}/copy")
        ...     sorted(str(p.relative_to(out)) for p in out.rglob("*.csv")), store_curves(f"{d}/none", f"{d}/c2")
        (['scalars/val/acc.csv'], None)
    """
    found = {key: sorted(pathlib.Path(log_dir).rglob(f"scalars/{key}.csv")) for key in CURVE_SCALARS}
    if not any(found.values()):
        return None
    dest = pathlib.Path(dest)
    if dest.exists():
        shutil.rmtree(dest)
    for key, files in found.items():
        if files:  # the last file of each scalar, as the figure reads it
            target = dest / "scalars" / f"{key}.csv"
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(files[-1], target)
    return dest


def curves_figures(table: str, done: dict, kw: dict, results: str | pathlib.Path) -> list[tuple[str, str]]:
    """Store the curves of ``done``'s rows that have a CSV log here (:func:`store_curves`), then draw each group of
    :func:`curve_groups` from every stored row; ``[(caption, figure path relative to results)]``, one per group
    with a stored row or an earlier figure (a group none of whose rows was stored keeps the figure it has). ``kw`` are the row keywords of :func:`~.runs.row_config` (``quick``, ``root``...)."""
    figures_dir = pathlib.Path(results).parent / "figures"
    quick = "_quick" if kw.get("quick") else ""
    stored = figures_dir / f"curves{quick}"
    out = []
    for group in curve_groups(table):
        for row in group.rows:
            if row.preset in done and "error" not in done[row.preset]:
                t = row_config(row, **kw).trainer
                store_curves(pathlib.Path(str(t.log_dir)) / str(t.exp_name), stored / row.preset)
        logs = {row.label: stored / row.preset for row in group.rows if (stored / row.preset).is_dir()}
        figure = figures_dir / f"{group.name}{quick}_curves.png"
        if logs:
            rows_learning_curves(logs, figure)
        if figure.exists():  # drawn now, or earlier from runs whose curves were never stored
            out.append((group.caption, os.path.relpath(figure, pathlib.Path(results).parent)))
    return out
