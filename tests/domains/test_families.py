"""The scale families: structure of each generator, seeding, and their bad-argument errors."""
from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from scipy.spatial import Delaunay

import torchrl_grmpn as tg
from torchrl_grmpn.domains import get_generator
from torchrl_grmpn.domains.families import FAMILIES, delaunay, geometric, knn, streets


def _undirected(s):
    return {tuple(sorted(e)) for e in s.edges.tolist()}


@pytest.mark.parametrize("name", FAMILIES)
def test_every_family_is_seeded_symmetric_euclidean_and_labelled(name):
    gen = get_generator(name)
    a, b = gen(np.random.default_rng(3)), gen(np.random.default_rng(3))
    assert np.array_equal(a.edges, b.edges) and np.array_equal(a.pos, b.pos) and a.goal == b.goal
    pairs = set(map(tuple, a.edges.tolist()))
    assert all((j, i) in pairs for i, j in pairs) and all(i != j for i, j in pairs)
    np.testing.assert_allclose(a.cost, np.linalg.norm(a.pos[a.edges[:, 1]] - a.pos[a.edges[:, 0]], axis=1))
    assert ((a.pos >= 0) & (a.pos <= 1)).all()
    G = nx.Graph(list(_undirected(a)))
    assert a.goal in max(nx.connected_components(G), key=len)  # the goal lies in the largest component
    gb = tg.data.collate([a])
    assert np.isfinite(gb["expert", "dist"].numpy()).mean() > 0.5


def test_delaunay_is_the_triangulation():
    s = delaunay(np.random.default_rng(0), num_nodes=60)
    tri = Delaunay(s.pos).simplices
    want = {tuple(sorted((int(t[i]), int(t[j])))) for t in tri for i, j in ((0, 1), (1, 2), (0, 2))}
    assert _undirected(s) == want


def test_streets_closures_and_diagonals():
    full = streets(np.random.default_rng(0), size=8, closure=0.0, diagonal=0.0)
    assert len(_undirected(full)) == 2 * 8 * 7
    closed = streets(np.random.default_rng(0), size=8, closure=0.5, diagonal=0.0)
    assert len(_undirected(closed)) < len(_undirected(full)) and _undirected(closed) <= _undirected(full)
    diag = streets(np.random.default_rng(0), size=8, closure=0.0, diagonal=1.0)
    assert len(_undirected(diag)) == 2 * 8 * 7 + 7 * 7


def test_knn_and_geometric_degrees():
    s = knn(np.random.default_rng(0), num_nodes=200, k=5)
    assert (np.bincount(s.edges[:, 0], minlength=200) >= 5).all()
    g = geometric(np.random.default_rng(0), num_nodes=2000, degree=8.0)
    assert 6.5 < len(g.edges) / 2000 < 8.5


@pytest.mark.parametrize("call, match", [
    (lambda r: delaunay(r, num_nodes=2), "num_nodes"),
    (lambda r: streets(r, size=1), "size"),
    (lambda r: streets(r, closure=1.5), "closure"),
    (lambda r: knn(r, num_nodes=5, k=5), "k must be"),
    (lambda r: geometric(r, degree=0), "degree"),
    (lambda r: delaunay(r, num_nodes=10, num_demos=-1), "num_demos"),
])
def test_bad_arguments_name_themselves(call, match):
    with pytest.raises(ValueError, match=match):
        call(np.random.default_rng(0))
