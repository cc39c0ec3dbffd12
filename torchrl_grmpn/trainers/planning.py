"""Deprecated: moved to :mod:`torchrl_grmpn.planning.graph`; this name re-exports it for old code."""
import warnings

from torchrl_grmpn.planning.graph import greedy_path, plan, read_graph_file

__all__ = ["greedy_path", "plan", "read_graph_file"]

warnings.warn("torchrl_grmpn.trainers.planning moved to torchrl_grmpn.planning", DeprecationWarning, stacklevel=2)
