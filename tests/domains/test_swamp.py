"""The swamp probe: a connected k-nearest graph whose expert pays 4x into the right half of the square."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from torchrl_grmpn.domains import get_generator
from torchrl_grmpn.domains.probes import swamp


def test_registered_same_seed_same_bytes():
    assert get_generator("swamp") is swamp
    a, b, c = (swamp(np.random.default_rng(s), num_nodes=30) for s in (2, 2, 3))
    for x, y in ((a.pos, b.pos), (a.edges, b.edges), (a.expert_cost, b.expert_cost), (a.demo_starts, b.demo_starts)):
        assert np.array_equal(x, y)
    assert not np.array_equal(a.pos, c.pos)


def test_connected_undirected_and_four_times_into_the_swamp():
    s = swamp(np.random.default_rng(0), num_nodes=60)
    n = len(s.pos)
    adj = sp.coo_matrix((np.ones(len(s.edges)), tuple(s.edges.T)), shape=(n, n))
    assert connected_components(adj, directed=False)[0] == 1
    pairs = set(map(tuple, s.edges.tolist()))
    assert all((v, u) in pairs for u, v in pairs)
    np.testing.assert_allclose(s.cost, np.linalg.norm(s.pos[s.edges[:, 1]] - s.pos[s.edges[:, 0]], axis=1))
    into = s.pos[s.edges[:, 1], 0] > 0.5
    assert 0.2 < into.mean() < 0.8
    np.testing.assert_allclose(s.expert_cost[into], 4.0 * s.cost[into])
    np.testing.assert_array_equal(s.expert_cost[~into], s.cost[~into])


def test_factor_and_boundary():
    s = swamp(np.random.default_rng(1), num_nodes=40, factor=2.5, boundary=0.25)
    into = s.pos[s.edges[:, 1], 0] > 0.25
    np.testing.assert_allclose(s.expert_cost / s.cost, np.where(into, 2.5, 1.0))


@pytest.mark.parametrize("params, match", [
    ({"num_nodes": 1}, "num_nodes"),
    ({"k": 0}, "k must"),
    ({"k": 15}, "k must"),
    ({"factor": 0.0}, "factor"),
    ({"boundary": float("nan")}, "boundary"),
])
def test_refuses_bad_parameters(params, match):
    with pytest.raises(ValueError, match=match):
        swamp(np.random.default_rng(0), **params)
