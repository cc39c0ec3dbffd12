r"""The ``"baxter_clearance"`` generator: Baxter roadmaps whose expert keeps the arm clear of the tables.

The roadmap, scene, goal and starts are those of :func:`~torchrl_grmpn.domains.baxter.generator.baxter_generator`
(same parameters, same draws). The planner is given each edge's joint-space length :math:`L` and, at every
node, ``x`` = the readings of proximity sensors at a few points of the arm (the elbow, the forearm, the wrist
and the gripper base by default, :data:`SENSOR_LINKS`): the distance from each sensor point to the nearest
obstacle, capped at ``max_range``. That is never the arm's clearance itself, which is over every covering
sphere of the arm, less its radius. The expert plans on

.. math::
    c_{uv} = L \cdot \frac{1}{P} \sum_{p=1}^{P} \Big(1 + \lambda \exp\!\big(-\operatorname{clr}(q_p) / \sigma\big)\Big),
    \qquad \operatorname{clr}(q) = \max\Big(\min_i \big(d(c_i(q), \mathcal O) - \rho_i\big), 0\Big),

with :math:`q_p` the ``cost_points`` configurations evenly spaced along the straight edge (both ends
included), :math:`c_i(q)`, :math:`\rho_i` the centres and radii of the torch checker's covering spheres
(:class:`~torchrl_grmpn.domains.baxter.torch_checker.TorchChecker`) and :math:`d(\cdot, \mathcal O)` the
exact distance to the scene's boxes and cylinders. So :math:`L \le c_{uv} \le (1 + \lambda) L` and
:math:`c_{uv} = c_{vu}`. Defaults: :math:`\lambda = 4`, :math:`\sigma = 0.15` m (the arm's links keep tens of
centimetres from the tables on most roadmap edges), sensors capped at 0.5 m.

Examples:
    >>> import numpy as np
    >>> s = baxter_clearance(np.random.default_rng(0), num_nodes=40, num_starts=5)
    >>> s.x.shape, bool((s.expert_cost >= s.cost - 1e-9).all()), bool((s.x <= 0.5).all())
    ((40, 4), True, True)
"""
from __future__ import annotations

import numpy as np
import torch

from torchrl_grmpn.domains.baxter.checkers import torch_checker
from torchrl_grmpn.domains.baxter.generator import baxter_generator
from torchrl_grmpn.domains.baxter.scene import Scene
from torchrl_grmpn.domains.baxter.torch_checker import TorchChecker
from torchrl_grmpn.domains.registry import GraphSample, register_generator
from torchrl_grmpn.domains.validation import check_number

__all__ = ["SENSOR_LINKS", "arm_clearance", "proximity_readings", "baxter_clearance"]

#: the arm links whose collision geometry carries a proximity sensor (at its capsule's mid point)
SENSOR_LINKS = ("right_lower_elbow", "right_lower_forearm", "right_wrist", "right_gripper_base_link")

#: configurations per vectorised pass
_CHUNK = 4096


@torch.no_grad()
def arm_clearance(checker: TorchChecker, q: np.ndarray | torch.Tensor) -> np.ndarray:
    r"""The arm's clearance :math:`\operatorname{clr}(q)` ``[B]`` (metres, module docstring) for ``q [B, 7]``.

    Examples:
        >>> import numpy as np
        >>> from torchrl_grmpn.domains.baxter.scene import random_scene
        >>> chk = torch_checker("cpu", random_scene(np.random.default_rng(0)))
        >>> c = arm_clearance(chk, np.zeros((3, 7)))
        >>> c.shape, bool((c >= 0).all())
        ((3,), True)
    """
    q = torch.as_tensor(np.asarray(q), dtype=torch.float32).reshape(-1, 7)
    radii = checker.sphere_radii  # [S]
    out = []
    for i in range(0, q.shape[0], _CHUNK):
        centres = checker.sphere_centres(q[i:i + _CHUNK])  # [b, S, 3]
        b, S, _ = centres.shape
        dist = checker.obstacle_distance(centres.reshape(-1, 3)).view(b, S)
        out.append((dist - radii).amin(1).clamp_min(0.0))
    return torch.cat(out).double().numpy() if out else np.zeros(0)


@torch.no_grad()
def proximity_readings(checker: TorchChecker, q: np.ndarray | torch.Tensor, links=SENSOR_LINKS,
                       max_range: float = 0.5) -> np.ndarray:
    """Proximity-sensor readings ``[B, len(links)]``: each sensor point's distance to the nearest obstacle, capped.

    A sensor sits at the mid point of its link's collision capsule.

    Examples:
        >>> import numpy as np
        >>> from torchrl_grmpn.domains.baxter.scene import random_scene
        >>> chk = torch_checker("cpu", random_scene(np.random.default_rng(0)))
        >>> proximity_readings(chk, np.zeros((2, 7))).shape
        (2, 4)
    """
    cap = check_number(max_range, "max_range")
    names = [g.link for g in checker.arm.arm_geoms]
    missing = [name for name in links if name not in names]
    if missing or not len(links):
        raise ValueError(f"links must name arm links with collision geometry ({sorted(set(names))}), got {list(links)}")
    cols = torch.as_tensor([names.index(name) for name in links])
    q = torch.as_tensor(np.asarray(q), dtype=torch.float32).reshape(-1, 7)
    out = []
    for i in range(0, q.shape[0], _CHUNK):
        mid = checker.capsule_midpoints(q[i:i + _CHUNK])[:, cols]  # [b, sensors, 3]
        b = mid.shape[0]
        dist = checker.obstacle_distance(mid.reshape(-1, 3)).view(b, len(cols))
        out.append(dist.double().clamp(max=cap))  # capped in float64: a reading is at most max_range exactly
    return torch.cat(out).numpy() if out else np.zeros((0, len(cols)))


@register_generator("baxter_clearance")
def baxter_clearance(
    rng: np.random.Generator,
    num_nodes: int = 300,
    *,
    weight: float = 4.0,
    scale: float = 0.15,
    cost_points: int = 8,
    max_range: float = 0.5,
    **roadmap,
) -> GraphSample:
    r"""One :func:`~torchrl_grmpn.domains.baxter.generator.baxter_generator` problem with the clearance expert.

    Args:
        rng: the only random source (same state, same bytes).
        num_nodes: roadmap size.
        weight, scale: :math:`\lambda` and :math:`\sigma` (metres) of the cost (module docstring).
        cost_points: configurations along an edge that average the penalty (>= 2: both ends).
        max_range: the proximity sensors' cap (metres).
        **roadmap: the parameters of :func:`~.generator.baxter_generator` (``num_starts``, ``k``, ``resolution``,
            ``n_tables``; the expert is the batched torch PRM*).

    Shapes:
        - **output**: ``pos`` ``[N, 7]``; ``x`` ``[N, 4]`` (:data:`SENSOR_LINKS`); ``cost`` (joint-space length)
          and ``expert_cost`` ``[E]``; ``extra`` as for ``baxter``
    """
    lam, sigma = check_number(weight, "weight"), check_number(scale, "scale")
    if isinstance(cost_points, bool) or not isinstance(cost_points, (int, np.integer)) or cost_points < 2:
        raise ValueError(f"cost_points must be an int >= 2, got {cost_points!r}")
    if roadmap.get("expert", "torch") != "torch":
        raise ValueError("baxter_clearance builds its roadmaps with the torch expert only (expert='torch')")
    s = baxter_generator(rng, num_nodes, **roadmap)
    chk = torch_checker("cpu", Scene.from_extra(s.extra))
    edges, length = np.asarray(s.edges), np.asarray(s.cost, dtype=np.float64)
    # one value per undirected edge, so that c_uv = c_vu
    lo, hi = edges.min(1), edges.max(1)
    key, back = np.unique(lo * len(s.pos) + hi, return_inverse=True)
    u, v = key // len(s.pos), key % len(s.pos)
    t = np.linspace(0.0, 1.0, int(cost_points))
    q = s.pos[u][:, None, :] + t[None, :, None] * (s.pos[v] - s.pos[u])[:, None, :]  # [U, P, 7]
    clr = arm_clearance(chk, q.reshape(-1, 7)).reshape(len(key), len(t))
    factor = (1.0 + lam * np.exp(-clr / sigma)).mean(1)
    s.expert_cost = length * factor[back.reshape(-1)]
    s.x = proximity_readings(chk, s.pos, max_range=max_range)
    return s
