"""VIN and GPPN with observed node features as image channels (``node_features``), on mazes and terrains."""
from __future__ import annotations

import numpy as np
import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.data.collate import collate
from torchrl_grmpn.domains.terrain import terrain
from torchrl_grmpn.domains.terrain_types import terrain_types
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.modules import lattice
from torchrl_grmpn.objectives import GrMPNImitationLoss

from tests.modules.conftest import lattice_batch

STEPS = 4
MODELS = {
    "vin": lambda **kw: tg.modules.VIN(steps=STEPS, l_h=6, l_q=4, **kw),
    "gppn": lambda **kw: tg.modules.GPPN(steps=STEPS, l_h=6, kernel=3, **kw),
}
FIRST = {"vin": "h", "gppn": "eta"}  # the convolution that reads the image


def _terrain_batch(seed: int = 0, num: int = 3, size: int = 6):
    rng = np.random.default_rng(seed)
    return tg.graphs.with_expert(collate([terrain(rng, size=size) for _ in range(num)]))


def _with_x(gb, features: int, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    out = gb.clone()
    out.set(K.NODE_X, torch.randn(*gb.get(K.NODE_MASK).shape, features, generator=g))
    return out


@pytest.mark.parametrize("name", list(MODELS))
def test_without_features_the_planner_is_the_formula_of_its_maze_image(name):
    """node_features=0: the image is [free, goal] on the cells pos rounds to, as before the option existed."""
    torch.manual_seed(0)
    net = MODELS[name]()
    gb = lattice_batch(0, 3)
    assert net.in_keys == [*tg.modules.base.GRAPH_IN_KEYS, K.LATTICE_FREE]
    assert getattr(net.module, FIRST[name]).weight.shape[1] == 2  # a checkpoint of the old planner loads strictly
    out = net(_with_x(gb, 2))  # features in the batch are not read
    pos, mask, nbr, nbr_mask = gb.get(K.POS), gb.get(K.NODE_MASK), gb.get(K.NBR), gb.get(K.NBR_MASK)
    img = torch.stack([gb.get(K.LATTICE_FREE).float(), torch.zeros_like(gb.get(K.LATTICE_FREE), dtype=torch.float)], 1)
    rc = pos.long()
    goal = rc[torch.arange(3), gb.get(K.GOAL)]
    img[torch.arange(3), 1, goal[:, 0], goal[:, 1]] = 1.0
    q, v = net.module._image_plan(img, STEPS)
    cell = rc[..., 0] * img.shape[-1] + rc[..., 1]
    expect = lattice.slot_logits_from_q(q, cell, lattice.slot_actions(pos, nbr, nbr_mask))
    assert torch.equal(out["step_logits"], expect)
    assert torch.equal(out["values"], lattice.node_values(v, torch.where(mask, cell, 0), mask))


@pytest.mark.parametrize("name", list(MODELS))
def test_features_change_the_forward_exactly_when_given(name):
    torch.manual_seed(0)
    plain = MODELS[name]()
    torch.manual_seed(0)
    feat = MODELS[name](node_features=2)
    gb = _with_x(lattice_batch(1, 3), 2)
    first, first_plain = getattr(feat.module, FIRST[name]), getattr(plain.module, FIRST[name])
    with torch.no_grad():  # the same weights on [free, goal], none on the features: the same planner
        feat.module.load_state_dict({k: v for k, v in plain.module.state_dict().items()
                                     if not k.startswith(FIRST[name] + ".weight")}, strict=False)
        first.weight.zero_()
        first.weight[:, :2] = first_plain.weight
        torch.testing.assert_close(feat(gb.clone())["step_logits"], plain(gb.clone())["step_logits"],
                                   rtol=1e-5, atol=1e-5)
        first.weight[:, 2:] = torch.randn_like(first.weight[:, 2:])
        out = feat(gb.clone())["logits"]
        assert not torch.allclose(out, plain(gb.clone())["logits"])
        other = gb.clone()
        other.set(K.NODE_X, gb.get(K.NODE_X) + torch.randn_like(gb.get(K.NODE_X)))
        assert not torch.allclose(feat(other)["logits"], out)
        # padding: features of padded nodes are not read
        B, N, Kk = gb.get(K.NBR).shape
        padded = tg.graphs.pad(gb.clone(), N + 3, Kk + 1)
        padded.get(K.NODE_X)[:, N:] = 100.0
        torch.testing.assert_close(feat(padded)["logits"][:, :N, :Kk], out, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("name", list(MODELS))
def test_a_missing_or_misshapen_x_is_refused_by_name(name):
    net = MODELS[name](node_features=3)
    gb = lattice_batch(0, 2)
    with pytest.raises(ValueError, match=r"\('graph', 'x'\).*none"):
        net(gb.clone())
    with pytest.raises(ValueError, match=r"\('graph', 'x'\) must have shape \[B, N, 3\] \(node_features\)"):
        net(_with_x(gb, 2))
    with pytest.raises(KeyError, match=r"no \('lattice', 'free'\) map"):
        net(_with_x(gb, 3).exclude(K.LATTICE_FREE))
    with pytest.raises(ValueError, match="node_features must be a non-negative int"):
        MODELS[name](node_features=-1)
    with pytest.raises(ValueError, match="feature_scale must be one of"):
        MODELS[name](node_features=1, feature_scale="metres")


@pytest.mark.parametrize("preset, cls, features, scale", [
    ("hidden_vin_terrain", "VIN", 1, "spacing"), ("hidden_gppn_terrain", "GPPN", 1, "spacing"),
    ("hidden_vin_terrain_types", "VIN", 3, "none"), ("hidden_gppn_terrain_types", "GPPN", 3, "none")])
def test_the_presets_build_planners_that_read_x(preset, cls, features, scale):
    from hydra.utils import instantiate

    from torchrl_grmpn.trainers.config import GPPNConfig, VINConfig, compose

    assert VINConfig().node_features == GPPNConfig().node_features == 0
    assert VINConfig().feature_scale == GPPNConfig().feature_scale == "none"
    cfg = compose([f"trainer={preset}"])
    assert (cfg.model.node_features, cfg.model.feature_scale) == (features, scale)
    net = instantiate(cfg.model, _convert_="all")
    assert type(net).__name__ == cls and net.in_keys[-1] == K.NODE_X and net.module.in_channels == 2 + features


@pytest.mark.parametrize("name", list(MODELS))
def test_spacing_scale_reads_slopes_whatever_the_unit_offset_and_cell_size(name):
    """On a terrain, x - mean in units of the cell side: metres or feet, sea level or a plateau, 10 m or 3 m cells."""
    torch.manual_seed(0)
    net = MODELS[name](node_features=1, feature_scale="spacing").eval()
    gb = _terrain_batch()
    with torch.no_grad():
        ref = net(gb.clone())["logits"]
        other = gb.clone()
        other.set(K.POS, gb.get(K.POS) * 0.3)
        other.set(K.NODE_X, gb.get(K.NODE_X) * 0.3 + 1500.0)
        torch.testing.assert_close(net(other)["logits"], ref, rtol=1e-4, atol=1e-4)


@pytest.mark.parametrize("name", list(MODELS))
@pytest.mark.parametrize("domain", ["terrain", "terrain_types"])
def test_a_tiny_training_step_on_a_hidden_cost_batch(name, domain, one_thread):
    rng = np.random.default_rng(0)
    if domain == "terrain":
        gb, features, scale = _terrain_batch(), 1, "spacing"
    else:
        gb = tg.graphs.with_expert(collate([terrain_types(rng, size=6) for _ in range(3)]))
        features, scale = 3, "none"
    assert gb.get(K.LATTICE_FREE).all() and gb.get(K.NODE_X).shape[-1] == features
    torch.manual_seed(0)
    net = MODELS[name](node_features=features, feature_scale=scale)
    loss = GrMPNImitationLoss(net, nodes="all", target="optimal")
    opt = torch.optim.Adam(net.parameters(), 1e-2)
    losses = []
    for _ in range(4):
        out = loss(gb.clone())
        opt.zero_grad()
        out["loss_imitation"].backward()
        first = getattr(net.module, FIRST[name]).weight.grad
        assert first[:, 2:].abs().sum() > 0  # the features' channels learn
        opt.step()
        losses.append(float(out["loss_imitation"].detach()))
    assert losses[-1] < losses[0]


def test_the_hidden_cost_generators_carry_an_all_free_lattice(tmp_path):
    rng = np.random.default_rng(0)
    for sample, shape in ((terrain(rng, size=(5, 7)), (5, 7)), (terrain_types(rng, size=(6, 4)), (6, 4))):
        free = sample.extra["lattice_free"]
        assert free.shape == shape and free.dtype == bool and free.all()
    path = tg.data.generate("terrain", tmp_path / "t", splits={"train": 2}, seed=0, progress=False, size=5)
    gb = tg.data.load(path).split("train")[:]
    assert gb.get(K.LATTICE_FREE).shape == (2, 5, 5) and bool(gb.get(K.LATTICE_FREE).all())
    g = tg.domains.terrain.from_elevation(np.zeros((3, 4)), cell_size=10.0, goal=5)
    assert g.get(K.LATTICE_FREE).shape == (1, 3, 4)
