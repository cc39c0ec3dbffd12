r"""``GraphPlanningEnv``: a stateless, natively batched TorchRL environment over a bank of graphs.

An episode is a walk on one graph of the bank from a start node to the goal. At node :math:`i` the
action is a neighbour slot :math:`k` (``Categorical(K)``); the walk moves to
:math:`j = \mathrm{nbr}_{ik}` and pays the edge cost:

.. math::
    s_{t+1} = \mathrm{nbr}_{s_t, a_t}, \qquad r_t = -c_{s_t, a_t}, \qquad
    \text{terminated}_{t+1} = [s_{t+1} = g] \lor [s_{t+1} \text{ has no out-edge}].

An action on a padded slot (``action_mask`` false) leaves the walk in place at zero cost. Where the
bank holds the expert's own cost ``("expert","cost")`` (a hidden cost), :math:`c` is that cost, read
from the bank by ``"graph_index"`` (the observation never carries it unless ``expert=True``); the
observed ``("graph","edge_cost")`` is then only what the policy sees.

An expert rollout therefore returns exactly :math:`-d(s_0)`. The environment never truncates; wrap
it with :class:`~torchrl.envs.StepCounter` for a step cap.
"""
from __future__ import annotations

import logging
from typing import Any, Sequence

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data.tensor_specs import Bounded, Categorical, Composite, Unbounded
from torchrl.envs.common import EnvBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.expert import cost_to_go, with_expert
from torchrl_grmpn.graphs.validation import check_graph_batch

__all__ = ["GraphPlanningEnv", "reset_request", "NODE", "POSITION", "ACTION_MASK", "GRAPH_INDEX", "INIT"]

logger = logging.getLogger(__name__)

NODE = "node"  #: current node, long [*B]
POSITION = "position"  #: position of the current node, float [*B, D]
ACTION_MASK = "action_mask"  #: legal slots of the current node, bool [*B, K]
GRAPH_INDEX = "graph_index"  #: index of the episode's graph in the bank, long [*B]
#: reset inputs: ("init", "graph" | "goal" | "start"), long [*B] each, all optional
INIT = "init"

_GRAPH_LEAVES = ("pos", "node_mask", "nbr", "nbr_mask", "edge_cost")
#: observed features the observation carries when the bank holds them
_FEATURE_LEAVES = ("x", "edge_attr")
_EXPERT_KEYS = (K.EXPERT_DIST, K.EXPERT_ACTION, K.EXPERT_OPTIMAL)


def _row(table: torch.Tensor, node: torch.Tensor) -> torch.Tensor:
    """``table[..., node, :]`` for a ``[*B, N, F]`` table and ``[*B]`` indices -> ``[*B, F]``."""
    idx = node[..., None, None].expand(*node.shape, 1, table.shape[-1])
    return torch.gather(table, -2, idx).squeeze(-2)


class GraphPlanningEnv(EnvBase):
    """Goal-reaching walks on the graphs of a bank; stateless (all episode state in the TensorDict).

    Args:
        graphs: the bank: a graph batch TensorDict (design §3), or anything with ``len()`` whose
            ``bank[index_tensor]`` returns a graph batch with the same ``N`` and ``K`` (a dataset).

    Keyword Args:
        batch_size: the environment's batch size (any shape; ``[B]`` runs ``B`` episodes at once).
        goal: ``"bank"`` keeps each graph's goal; ``"random"`` samples a goal uniformly among the
            nodes with an in-edge at every reset (the expert labels are then recomputed).
        expert: put the expert labels ``("expert", "dist" | "action" | "optimal")`` in the
            observation (hide them from a policy with :class:`HideExpert`), and ``("expert", "cost")``
            when the bank holds it. The labels are those of the expert's cost (``("expert", "cost")``
            when present).
        check_actions: raise ``ValueError`` when an action picks a padded slot (one host sync per
            step). By default (``False``) such an action is a no-op: the walk stays in place at zero
            cost, so unmasked random actions (``env.rand_action``, a ``SerialEnv``) stay valid. Wrap
            the env with :class:`~torchrl.envs.ActionMask` to sample legal slots only.
        seed: seed of the sampler (also settable with :meth:`set_seed`).
        device: device of the outputs.

    Reset samples a graph, a start and a goal for every batch element; ``("init", "graph")``,
    ``("init", "goal")`` and ``("init", "start")`` in the TensorDict given to :meth:`reset` fix any
    of them. Partial resets (a ``"_reset"`` mask) resample only the masked elements. Starts are
    sampled among the nodes that can reach the goal.

    .. note:: TorchRL's auto-reset (``rollout``, collectors) passes only ``"_reset"`` to a reset, so
        the env returns fresh episodes for every element and TorchRL keeps the old ones where the
        mask is false. Transforms that act on the reset output see those fresh values: after a
        partial auto-reset, :class:`~torchrl.envs.ActionMask`'s spec mask is stale for the
        elements that were not reset (the TensorDict's ``"action_mask"`` is right). Sample random
        legal actions with :class:`~torchrl_grmpn.envs.RandomPolicy`, which reads the TensorDict.

    Shapes (observation, for ``batch_size=[B]``):
        - ``("graph", "pos")`` [B, N, D], ``("graph", "nbr" | "nbr_mask" | "edge_cost")`` [B, N, K],
          ``("graph", "x")`` [B, N, F] and ``("graph", "edge_attr")`` [B, N, K, F'] when the bank holds them,
          ``("graph", "node_mask")`` [B, N], ``"goal"``, ``"node"``, ``"graph_index"`` [B],
          ``"position"`` [B, D], ``"action_mask"`` [B, K]; action ``"action"`` [B] in ``[0, K)``;
          ``"reward"``, ``"done"``, ``"terminated"``, ``"truncated"`` [B, 1].

    Examples:
        >>> import torchrl_grmpn as tg
        >>> from torchrl.envs.utils import check_env_specs
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 2.0], goal=2, directed=False)
        >>> env = GraphPlanningEnv(tg.graphs.stack([g, g]), batch_size=[4], seed=0)
        >>> check_env_specs(env)
        >>> td = env.reset()
        >>> td["action_mask"].shape, td["graph", "nbr"].shape
        (torch.Size([4, 2]), torch.Size([4, 3, 2]))
    """

    def __init__(
        self,
        graphs: Any,
        *,
        batch_size: Sequence[int] | torch.Size = (),
        goal: str = "bank",
        expert: bool = False,
        check_actions: bool = False,
        seed: int | None = None,
        device: torch.device | str | None = None,
    ) -> None:
        if goal not in ("bank", "random"):
            raise ValueError(f"goal must be 'bank' or 'random', got {goal!r}")
        if isinstance(graphs, TensorDictBase) and graphs.batch_dims == 0:
            graphs = graphs.unsqueeze(0)  # a single graph (``gb[0]``): a bank of one
        if not hasattr(graphs, "__len__") or not hasattr(graphs, "__getitem__"):
            raise TypeError("graphs must be a graph batch TensorDict or an indexable bank, "
                            f"got {type(graphs).__name__}")
        if len(graphs) == 0:
            raise ValueError("graphs must hold at least one graph")
        super().__init__(device=device, batch_size=torch.Size(batch_size))
        if isinstance(graphs, TensorDictBase):
            graphs = check_graph_batch(graphs, "graphs")
            has = all(k in graphs.keys(include_nested=True) for k in _EXPERT_KEYS)
            if goal == "bank" and not has:
                graphs = with_expert(_graph_part(graphs).clone())
            if goal == "bank":
                self._check_starts(graphs.get(K.EXPERT_DIST), graphs, "graphs")
        probe = check_graph_batch(graphs[torch.tensor([0])], "graphs[0]")
        self.bank = graphs
        self.goal_mode = goal
        self.expert = bool(expert)
        self.check_actions = bool(check_actions)
        _, self.num_nodes, self.num_slots = probe.get(K.NBR).shape
        self.pos_dim = probe.get(K.POS).shape[-1]
        self.float_dtype = probe.get(K.POS).dtype
        present = probe.keys(include_nested=True)
        #: the bank's observed features, ``{"x": F, "edge_attr": F'}`` for those it holds
        self.features = {leaf: probe.get((K.GRAPH, leaf)).shape[-1] for leaf in _FEATURE_LEAVES
                         if (K.GRAPH, leaf) in present}
        #: the reward is the expert's hidden cost, read from the bank (not the observed edge_cost)
        self.hidden_cost = K.EXPERT_COST in present
        self._make_specs()
        self.rng = torch.Generator()
        self._set_seed(seed)

    # ------------------------------------------------------------------ specs
    def _make_specs(self) -> None:
        bs, dev = self.batch_size, self.device
        N, Kk, D, dt = self.num_nodes, self.num_slots, self.pos_dim, self.float_dtype
        graph = Composite(
            pos=Unbounded(shape=(*bs, N, D), dtype=dt, device=dev),
            node_mask=Categorical(2, shape=(*bs, N), dtype=torch.bool, device=dev),
            nbr=Bounded(low=0, high=N - 1, shape=(*bs, N, Kk), dtype=torch.long, device=dev),
            nbr_mask=Categorical(2, shape=(*bs, N, Kk), dtype=torch.bool, device=dev),
            edge_cost=Unbounded(shape=(*bs, N, Kk), dtype=dt, device=dev),
            shape=bs,
            device=dev,
        )
        if "x" in self.features:
            graph["x"] = Unbounded(shape=(*bs, N, self.features["x"]), dtype=dt, device=dev)
        if "edge_attr" in self.features:
            graph["edge_attr"] = Unbounded(shape=(*bs, N, Kk, self.features["edge_attr"]), dtype=dt, device=dev)
        obs = Composite(
            {
                K.GRAPH: graph,
                K.GOAL: Categorical(N, shape=bs, dtype=torch.long, device=dev),
                NODE: Categorical(N, shape=bs, dtype=torch.long, device=dev),
                GRAPH_INDEX: Categorical(len(self.bank), shape=bs, dtype=torch.long, device=dev),
                POSITION: Unbounded(shape=(*bs, D), dtype=dt, device=dev),
                ACTION_MASK: Categorical(2, shape=(*bs, Kk), dtype=torch.bool, device=dev),
            },
            shape=bs,
            device=dev,
        )
        if self.expert:
            obs[K.EXPERT] = Composite(
                dist=Unbounded(shape=(*bs, N), dtype=dt, device=dev),
                action=Bounded(low=-1, high=Kk - 1, shape=(*bs, N), dtype=torch.long, device=dev),
                optimal=Categorical(2, shape=(*bs, N, Kk), dtype=torch.bool, device=dev),
                shape=bs,
                device=dev,
            )
            if self.hidden_cost:
                obs[K.EXPERT_COST] = Unbounded(shape=(*bs, N, Kk), dtype=dt, device=dev)
        self.observation_spec = obs
        self.state_spec = obs.clone()
        self.action_spec = Categorical(Kk, shape=bs, dtype=torch.long, device=dev)
        self.reward_spec = Unbounded(shape=(*bs, 1), dtype=dt, device=dev)
        done = Categorical(2, shape=(*bs, 1), dtype=torch.bool, device=dev)
        self.full_done_spec = Composite(
            done=done, terminated=done.clone(), truncated=done.clone(), shape=bs, device=dev
        )

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _check_starts(dist: torch.Tensor, graphs: TensorDictBase, name: str) -> None:
        N = dist.shape[-1]
        not_goal = torch.arange(N) != graphs.get(K.GOAL).unsqueeze(-1)
        ok = (torch.isfinite(dist) & graphs.get(K.NODE_MASK) & not_goal).any(-1)
        if not ok.all():
            bad = (~ok).nonzero().flatten()[:5].tolist()
            raise ValueError(f"{name}: graphs {bad} have no node other than the goal that can reach the goal")

    def _sample(self, weights: torch.Tensor) -> torch.Tensor:
        return torch.multinomial(weights.float(), 1, generator=self.rng).squeeze(-1)

    def _init(self, tensordict: TensorDictBase | None, name: str, n: int) -> torch.Tensor | None:
        if tensordict is None or (INIT, name) not in tensordict.keys(include_nested=True):
            return None
        value = tensordict.get((INIT, name))
        if value.shape != self.batch_size or value.dtype != torch.long:
            raise ValueError(
                f"reset input ('init', {name!r}) must be a long tensor of shape {list(self.batch_size)}, "
                f"got {value.dtype} {list(value.shape)}"
            )
        return value.reshape(n).cpu()

    # ------------------------------------------------------------------ reset / step
    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        n = self.batch_size.numel()
        reset = None
        if tensordict is not None and "_reset" in tensordict.keys():
            reset = tensordict.get("_reset").reshape(n).cpu()
        inits = {name: self._init(tensordict, name, n) for name in ("graph", "goal", "start")}
        partial = reset is not None and not bool(reset.all())
        present = tensordict.keys(include_nested=True) if tensordict is not None else ()
        has_state = all(k in present for k in (NODE, K.GOAL, GRAPH_INDEX, K.NBR))
        if partial and has_state:
            # only the masked elements get a new episode; the others keep theirs, so that transforms
            # acting on the reset output (ActionMask, NodeFeatures, ...) see the right state
            rows = reset.nonzero().squeeze(-1)
            new = self._new_episodes(rows.numel(), *(v[rows] if v is not None else None for v in inits.values()))
            old = tensordict.select(*new.keys(True, True), strict=False).reshape(n).to("cpu")
            if set(old.keys(True, True)) == set(new.keys(True, True)):
                out = old.clone()
                out[rows] = new
            else:  # the input holds no state to keep: start every element afresh
                out = self._new_episodes(n, *inits.values())
        else:
            out = self._new_episodes(n, *inits.values())
        out = out.reshape(self.batch_size)
        if tensordict is not None and INIT in tensordict.keys():
            out.set(INIT, tensordict.get(INIT).cpu())
        return out.to(self.device) if self.device is not None else out

    def _new_episodes(
        self, n: int, idx: torch.Tensor | None, goal: torch.Tensor | None, start: torch.Tensor | None
    ) -> TensorDictBase:
        """Sample (or take) a graph, goal and start for ``n`` new episodes: a ``[n]`` state."""
        N = self.num_nodes
        if idx is None:
            idx = torch.randint(len(self.bank), (n,), generator=self.rng)
        elif (idx < 0).any() or (idx >= len(self.bank)).any():
            raise ValueError(f"reset input ('init', 'graph') holds an index outside [0, {len(self.bank)})")
        graphs = self.bank[idx]
        if not isinstance(graphs, TensorDictBase) or graphs.get(K.NBR).shape != (n, N, self.num_slots):
            raise ValueError(f"graphs[index] must return a graph batch of N={N}, K={self.num_slots}")
        graphs = graphs.to("cpu")
        relabel = goal is not None or self.goal_mode == "random"
        node_mask, nbr, nbr_mask = graphs.get(K.NODE_MASK), graphs.get(K.NBR), graphs.get(K.NBR_MASK)
        if goal is None and self.goal_mode == "random":
            indeg = torch.zeros(n, N, dtype=torch.long).scatter_add_(1, nbr.flatten(1), nbr_mask.flatten(1).long())
            cand = node_mask & (indeg > 0)
            if not cand.any(-1).all():
                raise ValueError("goal='random' needs every graph to have an edge")
            goal = self._sample(cand)
        if goal is not None:
            if (goal < 0).any() or (goal >= N).any() or not node_mask.gather(1, goal[:, None]).all():
                raise ValueError("reset input ('init', 'goal') must point to real nodes")
            graphs = _graph_part(graphs).clone()
            graphs.set(K.GOAL, goal)
        has_labels = all(k in graphs.keys(include_nested=True) for k in _EXPERT_KEYS)
        if self.expert and (relabel or not has_labels):
            graphs = with_expert(_graph_part(graphs).clone() if not relabel else graphs)
        if K.EXPERT_DIST in graphs.keys(include_nested=True) and (self.expert or not relabel):
            dist = graphs.get(K.EXPERT_DIST)
        else:
            dist = cost_to_go(graphs)
        goal = graphs.get(K.GOAL)
        if start is None:
            self._check_starts(dist, graphs, "graphs")
            cand = node_mask & torch.isfinite(dist) & (torch.arange(N) != goal[:, None])
            start = self._sample(cand)
        elif (start < 0).any() or (start >= N).any() or not node_mask.gather(1, start[:, None]).all() or (
            start == goal
        ).any():
            raise ValueError("reset input ('init', 'start') must point to real nodes other than the goal")
        out = TensorDict(
            {
                K.GRAPH: graphs.get(K.GRAPH).select(*_GRAPH_LEAVES, *self.features),
                K.GOAL: goal,
                NODE: start,
                GRAPH_INDEX: idx,
                POSITION: _row(graphs.get(K.POS), start),
                ACTION_MASK: _row(nbr_mask, start),
                "done": torch.zeros(n, 1, dtype=torch.bool),
                "terminated": torch.zeros(n, 1, dtype=torch.bool),
                "truncated": torch.zeros(n, 1, dtype=torch.bool),
            },
            batch_size=[n],
        )
        if self.expert:
            out.set(K.EXPERT_DIST, graphs.get(K.EXPERT_DIST).to(self.float_dtype))
            out.set(K.EXPERT_ACTION, graphs.get(K.EXPERT_ACTION))
            out.set(K.EXPERT_OPTIMAL, graphs.get(K.EXPERT_OPTIMAL))
            if self.hidden_cost:
                out.set(K.EXPERT_COST, graphs.get(K.EXPERT_COST))
        return out

    def _expert_cost(self, index: torch.Tensor) -> torch.Tensor:
        """The bank's ``("expert","cost")`` ``[*B, N, K]`` of the graphs ``index`` ``[*B]``."""
        flat = index.reshape(-1).cpu()
        cost = self.bank.get(K.EXPERT_COST)[flat] if isinstance(self.bank, TensorDictBase) else \
            self.bank[flat].get(K.EXPERT_COST)
        return cost.reshape(*index.shape, *cost.shape[-2:]).to(index.device)

    def _check_action(self, action: torch.Tensor, node: torch.Tensor) -> torch.Tensor:
        """The action as a long ``[*B]`` tensor of slots in ``[0, K)``, or a ``TypeError``/``ValueError``.

        One host sync per step (the range check): an out-of-range slot would otherwise fail deep in a
        gather (or, on a GPU, as a device-side assert that ends the process).
        """
        Kk = self.num_slots
        if action is None:
            raise ValueError("the TensorDict given to step has no 'action' entry (a [*batch_size] slot index)")
        if not torch.is_tensor(action):
            raise TypeError(f"action must be a long tensor of slot indices, got {type(action).__name__}")
        if action.dtype == torch.bool or action.is_floating_point() or action.is_complex():
            raise TypeError(
                f"action must be an integer tensor of neighbour slots in [0, {Kk}) (Categorical({Kk}), "
                f"not one-hot), got dtype {action.dtype}"
            )
        if action.shape != node.shape:
            if action.numel() != node.numel():
                raise ValueError(
                    f"action must have shape {list(node.shape)} (one slot index per episode, the env "
                    f"batch size), got {list(action.shape)}"
                )
            action = action.reshape(node.shape)
        action = action.long()
        bad = (action < 0) | (action >= Kk)
        if bool(bad.any()):
            where = bad.nonzero()[0].tolist()
            raise ValueError(
                f"action must hold neighbour slots in [0, {Kk}) (K = {Kk} slots), got {int(action[tuple(where)])} "
                f"at batch index {where}"
            )
        return action

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        present = tensordict.keys(include_nested=True)
        needed = (NODE, K.GOAL, K.NBR, K.NBR_MASK, K.EDGE_COST, K.POS) + ((GRAPH_INDEX,) if self.hidden_cost else ())
        missing = [k for k in needed if k not in present]
        if missing:
            raise ValueError(
                f"the TensorDict given to step lacks the episode state {missing}; step the TensorDict "
                "that reset (or the previous step) returned"
            )
        node = tensordict.get(NODE)
        action = self._check_action(tensordict.get("action", None), node)
        nbr, nbr_mask = tensordict.get(K.NBR), tensordict.get(K.NBR_MASK)
        legal = torch.gather(_row(nbr_mask, node), -1, action.unsqueeze(-1)).squeeze(-1)
        if self.check_actions and not bool(legal.all()):
            raise ValueError("action picks a padded slot (see 'action_mask'); wrap the env with ActionMask")
        target = torch.gather(_row(nbr, node), -1, action.unsqueeze(-1)).squeeze(-1)
        paid = self._expert_cost(tensordict.get(GRAPH_INDEX)) if self.hidden_cost else tensordict.get(K.EDGE_COST)
        cost = torch.gather(_row(paid.to(self.float_dtype), node), -1, action.unsqueeze(-1)).squeeze(-1)
        new = torch.where(legal, target, node)
        cost = torch.where(legal, cost, torch.zeros_like(cost))
        mask = _row(nbr_mask, new)
        terminated = ((new == tensordict.get(K.GOAL)) | ~mask.any(-1)).unsqueeze(-1)
        out = tensordict.select(K.GRAPH, K.GOAL, GRAPH_INDEX, K.EXPERT, strict=False).copy()
        out.update(
            {
                NODE: new,
                POSITION: _row(tensordict.get(K.POS), new),
                ACTION_MASK: mask,
                "reward": -cost.unsqueeze(-1),
                "done": terminated.clone(),
                "terminated": terminated,
                "truncated": torch.zeros_like(terminated),
            }
        )
        return out

    def _set_seed(self, seed: int | None) -> None:
        if seed is None:
            seed = int(torch.empty((), dtype=torch.int64).random_().item())
        self.rng.manual_seed(int(seed))


def _graph_part(graphs: TensorDictBase) -> TensorDictBase:
    """The graph entries the expert labels are computed from (the hidden cost and features kept)."""
    return graphs.select(*K.REQUIRED_KEYS, K.EXPERT_COST, K.NODE_X, K.EDGE_ATTR, strict=False)


def reset_request(
    env: EnvBase,
    *,
    graph: Sequence[int] | torch.Tensor | None = None,
    goal: Sequence[int] | torch.Tensor | None = None,
    start: Sequence[int] | torch.Tensor | None = None,
) -> TensorDictBase:
    """A TensorDict for ``env.reset(...)`` that fixes the graph, goal and/or start of every episode.

    Each given argument is a ``[*env.batch_size]`` sequence of indices (``goal`` and ``start`` are
    node indices of the episode's graph); the others are sampled.

    Examples:
        >>> import torchrl_grmpn as tg
        >>> g = tg.graphs.from_edge_list([[0, 1], [1, 2]], cost=[1.0, 2.0], goal=2, directed=False)
        >>> env = GraphPlanningEnv(g, batch_size=[2])
        >>> env.reset(reset_request(env, start=[0, 1]))["node"].tolist()
        [0, 1]
    """
    fields = {}
    for name, value in (("graph", graph), ("goal", goal), ("start", start)):
        if value is not None:
            t = torch.as_tensor(value, dtype=torch.long)
            if t.shape != env.batch_size:
                raise ValueError(f"{name} must have shape {list(env.batch_size)} (the env batch size), "
                                 f"got {list(t.shape)}")
            fields[name] = t
    if not fields:
        raise ValueError("give at least one of graph, goal, start")
    return TensorDict({INIT: TensorDict(fields, batch_size=env.batch_size)}, batch_size=env.batch_size)
