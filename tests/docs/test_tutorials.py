"""The tutorials run (tiny scale, in a subprocess), make figures, and print what they promise."""
from __future__ import annotations

import ast
import os
import pathlib
import subprocess
import sys

import pytest

DOCS = pathlib.Path(__file__).resolve().parents[2] / "docs"
TUTORIALS = sorted((DOCS / "tutorials").glob("tut_*.py"))
FAST = {"tut_3_ppo_finetuning.py"}  # the smoke test that always runs
TIMEOUT_S = 300

_RUNNER = """
import runpy, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
runpy.run_path(sys.argv[1], run_name="__main__")
print("GRMPN-TUTORIAL-FIGURES", len(plt.get_fignums()))
"""


def run_tutorial(path: pathlib.Path, tmp_path: pathlib.Path) -> str:
    env = dict(os.environ, GRMPN_TUTORIAL_SCALE="tiny", MPLBACKEND="Agg", OMP_NUM_THREADS="1", PYTHONHASHSEED="0")
    proc = subprocess.run(
        [sys.executable, "-c", _RUNNER, str(path)],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=TIMEOUT_S,
    )
    assert proc.returncode == 0, f"{path.name} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-5000:]}"
    return proc.stdout


def test_tutorials_exist():
    names = {p.name for p in TUTORIALS}
    assert FAST <= names, f"missing tutorials: {FAST - names}"


@pytest.mark.parametrize("path", TUTORIALS, ids=lambda p: p.stem)
def test_tutorial_is_a_gallery_script(path):
    """sphinx-gallery needs a module docstring with an '=' underlined title; tests need the scale switch."""
    source = path.read_text()
    doc = ast.get_docstring(ast.parse(source))
    assert doc, f"{path.name} has no module docstring"
    title, underline = doc.splitlines()[:2]
    assert title.strip() and set(underline.strip()) == {"="} and len(underline.strip()) >= len(title.strip())
    assert "GRMPN_TUTORIAL_SCALE" in source


@pytest.mark.parametrize(
    "path",
    [p if p.name in FAST else pytest.param(p, marks=pytest.mark.slow) for p in TUTORIALS],
    ids=lambda p: p.stem,
)
def test_tutorial_runs_and_draws(path, tmp_path):
    out = run_tutorial(path, tmp_path)
    figures = int(out.rsplit("GRMPN-TUTORIAL-FIGURES", 1)[1].split()[0])
    assert figures >= 1, f"{path.name} drew no figure"
    if path.name == "tut_3_ppo_finetuning.py":
        assert "before PPO:" in out and "after PPO:" in out
        assert "sampled episodes reached:" in out
