"""The terrain-types domain: hidden vertex costs, noisy colours that one cell alone misreads, bad input."""
from __future__ import annotations

import math

import numpy as np
import pytest

from torchrl_grmpn.domains import get_generator
from torchrl_grmpn.domains.terrain_types import (
    DEFAULT_NOISE,
    TYPE_COLOURS,
    TYPE_COSTS,
    cell_error_rate,
    classify_cells,
    observe,
    terrain_types,
    type_map,
    window_error_rate,
)


def _arrays(s):
    return [s.edges, s.cost, s.pos, np.array([s.goal]), s.demo_starts, s.x, s.expert_cost, s.extra["cell_type"]]


def test_registered_and_same_seed_same_bytes():
    assert get_generator("terrain_types") is terrain_types
    a, b, c = (terrain_types(np.random.default_rng(s), size=12) for s in (5, 5, 6))
    assert all(np.array_equal(x, y) for x, y in zip(_arrays(a), _arrays(b)))
    assert not np.array_equal(a.x, c.x)


@pytest.mark.parametrize("size", [12, 18, 24, 30, 48])
def test_shapes_and_the_hidden_cost_is_the_heads_type_cost_times_length(size):
    s = terrain_types(np.random.default_rng(size), size=size)
    n = size * size
    types = s.extra["cell_type"]
    assert s.pos.shape == (n, 2) and s.x.shape == (n, 3) and types.shape == (size, size)
    assert set(np.unique(types)) <= set(range(len(TYPE_COSTS)))
    length = np.linalg.norm(s.pos[s.edges[:, 1]] - s.pos[s.edges[:, 0]], axis=1)
    np.testing.assert_allclose(s.cost, length)  # the given cost knows nothing of types
    assert set(np.round(s.cost, 9)) == {1.0, round(math.sqrt(2), 9)}
    np.testing.assert_allclose(s.expert_cost, TYPE_COSTS[types.reshape(-1)[s.edges[:, 1]]] * length)


def test_patches_are_contiguous_regions_of_one_type():
    t = type_map(np.random.default_rng(0), 60)
    same = (t[:, 1:] == t[:, :-1]).mean()
    assert same > 0.7  # neighbours mostly share a patch (a random map would give 0.2)
    assert len(np.unique(t)) == 5


def test_one_cell_alone_is_misread_on_at_least_ten_percent_but_neighbours_recover_it():
    rng = np.random.default_rng(0)
    wrong, wrong_window, cells = 0.0, 0.0, 0
    for _ in range(100):
        s = terrain_types(rng, size=12)
        t = s.extra["cell_type"]
        wrong += cell_error_rate(s.x, t) * t.size
        wrong_window += window_error_rate(s.x, t) * t.size
        cells += t.size
    assert wrong / cells >= 0.10
    assert wrong_window / cells < 0.5 * wrong / cells


def test_noise_free_colours_are_read_exactly():
    t = type_map(np.random.default_rng(1), 20)
    x = observe(np.random.default_rng(2), t, noise=0.0)
    assert cell_error_rate(x, t) == 0.0
    np.testing.assert_array_equal(classify_cells(TYPE_COLOURS), np.arange(len(TYPE_COLOURS)))
    assert DEFAULT_NOISE > 0


def test_custom_costs_and_probabilities():
    s = terrain_types(np.random.default_rng(0), size=12, type_probs=[0, 0, 0, 0, 1], type_costs=[1, 1, 1, 1, 3])
    assert (s.extra["cell_type"] == 4).all()
    np.testing.assert_allclose(s.expert_cost, 3 * s.cost)


def test_a_patch_range_draws_each_maps_patch_size():
    """A pair draws each map's patch area log-uniformly: small maps hold many types, big ones few."""
    counts = [len(np.unique(type_map(np.random.default_rng(seed), 30, patch_area=(4, 400)))) for seed in range(40)]
    assert min(counts) <= 2 and max(counts) == 5
    same = type_map(np.random.default_rng(3), 12, patch_area=(24, 24))
    # a point range is the number
    np.testing.assert_array_equal(same, type_map(np.random.default_rng(3), 12, patch_area=24))
    np.testing.assert_array_equal(type_map(np.random.default_rng(3), 12, patch_area=(8, 96)),
                                  type_map(np.random.default_rng(3), 12, patch_area=[8, 96]))


@pytest.mark.parametrize("params, match", [
    ({"size": 1}, "size"),
    ({"noise": -0.1}, "noise"),
    ({"patch_area": 0.5}, "patch_area"),
    ({"patch_area": (96, 24)}, "patch_area"),
    ({"patch_area": (24, 48, 96)}, "patch_area"),
    ({"patch_area": "24"}, "patch_area"),
    ({"type_probs": [1, 1]}, "type_probs"),
    ({"type_probs": [0, 0, 0, 0, 0]}, "type_probs"),
    ({"type_costs": [1, 2, 3, 4, 0]}, "type_costs"),
    ({"num_demos": -1}, "num_demos"),
])
def test_refuses_bad_parameters(params, match):
    with pytest.raises(ValueError, match=match):
        terrain_types(np.random.default_rng(0), **params)


def test_error_rate_helpers_refuse_bad_shapes():
    with pytest.raises(ValueError, match=r"x must have shape \[N, 3\]"):
        classify_cells(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="types must be"):
        window_error_rate(np.zeros((4, 3)), np.zeros(4, dtype=np.int64))
    with pytest.raises(ValueError, match="window"):
        window_error_rate(np.zeros((4, 3)), np.zeros((2, 2), dtype=np.int64), window=2)
