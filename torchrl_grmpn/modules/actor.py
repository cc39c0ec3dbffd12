r"""A masked stochastic policy over the ``K`` neighbour slots at the agent's node.

For an agent at node :math:`s` with slot mask :math:`m_s` (``"action_mask"``), the policy is

.. math::
    \pi(k \mid s) = \frac{m_{sk}\, \exp \ell_{sk}}{\sum_{k'} m_{sk'}\, \exp \ell_{sk'}}

with :math:`\ell` the planner's ``"logits"`` ``[B, N, K]``, read at the row of ``"node"`` ``[B]``.
"""
from __future__ import annotations

import torch
from tensordict.nn import TensorDictModule, TensorDictModuleBase, TensorDictSequential
from torchrl.modules import MaskedCategorical, MaskedOneHotCategorical, ProbabilisticActor

from torchrl_grmpn.graphs import keys as K

__all__ = ["make_masked_actor", "node_slot_logits", "NODE_LOGITS"]

#: where the actor writes the logits of the agent's node ``[B, K]``
NODE_LOGITS = "node_logits"


def node_slot_logits(logits: torch.Tensor, node: torch.Tensor) -> torch.Tensor:
    """The slot logits of the agent's node, with ``-inf`` replaced by the lowest finite float.

    Shapes:
        - **logits**: ``[..., N, K]``; **node**: ``[...]``
        - **output**: ``[..., K]``

    Examples:
        >>> l = torch.tensor([[[0.0, 1.0], [2.0, float("-inf")]]])
        >>> node_slot_logits(l, torch.tensor([1]))[0, 0].item()
        2.0
    """
    Kk = logits.shape[-1]
    idx = node.long().reshape(*node.shape, 1, 1).expand(*node.shape, 1, Kk)
    out = logits.gather(-2, idx).squeeze(-2)
    return out.clamp(min=torch.finfo(out.dtype).min)


def make_masked_actor(
    planner: TensorDictModuleBase,
    *,
    node_key: str = "node",
    mask_key: str = "action_mask",
    action_key: str = "action",
    one_hot: bool = False,
    spec=None,
    return_log_prob: bool = False,
    default_interaction_type: str | None = None,
) -> ProbabilisticActor:
    """Wrap a planner into a :class:`~torchrl.modules.ProbabilisticActor` for ``GraphPlanningEnv``.

    The actor runs the planner on the observation (the graph keys), reads the logits at ``node_key``
    and samples a slot from a :class:`~torchrl.modules.MaskedCategorical` (or
    :class:`~torchrl.modules.MaskedOneHotCategorical` with ``one_hot=True``) masked by ``mask_key``.

    Args:
        planner: any planner of this package (writes ``"logits"`` ``[B, N, K]``).
        node_key: observation key of the agent's node ``[B]``.
        mask_key: observation key of the valid slots ``[B, K]``.
        action_key: where the sampled slot is written.
        one_hot: one-hot actions instead of slot indices.
        spec: the env's action spec (optional).
        return_log_prob: also write the sample log-probability.
        default_interaction_type: e.g. ``"mode"`` for the greedy policy (default: sampling, TorchRL's
            ``"random"`` unless set by ``set_exploration_type``).

    Shapes:
        - **input**: graph keys ``[B, ...]``, ``node`` ``[B]``, ``action_mask`` ``[B, K]``
        - **output**: ``action`` ``[B]`` (``[B, K]`` if one-hot), plus the planner outputs

    Examples:
        >>> import torch, torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2], [0, 2]], pos=[[0, 0], [1, 0], [1, 1]], goal=2,
        ...                              directed=False)
        >>> g["node"] = torch.tensor([0]); g["action_mask"] = g["graph", "nbr_mask"][:, 0]
        >>> actor = make_masked_actor(tg.modules.GrMPN(steps=3))
        >>> out = actor(g)
        >>> out["action"].shape, bool(g["action_mask"][0, out["action"][0]])
        (torch.Size([1]), True)
    """
    if not isinstance(planner, TensorDictModuleBase):
        raise TypeError(f"planner must be a TensorDictModule, got {type(planner).__name__}")
    if K.LOGITS not in planner.out_keys:
        raise ValueError(f"planner must write {K.LOGITS!r}; its out_keys are {planner.out_keys}")
    select = TensorDictModule(node_slot_logits, in_keys=[K.LOGITS, node_key], out_keys=[NODE_LOGITS])
    kwargs = {}
    if default_interaction_type is not None:
        kwargs["default_interaction_type"] = default_interaction_type
    return ProbabilisticActor(
        TensorDictSequential(planner, select),
        in_keys={"logits": NODE_LOGITS, "mask": mask_key},
        out_keys=[action_key],
        distribution_class=MaskedOneHotCategorical if one_hot else MaskedCategorical,
        spec=spec,
        return_log_prob=return_log_prob,
        **kwargs,
    )
