r"""Planning metrics on a model's neighbour-slot logits: Acc, Succ, Diff (two conventions), %Opt, route match.

- :mod:`~torchrl_grmpn.metrics.scores`: :func:`evaluate` (the definitions, in math), :func:`parse_threshold`;
- :mod:`~torchrl_grmpn.metrics.moves`: a policy's slot logits, the nodes that count, its optimal moves (Acc), the
  runner-up gap (near-ties);
- :mod:`~torchrl_grmpn.metrics.rollout`: greedy rollouts from every node at once (Succ, Diff, %Opt, loops);
- :mod:`~torchrl_grmpn.metrics.routes`: :func:`route_match`, against held-out recorded routes.

Every metric is pooled over all nodes of all graphs of a batch, in the expert's cost.
"""
from torchrl_grmpn.metrics.moves import (NEAR_TIE, accuracy, counted_nodes, logits_of, masked_logits, optimal_moves,
                                        runner_up_gap, values_to_logits)
from torchrl_grmpn.metrics.rollout import greedy_rollout
from torchrl_grmpn.metrics.routes import route_match
from torchrl_grmpn.metrics.scores import OPT_RTOL, THRESHOLDS, evaluate, parse_threshold

__all__ = ["evaluate", "values_to_logits", "greedy_rollout", "accuracy", "optimal_moves", "counted_nodes", "THRESHOLDS",
           "OPT_RTOL", "route_match", "parse_threshold", "logits_of", "masked_logits", "runner_up_gap", "NEAR_TIE"]
