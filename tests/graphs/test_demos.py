"""Recorded routes as ("demo", "next") labels: tg.graphs.from_paths and demo_slots."""
from __future__ import annotations

import networkx as nx
import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K


def _grid():
    """A 2 x 3 grid, 4-connected, nodes named by (row, col); goal (0, 2)."""
    G = nx.grid_2d_graph(2, 3)
    nx.set_edge_attributes(G, 1.0, "weight")
    return G


def test_routes_on_a_networkx_graph_become_next_node_labels():
    G = _grid()
    nodes = list(G.nodes)  # (0,0) (0,1) (0,2) (1,0) (1,1) (1,2)
    g = tg.graphs.from_paths(G, [[(1, 0), (1, 1), (1, 2), (0, 2)], [(0, 0), (0, 1), (0, 2)]], pos=None)
    idx = {n: i for i, n in enumerate(nodes)}
    want = [-1] * 6
    for a, b in [((1, 0), (1, 1)), ((1, 1), (1, 2)), ((1, 2), (0, 2)), ((0, 0), (0, 1)), ((0, 1), (0, 2))]:
        want[idx[a]] = idx[b]
    assert g.get(K.DEMO_NEXT).tolist() == [want]
    assert g.get(K.DEMO_MASK).tolist() == [[w >= 0 for w in want]]
    assert int(g.get(K.GOAL)) == idx[(0, 2)]
    tg.graphs.check_graph_batch(g)  # every label is joined by an edge
    slots = tg.graphs.demo_slots(g)
    nbr = g.get(K.NBR)[0]
    for i, w in enumerate(want):
        assert (int(nbr[i, slots[0, i]]) == w) if w >= 0 else int(slots[0, i]) == -1


def test_conflicting_next_nodes_go_to_the_most_frequent_then_the_latest():
    g = tg.graphs.from_edge_list([[0, 1], [0, 2], [1, 3], [2, 3], [0, 3]], cost=[1.0] * 5, goal=3)
    via1, via2, direct = [0, 1, 3], [0, 2, 3], [0, 3]
    assert int(tg.graphs.from_paths(g, [via1, via2])[K.DEMO_NEXT][0, 0]) == 2  # one each: the latest
    assert int(tg.graphs.from_paths(g, [via2, via1])[K.DEMO_NEXT][0, 0]) == 1
    assert int(tg.graphs.from_paths(g, [via1, via1, via2, direct])[K.DEMO_NEXT][0, 0]) == 1  # most frequent
    # a route that loops through a node votes twice there, the later move last
    loop = tg.graphs.from_edge_list([[0, 1], [1, 0], [0, 2]], cost=[1.0] * 3, goal=2)
    assert tg.graphs.from_paths(loop, [[0, 1, 0, 2]])[K.DEMO_NEXT].tolist() == [[2, 0, -1]]


def test_a_batch_takes_one_list_of_routes_per_graph():
    g1 = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 1.0], goal=2)
    g2 = tg.graphs.from_edge_list([[1, 0]], cost=[1.0], goal=0)
    gb = tg.graphs.stack([g1, g2])
    out = tg.graphs.from_paths(gb, [[[0, 1, 2]], [[1, 0], [0]]])
    assert out.get(K.DEMO_NEXT).tolist() == [[1, 2, -1], [-1, 0, -1]]
    assert K.DEMO_NEXT not in gb.keys(True)  # the input is not modified
    with pytest.raises(ValueError, match="one list of routes per graph"):
        tg.graphs.from_paths(gb, [[[0, 1, 2]]])
    one = tg.graphs.from_paths(g1[0], [torch.tensor([1, 2])])  # a single graph, a tensor route
    assert one.get(K.DEMO_NEXT).tolist() == [[-1, 2, -1]]


@pytest.mark.parametrize(
    "paths, match",
    [
        ([[0, 2]], r"paths\[0\] leaves the graph: 0 -> 2"),
        ([[0, 1]], r"paths\[0\] ends at 1, not at the goal"),
        ([[0, 7, 2]], r"paths\[0\]\[1\] = 7 is not a node"),
        ([[0, 1, 2], ["a", 2]], r"paths\[1\]\[0\] = 'a' is not a node"),
        ([[0, 1, 2], []], r"paths\[1\] is empty"),
        ([[2, 1, 2]], r"passes the goal"),
    ],
)
def test_bad_routes_are_clear_errors(paths, match):
    g = tg.graphs.from_edge_list([[0, 1], [1, 2], [2, 1]], cost=[1.0] * 3, goal=2)
    with pytest.raises(ValueError, match=match):
        tg.graphs.from_paths(g, paths)


def test_bad_arguments_are_clear_errors():
    G = _grid()
    with pytest.raises(ValueError, match="end at different nodes"):
        tg.graphs.from_paths(G, [[(0, 0), (0, 1)], [(1, 0), (1, 1)]], pos=None)
    with pytest.raises(ValueError, match=r"paths\[0\] ends at \(0, 1\)"):
        tg.graphs.from_paths(G, [[(0, 0), (0, 1)]], goal=(0, 2), pos=None)
    with pytest.raises(ValueError, match=r"= \(5, 5\) is not a node"):
        tg.graphs.from_paths(G, [[(5, 5), (0, 2)]], pos=None)
    with pytest.raises(TypeError, match="paths must be a sequence of routes"):
        tg.graphs.from_paths(G, "abc")
    with pytest.raises(TypeError, match="graph must be a networkx graph or a graph batch"):
        tg.graphs.from_paths([[0, 1]], [[0, 1]])
    g = tg.graphs.from_edge_list([[0, 1]], cost=[1.0], goal=1)
    with pytest.raises(TypeError, match="goal= and conversion keywords"):
        tg.graphs.from_paths(g, [[0, 1]], goal=1)
