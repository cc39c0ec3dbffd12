"""The Dijkstra expert against networkx on random graphs; labels permute with the nodes."""
import math

import networkx as nx
import numpy as np
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K

GRAPHS_PER_EXAMPLE = 20
EXAMPLES = 50  # 50 examples x 20 graphs = 1000 random graphs, labelled in one call per example


def _random_specs(seed):
    """Random small graphs: 1-8 nodes, up to 3n edges (self-loops, duplicates, zero costs)."""
    rng = np.random.default_rng(seed)
    specs = []
    for _ in range(GRAPHS_PER_EXAMPLE):
        n = int(rng.integers(1, 9))
        m = int(rng.integers(0, 3 * n + 1))
        edges = rng.integers(0, n, size=(m, 2)).tolist()
        costs = rng.choice([0.0, 0.5, 1.0, 1.5, 2.0, 3.25], size=m).tolist()
        specs.append((n, edges, costs, int(rng.integers(0, n)), bool(rng.integers(0, 2))))
    return specs


def _networkx(n, edges, costs, directed):
    G = nx.DiGraph()
    G.add_nodes_from(range(n))
    for (u, v), c in zip(edges, costs):
        if u == v:
            continue
        for a, b in ((u, v), (v, u)) if not directed else ((u, v),):
            if not G.has_edge(a, b) or G[a][b]["weight"] > c:
                G.add_edge(a, b, weight=c)
    return G


@settings(max_examples=EXAMPLES, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_cost_to_go_equals_networkx(seed):
    specs = _random_specs(seed)
    batch = tg.graphs.stack(
        [
            tg.graphs.from_edge_list(np.asarray(e, dtype=np.int64).reshape(-1, 2), n, cost=c, goal=g, directed=d)
            for n, e, c, g, d in specs
        ]
    )
    batch = tg.graphs.with_expert(batch)  # one call for the whole batch
    dist = batch.get(K.EXPERT_DIST)
    for b, (n, e, c, g, d) in enumerate(specs):
        G = _networkx(n, e, c, d)
        ref = nx.shortest_path_length(G, target=g, weight="weight")
        for i in range(n):
            expected = ref.get(i, math.inf)
            assert math.isclose(float(dist[b, i]), expected, rel_tol=1e-6, abs_tol=1e-6) or (
                math.isinf(expected) and math.isinf(float(dist[b, i]))
            ), (b, i, float(dist[b, i]), expected)
            # following the expert action from any reachable node gives an optimal path
            if math.isfinite(expected) and i != g:
                path = tg.graphs.shortest_path(batch, i, index=b)
                assert path[0] == i and path[-1] == g
                length = sum(G[u][v]["weight"] for u, v in zip(path, path[1:]))
                assert math.isclose(length, expected, rel_tol=1e-6, abs_tol=1e-6)
        assert dist[b, n:].isinf().all()  # padded nodes


def test_every_tied_optimum_is_marked():
    # two equal-cost routes 0 -> 1 -> 3 and 0 -> 2 -> 3, and a worse direct edge
    g = tg.graphs.with_expert(tg.graphs.from_edge_list([[0, 1], [0, 2], [0, 3], [1, 3], [2, 3]],
                                                       cost=[1.0, 1.0, 2.5, 1.0, 1.0], goal=3))
    assert g.get(K.EXPERT_OPTIMAL)[0, 0].tolist() == [True, True, False]
    assert g.get(K.EXPERT_ACTION)[0, 0] == 0


def test_labels_permute_with_nodes():
    rng = np.random.default_rng(0)
    G = nx.connected_watts_strogatz_graph(12, 4, 0.3, seed=1)
    for u, v in G.edges:
        G[u][v]["weight"] = float(rng.integers(1, 5))
    goal = 5
    base = tg.graphs.with_expert(tg.graphs.from_networkx(G, goal=goal, pos=None))
    perm = rng.permutation(12)  # node i is called perm[i]
    H = nx.relabel_nodes(G, {i: int(perm[i]) for i in range(12)})
    H = nx.DiGraph(H)
    H2 = nx.DiGraph()
    H2.add_nodes_from(range(12))
    H2.add_edges_from(H.edges(data=True))
    other = tg.graphs.with_expert(tg.graphs.from_networkx(H2, goal=int(perm[goal]), pos=None))
    d0, d1 = base.get(K.EXPERT_DIST)[0], other.get(K.EXPERT_DIST)[0]
    assert torch.equal(d1[torch.as_tensor(perm)], d0)
    # the set of optimal next nodes is the same set of nodes, renamed
    for i in range(12):
        opt0 = {int(perm[j]) for j in base.get(K.NBR)[0, i][base.get(K.EXPERT_OPTIMAL)[0, i]].tolist()}
        p = int(perm[i])
        opt1 = set(other.get(K.NBR)[0, p][other.get(K.EXPERT_OPTIMAL)[0, p]].tolist())
        assert opt0 == opt1


def test_shortest_path_extraction():
    g = tg.graphs.from_edge_list([[0, 1], [1, 2], [2, 3], [0, 3]], cost=[1.0, 1.0, 1.0, 5.0], goal=3)
    assert tg.graphs.shortest_path(g, 0) == [0, 1, 2, 3]
    assert tg.graphs.shortest_path(g, 3) == [3]
