r"""Reference policies for :class:`~torchrl_grmpn.envs.GraphPlanningEnv`.

The expert policy takes at node :math:`s` the lowest optimal slot of the Dijkstra labels,

.. math::
    a(s) = \min \{ k : c_{s k} + d(\mathrm{nbr}_{s k}) = d(s) \},

so its return from any start is exactly :math:`-d(s_0)`.
"""
from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from torchrl_grmpn.envs.planning import ACTION_MASK, NODE
from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.expert import with_expert

__all__ = ["ExpertPolicy", "expert_policy", "RandomPolicy"]


class ExpertPolicy(TensorDictModuleBase):
    """Writes ``"action"``: the expert's optimal slot at the current node.

    Reads ``("expert", "action")`` when the observation carries it (``GraphPlanningEnv(expert=True)``);
    otherwise labels the observed graphs with :func:`~torchrl_grmpn.graphs.with_expert` on the fly
    (in ``("expert", "cost")`` when the observation carries it: on a hidden-cost bank, make the env
    with ``expert=True``).
    Where the current node has no optimal slot (it cannot reach the goal) it takes the first legal
    slot.

    Shapes:
        - **input**: ``"node"`` [*B], ``("expert","action")`` [*B, N] or the graph keys;
          **output**: ``"action"`` [*B].

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], cost=[1.0, 1.0, 3.0], goal=2)
        >>> env = tg.envs.GraphPlanningEnv(g, batch_size=[1], seed=0)
        >>> td = env.reset(tg.envs.reset_request(env, start=[0]))
        >>> ro = env.rollout(5, ExpertPolicy(), tensordict=td, auto_reset=False)
        >>> ro["next", "reward"].sum().item(), ro["next", "node"].flatten().tolist()
        (-2.0, [1, 2])
    """

    def __init__(self, action_key: str = "action") -> None:
        super().__init__()
        self.in_keys = [NODE, K.EXPERT_ACTION, ACTION_MASK]
        self.out_keys = [action_key]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        node = tensordict.get(NODE)
        if K.EXPERT_ACTION in tensordict.keys(include_nested=True):
            table = tensordict.get(K.EXPERT_ACTION)
        else:
            flat = tensordict.select(*K.REQUIRED_KEYS, K.EXPERT_COST, strict=False).reshape(-1)
            table = with_expert(flat.clone()).get(K.EXPERT_ACTION).to(node.device).reshape(*node.shape, -1)
        action = torch.gather(table, -1, node.unsqueeze(-1)).squeeze(-1)
        mask = tensordict.get(ACTION_MASK, None)
        fallback = mask.to(torch.uint8).argmax(-1) if mask is not None else torch.zeros_like(action)
        tensordict.set(self.out_keys[0], torch.where(action >= 0, action, fallback))
        return tensordict


def expert_policy(action_key: str = "action") -> ExpertPolicy:
    """An :class:`ExpertPolicy` (the optimal Dijkstra policy) for ``GraphPlanningEnv`` rollouts.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 2.0], goal=2, directed=False)
        >>> env = tg.envs.GraphPlanningEnv(g, batch_size=[3], expert=True, seed=0)
        >>> ro = env.rollout(4, expert_policy(), break_when_any_done=False)
        >>> bool((ro["action_mask"].gather(-1, ro["action"].unsqueeze(-1))).all())
        True
    """
    return ExpertPolicy(action_key)


class RandomPolicy(TensorDictModuleBase):
    """Writes ``"action"``: a uniformly random legal slot, read from the TensorDict's ``"action_mask"``.

    Unlike ``env.rand_action`` under :class:`~torchrl.envs.ActionMask` (which samples from the
    action spec's mask), this reads the mask of the TensorDict itself. That matters for batched
    rollouts with auto-reset: TorchRL resets a stateless env with only the ``"_reset"`` entry, so
    a transform's view of the not-reset elements is stale right after a partial reset, while the
    TensorDict is right.

    Args:
        seed: seed of the policy's own generator (``None``: the global RNG).

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 2.0], goal=2, directed=False)
        >>> env = tg.envs.GraphPlanningEnv(tg.graphs.pad(g, 3, 4), batch_size=[3], seed=0)
        >>> ro = env.rollout(20, RandomPolicy(seed=0), break_when_any_done=False)
        >>> bool(ro["action_mask"].gather(-1, ro["action"].unsqueeze(-1)).all())
        True
    """

    def __init__(self, seed: int | None = None, action_key: str = "action") -> None:
        super().__init__()
        self.in_keys = [ACTION_MASK]
        self.out_keys = [action_key]
        self.generator = torch.Generator().manual_seed(seed) if seed is not None else None

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        mask = tensordict.get(ACTION_MASK)
        weights = mask.reshape(-1, mask.shape[-1]).float()
        weights = torch.where(weights.sum(-1, keepdim=True) > 0, weights, torch.ones_like(weights))
        action = torch.multinomial(weights.cpu(), 1, generator=self.generator).to(mask.device)
        tensordict.set(self.out_keys[0], action.reshape(mask.shape[:-1]))
        return tensordict
