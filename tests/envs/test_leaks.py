"""No leaks under load (slow): benchmarks/leaks.py at full size must report a flat resident set."""
from __future__ import annotations

import importlib.util
import json
import pathlib

import pytest

SCRIPT = pathlib.Path(__file__).resolve().parents[2] / "benchmarks" / "leaks.py"


def _leaks():
    spec = importlib.util.spec_from_file_location("bench_leaks", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
@pytest.mark.parametrize("load", ["env", "eval"])
def test_resident_memory_is_flat_after_warm_up(load, capsys):
    """10,000 env steps at batch 1,024 on 200-node graphs; 1,000 planner evaluations."""
    code = _leaks().main(["--only", load, "--threads", "1"])
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert res["load"] == load and res["flat"], res
    assert code == 0


def test_the_leak_check_flags_a_growing_resident_set():
    """The flatness rule itself: a run that keeps 1 MiB per sample fails it; noise around a level passes."""
    mod = _leaks()
    growing = [(i * 10, 500.0 + i) for i in range(41)]
    assert not mod._summary("x", growing, 0.2, 16.0, 1.0)["flat"]
    level = [(i * 10, 500.0 + (3.0 if i % 2 else -3.0)) for i in range(41)]
    assert mod._summary("x", level, 0.2, 16.0, 1.0)["flat"]
