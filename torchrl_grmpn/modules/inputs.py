r"""Raw node and edge inputs a planner builds from a plain graph batch.

Node inputs (``node_inputs=``), with :math:`\mathbb 1_g` the goal flag and :math:`x` the positions:

* ``"goal"``: :math:`[\mathbb 1_g(i)]` (lattices, where only the goal matters);
* ``"relative"``: :math:`[\mathbb 1_g(i),\; x_g - x_i]` (irregular graphs and roadmaps);
* ``"direction"``: :math:`[\mathbb 1_g(i),\; (x_g - x_i) / \max(\lVert x_g - x_i \rVert, \epsilon)]`, the unit
  vector towards the goal: bounded, and the same on a graph drawn at any scale or size;
* ``"config"``: :math:`[\mathbb 1_g(i),\; x_i,\; x_g]` (raw configurations, for arms);
* ``"position"``: :math:`[\mathbb 1_g(i),\; x_i]` (where a node is, not where its goal is: what a cost of
  moving there may depend on).

Edge inputs (``edge_inputs=``) of the edge :math:`i \to j` with cost :math:`c_{ij}`:

* ``"cost_rel"``: :math:`[c_{ij},\; x_j - x_i]`; ``"cost"``: :math:`[c_{ij}]`; ``"rel"``: :math:`[x_j - x_i]`;
* ``"ones"``: :math:`[1]`, the parity setting of the original code (every edge feature 1.0).
"""
from __future__ import annotations

import torch

from torchrl_grmpn.modules.ops import gather_goal, gather_nodes, goal_flag

__all__ = ["NODE_INPUTS", "EDGE_INPUTS", "node_input_dim", "edge_input_dim", "node_inputs", "edge_inputs"]

NODE_INPUTS = ("goal", "relative", "direction", "config", "position")
EDGE_INPUTS = ("cost_rel", "cost", "rel", "ones")


def _check(name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{name} must be one of {list(choices)}, got {value!r}")


def node_input_dim(mode: str, pos_dim: int) -> int:
    """Width of :func:`node_inputs`.

    Examples:
        >>> node_input_dim("relative", 2)
        3
    """
    _check("node_inputs", mode, NODE_INPUTS)
    return {"goal": 1, "relative": 1 + pos_dim, "direction": 1 + pos_dim, "config": 1 + 2 * pos_dim,
            "position": 1 + pos_dim}[mode]


def edge_input_dim(mode: str, pos_dim: int) -> int:
    """Width of :func:`edge_inputs`.

    Examples:
        >>> edge_input_dim("cost_rel", 2)
        3
    """
    _check("edge_inputs", mode, EDGE_INPUTS)
    return {"cost_rel": 1 + pos_dim, "cost": 1, "rel": pos_dim, "ones": 1}[mode]


def node_inputs(mode: str, pos: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """Node inputs ``[B, N, F]`` from positions ``[B, N, D]`` and goals ``[B]``.

    Examples:
        >>> pos = torch.tensor([[[0.0, 0.0], [1.0, 2.0]]])
        >>> node_inputs("relative", pos, torch.tensor([1])).tolist()
        [[[0.0, 1.0, 2.0], [1.0, 0.0, 0.0]]]
        >>> [round(v, 4) for v in node_inputs("direction", pos * 10, torch.tensor([1]))[0, 0].tolist()]
        [0.0, 0.4472, 0.8944]
    """
    _check("node_inputs", mode, NODE_INPUTS)
    flag = goal_flag(goal, pos.shape[1], pos.dtype).unsqueeze(-1)
    if mode == "goal":
        return flag
    if mode == "position":
        return torch.cat([flag, pos], -1)
    gpos = gather_goal(pos, goal)
    if mode == "relative":
        return torch.cat([flag, gpos - pos], -1)
    if mode == "direction":
        rel = gpos - pos
        return torch.cat([flag, rel / rel.norm(dim=-1, keepdim=True).clamp_min(1e-6)], -1)
    return torch.cat([flag, pos, gpos.expand_as(pos)], -1)


def edge_inputs(mode: str, pos: torch.Tensor, edge_cost: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """Edge inputs ``[B, N, K, F]``; ``index`` is :func:`~torchrl_grmpn.modules.ops.flat_index` of ``nbr``.

    Examples:
        >>> from torchrl_grmpn.modules.ops import flat_index
        >>> pos = torch.tensor([[[0.0, 0.0], [3.0, 4.0]]])
        >>> nbr = torch.tensor([[[1], [0]]]); cost = torch.tensor([[[5.0], [5.0]]])
        >>> edge_inputs("cost_rel", pos, cost, flat_index(nbr))[0, 0].tolist()
        [[5.0, 3.0, 4.0]]
    """
    _check("edge_inputs", mode, EDGE_INPUTS)
    c = edge_cost.unsqueeze(-1).to(pos.dtype)
    if mode == "ones":
        return torch.ones_like(c)
    if mode == "cost":
        return c
    rel = gather_nodes(pos, index, edge_cost.shape) - pos.unsqueeze(2)
    return rel if mode == "rel" else torch.cat([c, rel], -1)
