"""Every malformed input gives a clear error naming the argument (issue 2, "Must show")."""
import math

import networkx as nx
import numpy as np
import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K


def _good():
    return tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 2.0], goal=2)


def test_no_nodes_builder():
    with pytest.raises(ValueError, match="has no nodes"):
        tg.graphs.from_edge_list(np.zeros((0, 2), dtype=np.int64), num_nodes=0, cost=[])


def test_no_nodes_networkx():
    with pytest.raises(ValueError, match="G has no nodes"):
        tg.graphs.from_networkx(nx.DiGraph(), goal=0)


def test_no_nodes_batch():
    g = _good()
    empty = g.empty(recurse=True)
    empty.set(K.POS, torch.zeros(1, 0, 1))
    for key in (K.NODE_MASK, K.NBR, K.NBR_MASK, K.EDGE_COST, K.GOAL):
        empty.set(key, g.get(key))
    with pytest.raises(ValueError, match=r"has no nodes \(N == 0\)"):
        tg.graphs.check_graph_batch(empty, "gb")


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_nonfinite_positions(bad):
    with pytest.raises(ValueError, match="pos holds NaN or inf"):
        tg.graphs.from_edge_list([[0, 1]], pos=[[0.0, 0.0], [bad, 1.0]])
    g = tg.graphs.from_edge_list([[0, 1]], pos=[[0.0, 0.0], [1.0, 1.0]], goal=1)
    g.get(K.POS)[0, 1, 0] = bad
    with pytest.raises(ValueError, match=r"gb\[\('graph','pos'\)\] holds NaN or inf at a real node"):
        tg.graphs.check_graph_batch(g, "gb")


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_nonfinite_costs(bad):
    with pytest.raises(ValueError, match="cost holds NaN or inf"):
        tg.graphs.from_edge_list([[0, 1]], cost=[bad])
    g = _good()
    g.get(K.EDGE_COST)[0, 0, 0] = bad
    with pytest.raises(ValueError, match=r"gb\[\('graph','edge_cost'\)\] holds NaN or inf on a real edge"):
        tg.graphs.check_graph_batch(g, "gb")


def test_negative_cost():
    with pytest.raises(ValueError, match="cost holds a negative value"):
        tg.graphs.from_edge_list([[0, 1]], cost=[-1.0])
    g = _good()
    g.get(K.EDGE_COST)[0, 0, 0] = -0.5
    with pytest.raises(ValueError, match="holds a negative cost"):
        tg.graphs.check_graph_batch(g, "gb")


def test_goal_out_of_range():
    with pytest.raises(ValueError, match=r"goal=5 is outside \[0, 3\)"):
        tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 1.0], goal=5)
    g = _good()
    g.set(K.GOAL, torch.tensor([7]))
    with pytest.raises(ValueError, match=r"gb\['goal'\] holds a node index outside \[0, 3\)"):
        tg.graphs.check_graph_batch(g, "gb")


def test_goal_on_padded_node():
    g = tg.graphs.pad(_good(), 4, 1)
    g.set(K.GOAL, torch.tensor([3]))
    with pytest.raises(ValueError, match="points to a padded node"):
        tg.graphs.check_graph_batch(g, "gb")


def test_edge_endpoint_out_of_range():
    with pytest.raises(ValueError, match=r"edges hold a node index outside \[0, 2\)"):
        tg.graphs.from_edge_list([[0, 2]], num_nodes=2, cost=[1.0])
    g = _good()
    g.get(K.NBR)[0, 0, 0] = 9
    with pytest.raises(ValueError, match=r"gb\[\('graph','nbr'\)\] holds a node index outside \[0, 3\)"):
        tg.graphs.check_graph_batch(g, "gb")


def test_edge_into_padded_node():
    g = tg.graphs.pad(_good(), 4, 1)
    g.get(K.NBR)[0, 0, 0] = 3
    with pytest.raises(ValueError, match="marks an edge into a padded node"):
        tg.graphs.check_graph_batch(g, "gb")


def test_mismatched_shapes():
    with pytest.raises(ValueError, match=r"cost must have one entry per edge \(2\), got 1"):
        tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0])
    with pytest.raises(ValueError, match="pos has 2 rows but num_nodes is 3"):
        tg.graphs.from_edge_list([[0, 1]], num_nodes=3, pos=[[0.0], [1.0]])
    with pytest.raises(ValueError, match=r"edges must have shape \[E, 2\]"):
        tg.graphs.from_edge_list([[0, 1, 2]], cost=[1.0])
    g = _good()
    g2 = g.clone()
    g2.del_(K.NBR_MASK)
    g2.set(K.NBR_MASK, torch.ones(1, 3, 2, dtype=torch.bool))
    with pytest.raises(ValueError, match=r"gb\[\('graph','nbr_mask'\)\] must be a bool tensor of shape \[1, 3, 1\]"):
        tg.graphs.check_graph_batch(g2, "gb")


def test_mismatched_dtypes():
    g = _good()
    g.set(K.NBR, g.get(K.NBR).float())
    with pytest.raises(TypeError, match=r"gb\[\('graph','nbr'\)\] must be a long tensor"):
        tg.graphs.check_graph_batch(g, "gb")
    g = _good()
    g.set(K.EDGE_COST, g.get(K.EDGE_COST).double())
    with pytest.raises(TypeError, match="expected the same float dtype"):
        tg.graphs.check_graph_batch(g, "gb")
    with pytest.raises(TypeError, match="edges must hold integer node indices"):
        tg.graphs.from_edge_list([[0.5, 1.0]], cost=[1.0])
    with pytest.raises(TypeError, match="td must be a TensorDict graph batch"):
        tg.graphs.check_graph_batch({"graph": 1}, "td")


def test_mismatched_label_shape():
    g = tg.graphs.with_expert(_good())
    g.set(K.EXPERT_ACTION, g.get(K.EXPERT_ACTION).int())
    with pytest.raises(TypeError, match=r"\('expert', 'action'\).*must have dtype torch.int64"):
        tg.graphs.check_graph_batch(g, "gb")


def test_more_neighbours_than_k():
    with pytest.raises(ValueError, match="max_degree=1 but node 0 has 2 out-neighbours"):
        tg.graphs.from_edge_list([[0, 1], [0, 2]], cost=[1.0, 1.0], max_degree=1)


def test_duplicate_edges_merged_with_min_cost():
    g = tg.graphs.from_edge_list([[0, 1], [0, 1], [0, 1]], cost=[3.0, 1.5, 2.0], goal=1)
    assert g.get(K.NBR_MASK)[0].sum() == 1
    assert g.get(K.EDGE_COST)[0, 0, 0] == 1.5
    M = nx.MultiDiGraph()
    M.add_edge(0, 1, weight=4.0)
    M.add_edge(0, 1, weight=2.5)
    assert tg.graphs.from_networkx(M, goal=1, pos=None).get(K.EDGE_COST)[0, 0, 0] == 2.5


def test_self_loops_dropped():
    g = tg.graphs.from_edge_list([[0, 0], [0, 1], [1, 1]], cost=[1.0, 2.0, 3.0], goal=1)
    assert g.get(K.NBR_MASK)[0].tolist() == [[True], [False]]
    assert g.get(K.NBR)[0, 0, 0] == 1


def test_unreachable_goal_is_allowed():
    g = tg.graphs.with_expert(tg.graphs.from_edge_list([[1, 0]], num_nodes=3, cost=[1.0], goal=0))
    assert g.get(K.EXPERT_DIST)[0].tolist() == [0.0, 1.0, math.inf]
    assert g.get(K.EXPERT_ACTION)[0].tolist() == [-1, 0, -1]
    assert tg.graphs.shortest_path(g, 2) is None
