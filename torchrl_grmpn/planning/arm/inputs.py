"""Checks of the arm planner's arguments: configurations within the joint limits, counts, seeds, steps.

Each raises a ``TypeError`` or ``ValueError`` that names the argument. :func:`random_free_configuration`
draws a valid configuration for examples and tests.
"""
from __future__ import annotations

from typing import Sequence, Union

import numpy as np
import torch

from torchrl_grmpn.domains.baxter.checkers import fcl_checker, torch_checker
from torchrl_grmpn.domains.baxter.scene import Scene

__all__ = ["Configuration", "random_free_configuration"]

#: 7 joint angles (radians, ``right_s0 ... right_w2``): a sequence, an array or a tensor
Configuration = Union[Sequence[float], np.ndarray, torch.Tensor]


def _as_rng(seed) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed must be an int or a numpy.random.Generator, got {type(seed).__name__}")
    return np.random.default_rng(int(seed))


def _configuration(q, name: str, arm) -> np.ndarray:
    """``q`` as a float64 ``[7]`` within ``arm``'s joint limits, or a ``TypeError`` / ``ValueError`` naming ``name``."""
    if isinstance(q, (str, bytes)) or q is None:
        raise TypeError(f"{name} must be 7 joint angles (a sequence or an array of numbers), got {type(q).__name__}")
    try:
        a = np.asarray(q.detach().cpu() if torch.is_tensor(q) else q)
    except (TypeError, ValueError) as err:
        raise TypeError(f"{name} must be 7 joint angles, got {type(q).__name__} ({err})") from None
    if a.dtype == bool or not (np.issubdtype(a.dtype, np.number)):
        raise TypeError(f"{name} must hold numbers, got dtype {a.dtype}")
    if np.iscomplexobj(a):
        raise TypeError(f"{name} must hold real numbers, got dtype {a.dtype}")
    if a.shape != (7,):
        raise ValueError(f"{name} must hold 7 joint angles (shape (7,)), got shape {a.shape}")
    a = a.astype(np.float64)
    bad = np.flatnonzero(~np.isfinite(a))
    if len(bad):
        raise ValueError(f"{name} has non-finite joint angles at {bad.tolist()}: {a[bad].tolist()}")
    out = np.flatnonzero((a < arm.lower) | (a > arm.upper))
    if len(out):
        j = int(out[0])
        more = f" (and {len(out) - 1} more joints)" if len(out) > 1 else ""
        raise ValueError(f"{name}: joint {j} ({arm.joint_names[j]}) = {a[j]:.4f} is outside its limits "
                         f"[{arm.lower[j]:.4f}, {arm.upper[j]:.4f}]{more}")
    return a


def _positive_int(value, name: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an int, got {type(value).__name__}")
    if value < low:
        raise ValueError(f"{name} must be >= {low}, got {value}")
    return int(value)


def _check_steps(steps) -> None:
    if steps is None or steps == "auto":
        return
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"steps must be a positive int, 'auto' or None, got {steps!r}")


def _net_device(net) -> torch.device:
    if isinstance(net, torch.nn.Module):
        for p in net.parameters():
            return p.device
    return torch.device("cpu")


def random_free_configuration(scene: Scene, rng: int | np.random.Generator, *, device: str = "cpu",
                              max_tries: int = 100) -> np.ndarray:
    """A configuration drawn uniformly within the joint limits until it is free in ``scene``.

    Free means free under FCL *and* under the (conservative) torch checker the roadmap is built with, so
    that the roadmap can connect it. Draws batches of 64; ``max_tries`` batches at most.

    Shapes:
        - returns ``[7]`` float64.

    Examples:
        >>> import numpy as np
        >>> from torchrl_grmpn.domains.baxter.scene import random_scene
        >>> random_free_configuration(random_scene(np.random.default_rng(0)), 0).shape
        (7,)
    """
    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    rng = _as_rng(rng)
    fcl = fcl_checker(scene)
    chk = torch_checker(device, scene)
    for _ in range(_positive_int(max_tries, "max_tries", 1)):
        q = fcl.arm.sample(64, rng)
        ok = ~chk.check(torch.from_numpy(q)).cpu().numpy()
        for i in np.flatnonzero(ok):
            if not fcl.check(q[i : i + 1])[0]:
                return q[i]
    raise RuntimeError(f"no collision-free configuration in {64 * max_tries} draws (scene too cluttered?)")
