import math

import numpy as np
import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.report.experiments.analysis import (accuracy_by_gap, accuracy_by_hops, accuracy_under_scaling,
                                                       hop_profile, neighbour_gaps)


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


def test_hop_profile_counts_hops_along_the_optimal_path_not_the_fewest():
    # 0 -> 3 directly costs 10; the optimal path 0 -> 1 -> 2 -> 3 costs 3, so node 0 is 3 hops out
    g = tg.graphs.with_expert(tg.graphs.from_edge_list([[0, 1], [1, 2], [2, 3], [0, 3]], cost=[1.0, 1.0, 1.0, 10.0],
                                                       goal=3))
    assert hop_profile(g, [1, 2, 3]) == {"max_hops": 3.0, "beyond_1": 2 / 3, "beyond_2": 1 / 3, "beyond_3": 0.0}
    assert hop_profile(tg.graphs.with_expert(_path(8)), [5])["beyond_5"] == 2 / 7


def test_a_chain_has_no_runner_up_moves():
    out = neighbour_gaps(_path(5), [0.5])
    assert out == {"out_degree": 1.0, "mean_edge_cost": 1.0, "within_0.5": 0.0}


def _graphs(kind, num_nodes, n=4):
    from torchrl_grmpn.data.collate import collate
    from torchrl_grmpn.domains.irregular import irregular

    return collate([irregular(np.random.default_rng(i), num_nodes=num_nodes, kind=kind) for i in range(n)])


def test_value_readout_ceiling_is_one_on_unit_costs_and_below_one_on_dense_euclidean_graphs():
    from torchrl_grmpn.graphs.expert import cost_to_go
    from torchrl_grmpn.metrics import optimal_moves
    from torchrl_grmpn.report.experiments.analysis import value_readout_ceiling

    assert value_readout_ceiling(_path(6)) == 1.0
    dense = _graphs("dense", 60)
    assert value_readout_ceiling(dense) < 0.8
    # a Q readout fed the exact values, -(c_sj + d(j)), is right everywhere on the same graphs
    nbr = dense["graph", "nbr"]
    q = -(dense["graph", "edge_cost"] + cost_to_go(dense).gather(1, nbr.flatten(1)).view(nbr.shape))
    hit, counted = optimal_moves(q.masked_fill(~dense["graph", "nbr_mask"], -math.inf), dense)
    assert bool(hit[counted].all())


def test_scaling_exposes_a_planner_that_reads_absolute_costs_and_rejects_bad_factors():
    g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 3.0], goal=2)
    g["graph", "pos"] = torch.tensor([[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]])
    # a planner that reads absolute costs: right at scale 1, wrong once the edges are 10x longer
    def cost_threshold(td):
        first = td["graph", "edge_cost"][..., 0]  # cost of each node's first out-edge
        return td.set("value", torch.where(first < 2.0, 1.0, -1.0) * torch.tensor([0.0, 1.0, 0.0]))
    acc = accuracy_under_scaling(cost_threshold, g, [1.0, 10.0])
    assert acc[1.0] == 1.0 and acc[10.0] < 1.0
    with pytest.raises(ValueError, match="factors"):
        accuracy_under_scaling(cost_threshold, g, [0.0])


def test_gap_bands_cover_every_counted_node_and_separate_near_ties():
    g = tg.graphs.stack([_path(5), tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 2.01], goal=2)])
    exact = -tg.graphs.cost_to_go(g)  # a value readout of the exact cost-to-go
    bands = accuracy_by_gap(exact, g, [0.01, 0.1])
    assert sum(b["fraction"] for b in bands) == pytest.approx(1.0)
    # the near-tie node (2.01 against 2) is the only one in the first band, and the value readout misses it
    assert bands[0]["fraction"] == pytest.approx(1 / 6) and bands[0]["acc"] == 0.0
    assert math.isnan(bands[1]["acc"]) and bands[2]["acc"] == 1.0
    with pytest.raises(ValueError, match="edges"):
        accuracy_by_gap(exact, g, [0.1, 0.01])
