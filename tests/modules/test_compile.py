"""torch.compile gives the same outputs as eager (no graph breaks from .item() or data-dependent shapes)."""
from __future__ import annotations

import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules.base import GRAPH_IN_KEYS


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["gat", "gn"])
def test_compiled_grmpn_matches_eager(variant, graphs):
    torch.manual_seed(0)
    net = tg.modules.GrMPN(variant=variant, steps=4, heads=2)
    tensors = [graphs.get(k) for k in GRAPH_IN_KEYS]
    ref = net.module(*tensors)
    compiled = torch.compile(net.module, fullgraph=True, dynamic=False)
    out = compiled(*tensors)
    for a, b in zip(out, ref):
        torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-5)


@pytest.mark.slow
def test_compiled_gvin_matches_eager(graphs):
    torch.manual_seed(0)
    net = tg.modules.GVIN(steps=4)
    tensors = [graphs.get(k) for k in GRAPH_IN_KEYS]
    ref = net.module(*tensors)
    out = torch.compile(net.module, fullgraph=True, dynamic=False)(*tensors)
    for a, b in zip(out, ref):
        torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-5)
