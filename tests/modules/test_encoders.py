"""Node encoders over the 7-joint chain and GrMPN with raw configurations (Baxter)."""
from __future__ import annotations

import numpy as np
import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K


def config_batch(seed=0):
    rng = np.random.default_rng(seed)
    gs = []
    for _ in range(3):
        q = rng.uniform(-1.5, 1.5, (10, 7))
        d = np.linalg.norm(q[:, None] - q[None], axis=-1)
        edges = [(i, int(j)) for i in range(10) for j in np.argsort(d[i])[1:4]]
        gs.append(tg.graphs.from_edge_list(edges, pos=q, goal=int(rng.integers(10)), directed=False))
    return tg.graphs.stack(gs)


@pytest.mark.parametrize("kind", ["mlp", "gcn", "gn"])
def test_chain_encoders(kind):
    torch.manual_seed(0)
    enc = tg.modules.make_chain_encoder(kind, joints=7, hidden=8)
    q = torch.randn(4, 5, 7)
    z = enc(q)
    assert z.shape == (4, 5, 8)
    # the encoding depends on every joint
    for j in range(7):
        q2 = q.clone()
        q2[..., j] += 0.5
        assert not torch.allclose(enc(q2), z), j
    with pytest.raises(ValueError, match="joints"):
        enc(torch.zeros(3, 6))


@pytest.mark.parametrize("kind", [None, "mlp", "gcn", "gn"])
def test_grmpn_with_configurations(kind):
    torch.manual_seed(0)
    gb = config_batch()
    net = tg.modules.GrMPN(variant="gat", hidden=8, steps=4, pos_dim=7, node_inputs="config", node_encoder=kind)
    out = net(gb.clone())
    assert out["logits"].shape == gb.get(K.NBR).shape
    out["values"].sum().backward()
    assert all(p.grad is not None for p in net.parameters())


def test_node_encoder_needs_config():
    with pytest.raises(ValueError, match="config"):
        tg.modules.GrMPN(node_encoder="gcn", pos_dim=7)
