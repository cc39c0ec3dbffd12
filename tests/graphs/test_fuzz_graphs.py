"""Property-based fuzzing of the graph boundary: builders, conversions, the expert, and bad inputs.

Random graphs carry duplicate edges, self-loops, zero costs, isolated nodes and unreachable goals.
Every builder must give the same canonical batch; ``with_expert`` must agree with scipy's Dijkstra;
every wrong input must raise ``ValueError``/``TypeError`` naming the argument or entry at fault.
"""
from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp
import torch
from hypothesis import given
from hypothesis import strategies as st

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from tests.fuzzing import (
    assert_names,
    fuzz_settings,
    graph_batches,
    graph_specs,
    runs,
    scipy_cost_to_go,
)


def _assert_same_batch(a, b, where: str) -> None:
    for key in K.REQUIRED_KEYS:
        x, y = a.get(key), b.get(key)
        assert x.shape == y.shape and x.dtype == y.dtype, (where, key, x.shape, y.shape)
        assert torch.equal(x, y), (where, key)


def _networkx(spec):
    """A (multi)graph whose parallel edges survive, with string labels in node order."""
    G = nx.MultiDiGraph() if spec.directed else nx.MultiGraph()
    for i in range(spec.n):
        G.add_node(f"n{i}", pos=tuple(spec.pos[i]))
    for (u, v), c in zip(spec.edges, spec.costs):
        G.add_edge(f"n{u}", f"n{v}", weight=c)
    return G


@pytest.mark.parametrize("examples", runs(300))
def test_every_builder_gives_the_canonical_batch(examples):
    """edge list, networkx, scipy, PyG and the flat view agree byte for byte, and round-trip."""

    @fuzz_settings(examples)
    @given(graph_specs())
    def prop(spec):
        g = spec.build()
        tg.graphs.check_graph_batch(g)
        # the canonical edges: self-loops dropped, duplicates merged at the minimum, sorted neighbours
        edges, cost, pos, goal = tg.graphs.to_edge_list(g)
        got = {(int(u), int(v)): float(c) for (u, v), c in zip(edges, cost)}
        assert got == spec.canonical()
        assert goal == spec.goal and np.allclose(pos, spec.pos.astype(np.float32))
        nbr, mask = g.get(K.NBR)[0], g.get(K.NBR_MASK)[0]
        for i in range(spec.n):
            real = nbr[i][mask[i]].tolist()
            assert real == sorted(set(real)) and i not in real
            assert (nbr[i][~mask[i]] == i).all()  # padding points to the node itself
        # networkx (string labels, parallel edges) -> the same bytes
        _assert_same_batch(tg.graphs.from_networkx(_networkx(spec), goal=f"n{spec.goal}"), g, "networkx")
        # scipy: a COO matrix keeps duplicates, which the builder merges at the minimum
        rows = [u for u, _ in spec.edges] + ([v for _, v in spec.edges] if not spec.directed else [])
        cols = [v for _, v in spec.edges] + ([u for u, _ in spec.edges] if not spec.directed else [])
        data = list(spec.costs) * (1 if spec.directed else 2)
        A = sp.coo_matrix((np.asarray(data, float), (rows, cols)), shape=(spec.n, spec.n))
        _assert_same_batch(tg.graphs.from_scipy(A, goal=spec.goal, pos=spec.pos), g, "scipy")
        # networkx round trip
        G2 = tg.graphs.to_networkx(g)
        assert {(u, v): w for u, v, w in G2.edges(data="weight")} == spec.canonical()
        _assert_same_batch(tg.graphs.from_networkx(G2, goal=G2.graph["goal"]), g, "to_networkx")
        # flat view and back (also with its optional ordering keys dropped)
        flat = tg.graphs.to_flat(g)
        _assert_same_batch(tg.graphs.from_flat(flat), g, "flat")
        bare = flat.clone()
        del bare["nodes", "index"], bare["edges", "slot"]
        _, _, Kk = g.get(K.NBR).shape
        _assert_same_batch(tg.graphs.from_flat(bare, num_slots=Kk), g, "flat without index/slot")
        if tg.graphs.HAS_PYG:
            _assert_same_batch(tg.graphs.from_pyg(tg.graphs.to_pyg(g)), g, "pyg")

    prop()


@pytest.mark.parametrize("examples", runs(300))
def test_with_expert_matches_scipy_dijkstra(examples):
    """dist = scipy's Dijkstra; the action chain reaches the goal at that cost; optimal = the tied slots."""

    @fuzz_settings(examples)
    @given(graph_batches())
    def prop(case):
        specs, gb = case
        gb = tg.graphs.with_expert(gb)
        dist, action, optimal = gb.get(K.EXPERT_DIST), gb.get(K.EXPERT_ACTION), gb.get(K.EXPERT_OPTIMAL)
        nbr, mask, cost = gb.get(K.NBR), gb.get(K.NBR_MASK), gb.get(K.EDGE_COST)
        B, N, _ = nbr.shape
        for b, spec in enumerate(specs):
            ref = scipy_cost_to_go(spec)
            d = dist[b].double().numpy()
            assert np.array_equal(np.isinf(d[: spec.n]), np.isinf(ref)), (b, d, ref)
            fin = np.isfinite(ref)
            np.testing.assert_allclose(d[: spec.n][fin], ref[fin], rtol=1e-5, atol=1e-5)
            assert np.isinf(d[spec.n:]).all() and (action[b, spec.n:] == -1).all()
            assert not optimal[b, spec.n:].any()
            for i in range(spec.n):
                if i == spec.goal or not fin[i]:
                    assert action[b, i] == -1 and not optimal[b, i].any()
                    continue
                # the optimal slots are exactly those with c_ij + d_j <= d_i (ties within 1e-9 relative),
                # computed here from scipy's distances in float64
                refp = torch.as_tensor(np.concatenate([ref, np.full(N - spec.n, np.inf)]))
                through = cost[b, i].double() + refp[nbr[b, i]]
                tie = mask[b, i] & (through <= ref[i] + tg.graphs.expert.TIE_RTOL * max(ref[i], 1.0))
                assert optimal[b, i].tolist() == tie.tolist(), (b, i)
                # following the action from i reaches the goal at cost d(i) in at most n - 1 moves
                node, paid = i, 0.0
                for _ in range(spec.n):
                    if node == spec.goal:
                        break
                    k = int(action[b, node])
                    assert k >= 0 and mask[b, node, k] and optimal[b, node, k]
                    paid += float(cost[b, node, k])
                    node = int(nbr[b, node, k])
                assert node == spec.goal, (b, i)
                assert math.isclose(paid, ref[i], rel_tol=1e-4, abs_tol=1e-4)

    prop()


# ---------------------------------------------------------------------------------------------------
# wrong graph batches: every public graph function names the entry at fault


def _corruptions():
    """(what is corrupted, the words one of which the error must contain, the corruption)."""

    def set_(key, fn):
        def apply(gb):
            gb.set(key, fn(gb.get(key)))
            return gb
        return apply

    def first_real_edge(gb):
        b, i, k = [int(x[0]) for x in gb.get(K.NBR_MASK).nonzero(as_tuple=True)]
        return b, i, k

    def edge_value(key, value):
        def apply(gb):
            if not gb.get(K.NBR_MASK).any():
                return None
            b, i, k = first_real_edge(gb)
            gb.get(key)[b, i, k] = value
            return gb
        return apply

    def delete(key):
        def apply(gb):
            del gb[key]
            return gb
        return apply

    def goal_to_padded(gb):
        N = gb.get(K.NBR).shape[1]
        gb = tg.graphs.pad(gb, N + 1, gb.get(K.NBR).shape[2])
        gb.get(K.GOAL)[0] = N
        return gb

    def edge_from_padded(gb):
        B, N, Kk = gb.get(K.NBR).shape
        gb = tg.graphs.pad(gb, N + 1, Kk)
        gb.get(K.NBR_MASK)[0, N, 0] = True
        gb.get(K.NBR)[0, N, 0] = 0
        return gb

    return [
        ("nbr", ["nbr"], set_(K.NBR, lambda t: t.int())),
        ("nbr range", ["nbr"], set_(K.NBR, lambda t: t + t.shape[1])),
        ("nbr negative", ["nbr"], set_(K.NBR, lambda t: t - t.shape[1])),
        ("nbr shape", ["nbr"], set_(K.NBR, lambda t: t[..., :0])),
        ("nbr_mask dtype", ["nbr_mask"], set_(K.NBR_MASK, lambda t: t.float())),
        ("node_mask dtype", ["node_mask"], set_(K.NODE_MASK, lambda t: t.long())),
        ("node_mask shape", ["node_mask"], set_(K.NODE_MASK, lambda t: t[:, :-1])),
        ("pos dtype", ["pos"], set_(K.POS, lambda t: t.long())),
        ("pos nan", ["pos"], set_(K.POS, lambda t: t.fill_(math.nan))),
        ("pos rank", ["pos"], set_(K.POS, lambda t: t[..., 0])),
        ("cost dtype", ["edge_cost"], set_(K.EDGE_COST, lambda t: t.double())),
        ("cost shape", ["edge_cost"], set_(K.EDGE_COST, lambda t: t[..., :1, :])),
        ("cost nan", ["edge_cost"], edge_value(K.EDGE_COST, math.nan)),
        ("cost inf", ["edge_cost"], edge_value(K.EDGE_COST, math.inf)),
        ("cost negative", ["edge_cost"], edge_value(K.EDGE_COST, -1.0)),
        ("goal range", ["goal"], set_(K.GOAL, lambda t: t + 1000)),
        ("goal negative", ["goal"], set_(K.GOAL, lambda t: t - 1000)),
        ("goal dtype", ["goal"], set_(K.GOAL, lambda t: t.float())),
        ("goal padded", ["goal"], goal_to_padded),
        ("edge from a padded node", ["nbr_mask"], edge_from_padded),
        ("missing pos", ["missing", "pos"], delete(K.POS)),
        ("missing nbr_mask", ["missing", "nbr_mask"], delete(K.NBR_MASK)),
        ("missing goal", ["missing", "goal"], delete(K.GOAL)),
        ("extra batch dim", ["batch_size"], lambda gb: gb.unsqueeze(0)),
        ("no batch dim", ["batch_size"], lambda gb: gb[0]),
    ]


CORRUPTIONS = _corruptions()

GRAPH_FUNCTIONS = {
    "check_graph_batch": lambda gb: tg.graphs.check_graph_batch(gb, "gb"),
    "with_expert": lambda gb: tg.graphs.with_expert(gb),
    "cost_to_go": lambda gb: tg.graphs.cost_to_go(gb),
    "to_flat": lambda gb: tg.graphs.to_flat(gb),
    "pad": lambda gb: tg.graphs.pad(gb, 50, 20),
    "trim": lambda gb: tg.graphs.trim(gb),
    "stack": lambda gb: tg.graphs.stack([gb]),
    "goal_hops": lambda gb: tg.graphs.goal_hops(gb),
    "env": lambda gb: tg.envs.GraphPlanningEnv(gb, batch_size=[2]),
}
if tg.graphs.HAS_PYG:
    GRAPH_FUNCTIONS["to_pyg"] = lambda gb: tg.graphs.to_pyg(gb)


@pytest.mark.parametrize("examples", runs(300))
def test_wrong_graph_batches_are_refused_by_name(examples):
    names = [c[0] for c in CORRUPTIONS]

    @fuzz_settings(examples)
    @given(graph_batches(max_graphs=3, min_nodes=2), st.sampled_from(names), st.sampled_from(sorted(GRAPH_FUNCTIONS)))
    def prop(case, what, fn):
        _, gb = case
        gb = tg.graphs.with_expert(gb)
        _, words, corrupt = CORRUPTIONS[names.index(what)]
        if what == "no batch dim" and fn in ("stack", "env"):
            return  # these take a single graph (batch_size []) on purpose
        bad = corrupt(gb.clone())
        if bad is None:
            return  # the corruption needs a real edge and the batch has none
        with pytest.raises((ValueError, TypeError)) as info:
            GRAPH_FUNCTIONS[fn](bad)
        assert_names(info.value, *words)

    prop()


# ---------------------------------------------------------------------------------------------------
# wrong builder arguments


def _builder_cases(spec):
    """(argument name, call) pairs, each call a builder given one wrong argument."""
    e, c, n = spec.edges or [(0, 0)], spec.costs or [1.0], spec.n
    if not spec.edges:
        c = [1.0]
    G = _networkx(spec)
    first = f"n{0}"
    ragged = {f"n{i}": tuple(spec.pos[i]) + ((1.0,) if i == n - 1 else ()) for i in range(n)}
    if n == 1:  # one node cannot disagree with another: give it a ragged coordinate list instead
        ragged = {first: [[1.0], [2.0, 3.0]]}
    A = sp.coo_matrix((np.asarray(c, float), ([u for u, _ in e], [v for _, v in e])), shape=(n, n))
    return [
        ("edges", lambda: tg.graphs.from_edge_list([list(x) for x in e] + [[0]], n, cost=c + [1.0])),
        ("edges", lambda: tg.graphs.from_edge_list(np.asarray(e, float) + 0.5, n, cost=c)),
        ("edges", lambda: tg.graphs.from_edge_list([(u, v + n) for u, v in e], n, cost=c)),
        ("edges", lambda: tg.graphs.from_edge_list([(u - n, v) for u, v in e], n, cost=c)),
        ("edges", lambda: tg.graphs.from_edge_list(np.asarray(e)[:, :1], n, cost=c)),
        ("cost", lambda: tg.graphs.from_edge_list(e, n, cost=c + [1.0])),
        ("cost", lambda: tg.graphs.from_edge_list(e, n, cost=[math.nan] * len(c))),
        ("cost", lambda: tg.graphs.from_edge_list(e, n, cost=[-1.0] * len(c))),
        ("cost", lambda: tg.graphs.from_edge_list(e, n, cost=["a"] * len(c))),
        ("cost", lambda: tg.graphs.from_edge_list(e, n)),
        ("pos", lambda: tg.graphs.from_edge_list(e, n, pos=spec.pos[:-1] if n > 1 else np.zeros((2, 1)))),
        ("pos", lambda: tg.graphs.from_edge_list(e, n, pos=[list(r) for r in spec.pos[:-1]] + [[1.0] * 5]
                                                 if n > 1 else [[1.0], [1.0, 2.0]])),
        ("pos", lambda: tg.graphs.from_edge_list(e, n, pos=np.full_like(spec.pos, np.nan))),
        ("goal", lambda: tg.graphs.from_edge_list(e, n, cost=c, goal=n)),
        ("goal", lambda: tg.graphs.from_edge_list(e, n, cost=c, goal=-1)),
        ("goal", lambda: tg.graphs.from_edge_list(e, n, cost=c, goal=0.5)),
        ("goal", lambda: tg.graphs.from_edge_list(e, n, cost=c, goal="0")),
        ("num_nodes", lambda: tg.graphs.from_edge_list(e, float(n), cost=c)),
        ("num_nodes", lambda: tg.graphs.from_edge_list(e, -n, cost=c)),
        ("max_degree", lambda: tg.graphs.from_edge_list([(0, i) for i in range(1, n)] + [(0, 0)], n,
                                                        cost=[1.0] * n, max_degree=max(n - 2, 1) if n > 2 else 0)),
        ("dtype", lambda: tg.graphs.from_edge_list(e, n, cost=c, dtype=torch.long)),
        ("directed", lambda: tg.graphs.from_edge_list(e, n, cost=c, directed="no")),
        ("goal", lambda: tg.graphs.from_networkx(G, goal="nowhere")),
        ("goal", lambda: tg.graphs.from_networkx(G, goal=[0])),
        ("pos", lambda: tg.graphs.from_networkx(G, goal=first, pos=ragged)),
        ("pos", lambda: tg.graphs.from_networkx(G, goal=first, pos={f"n{i}": "xy" for i in range(n)})),
        ("pos", lambda: tg.graphs.from_networkx(G, goal=first, pos={f"n{i}": (math.inf,) for i in range(n)})),
        ("pos", lambda: tg.graphs.from_networkx(G, goal=first, pos={first: (0.0,)} if n > 1 else 3)),
        ("G", lambda: tg.graphs.from_networkx({0: [1]}, goal=0)),
        ("adjacency", lambda: tg.graphs.from_scipy(A.toarray(), goal=0)),
        ("adjacency", lambda: tg.graphs.from_scipy(sp.coo_matrix((n, n + 1)), goal=0)),
        ("adjacency", lambda: tg.graphs.from_scipy(
            sp.coo_matrix((-A.data - 1.0, (A.row, A.col)), shape=A.shape), goal=0)),
        ("adjacency", lambda: tg.graphs.from_scipy(
            sp.coo_matrix((A.data * np.nan, (A.row, A.col)), shape=A.shape), goal=0)),
        ("pos", lambda: tg.graphs.from_scipy(A, goal=0, use_weights=False)),
        ("goal", lambda: tg.graphs.from_scipy(A, goal=n)),
    ]


def _networkx_weight_cases(spec):
    if not spec.edges:
        return []
    out = []
    for bad in ("heavy", math.nan, -2.0, None):
        G = _networkx(spec)
        u, v, key = next(iter(G.edges(keys=True)))
        G.edges[u, v, key]["weight"] = bad
        if bad is None:
            for node in G.nodes:
                del G.nodes[node]["pos"]
            out.append(("weight", lambda G=G: tg.graphs.from_networkx(G, goal="n0")))
        else:
            out.append(("weight", lambda G=G: tg.graphs.from_networkx(G, goal="n0")))
    return out


@pytest.mark.parametrize("examples", runs(200))
def test_wrong_builder_arguments_are_refused_by_name(examples):
    @fuzz_settings(examples)
    @given(graph_specs(), st.integers(0, 10_000))
    def prop(spec, pick):
        cases = _builder_cases(spec) + _networkx_weight_cases(spec)
        name, call = cases[pick % len(cases)]
        with pytest.raises((ValueError, TypeError)) as info:
            call()
        words = {"weight": ("weight", "edge ("), "G": ("G must",)}.get(name, (name,))
        assert_names(info.value, *words)

    prop()


def test_from_networkx_names_pos_and_the_node_for_ragged_coordinates():
    """The issue's first case, as a user meets it."""
    G = nx.path_graph(3)
    nx.set_node_attributes(G, {0: (0.0, 0.0), 1: (1.0, 0.0, 2.0), 2: (1.0, 2.0)}, "pos")
    with pytest.raises(ValueError, match=r"pos of node 1 has 3 coordinates but pos of node 0 has 2"):
        tg.graphs.from_networkx(G, goal=2)


@pytest.mark.parametrize("examples", runs(100))
def test_from_pyg_refuses_wrong_data_by_name(examples):
    pytest.importorskip("torch_geometric")
    from torch_geometric.data import Data

    @fuzz_settings(examples)
    @given(graph_specs(min_nodes=2), st.sampled_from(["edge_index dtype", "edge_index shape", "edge_attr",
                                                       "goal", "goal range", "no nodes"]))
    def prop(spec, what):
        ei = torch.as_tensor(spec.edges or [(0, 1)], dtype=torch.long).t()
        attr = torch.ones(ei.shape[1])
        fields = {"pos": torch.as_tensor(spec.pos, dtype=torch.float32), "edge_index": ei, "edge_attr": attr,
                  "goal": torch.tensor([spec.goal])}
        word = what.split()[0]
        if what == "edge_index dtype":
            fields["edge_index"] = ei.float()
        elif what == "edge_index shape":
            fields["edge_index"] = ei[:1]
        elif what == "edge_attr":
            fields["edge_attr"] = torch.ones(ei.shape[1], 3)
        elif what == "goal":
            fields["goal"] = torch.tensor([0.5])
        elif what == "goal range":
            fields["goal"] = torch.tensor([spec.n + 3])
        else:
            fields = {"edge_index": torch.zeros(2, 0, dtype=torch.long), "goal": torch.tensor([0])}
            word = "nodes"
        with pytest.raises((ValueError, TypeError)) as info:
            tg.graphs.from_pyg(Data(**fields))
        assert_names(info.value, word)
        assert "data[0]" in str(info.value)

    prop()
