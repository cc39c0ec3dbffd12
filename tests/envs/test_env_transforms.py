"""NodeFeatures, HideExpert and PlannerTransform keep the env's specs valid and write what they say."""
import torch
from tensordict.nn import TensorDictModule
from torchrl.envs import ActionMask, Compose, StepCounter, TransformedEnv
from torchrl.envs.utils import check_env_specs

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K
from .test_planning_env import bank


def _env(**kw):
    return tg.envs.GraphPlanningEnv(bank(), batch_size=[5], seed=0, **kw)


def _goal_distance_planner():
    """A small planner: value = minus the Euclidean distance to the goal."""
    def value(pos, goal):
        gp = pos.gather(1, goal.view(-1, 1, 1).expand(-1, 1, pos.shape[-1]))
        return -torch.linalg.vector_norm(pos - gp, dim=-1)

    return TensorDictModule(value, in_keys=[K.POS, K.GOAL], out_keys=[K.VALUE])


def test_node_features_specs_and_values():
    env = TransformedEnv(_env(), tg.envs.NodeFeatures(("goal", "current", "pos", "goal_offset", "goal_distance")))
    check_env_specs(env)
    td = env.reset()
    x = td["graph", "x"]
    assert x.shape == (5, td["graph", "pos"].shape[1], 1 + 1 + 2 + 2 + 1)
    b = torch.arange(5)
    assert (x[b, td["goal"], 0] == 1).all() and x[..., 0].sum() == 5
    assert (x[b, td["node"], 1] == 1).all()
    assert (x[~td["graph", "node_mask"]] == 0).all()
    # the "current" indicator follows the walk
    nxt = env.step(tg.envs.RandomPolicy(seed=0)(td))["next"]
    assert (nxt["graph", "x"][b, nxt["node"], 1] == 1).all()


def test_hide_expert_removes_labels_and_keeps_specs():
    env = TransformedEnv(_env(expert=True), Compose(ActionMask(), tg.envs.HideExpert()))
    check_env_specs(env)
    ro = env.rollout(5)
    assert "expert" not in ro.keys() and "expert" not in ro["next"].keys()
    assert "expert" not in env.observation_spec.keys()


def test_planner_transform_specs_and_outputs():
    env = TransformedEnv(_env(), Compose(ActionMask(), StepCounter(8),
                                         tg.envs.PlannerTransform(_goal_distance_planner())))
    check_env_specs(env)
    td = env.reset()
    value, logits = td["planner", "value"], td["planner", "logits"]
    nbr, mask = td["graph", "nbr"], td["graph", "nbr_mask"]
    expected = torch.where(mask, value.gather(1, nbr.flatten(1)).view_as(nbr), torch.tensor(float("-inf")))
    assert torch.equal(logits, expected)
    b = torch.arange(5)
    assert torch.equal(td["planner", "action_logits"], logits[b, td["node"]])


def test_planner_cached_maps_equal_recomputed_maps():
    cached = TransformedEnv(_env(), tg.envs.PlannerTransform(_goal_distance_planner()))
    fresh = TransformedEnv(_env(), tg.envs.PlannerTransform(_goal_distance_planner(), every_step=True))
    ra = cached.rollout(12, tg.envs.RandomPolicy(seed=1), break_when_any_done=False)
    rb = fresh.rollout(12, tg.envs.RandomPolicy(seed=1), break_when_any_done=False)
    for key in (("next", "planner", "value"), ("next", "planner", "logits"), ("next", "planner", "action_logits")):
        assert torch.equal(ra[key], rb[key]), key


def test_planner_logits_drive_a_greedy_policy_to_the_goal():
    # a planner with the exact cost-to-go and cost-aware logits is the expert
    def logits(nbr, nbr_mask, edge_cost, node_mask, pos, goal):
        from tensordict import TensorDict
        td = TensorDict({"graph": {"pos": pos, "node_mask": node_mask, "nbr": nbr, "nbr_mask": nbr_mask,
                                   "edge_cost": edge_cost}, "goal": goal}, batch_size=goal.shape)
        d = tg.graphs.cost_to_go(td).float()
        q = -(edge_cost + d.gather(1, nbr.flatten(1)).view_as(nbr))
        return q.masked_fill(~nbr_mask, float("-inf"))

    planner = TensorDictModule(logits, in_keys=[K.NBR, K.NBR_MASK, K.EDGE_COST, K.NODE_MASK, K.POS, K.GOAL],
                               out_keys=[K.LOGITS])
    env = TransformedEnv(_env(), tg.envs.PlannerTransform(planner))
    check_env_specs(env)
    greedy = TensorDictModule(lambda l: l.argmax(-1), in_keys=[("planner", "action_logits")], out_keys=["action"])
    td = env.reset()
    dist = tg.graphs.cost_to_go(td.select(*K.REQUIRED_KEYS))[torch.arange(5), td["node"]]
    ro = env.rollout(30, greedy, tensordict=td, auto_reset=False, break_when_all_done=True, break_when_any_done=False)
    done = ro["next", "done"].squeeze(-1)
    first = done.float().argmax(-1)
    ret = torch.stack([ro["next", "reward"][i, : first[i] + 1].sum() for i in range(5)])
    assert done.any(-1).all()
    assert torch.allclose(-ret.double(), dist, rtol=1e-5)
