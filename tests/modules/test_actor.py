"""The masked ProbabilisticActor over neighbour slots."""
from __future__ import annotations

import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K


def _obs(graphs, seed=0):
    g = torch.Generator().manual_seed(seed)
    B, N, _ = graphs.get(K.NBR).shape
    obs = graphs.clone()
    n_real = graphs.get(K.NODE_MASK).sum(1)
    node = (torch.rand(B, generator=g) * n_real).long()
    obs["node"] = node
    obs["action_mask"] = graphs.get(K.NBR_MASK)[torch.arange(B), node]
    return obs


def test_actor_samples_only_valid_slots(graphs):
    torch.manual_seed(0)
    actor = tg.modules.make_masked_actor(tg.modules.GrMPN(steps=3), return_log_prob=True)
    for seed in range(5):
        obs = _obs(graphs, seed)
        out = actor(obs)
        a = out["action"]
        assert a.shape == obs["node"].shape
        assert obs["action_mask"].gather(1, a[:, None]).all()
        assert torch.isfinite(out["action_log_prob"]).all()


def test_greedy_actor_picks_best_neighbour(graphs):
    torch.manual_seed(0)
    planner = tg.modules.GVIN(steps=4)
    actor = tg.modules.make_masked_actor(planner)
    obs = _obs(graphs, 3)
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        out = actor(obs)
    B = obs.batch_size[0]
    expect = out["logits"][torch.arange(B), obs["node"]].argmax(-1)
    assert torch.equal(out["action"], expect)


def test_actor_one_hot(graphs):
    actor = tg.modules.make_masked_actor(tg.modules.GrMPN(variant="gn", steps=2), one_hot=True)
    out = actor(_obs(graphs))
    assert out["action"].shape == out["action_mask"].shape
    assert (out["action"].sum(-1) == 1).all()
