"""GraphPlanningEnv: specs, expert rollouts at optimal cost, legal random rollouts, partial resets."""
import networkx as nx
import numpy as np
import pytest
import torch
from torchrl.envs import ActionMask, Compose, RewardSum, SerialEnv, StepCounter, TransformedEnv
from torchrl.envs.utils import check_env_specs, step_mdp

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K

B = 6


def bank(num=4, directed=False):
    graphs = []
    rng = np.random.default_rng(0)
    for i in range(num):
        G = nx.connected_watts_strogatz_graph(8 + i, 4, 0.4, seed=i)
        nx.set_node_attributes(G, {n: tuple(rng.random(2)) for n in G}, "pos")
        if directed:
            G = nx.DiGraph(G)
            G.remove_edges_from([(u, v) for u, v in list(G.edges) if u < v and rng.random() < 0.3])
        graphs.append(tg.graphs.from_networkx(G, goal=i, weight=None))
    return tg.graphs.stack(graphs)


def make_env(**kw):
    kw.setdefault("seed", 0)
    return tg.envs.GraphPlanningEnv(bank(), batch_size=[B], **kw)


def test_check_env_specs_plain_and_expert():
    check_env_specs(make_env())
    check_env_specs(make_env(expert=True))
    check_env_specs(make_env(goal="random", expert=True))


def test_check_env_specs_wrapped():
    env = TransformedEnv(make_env(), Compose(ActionMask(), StepCounter(max_steps=10), RewardSum()))
    check_env_specs(env)
    ro = env.rollout(30, break_when_any_done=False)
    assert ro["next", "step_count"].max() <= 10


def test_check_env_specs_serial():
    env = SerialEnv(2, make_env)
    check_env_specs(env)


def _first_episode_return(env, policy, steps):
    td = env.reset()
    ret = torch.zeros(env.batch_size)
    done = torch.zeros(env.batch_size, dtype=torch.bool)
    start = td["node"].clone()
    final = td["node"].clone()
    for _ in range(steps):
        td = env.step(policy(td))
        ret = ret + torch.where(done, 0.0, td["next", "reward"].squeeze(-1))
        final = torch.where(done, final, td["next", "node"])
        done = done | td["next", "done"].squeeze(-1)
        td = step_mdp(td)
        if done.all():
            break
    td["node"] = final  # where each first episode ended
    return start, td, ret, done


@pytest.mark.parametrize("expert", [True, False])
@pytest.mark.parametrize("directed", [False, True])
def test_expert_rollout_reaches_goal_at_optimal_cost(expert, directed):
    gb = bank(directed=directed)
    env = tg.envs.GraphPlanningEnv(gb, batch_size=[64], expert=expert, seed=3)
    start, td, ret, done = _first_episode_return(env, tg.envs.expert_policy(), steps=gb.get(K.NBR).shape[1])
    assert done.all()
    assert (td["node"] == td["goal"]).all()
    dist = tg.graphs.cost_to_go(gb)[td["graph_index"], start]
    assert torch.allclose(-ret.double(), dist, rtol=1e-5)


def test_expert_rollout_with_random_goals():
    env = tg.envs.GraphPlanningEnv(bank(), batch_size=[32], goal="random", expert=True, seed=1)
    start, td, ret, done = _first_episode_return(env, tg.envs.expert_policy(), steps=20)
    assert done.all() and (td["node"] == td["goal"]).all()
    assert len(set(td["goal"].tolist())) > 1


def _legal(ro):
    return ro["action_mask"].gather(-1, ro["action"].unsqueeze(-1)).all()


def test_random_rollouts_take_only_legal_slots():
    # ActionMask + rand_action: legal while every element resets together
    env = TransformedEnv(make_env(), ActionMask())
    for _ in range(5):
        assert _legal(env.rollout(50, break_when_any_done=True))
    # the mask-reading RandomPolicy, through partial auto-resets of a batched env
    ro = make_env().rollout(50, tg.envs.RandomPolicy(seed=0), break_when_any_done=False)
    assert ro["next", "done"].sum() > 1 and _legal(ro)
    # the walk follows real edges and pays their cost
    nbr = ro["graph", "nbr"]
    node, act = ro["node"], ro["action"]
    row = nbr.gather(-2, node[..., None, None].expand(*node.shape, 1, nbr.shape[-1])).squeeze(-2)
    moved = row.gather(-1, act.unsqueeze(-1)).squeeze(-1)
    assert torch.equal(moved, ro["next", "node"])
    assert (ro["next", "reward"] < 0).all()


def test_illegal_action_is_a_no_op_or_raises():
    env = make_env()
    td = env.reset()
    pad = (~td["action_mask"]).to(torch.uint8).argmax(-1)
    has_padding = (~td["action_mask"]).any(-1)
    td["action"] = torch.where(has_padding, pad, td["action_mask"].to(torch.uint8).argmax(-1))
    out = env.step(td.clone())["next"]
    assert torch.equal(out["node"][has_padding], td["node"][has_padding])
    assert (out["reward"][has_padding] == 0).all()
    env = make_env(check_actions=True)
    td = env.reset()
    bad = (~td["action_mask"]).to(torch.uint8).argmax(-1)
    has_padding = (~td["action_mask"]).any(-1)
    if not has_padding.any():
        pytest.skip("no padded slot at the sampled starts")
    td["action"] = torch.where(has_padding, bad, td["action_mask"].to(torch.uint8).argmax(-1))
    with pytest.raises(ValueError, match="padded slot"):
        env.step(td)


def test_partial_reset_only_touches_masked_elements():
    env = make_env()
    td = env.reset()
    for _ in range(2):
        td = step_mdp(env.step(env.rand_action(td)))
    before = td.clone()
    mask = torch.tensor([True, False, True, False, False, False]).unsqueeze(-1)
    td.set("_reset", mask)
    out = env.reset(td)
    keep = ~mask.squeeze(-1)
    for key in ("node", "goal", "graph_index", ("graph", "nbr"), "position"):
        assert torch.equal(out[key][keep], before[key][keep]), key
    assert not out["done"][mask.squeeze(-1)].any()
    nm = out["graph", "node_mask"][mask.squeeze(-1)]
    assert nm.gather(-1, out["node"][mask.squeeze(-1)].unsqueeze(-1)).all()


def test_reset_request_fixes_graph_goal_and_start():
    env = make_env(expert=True)
    req = tg.envs.reset_request(env, graph=[1] * B, goal=[0, 1, 2, 3, 4, 5], start=[7, 6, 5, 4, 3, 2])
    td = env.reset(req)
    assert td["graph_index"].tolist() == [1] * B
    assert td["goal"].tolist() == [0, 1, 2, 3, 4, 5] and td["node"].tolist() == [7, 6, 5, 4, 3, 2]
    # labels follow the requested goals
    assert (td["expert", "dist"].gather(-1, td["goal"].unsqueeze(-1)) == 0).all()
    with pytest.raises(ValueError, match="must point to real nodes other than the goal"):
        env.reset(tg.envs.reset_request(env, graph=[0] * B, goal=[0] * B, start=[0] * B))


def test_seeding_gives_the_same_episodes():
    a, b = make_env(seed=7), make_env(seed=7)
    ta, tb = a.reset(), b.reset()
    assert (ta == tb).all()
    a.set_seed(11)
    b.set_seed(11)
    assert (a.reset() == b.reset()).all()


def test_bad_banks_are_rejected():
    g = tg.graphs.from_edge_list([[0, 1]], num_nodes=2, cost=[1.0], goal=0)  # nobody reaches node 0
    with pytest.raises(ValueError, match="no node other than the goal that can reach the goal"):
        tg.envs.GraphPlanningEnv(g, batch_size=[2])
    with pytest.raises(ValueError, match="goal must be 'bank' or 'random'"):
        tg.envs.GraphPlanningEnv(bank(), goal="near")
    with pytest.raises(TypeError, match="graphs must be a graph batch TensorDict"):
        tg.envs.GraphPlanningEnv(3)
