"""The process's collision checkers, built once and reused: one torch checker per device, one FCL checker.

Building a checker loads the robot (URDF, meshes, the body's distance fields); a scene only replaces its
obstacles. The ``"baxter"`` generator and the arm planner (:mod:`torchrl_grmpn.planning.arm`) share them.

Examples:
    >>> import numpy as np
    >>> from torchrl_grmpn.domains.baxter.scene import random_scene
    >>> scene = random_scene(np.random.default_rng(0))
    >>> fcl_checker(scene) is fcl_checker(scene), fcl_checker(scene).scene is scene
    (True, True)
"""
from __future__ import annotations

from torchrl_grmpn.domains.baxter.fcl_checker import FCLChecker
from torchrl_grmpn.domains.baxter.scene import Scene
from torchrl_grmpn.domains.baxter.torch_checker import TorchChecker

__all__ = ["torch_checker", "fcl_checker"]

_TORCH: dict[str, TorchChecker] = {}
_FCL: list[FCLChecker] = []  # one FCLChecker per process (its scene is replaced per call)


def torch_checker(device: str = "cpu", scene: Scene | None = None, *, force: bool = False) -> TorchChecker:
    """The process's torch checker on ``device``; holding ``scene`` when one is given (set again when ``force``)."""
    device = str(device)
    if device not in _TORCH:
        _TORCH[device] = TorchChecker(None, device=device)
    chk = _TORCH[device]
    if scene is not None and (force or chk.scene is not scene):
        chk.set_scene(scene)
    return chk


def fcl_checker(scene: Scene) -> FCLChecker:
    """The process's FCL checker, holding ``scene``."""
    if not _FCL:
        _FCL.append(FCLChecker(scene))
    chk = _FCL[0]
    if chk.scene is not scene:
        chk.set_scene(scene)
    return chk
