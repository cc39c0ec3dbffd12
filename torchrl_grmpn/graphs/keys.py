"""Names of the entries of a graph batch (design.md §3).

A graph batch is a :class:`~tensordict.TensorDict` with ``batch_size=[B]`` whose graphs are padded to
``N`` nodes and ``K`` neighbour slots. Every key the project reads or writes is named here, so that a
typo is an ``AttributeError`` rather than a silent new entry.

============================  =============  =====================================================
key                           shape          meaning
============================  =============  =====================================================
``("graph", "pos")``          [B, N, D]      node coordinates or configurations (float)
``("graph", "node_mask")``    [B, N]         real node (bool)
``("graph", "nbr")``          [B, N, K]      k-th out-neighbour (long; padding points to the node)
``("graph", "nbr_mask")``     [B, N, K]      real edge (bool)
``("graph", "edge_cost")``    [B, N, K]      edge cost (float, >= 0)
``("graph", "x")``            [B, N, F]      observed node features (float, optional; PyG's ``x``)
``("graph", "edge_attr")``    [B, N, K, F']  observed edge features (float, optional; PyG's ``edge_attr``)
``"goal"``                    [B]            goal node (long)
``("expert", "dist")``        [B, N]         cost-to-go to the goal (inf where unreachable)
``("expert", "action")``      [B, N]         one optimal slot per node (-1 at the goal/unreachable)
``("expert", "optimal")``     [B, N, K]      every optimal slot (ties within a relative 1e-9)
``("expert", "cost")``        [B, N, K]      the cost the expert plans with (float, >= 0, optional;
                                             hidden from every planner; default: ``edge_cost``)
``("demo", "mask")``          [B, N]         nodes on demonstration trajectories
``("demo", "next")``          [B, N]         demonstrated next node (long; -1 off the recorded routes)
``("lattice", "free")``       [B, H, W]      free cells of a maze image (lattice domains only)
``"value"``                   [B, N]         a planner's value of every node (last step)
``"values"``                  [B, k, N]      a planner's value after every processing step
``"logits"``                  [B, N, K]      slot logits (``-inf`` on padded or missing slots)
``"step_logits"``             [B, k, N, K]   slot logits after every step (deep supervision)
============================  =============  =====================================================
"""
from __future__ import annotations

GRAPH = "graph"
POS = ("graph", "pos")
NODE_MASK = ("graph", "node_mask")
NBR = ("graph", "nbr")
NBR_MASK = ("graph", "nbr_mask")
EDGE_COST = ("graph", "edge_cost")
#: observed node features ``[B, N, F]`` and edge features ``[B, N, K, F']`` (optional)
NODE_X = ("graph", "x")
EDGE_ATTR = ("graph", "edge_attr")
GOAL = "goal"

EXPERT = "expert"
EXPERT_DIST = ("expert", "dist")
EXPERT_ACTION = ("expert", "action")
EXPERT_OPTIMAL = ("expert", "optimal")
#: the cost the expert plans with, ``[B, N, K]``, hidden from every planner (optional: ``EDGE_COST`` when absent)
EXPERT_COST = ("expert", "cost")

DEMO_MASK = ("demo", "mask")
#: the demonstrated next node ``[B, N]`` on recorded routes (long, -1 elsewhere): supervision without a cost
DEMO_NEXT = ("demo", "next")

#: lattice domains (mazes): the free-cell image ``[B, H, W]`` (bool); node ``pos`` is ``(row, col)``
LATTICE_FREE = ("lattice", "free")

#: outputs of planner modules
VALUE = "value"  # [B, N] value of every node after the last step
VALUES = "values"  # [B, k, N] value after every step (deep supervision)
LOGITS = "logits"  # [B, N, K] neighbour-slot logits, -inf on padded/missing slots
STEP_LOGITS = "step_logits"  # [B, k, N, K] slot logits after every step (deep supervision)

#: keys every graph batch must hold
REQUIRED_KEYS = (POS, NODE_MASK, NBR, NBR_MASK, EDGE_COST, GOAL)

#: keys indexed by node ([B, N, ...]) and the value that fills padded nodes
NODE_KEYS_PAD = {
    POS: 0.0,
    NODE_MASK: False,
    EXPERT_DIST: float("inf"),
    EXPERT_ACTION: -1,
    DEMO_MASK: False,
    NODE_X: 0.0,
    DEMO_NEXT: -1,
}

#: keys indexed by node and slot ([B, N, K]) and the value that fills padded slots;
#: ``NBR`` is special-cased: padding points to the node itself
SLOT_KEYS_PAD = {
    NBR: None,
    NBR_MASK: False,
    EDGE_COST: 0.0,
    EXPERT_OPTIMAL: False,
    EXPERT_COST: 0.0,
    EDGE_ATTR: 0.0,  # [B, N, K, F']: the trailing feature dimension is kept
}
