"""The hidden-cost data model in graphs/: keys, padding, validation, the expert's cost, conversions."""
from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K


def _triangle(**kw):
    """0 -> 1 -> 2 (given cost 1 + 1) and 0 -> 2 (given 1): Dijkstra on the given cost goes straight."""
    return tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 1.0], goal=2, **kw)


def test_the_expert_plans_on_its_own_cost_where_given_and_on_edge_cost_otherwise():
    plain = _triangle()
    hidden = _triangle(expert_cost=[1.0, 1.0, 5.0])  # the direct edge is slow for the expert
    assert tg.graphs.cost_to_go(plain).tolist() == [[1.0, 1.0, 0.0]]
    assert tg.graphs.cost_to_go(hidden).tolist() == [[2.0, 1.0, 0.0]]
    assert tg.graphs.shortest_path(plain, 0) == [0, 2]
    assert tg.graphs.shortest_path(hidden, 0) == [0, 1, 2]
    labelled = tg.graphs.with_expert(hidden.clone())
    assert labelled["expert", "action"].tolist() == [[0, 0, -1]]
    assert labelled["expert", "optimal"][0, 0].tolist() == [True, False]
    # the observed graph is untouched
    assert torch.equal(labelled["graph", "edge_cost"], plain["graph", "edge_cost"])
    assert tg.graphs.expert_edge_cost(plain) is plain.get(K.EDGE_COST)


def test_without_a_hidden_cost_the_labels_are_bit_for_bit_as_before():
    rng = np.random.default_rng(0)
    pos = rng.random((30, 2))
    edges = [(i, j) for i in range(30) for j in range(30) if i != j and np.linalg.norm(pos[i] - pos[j]) < 0.35]
    g = tg.graphs.from_edge_list(edges, pos=pos, goal=3)
    same = g.clone()
    same.set(K.EXPERT_COST, g.get(K.EDGE_COST).clone())  # the expert's cost equal to the given one
    a, b = tg.graphs.with_expert(g.clone()), tg.graphs.with_expert(same)
    for key in (K.EXPERT_DIST, K.EXPERT_ACTION, K.EXPERT_OPTIMAL):
        assert torch.equal(a.get(key), b.get(key)), key


def test_pad_stack_trim_and_flat_carry_features_and_the_hidden_cost():
    g1 = tg.graphs.from_edge_list([[0, 1]], cost=[1.0], goal=1, expert_cost=[3.0], x=[[1.0, 2.0], [3.0, 4.0]],
                                  edge_attr=[[5.0, 6.0, 7.0]])
    g2 = tg.graphs.from_edge_list([[0, 1], [0, 2], [1, 2]], cost=[1.0, 1.0, 1.0], goal=2, expert_cost=[2.0, 4.0, 8.0],
                                  x=np.ones((3, 2)), edge_attr=np.full((3, 3), 9.0))
    gb = tg.graphs.stack([g1, g2])
    assert gb.get(K.NODE_X).shape == (2, 3, 2) and gb.get(K.EDGE_ATTR).shape == (2, 3, 2, 3)
    assert gb.get(K.EXPERT_COST)[0].tolist() == [[3.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
    assert gb.get(K.EDGE_ATTR)[0, 0].tolist() == [[5.0, 6.0, 7.0], [0.0, 0.0, 0.0]]
    assert gb.get(K.NODE_X)[0, 2].tolist() == [0.0, 0.0]  # a padded node
    padded = tg.graphs.pad(gb, 5, 4)
    assert padded.get(K.EDGE_ATTR).shape == (2, 5, 4, 3)
    back = tg.graphs.trim(padded)
    for key in (K.NODE_X, K.EDGE_ATTR, K.EXPERT_COST):
        assert torch.equal(back.get(key), gb.get(key)), key
    flat = tg.graphs.to_flat(gb)
    assert flat["edges", "graph", "edge_attr"].shape == (4, 3) and flat["nodes", "graph", "x"].shape == (5, 2)
    again = tg.graphs.from_flat(flat)
    for key in (K.NODE_X, K.EDGE_ATTR, K.EXPERT_COST):
        assert torch.equal(again.get(key), gb.get(key)), key
    g3 = tg.graphs.from_paths(g2, [[0, 1, 2]])
    assert tg.graphs.pad(g3, 5, 3).get(K.DEMO_NEXT).tolist() == [[1, 2, -1, -1, -1]]


@pytest.mark.parametrize(
    "value, match",
    [
        (torch.zeros(1, 3, 3), "must be a float tensor of shape"),  # wrong K
        (torch.tensor([[[1.0, -1.0], [1.0, 0.0], [0.0, 0.0]]]), "negative"),
        (torch.tensor([[[1.0, float("nan")], [1.0, 0.0], [0.0, 0.0]]]), "NaN or inf"),
        (torch.tensor([[[1.0, float("inf")], [1.0, 0.0], [0.0, 0.0]]]), "NaN or inf"),
        (torch.tensor([[[1.0, 1.0], [1.0, 2.0], [0.0, 0.0]]]), "padded slot"),  # node 1 has one real slot
        (torch.ones(1, 3, 2, dtype=torch.long), "float tensor"),
    ],
)
def test_a_bad_expert_cost_is_a_value_error_naming_the_key(value, match):
    g = tg.graphs.from_edge_list([[0, 1], [0, 2], [1, 2]], cost=[1.0, 1.0, 1.0], goal=2)
    g.set(K.EXPERT_COST, value)
    with pytest.raises(ValueError, match=match) as err:
        tg.graphs.check_graph_batch(g)
    assert "('expert', 'cost')" in str(err.value)
    g.set(K.EXPERT_COST, torch.tensor([[[1.0, 1.0], [1.0, 0.0], [0.0, 0.0]]], dtype=torch.float64))
    with pytest.raises(TypeError, match="expert"):
        tg.graphs.with_expert(g)


def test_bad_features_and_demo_labels_are_errors_naming_the_key():
    g = _triangle()
    for key, value, match in [
        (K.NODE_X, torch.zeros(1, 2, 1), "must have shape"),
        (K.NODE_X, torch.full((1, 3, 1), float("nan")), "NaN or inf"),
        (K.NODE_X, torch.zeros(1, 3, 1, dtype=torch.float64), "float dtype"),
        (K.EDGE_ATTR, torch.zeros(1, 3, 2), "must have shape"),
        (K.DEMO_NEXT, torch.tensor([[2, 0, -1]]), "no edge joins"),  # 1 -> 0 is not an edge
        (K.DEMO_NEXT, torch.tensor([[2, 2, 0]]), "no edge joins"),
        (K.DEMO_NEXT, torch.tensor([[-2, 2, -1]]), "no edge joins"),
        (K.DEMO_NEXT, torch.tensor([[2.0, 2.0, -1.0]]), "long tensor"),
    ]:
        bad = g.clone()
        bad.set(key, value)
        with pytest.raises((ValueError, TypeError), match=match) as err:
            tg.graphs.check_graph_batch(bad)
        assert repr(key) in str(err.value), (key, err.value)


def test_from_edge_list_checks_and_merges_the_per_edge_arrays():
    # undirected: both directions carry the edge's expert cost and features
    g = tg.graphs.from_edge_list([[0, 1]], cost=[1.0], goal=1, directed=False, expert_cost=[4.0],
                                 edge_attr=[[1.0, 2.0]])
    assert g.get(K.EXPERT_COST)[0].tolist() == [[4.0], [4.0]]
    assert g.get(K.EDGE_ATTR)[0].tolist() == [[[1.0, 2.0]], [[1.0, 2.0]]]
    # duplicates keep the copy of minimum given cost, the first listed among equal costs; self-loops go
    d = tg.graphs.from_edge_list([[0, 1], [0, 1], [0, 1], [1, 1]], cost=[2.0, 1.0, 1.0, 0.0], goal=1,
                                 expert_cost=[10.0, 20.0, 30.0, 40.0], edge_attr=[[1.0], [2.0], [3.0], [4.0]])
    assert d.get(K.EXPERT_COST)[0, 0].tolist() == [20.0] and d.get(K.EDGE_ATTR)[0, 0].tolist() == [[2.0]]
    for kw, match in [
        ({"expert_cost": [1.0, 2.0]}, "expert_cost must have one entry per edge"),
        ({"expert_cost": [-1.0]}, "expert_cost holds a negative value -1.0"),
        ({"expert_cost": [float("nan")]}, r"expert_cost holds NaN or inf \(nan"),
        ({"x": np.zeros((3, 1))}, r"x must have shape \[N, F\]"),
        ({"x": [[np.inf], [0.0]]}, "x holds NaN or inf"),
        ({"edge_attr": np.zeros((2, 1))}, r"edge_attr must have shape \[E, F\]"),
    ]:
        with pytest.raises(ValueError, match=match):
            tg.graphs.from_edge_list([[0, 1]], cost=[1.0], goal=1, **kw)


def test_networkx_round_trip_with_an_osmnx_style_travel_time():
    G = nx.MultiDiGraph()
    for n, (xy, elev) in {"a": ((0.0, 0.0), 1.0), "b": ((1.0, 0.0), 2.0), "c": ((1.0, 1.0), 3.0)}.items():
        G.add_node(n, pos=xy, elevation=elev, kind=(elev, -elev))
    G.add_edge("a", "b", length=1.0, travel_time=10.0, lanes=2.0)
    G.add_edge("a", "b", length=3.0, travel_time=1.0, lanes=1.0)  # a parallel, longer road: merged away
    G.add_edge("b", "c", length=1.0, travel_time=20.0, lanes=3.0)
    G.add_edge("a", "c", length=1.5, travel_time=60.0, lanes=1.0)
    g = tg.graphs.from_networkx(G, goal="c", weight="length", expert_cost="travel_time", x=["elevation"],
                                edge_attr="lanes")
    assert g.get(K.EDGE_COST)[0, 0].tolist() == [1.0, 1.5]
    assert g.get(K.EXPERT_COST)[0, 0].tolist() == [10.0, 60.0]  # the kept copy's travel time
    assert g.get(K.EDGE_ATTR)[0, 0].tolist() == [[2.0], [1.0]]
    assert g.get(K.NODE_X)[0].tolist() == [[1.0], [2.0], [3.0]]
    assert tg.graphs.shortest_path(g, 0) == [0, 1, 2]  # 30 s through b beats 60 s direct
    two = tg.graphs.from_networkx(G, goal="c", weight="length", x="kind")
    assert two.get(K.NODE_X)[0, 1].tolist() == [2.0, -2.0] and K.EXPERT_COST not in two.keys(True)
    g = tg.graphs.from_paths(g, [[0, 1, 2]])
    H = tg.graphs.to_networkx(g)
    assert H.edges[0, 1]["expert_cost"] == 10.0 and H.edges[0, 1]["edge_attr"] == (2.0,)
    assert H.nodes[1]["x"] == (2.0,) and H.nodes[0]["demo_next"] == 1 and "demo_next" not in H.nodes[2]
    back = tg.graphs.from_networkx(H, goal=2, weight="weight", expert_cost="expert_cost", x="x", edge_attr="edge_attr")
    for key in (K.EDGE_COST, K.EXPERT_COST, K.EDGE_ATTR, K.NODE_X, K.NBR, K.NBR_MASK):
        assert torch.equal(back.get(key), g.get(key)), key


def test_networkx_errors_name_the_attribute():
    G = nx.path_graph(3)
    nx.set_edge_attributes(G, {(0, 1): 1.0}, "travel_time")
    with pytest.raises(ValueError, match="has no 'travel_time' attribute"):
        tg.graphs.from_networkx(G, goal=2, pos={i: (float(i),) for i in range(3)}, expert_cost="travel_time")
    nx.set_edge_attributes(G, {(1, 2): "slow"}, "travel_time")
    with pytest.raises(ValueError, match="expected a number"):
        tg.graphs.from_networkx(G, goal=2, pos={i: (float(i),) for i in range(3)}, expert_cost="travel_time")
    nx.set_edge_attributes(G, {(1, 2): -1.0}, "travel_time")
    with pytest.raises(ValueError, match="expert_cost"):
        tg.graphs.from_networkx(G, goal=2, pos={i: (float(i),) for i in range(3)}, expert_cost="travel_time")
    with pytest.raises(ValueError, match="node 0 has no 'elevation' attribute \(x='elevation'\)"):
        tg.graphs.from_networkx(G, goal=2, pos={i: (float(i),) for i in range(3)}, x="elevation")
    with pytest.raises(TypeError, match="expert_cost must be an edge attribute name"):
        tg.graphs.from_networkx(G, goal=2, pos={i: (float(i),) for i in range(3)}, expert_cost=3)


@pytest.mark.skipif(not tg.graphs.HAS_PYG, reason="needs torch_geometric")
def test_pyg_round_trip_of_features_and_the_hidden_cost():
    g1 = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 2.0], goal=2, expert_cost=[3.0, 4.0],
                                  x=[[1.0], [2.0], [3.0]], edge_attr=[[1.0, 0.0], [0.0, 1.0]], directed=False)
    g2 = tg.graphs.from_edge_list([[0, 1]], cost=[5.0], goal=1, expert_cost=[6.0], x=[[7.0], [8.0]],
                                  edge_attr=[[2.0, 2.0]])
    gb = tg.graphs.stack([tg.graphs.from_paths(g1, [[0, 1, 2]]), tg.graphs.from_paths(g2, [[0, 1]])])
    gb = tg.graphs.pad(gb, 4, 3)  # the padding is dropped in the Data and restored by stack
    data = tg.graphs.to_pyg(gb)
    assert data.demo_next.tolist() == [1, 2, -1, 1, -1]
    assert data.x.shape == (5, 1) and data.edge_attr.shape == (5, 2) and data.expert_cost.tolist()[:2] == [3.0, 3.0]
    assert data.edge_weight.tolist() == [1.0, 1.0, 2.0, 2.0, 5.0]
    back = tg.graphs.from_pyg(data)
    gb = tg.graphs.trim(gb)
    for key in (K.EDGE_COST, K.EXPERT_COST, K.EDGE_ATTR, K.NODE_X, K.NBR, K.NBR_MASK, K.GOAL, K.DEMO_NEXT, K.DEMO_MASK):
        assert torch.equal(back.get(key), gb.get(key)), key
    data.demo_next[0] = 2  # 0 -> 2 is not an edge
    with pytest.raises(ValueError, match=r"data\[0\].*\('demo', 'next'\)"):
        tg.graphs.from_pyg(data)
    plain = tg.graphs.from_pyg(tg.graphs.to_pyg(tg.graphs.stack([_triangle()])))  # as before: edge_attr = cost
    assert set(plain.keys(True, True)) == set(_triangle().keys(True, True))
