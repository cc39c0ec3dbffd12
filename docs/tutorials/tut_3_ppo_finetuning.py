r"""
GrMPN inside a TorchRL pipeline: PPO fine-tuning
================================================

A GrMPN network is an ordinary :class:`~tensordict.nn.TensorDictModule`, so it plugs into any TorchRL
pipeline. This tutorial wraps it into a masked stochastic actor
(:func:`torchrl_grmpn.modules.make_masked_actor`), collects walks on
:class:`~torchrl_grmpn.envs.GraphPlanningEnv` with TorchRL's :class:`~torchrl.collectors.Collector`,
and fine-tunes it with TorchRL's PPO loss (:class:`~torchrl.objectives.ClipPPOLoss` with
:class:`~torchrl.objectives.value.GAE` advantages).

The reward of a step is minus the edge cost, plus a bonus when the walk reaches the goal:

.. math::
    r_t = -c_{s_t, a_t} + b \, \mathbb{1}[s_{t+1} = g],

and PPO maximises the clipped surrogate

.. math::
    L(\theta) = \mathbb{E}_t\big[\min(\rho_t \hat A_t,\;
        \operatorname{clip}(\rho_t, 1-\epsilon, 1+\epsilon)\, \hat A_t)\big],
    \qquad \rho_t = \frac{\pi_\theta(a_t \mid s_t)}{\pi_{\theta_{\text{old}}}(a_t \mid s_t)},

with :math:`\hat A_t` the generalised advantage estimate of a critic.

The environment variable ``GRMPN_TUTORIAL_SCALE=tiny`` shrinks every size (the test suite runs the
tutorials that way); the documentation is built at the default scale.
"""

# %%
# Sizes
# -----
# Everything below is seeded: the same script prints the same numbers.
import copy
import os

import matplotlib.pyplot as plt
import networkx as nx
import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torchrl.collectors import Collector
from torchrl.envs import Compose, StepCounter, Transform, TransformedEnv
from torchrl.envs.utils import ExplorationType, check_env_specs, set_exploration_type
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

import torchrl_grmpn as tg
from torchrl_grmpn.modules import PlannerModule

TINY = os.environ.get("GRMPN_TUTORIAL_SCALE", "full") == "tiny"
NUM_NODES = 12 if TINY else 20  # nodes per graph
NUM_TRAIN, NUM_TEST = (8, 4) if TINY else (64, 32)  # graphs in the training and test banks
NUM_ENVS = 4 if TINY else 16  # episodes collected side by side
MAX_STEPS = 8 if TINY else 20  # step cap of an episode
ITERS = 2 if TINY else 15  # PPO iterations (one collector batch each)
EPOCHS, MINIBATCH = (1, 16) if TINY else (2, 160)
PROCESSING_STEPS = 4 if TINY else 10  # GrMPN's k
GOAL_BONUS = 2.0
torch.manual_seed(0)

# %%
# A bank of random geometric graphs
# ---------------------------------
# Any graph works: here ``networkx`` random geometric graphs in the unit square, connected, with
# Euclidean edge costs. :func:`torchrl_grmpn.graphs.from_networkx` turns each into a one-graph batch
# and :func:`torchrl_grmpn.graphs.stack` pads them to a common number of nodes and neighbour slots.


def random_graphs(num: int, first_seed: int) -> list:
    graphs, seed = [], first_seed
    while len(graphs) < num:
        G = nx.random_geometric_graph(NUM_NODES, radius=0.3, seed=seed)
        seed += 1
        if nx.is_connected(G):
            graphs.append(tg.graphs.from_networkx(G, goal=seed % NUM_NODES, pos="pos", weight=None))
    return graphs


train_bank = tg.graphs.stack(random_graphs(NUM_TRAIN, 0))
test_bank = tg.graphs.with_expert(tg.graphs.stack(random_graphs(NUM_TEST, 10_000)))
print("train bank:", train_bank.batch_size, "graphs of", train_bank["graph", "nbr"].shape[1:], "(N, K)")

# %%
# The environment: step cap and a goal bonus
# ------------------------------------------
# :class:`~torchrl_grmpn.envs.GraphPlanningEnv` already pays ``-cost`` per step and terminates at
# the goal. A goal bonus is a five-line :class:`~torchrl.envs.Transform`; TorchRL's
# :class:`~torchrl.envs.StepCounter` truncates long walks. ``goal="random"`` draws a new goal at
# every reset, so the policy must plan for any goal.


class GoalBonus(Transform):
    """Add ``bonus`` to the reward of the step that reaches the goal."""

    def __init__(self, bonus: float) -> None:
        super().__init__(in_keys=["node", "goal"], out_keys=["reward"])
        self.bonus = bonus

    def _step(self, tensordict, next_tensordict):
        reached = (next_tensordict["node"] == next_tensordict["goal"]).unsqueeze(-1)
        next_tensordict["reward"] = next_tensordict["reward"] + self.bonus * reached
        return next_tensordict


def make_env(bank, batch: int, seed: int) -> TransformedEnv:
    base = tg.envs.GraphPlanningEnv(bank, batch_size=[batch], goal="random", seed=seed)
    return TransformedEnv(base, Compose(StepCounter(max_steps=MAX_STEPS), GoalBonus(GOAL_BONUS)))


env = make_env(train_bank, NUM_ENVS, seed=0)
check_env_specs(env)

# %%
# Actor and critic
# ----------------
# The actor is a GrMPN-GAT planner wrapped by :func:`~torchrl_grmpn.modules.make_masked_actor`: it
# plans on the observed graph, reads the slot logits of the agent's node and samples from a
# :class:`~torchrl.modules.MaskedCategorical` over the legal slots. The critic is a second GrMPN whose
# value map is read at the agent's node; its outputs go to a ``"critic"`` sub-TensorDict so that they
# do not overwrite the actor's.

planner = tg.modules.GrMPN(variant="gat", hidden=16, steps=PROCESSING_STEPS, heads=2)
actor = tg.modules.make_masked_actor(planner, spec=env.action_spec, return_log_prob=True)

critic_core = tg.modules.GrMPN(variant="gn", hidden=16, steps=PROCESSING_STEPS).module
critic_planner = PlannerModule(
    critic_core, out_keys=[("critic", "value"), ("critic", "values"), ("critic", "logits"), ("critic", "step_logits")]
)


def value_at_node(value: torch.Tensor, node: torch.Tensor) -> torch.Tensor:
    return value.gather(-1, node.unsqueeze(-1))


critic = TensorDictSequential(
    critic_planner,
    TensorDictModule(value_at_node, in_keys=[("critic", "value"), "node"], out_keys=["state_value"]),
)
initial_planner = copy.deepcopy(planner)

# %%
# Success before fine-tuning
# --------------------------
# Two measures: the share of sampled episodes (the PPO policy, fixed test episodes) that reach the
# goal within the step cap, and the package's greedy metric :func:`torchrl_grmpn.metrics.evaluate`
# (rollouts from every node of the test graphs; ``gppn_succ`` = reached the goal, ``succ`` = reached
# it with an excess cost of at most 0.1, the irregular-graph threshold).


def episode_success(policy, episodes: int = 4 * NUM_TEST) -> float:
    test_env = make_env(test_bank, episodes, seed=123)
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        ro = test_env.rollout(MAX_STEPS, policy, break_when_all_done=True, break_when_any_done=False)
    reached = (ro["next", "node"] == ro["next", "goal"]).any(-1)
    return reached.float().mean().item()


def greedy_success(net) -> dict:
    with torch.no_grad():
        m = tg.metrics.evaluate(net, test_bank, threshold=0.1, max_steps=MAX_STEPS)
    return {"greedy reached": m["gppn_succ"], "greedy succ": m["succ"]}


before = {"sampled episodes reached": episode_success(actor), **greedy_success(planner)}
print("before PPO:", {k: round(v, 3) for k, v in before.items()})

# %%
# PPO fine-tuning
# ---------------
# A standard TorchRL PPO loop: the collector gathers ``NUM_ENVS x MAX_STEPS`` frames with the current
# actor, GAE computes advantages with the critic, and ``ClipPPOLoss`` runs a few epochs of
# minibatch updates (advantages computed once per batch).

frames = NUM_ENVS * MAX_STEPS
collector = Collector(env, actor, frames_per_batch=frames, total_frames=ITERS * frames,
                      auto_register_policy_transforms=False)
advantage = GAE(gamma=0.99, lmbda=0.95, value_network=critic, average_gae=True)
loss_module = ClipPPOLoss(actor, critic, clip_epsilon=0.2, entropy_coeff=0.01, critic_coeff=0.5)
optim = torch.optim.Adam(loss_module.parameters(), lr=1e-3)

history = {"episode success": [], "mean return": []}
for data in collector:
    done = data["next", "done"].squeeze(-1)
    reached = data["next", "node"] == data["next", "goal"]
    history["episode success"].append((reached & done).sum().item() / max(done.sum().item(), 1))
    history["mean return"].append(data["next", "reward"].sum().item() / max(done.sum().item(), 1))
    with torch.no_grad():
        advantage(data)
    flat = data.reshape(-1)
    for _ in range(EPOCHS):
        for idx in torch.randperm(flat.numel()).split(MINIBATCH):
            losses = loss_module(flat[idx])
            total = losses["loss_objective"] + losses["loss_critic"] + losses["loss_entropy"]
            optim.zero_grad()
            total.backward()
            torch.nn.utils.clip_grad_norm_(loss_module.parameters(), 1.0)
            optim.step()
    collector.update_policy_weights_()
    if len(history["episode success"]) % 5 == 0:
        print(f"iteration {len(history['episode success']):3d}: episode success {history['episode success'][-1]:.3f}")
collector.shutdown()

# %%
# Success after fine-tuning
# -------------------------

after = {"sampled episodes reached": episode_success(actor), **greedy_success(planner)}
print("after PPO: ", {k: round(v, 3) for k, v in after.items()})
for key in before:
    print(f"{key:>26}: {before[key]:.3f} -> {after[key]:.3f}")

# %%
# Training curves: the share of finished episodes of each collector batch that ended at the goal,
# and the return per finished episode.

fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
for ax, (name, values) in zip(axes, history.items()):
    ax.plot(range(1, len(values) + 1), values, marker="o", ms=3)
    ax.set_xlabel("PPO iteration")
    ax.set_title(name)
fig.tight_layout()

# %%
# Value maps of one test graph before and after fine-tuning, with the greedy walk from the node
# farthest from the goal.


def greedy_path(net, g, start: int) -> list:
    with torch.no_grad():
        logits = net(g.exclude("expert").clone())["logits"][0]
    nbr, path = g["graph", "nbr"][0], [start]
    goal = int(g["goal"][0])
    while path[-1] != goal and len(path) <= MAX_STEPS:
        path.append(int(nbr[path[-1], logits[path[-1]].argmax()]))
    return path


g = test_bank[:1]
pos = g["graph", "pos"][0].numpy()
dist = g["expert", "dist"][0]
start = int(torch.where(torch.isfinite(dist), dist, -1.0).argmax())
fig, axes = plt.subplots(1, 2, figsize=(9, 4.2))
for ax, (title, net) in zip(axes, (("before PPO", initial_planner), ("after PPO", planner))):
    with torch.no_grad():
        value = net(g.exclude("expert").clone())["value"][0].numpy()
    for i, k in zip(*torch.nonzero(g["graph", "nbr_mask"][0], as_tuple=True)):
        j = int(g["graph", "nbr"][0, i, k])
        ax.plot(pos[[int(i), j], 0], pos[[int(i), j], 1], color="0.85", lw=0.6, zorder=0)
    sc = ax.scatter(pos[:, 0], pos[:, 1], c=value, cmap="viridis", s=40, zorder=1)
    path = greedy_path(net, g, start)
    ax.plot(pos[path, 0], pos[path, 1], "r-", lw=2, zorder=2, label="greedy walk")
    goal = int(g["goal"][0])
    ax.scatter(pos[goal, 0], pos[goal, 1], marker="*", s=250, color="red", zorder=3, label="goal")
    ax.set_title(title)
    ax.set_aspect("equal")
    fig.colorbar(sc, ax=ax, shrink=0.8, label="value")
axes[0].legend(loc="lower left", fontsize=8)
fig.tight_layout()
plt.show()
