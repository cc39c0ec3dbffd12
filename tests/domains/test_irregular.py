import networkx as nx
import numpy as np
import pytest

from torchrl_grmpn.data.collate import collate
from torchrl_grmpn.domains.irregular import graph_statistics, irregular

# the paper's Table 6 (edges, %sparsity, regularity)
TABLE6 = {
    ("sparse", 100): (285, 0.057, 1.63),
    ("dense", 100): (1097, 0.219, 3.37),
    ("dense", 150): (2493, 0.221, 3.77),
}


@pytest.mark.parametrize("kind,n", sorted(TABLE6))
def test_table6_statistics_within_10_percent(kind, n):
    samples = [irregular(np.random.default_rng([7, i]), num_nodes=n, kind=kind) for i in range(60)]
    st = graph_statistics(samples)
    ref = dict(zip(("edges", "sparsity", "regularity"), TABLE6[kind, n]))
    print(f"{kind} {n} nodes: measured {st} vs Table 6 {ref}")
    for key, val in ref.items():
        assert abs(st[key] - val) <= 0.1 * val, (key, st[key], val)


def test_tree_like_is_near_tree_and_connected():
    samples = [irregular(np.random.default_rng(i), num_nodes=50, kind="tree") for i in range(30)]
    st = graph_statistics(samples)
    print(f"tree 50 nodes: {st}")
    assert 49 <= st["edges"] <= 49 * 1.4
    for s in samples:
        G = nx.Graph([tuple(e) for e in s.edges.tolist()])
        assert G.number_of_nodes() == 50 and nx.is_connected(G)


def test_edges_symmetric_with_euclidean_cost():
    s = irregular(np.random.default_rng(1), num_nodes=40, kind="dense")
    pairs = set(map(tuple, s.edges.tolist()))
    assert all((b, a) in pairs for a, b in pairs)
    assert np.allclose(s.cost, np.linalg.norm(s.pos[s.edges[:, 1]] - s.pos[s.edges[:, 0]], axis=1))
    assert (s.pos >= 0).all() and (s.pos <= 1).all()


def test_expert_agrees_with_networkx():
    samples = [irregular(np.random.default_rng(i), num_nodes=n, kind=k)
               for i, (n, k) in enumerate([(30, "dense"), (50, "sparse"), (40, "tree")])]
    td = collate(samples)
    for b, s in enumerate(samples):
        G = nx.Graph()
        G.add_weighted_edges_from([(int(u), int(v), float(c)) for (u, v), c in zip(s.edges, s.cost)])
        ref = nx.single_source_dijkstra_path_length(G, s.goal)
        got = td["expert", "dist"][b, : len(s.pos)].double().numpy()
        assert np.allclose(got, [ref[i] for i in range(len(s.pos))], rtol=1e-5, atol=1e-5)


def test_bad_parameters():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="kind"):
        irregular(rng, kind="medium")
    with pytest.raises(ValueError, match="num_nodes"):
        irregular(rng, num_nodes=1)
    with pytest.raises(ValueError, match="theta"):
        irregular(rng, theta=-1.0)


@pytest.mark.parametrize("weights", ["constant", "exponential"])
def test_numpy_threshold_rule_matches_networkx(weights):
    from torchrl_grmpn.domains.irregular import threshold_pairs

    rng = np.random.default_rng(3)
    for n, theta in [(30, 20.5), (100, 97.0), (50, 200.0)]:
        pos = rng.random((n, 2))
        w = np.ones(n) if weights == "constant" else rng.exponential(1.0, n)
        fast = threshold_pairs(pos, w, theta, backend="numpy")
        ref = threshold_pairs(pos, w, theta, backend="networkx")
        assert len(ref) > 0
        np.testing.assert_array_equal(fast, ref)


def test_backends_give_the_same_sample():
    a = irregular(np.random.default_rng(5), num_nodes=40, kind="sparse", backend="numpy")
    b = irregular(np.random.default_rng(5), num_nodes=40, kind="sparse", backend="networkx")
    np.testing.assert_array_equal(a.edges, b.edges)
    assert a.goal == b.goal
