"""Lattice graph <-> image conversion and the image planners (VIN, GPPN) on graph batches."""
from __future__ import annotations

import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules import lattice
from torchrl_grmpn.modules.gppn import GPPNCore


def test_slot_actions_point_at_the_neighbour(lattices):
    pos, nbr, mask = lattices.get(K.POS), lattices.get(K.NBR), lattices.get(K.NBR_MASK)
    act = lattice.slot_actions(pos, nbr, mask)
    assert ((act >= 0) == mask).all()
    b, i, k = mask.nonzero(as_tuple=True)
    moves = torch.tensor(lattice.MOORE, dtype=pos.dtype)[act[b, i, k]]
    torch.testing.assert_close(pos[b, i] + moves, pos[b, nbr[b, i, k]])


def test_image_and_q_readout(lattices):
    img = lattice.to_image(lattices)
    B, _, H, W = img.shape
    assert torch.equal(img[:, 0].bool(), lattices.get(K.LATTICE_FREE))
    assert (img[:, 1].flatten(1).sum(1) == 1).all()
    goal_rc = lattices.get(K.POS)[torch.arange(B), lattices.get(K.GOAL)].long()
    assert (img[torch.arange(B), 1, goal_rc[:, 0], goal_rc[:, 1]] == 1).all()
    # q_a(r, c) = 100 a + 10 r + c: the readout must give each slot its move and its own cell
    a = torch.arange(8).view(1, 8, 1, 1)
    r = torch.arange(H).view(1, 1, H, 1)
    c = torch.arange(W).view(1, 1, 1, W)
    q = (100 * a + 10 * r + c).float().expand(B, 8, H, W)
    pos, nm = lattices.get(K.POS), lattices.get(K.NODE_MASK)
    cell = lattice.cell_index(pos, nm, W)
    act = lattice.slot_actions(pos, lattices.get(K.NBR), lattices.get(K.NBR_MASK))
    logits = lattice.slot_logits_from_q(q, cell, act)
    m = act >= 0
    expect = 100 * act + 10 * pos[..., 0:1].long() + pos[..., 1:2].long()
    assert torch.equal(logits[m], expect[m].float())
    assert torch.isneginf(logits[~m]).all()


def test_to_image_needs_a_lattice(graphs):
    with pytest.raises(KeyError, match="lattice"):
        lattice.to_image(graphs)


IMAGE_MODELS = {
    "vin": lambda: tg.modules.VIN(steps=5, l_h=12, l_q=6),
    "gppn": lambda: tg.modules.GPPN(steps=4, l_h=12, kernel=3),
}


@pytest.mark.parametrize("name", list(IMAGE_MODELS))
def test_image_planner_outputs(name, lattices):
    torch.manual_seed(0)
    net = IMAGE_MODELS[name]()
    out = net(lattices.clone())
    B, N, Kk = lattices.get(K.NBR).shape
    k = net.steps
    assert out["values"].shape == (B, k, N) and out["step_logits"].shape == (B, k, N, Kk)
    mask = lattices.get(K.NBR_MASK)
    assert torch.isneginf(out["logits"][~mask]).all() and torch.isfinite(out["logits"][mask]).all()
    assert net(lattices.clone(), steps=k + 2)["values"].shape[1] == k + 2
    # padding nodes and slots of the graph changes nothing on the real ones
    pad = net(tg.graphs.pad(lattices.clone(), N + 4, Kk + 2))
    torch.testing.assert_close(pad["step_logits"][..., :N, :Kk], out["step_logits"])
    # gradients reach every parameter
    (out["step_logits"][torch.isfinite(out["step_logits"])].sum() + out["values"].sum()).backward()
    for pname, p in net.named_parameters():
        assert p.grad is not None and p.grad.abs().sum() > 0, pname


def test_lattice_models_share_labels_with_graph_models(lattices):
    """One lattice batch drives VIN, GPPN, GVIN and GrMPN; logits align with the expert's slots."""
    act = lattices.get(K.EXPERT_ACTION)
    valid = act >= 0
    for net in (tg.modules.VIN(steps=3, l_h=8), tg.modules.GPPN(steps=2, l_h=8, kernel=3),
                tg.modules.GVIN(steps=3), tg.modules.GrMPN(steps=3)):
        logits = net(lattices.clone())["logits"]
        chosen = logits.gather(-1, act.clamp(min=0).unsqueeze(-1)).squeeze(-1)
        assert torch.isfinite(chosen[valid]).all()


@pytest.mark.parametrize("make", [lambda k: tg.modules.VIN(kernel=k), lambda k: tg.modules.GPPN(kernel=k)])
@pytest.mark.parametrize("kernel", [4, 0, 2.0])
def test_image_planners_reject_bad_kernels(make, kernel):
    with pytest.raises(ValueError, match="kernel must be a positive odd int"):
        make(kernel)


def _gppn_by_the_definition(core: GPPNCore, x: torch.Tensor, steps: int):
    """GPPN's update as written in its docstring: a convolution over ``[R, h]``, then the LSTM cell."""
    B, _, H, W = x.shape
    eta = core.eta(x)
    r, h, c = core.r(eta), core.h0(eta), core.c0(eta)
    cells = lambda t: t.permute(0, 2, 3, 1).reshape(B * H * W, -1)  # noqa: E731
    hc, cc = cells(h), cells(c)
    qs = []
    for _ in range(steps):
        i = core.inp(torch.cat([r, h], 1))
        hc, cc = core.lstm(cells(i), (hc, cc))
        h = hc.view(B, H, W, -1).permute(0, 3, 1, 2)
        qs.append(core.policy(h))
    return torch.stack(qs, 1)


@pytest.mark.parametrize("kernel,l_i,size", [(3, 1, (5, 7)), (5, 2, (6, 4)), (7, 1, (8, 8))])
def test_gppn_matches_its_update_rule(kernel, l_i, size):
    """The matmul-and-fold step gives the convolution's outputs and gradients."""
    torch.manual_seed(0)
    core = GPPNCore(steps=4, l_h=6, kernel=kernel, l_i=l_i)
    x = (torch.rand(3, 2, *size) > 0.5).float()
    q, v = core._image_plan(x, 4)
    q_ref = _gppn_by_the_definition(core, x, 4)
    torch.testing.assert_close(q, q_ref, rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(v, q_ref.amax(2))
    grads = torch.autograd.grad(q.square().sum(), list(core.parameters()))
    grads_ref = torch.autograd.grad(q_ref.square().sum(), list(core.parameters()))
    for g, g_ref in zip(grads, grads_ref):
        torch.testing.assert_close(g, g_ref, rtol=1e-4, atol=1e-6)
