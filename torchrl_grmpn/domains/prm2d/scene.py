r"""Random 2D workspaces: the unit square with boxes (axis-aligned or rotated) and discs.

A scene is three fixed-shape arrays, so that every roadmap of a dataset stores the same keys and
shapes whatever its number of obstacles:

* ``params`` ``[M, 5]`` float64: ``(cx, cy, hx, hy, theta)`` -- centre, half-extents and rotation of a
  box; for a disc ``hx = hy =`` radius and ``theta = 0``;
* ``kind`` ``[M]`` int64: :data:`BOX` or :data:`DISC`;
* ``mask`` ``[M]`` bool: real obstacle (padded rows are zeros and never collide).

A box covers the points :math:`p` with :math:`|R(-\theta)(p - c)| \le h` component-wise, a disc the
points with :math:`\lVert p - c \rVert \le r`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BOX", "DISC", "Scene", "random_scene", "KIND_NAMES"]

BOX = 0
DISC = 1
KIND_NAMES = {BOX: "box", DISC: "disc"}


@dataclass(frozen=True)
class Scene:
    """Obstacles of one workspace (the unit square), padded to ``M`` rows.

    Shapes:
        - **params**: ``[M, 5]`` ``(cx, cy, hx, hy, theta)``
        - **kind**: ``[M]`` (:data:`BOX` or :data:`DISC`)
        - **mask**: ``[M]`` real obstacle

    Examples:
        >>> s = random_scene(np.random.default_rng(0), max_obstacles=6)
        >>> s.params.shape, s.kind.shape, s.mask.shape
        ((6, 5), (6,), (6,))
    """

    params: np.ndarray
    kind: np.ndarray
    mask: np.ndarray

    def as_extra(self) -> dict[str, np.ndarray]:
        """The scene as :class:`~torchrl_grmpn.domains.GraphSample` ``extra`` arrays."""
        return {"obstacle_params": self.params, "obstacle_kind": self.kind, "obstacle_mask": self.mask}

    @classmethod
    def from_extra(cls, extra) -> "Scene":
        """Inverse of :meth:`as_extra` (accepts numpy arrays, tensors, or a TensorDict)."""
        get = (lambda k: np.asarray(extra[k].cpu() if hasattr(extra[k], "cpu") else extra[k]))
        return cls(get("obstacle_params").astype(np.float64), get("obstacle_kind").astype(np.int64),
                   get("obstacle_mask").astype(bool))


def random_scene(
    rng: np.random.Generator,
    *,
    min_obstacles: int = 4,
    max_obstacles: int = 10,
    box_half_extent: tuple[float, float] = (0.03, 0.12),
    disc_radius: tuple[float, float] = (0.04, 0.12),
    kinds: tuple[str, ...] = ("box", "rotated_box", "disc"),
) -> Scene:
    """Draw a random scene: ``U{min_obstacles..max_obstacles}`` obstacles with uniform centres in the
    unit square, each an axis-aligned box, a rotated box (:math:`\\theta \\sim U[0, \\pi)`) or a disc.

    Args:
        rng: the random source (the only one used).
        min_obstacles, max_obstacles: range of the obstacle count; the arrays are padded to
            ``max_obstacles`` rows.
        box_half_extent: ``(low, high)`` of each box half-extent.
        disc_radius: ``(low, high)`` of the disc radii.
        kinds: obstacle kinds drawn uniformly, a subset of ``("box", "rotated_box", "disc")``.

    Examples:
        >>> s = random_scene(np.random.default_rng(1), min_obstacles=3, max_obstacles=3, kinds=("disc",))
        >>> s.mask.tolist(), s.kind.tolist()
        ([True, True, True], [1, 1, 1])
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if not 0 <= min_obstacles <= max_obstacles or max_obstacles < 1:
        raise ValueError(
            f"need 0 <= min_obstacles <= max_obstacles and max_obstacles >= 1, got {min_obstacles}, {max_obstacles}"
        )
    known = ("box", "rotated_box", "disc")
    if not kinds or any(k not in known for k in kinds):
        raise ValueError(f"kinds must be a non-empty subset of {known}, got {kinds}")
    for name, (lo, hi) in (("box_half_extent", box_half_extent), ("disc_radius", disc_radius)):
        if not 0 < lo <= hi:
            raise ValueError(f"{name} must be (low, high) with 0 < low <= high, got {(lo, hi)}")
    m = int(rng.integers(min_obstacles, max_obstacles + 1))
    which = rng.integers(0, len(kinds), size=m)
    centre = rng.random((m, 2))
    half = rng.uniform(*box_half_extent, size=(m, 2))
    radius = rng.uniform(*disc_radius, size=m)
    theta = rng.uniform(0.0, np.pi, size=m)
    params = np.zeros((max_obstacles, 5))
    kind = np.zeros(max_obstacles, dtype=np.int64)
    mask = np.zeros(max_obstacles, dtype=bool)
    for i in range(m):
        name = kinds[which[i]]
        if name == "disc":
            params[i] = (*centre[i], radius[i], radius[i], 0.0)
            kind[i] = DISC
        else:
            params[i] = (*centre[i], *half[i], theta[i] if name == "rotated_box" else 0.0)
            kind[i] = BOX
        mask[i] = True
    return Scene(params, kind, mask)
