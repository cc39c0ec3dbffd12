"""Planning a hike over a user's elevation map: the shipped terrain planner, its errors, and
``grmpn plan --elevation``."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import torchrl_grmpn as tg
from torchrl_grmpn.planning import format_terrain_plan, plan_terrain


def _dem(size: int = 40, seed: int = 3) -> np.ndarray:
    """Two smooth hills and a valley: a map no generator of the package makes."""
    r, c = np.mgrid[0:size, 0:size] / size
    rng = np.random.default_rng(seed)
    return (70 * np.exp(-((r - 0.35) ** 2 + (c - 0.5) ** 2) / 0.02)
            + 45 * np.exp(-((r - 0.7) ** 2 + (c - 0.3) ** 2) / 0.03)
            + 3 * rng.standard_normal((size, size)))


def test_the_shipped_terrain_planner_hikes_round_the_hills_at_the_optimal_time():
    net = tg.load_pretrained("grmpn-bf-terrain")
    hike = plan_terrain(net, _dem(), (0, 20), (39, 20), cell_size=15.0)
    assert hike.reached and hike.path[0] == (0, 20) and hike.path[-1] == (39, 20)
    assert hike.time <= 1.05 * hike.optimal_time  # within 5% of the fastest hike ...
    assert hike.time < hike.naive_time  # ... and faster than the shortest route over the hills
    assert "learned" in format_terrain_plan(hike)


@pytest.mark.parametrize("elevation,start,goal,match", [
    (np.full((5, 5), np.nan), (0, 0), (4, 4), "finite|NaN"),
    (np.zeros(25), (0, 0), (4, 4), "2-D"),
    (np.zeros((5, 5)), (0, 9), (4, 4), "start"),
    (np.zeros((5, 5)), (0, 0), (5, 0), "goal"),
])
def test_bad_maps_and_cells_are_refused_by_name(elevation, start, goal, match):
    with pytest.raises(ValueError, match=match):
        plan_terrain(tg.load_pretrained("grmpn-bf-terrain"), elevation, start, goal)


def test_grmpn_plan_on_an_elevation_file_prints_the_three_routes_and_writes_the_map(tmp_path):
    np.save(tmp_path / "dem.npy", _dem(24))
    figure = tmp_path / "hike.png"
    r = subprocess.run([sys.executable, "-m", "torchrl_grmpn.cli", "plan", "--checkpoint", "grmpn-bf-terrain",
                        "--elevation", str(tmp_path / "dem.npy"), "--cell-size", "15", "--start", "0,12",
                        "--goal", "23,12", "--figure", str(figure)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "learned" in r.stdout and "naive" in r.stdout and "fastest" in r.stdout
    assert figure.stat().st_size > 1000
    bad = subprocess.run([sys.executable, "-m", "torchrl_grmpn.cli", "plan", "--checkpoint", "grmpn-bf-terrain",
                          "--elevation", str(tmp_path / "dem.npy"), "--start", "0-12", "--goal", "23,12"],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "--start" in bad.stderr
