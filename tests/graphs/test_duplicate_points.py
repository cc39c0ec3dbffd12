"""Duplicate points and zero-length edges are accepted by every builder and planned through (design.md)."""
from __future__ import annotations

import networkx as nx
import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K

# 0 - 1 = 2 - 3 with 1 and 2 at one point (a zero-length edge), plus 0 - 2 and 1 - 3: every move of 1, 2 ties
POS = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 0.0]]
EDGES = [[0, 1], [1, 2], [1, 3], [2, 3], [0, 2]]


def _edge_list():
    return tg.graphs.from_edge_list(EDGES, pos=POS, goal=3, directed=False)


def _networkx():
    G = nx.Graph()
    G.add_nodes_from((i, {"pos": tuple(p)}) for i, p in enumerate(POS))
    G.add_edges_from(map(tuple, EDGES))
    return tg.graphs.from_networkx(G, goal=3, weight=None)


def _pyg():
    from torch_geometric.data import Data

    ei = torch.tensor(EDGES + [e[::-1] for e in EDGES]).t()
    return tg.graphs.from_pyg(Data(pos=torch.tensor(POS), edge_index=ei), goal=3)


@pytest.mark.parametrize("build", [_edge_list, _networkx, _pyg])
def test_duplicate_points_are_kept_and_planned_through(build):
    if build is _pyg and not tg.graphs.HAS_PYG:
        pytest.skip("torch_geometric is not installed")
    gb = tg.graphs.with_expert(build())
    nbr, mask, cost = gb.get(K.NBR)[0], gb.get(K.NBR_MASK)[0], gb.get(K.EDGE_COST)[0]
    zero = {(i, int(nbr[i, k])) for i in range(4) for k in range(nbr.shape[1]) if mask[i, k] and cost[i, k] == 0}
    assert zero == {(1, 2), (2, 1)}  # the zero-length edge, both directions, and nothing else
    assert gb.get(K.EXPERT_DIST)[0].tolist() == [2.0, 1.0, 1.0, 0.0]
    assert gb.get(K.EXPERT_OPTIMAL)[0, 1].sum() == 2 and gb.get(K.EXPERT_OPTIMAL)[0, 2].sum() == 2  # the ties
    assert tg.graphs.shortest_path(gb, 0)[-1] == 3 and len(tg.graphs.shortest_path(gb, 1)) == 2
    for net in (tg.modules.BellmanGrMPN(), tg.load_pretrained("grmpn-bf-general")):
        m = tg.metrics.evaluate(net, gb, threshold=0.1, steps="auto")
        assert m["succ"] == 1.0 and m["loops"] == 0.0 and m["acc"] == 1.0, m
