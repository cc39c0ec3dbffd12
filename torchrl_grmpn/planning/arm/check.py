r"""The exact check of an arm motion: every state at the edge resolution through the FCL checker.

The states are those of :func:`~torchrl_grmpn.domains.baxter.prm.motion_states`: the path's nodes and
the interior states where each joint :math:`j` moves at most ``resolution`` :math:`\cdot\, r_j` of its
range between consecutive states.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import numpy as np

from torchrl_grmpn.domains.baxter.prm import motion_states
from torchrl_grmpn.planning.arm.inputs import Configuration

if TYPE_CHECKING:
    from torchrl_grmpn.domains.baxter.fcl_checker import FCLChecker

__all__ = ["path_is_collision_free", "checked_states"]


def checked_states(checker: FCLChecker, path: np.ndarray, resolution: float) -> tuple[np.ndarray, bool]:
    """The states of ``path`` [T, 7] at the edge resolution, and whether all of them are free under ``checker``."""
    states = motion_states(path, checker.arm.joint_range, resolution)
    return states, not bool(np.asarray(checker.check(states)).any())


def path_is_collision_free(checker: FCLChecker, path: np.ndarray | Sequence[Configuration],
                           resolution: float = 0.01) -> bool:
    """Whether the joint-space polyline ``path`` is free under ``checker`` at the edge resolution.

    Checks every state of :func:`~torchrl_grmpn.domains.baxter.prm.motion_states` (the path's nodes and the
    interior states the roadmap's edge validation checks: each joint moves at most ``resolution`` of its
    range :math:`r_j` between consecutive states).

    Args:
        checker: an :class:`~torchrl_grmpn.domains.baxter.fcl_checker.FCLChecker` (anything with
            ``check(q [B, 7]) -> [B]`` bool and an ``arm``).
        path: ``[T, 7]`` configurations.
        resolution: the checking step as a fraction of each joint's range.

    Examples:
        >>> import numpy as np
        >>> from torchrl_grmpn.domains.baxter.fcl_checker import FCLChecker
        >>> from torchrl_grmpn.domains.baxter.scene import random_scene
        >>> chk = FCLChecker(random_scene(np.random.default_rng(0)))
        >>> path_is_collision_free(chk, np.zeros((2, 7)))
        True
    """
    return checked_states(checker, np.asarray(path), resolution)[1]
