import math

import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.report.analysis import accuracy_by_hops, neighbour_gaps


def _path(n=8):
    return tg.graphs.from_edge_list([[i, i + 1] for i in range(n - 1)], cost=[1.0] * (n - 1), goal=n - 1)


def test_hop_bands_cover_every_counted_node_and_a_perfect_planner_scores_one():
    g = _path(8)  # nodes 0..6 are 7..1 hops from the goal
    values = -torch.tensor([[7.0, 6, 5, 4, 3, 2, 1, 0]])  # the true negated cost-to-go
    bands = accuracy_by_hops(values, g, edges=[2, 5])
    assert [(b["lo"], b["hi"]) for b in bands] == [(1, 2), (3, 5), (6, math.inf)]
    assert [round(b["fraction"] * 7) for b in bands] == [2, 3, 2]
    assert all(b["acc"] == 1.0 for b in bands)
    with pytest.raises(ValueError, match="edges"):
        accuracy_by_hops(values, g, edges=[5, 2])


def test_a_chain_has_no_runner_up_moves():
    out = neighbour_gaps(_path(5), [0.5])
    assert out == {"out_degree": 1.0, "within_0.5": 0.0}
