"""Planners that read observed node and edge features: what enters, what it changes, and clear errors."""
from __future__ import annotations

import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules.features import feature_edge_inputs, parse_feature_inputs
from torchrl_grmpn.modules.ops import flat_index

from tests.fuzzing import permute_nodes
from tests.modules.conftest import random_batch


def _with_features(gb, seed: int, width: int = 2):
    g = torch.Generator().manual_seed(seed)
    gb = gb.clone()
    gb.set(K.NODE_X, torch.randn(*gb.get(K.NODE_MASK).shape, width, generator=g))
    return gb


PLANNERS = {
    "bf-node": lambda: tg.modules.BellmanGrMPN(node_features=2, cost_init="random"),
    "bf-rate": lambda: tg.modules.BellmanGrMPN(node_features=2, feature_inputs="rate", cost_init="random"),
    "bf-perception": lambda: tg.modules.BellmanGrMPN(node_features=2, feature_inputs="node+diff+rate",
                                                     perception_layers=2, cost_init="random"),
    "bf-attention-scan": lambda: tg.modules.BellmanGrMPN(node_features=2, feature_inputs="node+scan",
                                                         perception_layers=2, perception="attention",
                                                         cost_init="random"),
    "bf-message": lambda: tg.modules.BellmanGrMPN(node_features=2, feature_inputs="node+diff", perception_layers=2,
                                                  perception="message", cost_init="random"),
    "gat": lambda: tg.modules.GrMPN("gat", steps=5, node_features=2, feature_inputs="node+rate"),
    "gn": lambda: tg.modules.GrMPN("gn", steps=5, node_features=2, feature_inputs="node+diff", aggregate="max"),
}


@pytest.mark.parametrize("name", list(PLANNERS))
def test_a_feature_planner_reads_x_and_stays_permutation_equivariant(name):
    torch.manual_seed(0)
    net = PLANNERS[name]()
    assert K.NODE_X in net.in_keys
    gb = _with_features(random_batch(0, 3), 0)
    with torch.no_grad():
        out = net(gb.clone())["logits"]
        other = gb.clone()
        other.set(K.NODE_X, gb.get(K.NODE_X) + torch.randn_like(gb.get(K.NODE_X)))
        assert not torch.allclose(net(other)["logits"], out)  # the features matter ...
        permuted, sigma, tau = permute_nodes(gb, seed=1)
        moved = net(permuted)["logits"]
    B, N, Kk = gb.get(K.NBR).shape  # ... and the plan does not depend on the order of the nodes or slots
    torch.testing.assert_close(moved, out[:, sigma].gather(2, tau.expand(B, N, Kk)), atol=1e-5, rtol=1e-5)


def test_attention_perception_listens_to_the_neighbours_that_look_alike_and_refuses_unknown_modes():
    from torchrl_grmpn.modules.features import Perception

    torch.manual_seed(0)
    nbr = torch.tensor([[[1, 2], [0, 0], [0, 0]]])
    mask = torch.tensor([[[True, True], [True, False], [True, False]]])
    p = Perception(4, layers=1, aggregate="attention")
    h = torch.randn(1, 3, 4)
    out = p(h, nbr, mask, flat_index(nbr))
    other = h.clone()
    other[0, 0] += 1.0  # node 0's own encoding changes whom it listens to, node 1 and 2 have one neighbour only
    assert out.shape == (1, 3, 4) and not torch.allclose(p(other, nbr, mask, flat_index(nbr))[0, 0], out[0, 0])
    lonely = torch.zeros_like(mask)  # no neighbours: nothing is pooled, no NaN
    assert torch.isfinite(p(h, nbr, lonely, flat_index(nbr))).all()
    with pytest.raises(ValueError, match="aggregate"):
        Perception(4, layers=1, aggregate="max")


def test_message_perception_reads_each_edge_s_inputs_and_asks_for_them():
    from torchrl_grmpn.modules.features import Perception

    torch.manual_seed(0)
    nbr = torch.tensor([[[1, 2], [0, 0], [0, 0]]])
    mask = torch.tensor([[[True, True], [True, False], [True, False]]])
    p = Perception(4, layers=1, aggregate="message", edge_dim=2)
    h, edge = torch.randn(1, 3, 4), torch.randn(1, 3, 2, 2)
    out = p(h, nbr, mask, flat_index(nbr), edge)
    changed = edge.clone()
    changed[0, 0, 1] += 1.0  # the edge 0 -> 2 looks different: only node 0's embedding moves
    moved = p(h, nbr, mask, flat_index(nbr), changed)
    assert not torch.allclose(moved[0, 0], out[0, 0]) and torch.equal(moved[0, 1:], out[0, 1:])
    padded = edge.clone()
    padded[0, 1, 1] = 1e3  # an empty slot's inputs are never read
    assert torch.equal(p(h, nbr, mask, flat_index(nbr), padded), out)
    with pytest.raises(ValueError, match=r"edge inputs of shape \[1, 3, 2, 2\]"):
        p(h, nbr, mask, flat_index(nbr))


def test_rate_is_the_change_per_unit_of_given_cost():
    x = torch.tensor([[[0.0], [3.0], [1.0]]])
    nbr = torch.tensor([[[1, 2], [0, 0], [0, 0]]])
    cost = torch.tensor([[[2.0, 0.0], [2.0, 0.0], [4.0, 0.0]]])
    rate = feature_edge_inputs(parse_feature_inputs("rate"), x, None, cost, torch.tensor([2.0]), flat_index(nbr))
    assert rate[0, 0, 0].item() == 1.5 and rate[0, 2, 0].item() == -0.25
    assert torch.isfinite(rate).all()  # a zero-cost slot divides by 1e-3 of the mean edge cost, not by zero


@pytest.mark.parametrize("name", ["bf-node", "gat"])
def test_feature_planners_refuse_missing_or_misshapen_features(name):
    net = PLANNERS[name]()
    gb = random_batch(0, 2)
    with pytest.raises(KeyError):
        net(gb.clone())
    bad = _with_features(gb, 0, width=3)
    with pytest.raises(ValueError, match=r"\('graph', 'x'\).*node_features"):
        net(bad)
    with pytest.raises(ValueError, match="feature_inputs"):
        tg.modules.BellmanGrMPN(node_features=1, feature_inputs="node+slope")
    with pytest.raises(ValueError, match="perception_layers"):
        tg.modules.BellmanGrMPN(perception_layers=-1)


def test_planners_without_features_keep_their_keys_and_weights():
    for net in (tg.modules.BellmanGrMPN(), tg.modules.GrMPN()):
        assert K.NODE_X not in net.in_keys and K.EDGE_ATTR not in net.in_keys
    assert not any("perception" in name for name, _ in tg.modules.BellmanGrMPN().named_parameters())
    for name in tg.list_pretrained():  # shipped checkpoints load; those that read no features read no x
        net = tg.load_pretrained(name)
        assert (K.NODE_X in net.in_keys) == bool(getattr(net.module, "node_features", 0))


def test_scan_features_turn_with_the_scene():
    """``"scan"``: a scene turned by a multiple of the rays' spacing, its scans turned with it, gives the same costs."""
    from torchrl_grmpn.modules.bellman import learned_edge_costs

    torch.manual_seed(0)
    F, n = 8, 12
    pos = torch.rand(n, 2)
    edges = [[i, j] for i in range(n) for j in range(n) if i != j and (pos[i] - pos[j]).norm() < 0.5]
    cost = [float((pos[i] - pos[j]).norm()) for i, j in edges]
    scan = torch.rand(n, F)
    net = tg.modules.BellmanGrMPN(hidden=8, node_features=F, feature_inputs="scan", edge_inputs="cost",
                                  cost_init="random", perception_layers=1)

    def costs(p, x, net=net):
        g = tg.graphs.from_edge_list(edges, cost=cost, pos=p.tolist(), goal=0, num_nodes=n)
        g.set(("graph", "x"), x.unsqueeze(0))
        with torch.no_grad():
            return learned_edge_costs(net, g)

    turn = 3  # by 3 rays: 135 degrees
    a = torch.tensor(2 * torch.pi * turn / F)
    rot = torch.stack([torch.stack([a.cos(), -a.sin()]), torch.stack([a.sin(), a.cos()])])
    # the turned scene's ray m looks where the original's ray m - turn looked
    turned = costs(pos @ rot.T, scan.roll(turn, dims=-1))
    torch.testing.assert_close(turned, costs(pos, scan), atol=1e-5, rtol=1e-5)
    # the node mode reads the world-frame scan: the same turn changes the costs
    plain = tg.modules.BellmanGrMPN(hidden=8, node_features=F, feature_inputs="node", edge_inputs="cost",
                                    cost_init="random")
    assert not torch.allclose(costs(pos @ rot.T, scan.roll(turn, dims=-1), plain), costs(pos, scan, plain), atol=1e-4)
    with pytest.raises(ValueError, match="scan"):
        tg.modules.BellmanGrMPN(pos_dim=3, node_features=F, feature_inputs="scan")
