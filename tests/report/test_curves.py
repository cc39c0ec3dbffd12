"""Learning-curve figures of a results section: stored with the figure, redrawn on a machine without the runs."""
import pathlib

from torchrl_grmpn.report.paper.curves import curve_groups, curves_figures
from torchrl_grmpn.report.paper.runs import row_config
from torchrl_grmpn.report.paper.tables import ROADMAPS, roadmap_of, rows


def _log(tmp_path, row, kw, acc):
    t = row_config(row, **kw).trainer
    scalars = pathlib.Path(str(t.log_dir)) / str(t.exp_name) / "scalars"
    for key, text in {"val/acc": f"64,{acc}\n128,{acc + 0.1}\n", "loss_imitation": "64,1.0\n128,0.5\n",
                      "optim_steps": "64,2\n128,4\n"}.items():
        (scalars / f"{key}.csv").parent.mkdir(parents=True, exist_ok=True)
        (scalars / f"{key}.csv").write_text(text)
    return scalars.parent


def test_every_trained_table4_row_is_in_the_figure_of_its_roadmap_kind():
    groups = curve_groups("table4")
    assert [g.name for g in groups] == [f"table4{kind.env_suffix}" for kind in ROADMAPS]
    drawn = [r.preset for g in groups for r in g.rows]
    assert sorted(drawn) == sorted(r.preset for r in rows("table4") if r.train_from is None)
    assert all(roadmap_of(r) == kind for g, kind in zip(groups, ROADMAPS) for r in g.rows)


def test_curves_are_stored_beside_the_figure_and_redrawn_without_the_run(tmp_path):
    kw = dict(quick=False, root=str(tmp_path / "runs"), data_root=str(tmp_path / "data"), epochs=None, patience=None)
    results = tmp_path / "docs" / "results.md"
    k10 = [r for r in rows("table4") if r.preset == "t4_grmpn_gat_k10"][0]
    log_dir = _log(tmp_path, k10, kw, 0.5)
    assert curves_figures("table4", {k10.preset: {}}, kw, results) == [
        (ROADMAPS[2].task, "figures/table4_k10_curves.png")]
    stored = tmp_path / "docs" / "figures" / "curves" / k10.preset / "scalars" / "val" / "acc.csv"
    assert stored.read_text() == (log_dir / "scalars" / "val" / "acc.csv").read_text()
    # another machine: no run, no figure file, only what was committed: the figure is drawn from the stored curves
    for p in sorted(log_dir.rglob("*"), reverse=True):
        p.unlink() if p.is_file() else p.rmdir()
    (tmp_path / "docs" / "figures" / "table4_k10_curves.png").unlink()
    (tmp_path / "docs" / "figures" / "table4_curves.png").write_bytes(b"drawn earlier")  # a group never stored
    figures = curves_figures("table4", {}, kw, results)
    assert figures == [(ROADMAPS[0].task, "figures/table4_curves.png"),
                       (ROADMAPS[2].task, "figures/table4_k10_curves.png")]
    assert (tmp_path / "docs" / "figures" / "table4_k10_curves.png").stat().st_size > 1000
    # a run here replaces its stored curves; a failed row stores nothing
    _log(tmp_path, k10, kw, 0.7)
    curves_figures("table4", {k10.preset: {"error": "RuntimeError: x"}}, kw, results)
    assert stored.read_text().startswith("64,0.5")
    curves_figures("table4", {k10.preset: {}}, kw, results)
    assert stored.read_text().startswith("64,0.7")
