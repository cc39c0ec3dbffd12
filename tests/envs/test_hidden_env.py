"""GraphPlanningEnv on banks with observed features and a hidden expert cost: reward in the expert's cost."""
from __future__ import annotations

import numpy as np
import pytest
import torch
from tensordict.nn import TensorDictModule
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K

from tests.envs.test_planning_env import _first_episode_return, bank


def hidden_bank(num=4, seed=0):
    """The env tests' bank with node features, edge features and an expert cost of 1 to 5 times the length."""
    gb = bank(num)
    g = torch.Generator().manual_seed(seed)
    mask = gb.get(K.NBR_MASK)
    gb.set(K.EXPERT_COST, gb.get(K.EDGE_COST) * (1 + 4 * torch.rand(mask.shape, generator=g)) * mask)
    gb.set(K.NODE_X, torch.rand(*gb.get(K.NODE_MASK).shape, 3, generator=g) * gb.get(K.NODE_MASK)[..., None])
    gb.set(K.EDGE_ATTR, torch.rand(*mask.shape, 2, generator=g) * mask[..., None])
    return gb


def test_specs_and_observations_with_features_and_a_hidden_cost():
    gb = hidden_bank()
    env = tg.envs.GraphPlanningEnv(gb, batch_size=[5], seed=0)
    check_env_specs(env)
    td = env.reset()
    assert td["graph", "x"].shape == (5, *gb.get(K.NODE_X).shape[1:])
    assert td["graph", "edge_attr"].shape == (5, *gb.get(K.EDGE_ATTR).shape[1:])
    assert "expert" not in td.keys()  # the hidden cost is not observed
    assert torch.equal(td["graph", "x"], gb.get(K.NODE_X)[td["graph_index"]])
    expert = tg.envs.GraphPlanningEnv(gb, batch_size=[5], seed=0, expert=True)
    check_env_specs(expert)
    td = expert.reset()
    assert torch.equal(td["expert", "cost"], gb.get(K.EXPERT_COST)[td["graph_index"]])
    hidden = TransformedEnv(expert, tg.envs.HideExpert())
    check_env_specs(hidden)
    assert "expert" not in hidden.reset().keys()
    check_env_specs(tg.envs.GraphPlanningEnv(gb, batch_size=[5], seed=0, goal="random", expert=True))


def test_the_reward_is_the_expert_cost_of_the_move():
    gb = hidden_bank()
    env = tg.envs.GraphPlanningEnv(gb, batch_size=[3], seed=0)
    td = env.reset(tg.envs.reset_request(env, graph=[0, 1, 2], start=[1, 2, 3]))
    td["action"] = torch.zeros(3, dtype=torch.long)
    out = env.step(td)["next"]
    want = gb.get(K.EXPERT_COST)[torch.tensor([0, 1, 2]), torch.tensor([1, 2, 3]), 0]
    assert torch.equal(-out["reward"].squeeze(-1), want)
    assert not torch.equal(want, gb.get(K.EDGE_COST)[torch.tensor([0, 1, 2]), torch.tensor([1, 2, 3]), 0])


@pytest.mark.parametrize("goal", ["bank", "random"])
def test_the_expert_walks_at_its_own_optimal_cost(goal):
    gb = hidden_bank()
    env = tg.envs.GraphPlanningEnv(gb, batch_size=[48], seed=2, expert=True, goal=goal)
    start, td, ret, done = _first_episode_return(env, tg.envs.expert_policy(), steps=gb.get(K.NBR).shape[1])
    assert done.all() and (td["node"] == td["goal"]).all()
    if goal == "bank":
        dist = tg.graphs.cost_to_go(gb)[td["graph_index"], start]  # in the expert cost
        assert torch.allclose(-ret.double(), dist, rtol=1e-5)
        naive = tg.graphs.cost_to_go(gb.exclude(K.EXPERT_COST))[td["graph_index"], start]
        assert (dist > naive + 1e-6).any()


def test_the_reward_is_read_from_a_dataset_bank(tmp_path):
    from tests.data.test_hidden_data import _toy  # noqa: F401 (registers the toy generator)

    path = tg.data.generate("test-hidden-toy", tmp_path / "d", num=4, seed=0, progress=False)
    split = tg.data.load(path).split("train")
    env = tg.envs.GraphPlanningEnv(split, batch_size=[4], seed=0, expert=True)
    check_env_specs(env)
    start, td, ret, done = _first_episode_return(env, tg.envs.expert_policy(), steps=split.info["num_nodes"])
    assert done.all()
    dist = split[:].get(K.EXPERT_DIST)[td["graph_index"], start]  # the stored labels, in the expert cost
    assert torch.allclose(-ret, dist, rtol=1e-5)


def test_a_planner_transform_never_passes_the_hidden_cost_on():
    gb = hidden_bank(1)
    seen = []

    def value(pos):
        return -pos.sum(-1)

    class Spy(TensorDictModule):
        def forward(self, td, **kw):
            seen.append(set(td.keys(include_nested=True, leaves_only=True)))
            return super().forward(td, **kw)

    env = TransformedEnv(tg.envs.GraphPlanningEnv(gb, batch_size=[2], seed=0, expert=True),
                         tg.envs.PlannerTransform(Spy(value, in_keys=[K.POS], out_keys=["value"])))
    env.reset()
    assert seen and all(not any(isinstance(k, tuple) and k[0] in ("expert", "demo") for k in s) for s in seen)
    assert all(K.NODE_X in s for s in seen)


def test_node_features_refuse_to_overwrite_the_observed_x():
    env = tg.envs.GraphPlanningEnv(hidden_bank(), batch_size=[2], seed=0)
    with pytest.raises(ValueError, match="already observes"):
        TransformedEnv(env, tg.envs.NodeFeatures()).observation_spec
    feats = TransformedEnv(env, tg.envs.NodeFeatures(out_key=("graph", "features")))
    check_env_specs(feats)
    assert np.isfinite(feats.reset()["graph", "features"].numpy()).all()
