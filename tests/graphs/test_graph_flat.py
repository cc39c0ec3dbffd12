"""The flat (nodes/edges/graphs) view and PyG conversion round-trip the padded layout."""
import networkx as nx
import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K


def _batch():
    G1 = nx.connected_watts_strogatz_graph(7, 4, 0.3, seed=0)
    nx.set_node_attributes(G1, {i: (float(i), float(i % 3)) for i in G1}, "pos")
    G2 = nx.path_graph(4)
    nx.set_node_attributes(G2, {i: (0.0, float(i)) for i in G2}, "pos")
    gb = tg.graphs.stack([tg.graphs.from_networkx(G1, goal=3), tg.graphs.from_networkx(G2, goal=0)])
    gb = tg.graphs.with_expert(gb)
    gb.set(K.DEMO_MASK, torch.zeros(2, 7, dtype=torch.bool))
    gb.get(K.DEMO_MASK)[1, 2] = True
    return gb


def test_flat_round_trip_is_exact():
    gb = _batch()
    flat = tg.graphs.to_flat(gb)
    assert flat["ptr"].tolist() == [0, 7, 11]
    assert flat["nodes"].batch_size == torch.Size([11])
    E = int(gb.get(K.NBR_MASK).sum())
    assert flat["edge_index"].shape == (2, E) and flat["edges"].batch_size == torch.Size([E])
    back = tg.graphs.from_flat(flat)
    assert set(back.keys(True, True)) == set(gb.keys(True, True))
    assert (back == gb).all()


def test_flat_edges_are_global_and_match_networkx():
    gb = _batch()
    flat = tg.graphs.to_flat(gb)
    src, dst = flat["edge_index"]
    assert (flat["nodes", "batch"][src] == flat["nodes", "batch"][dst]).all()
    second = src >= 7
    got = sorted(zip((src[second] - 7).tolist(), (dst[second] - 7).tolist()))
    assert got == sorted(nx.DiGraph(nx.path_graph(4)).edges)


def test_from_flat_without_slot_and_index_fills_slots_in_order():
    gb = _batch()
    flat = tg.graphs.to_flat(gb)
    flat = flat.exclude(("edges", "slot"), ("nodes", "index"))
    back = tg.graphs.from_flat(flat, num_nodes=9, num_slots=5)
    assert back.get(K.NBR).shape == (2, 9, 5)
    assert torch.equal(tg.graphs.cost_to_go(back)[:, :7], tg.graphs.cost_to_go(gb))


def test_from_flat_rejects_edges_between_graphs():
    flat = tg.graphs.to_flat(_batch())
    flat["edge_index"][1, 0] = 10
    with pytest.raises(ValueError, match="between two different graphs"):
        tg.graphs.from_flat(flat)


pyg = pytest.importorskip("torch_geometric")


def test_pyg_round_trip():
    gb = _batch()
    data = tg.graphs.to_pyg(gb)
    assert data.num_graphs == 2
    assert data.edge_index.shape[1] == int(gb.get(K.NBR_MASK).sum())
    assert data.goal.tolist() == [3, 0]
    assert torch.equal(data.dist, tg.graphs.to_flat(gb)["nodes", "expert", "dist"])
    back = tg.graphs.from_pyg(data, with_expert=True)
    for key in (K.POS, K.NODE_MASK, K.NBR, K.NBR_MASK, K.EDGE_COST, K.GOAL, K.EXPERT_DIST, K.EXPERT_ACTION):
        assert torch.equal(back.get(key), gb.get(key)), key


def test_from_pyg_needs_a_goal():
    from torch_geometric.data import Data

    d = Data(pos=torch.zeros(2, 2), edge_index=torch.tensor([[0], [1]]))
    with pytest.raises(ValueError, match="has no 'goal' attribute"):
        tg.graphs.from_pyg(d)
    with pytest.raises(TypeError, match="must be a torch_geometric Data or Batch"):
        tg.graphs.from_pyg({"edge_index": 1})
