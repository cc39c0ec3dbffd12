"""Baxter workspaces after Qureshi et al. (MPNet): tables in front of the robot, five objects on them.

A scene is a set of obstacles in Baxter's ``base`` frame (the floor is at ``z = -0.93``): ``n_tables``
tables (solid boxes from the floor to the table top) in front of and to the right of the robot, and five
objects dropped at random on the table tops: a box, a bottle, a can, a mug and a book. Boxes may be
rotated about the vertical axis (``yaw``); cylinders stand upright.

Everything is plain numpy with fixed shapes, so a scene travels in :attr:`GraphSample.extra`
(:meth:`Scene.to_extra` / :meth:`Scene.from_extra`).

Examples:
    >>> import numpy as np
    >>> s = random_scene(np.random.default_rng(0))
    >>> s.box_center.shape, s.cyl_center.shape
    ((4, 3), (3, 3))
    >>> Scene.from_extra(s.to_extra()).box_half.tolist() == s.box_half.tolist()
    True
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict

import numpy as np

__all__ = ["Scene", "random_scene", "FLOOR_Z", "OBJECT_NAMES"]

FLOOR_Z = -0.93
#: objects per scene: (name, kind, full sizes) - boxes: (x, y, z); cylinders: (radius, height)
_OBJECTS = (
    ("box", "box", (0.14, 0.10, 0.20)),
    ("book", "box", (0.24, 0.17, 0.05)),
    ("bottle", "cyl", (0.035, 0.26)),
    ("can", "cyl", (0.033, 0.12)),
    ("mug", "cyl", (0.045, 0.10)),
)
OBJECT_NAMES = tuple(o[0] for o in _OBJECTS)


@dataclass
class Scene:
    """Obstacles of one workspace.

    Attributes:
        box_center: ``[Mb, 3]`` box centres; box_half: ``[Mb, 3]`` half sizes; box_yaw: ``[Mb]`` rotation
            about z (radians).
        cyl_center: ``[Mc, 3]`` upright cylinder centres; cyl_radius: ``[Mc]``; cyl_half: ``[Mc]`` half
            heights.
    """

    box_center: np.ndarray
    box_half: np.ndarray
    box_yaw: np.ndarray
    cyl_center: np.ndarray
    cyl_radius: np.ndarray
    cyl_half: np.ndarray

    def to_extra(self) -> Dict[str, np.ndarray]:
        """The scene as ``GraphSample.extra`` arrays (float64, fixed shapes)."""
        return {f"scene_{k}": np.asarray(getattr(self, k), dtype=np.float64) for k in _FIELDS}

    @classmethod
    def from_extra(cls, extra: Dict[str, np.ndarray]) -> "Scene":
        """Inverse of :meth:`to_extra` (accepts numpy arrays or tensors)."""
        missing = [k for k in _FIELDS if f"scene_{k}" not in extra]
        if missing:
            raise ValueError(f"extra is missing the scene arrays {['scene_' + k for k in missing]}")
        return cls(**{k: np.asarray(extra[f"scene_{k}"], dtype=np.float64) for k in _FIELDS})

    @property
    def num_obstacles(self) -> int:
        return int(self.box_center.shape[0] + self.cyl_center.shape[0])


_FIELDS = ("box_center", "box_half", "box_yaw", "cyl_center", "cyl_radius", "cyl_half")

# table footprints: (x range of the centre, y range of the centre, size x, size y)
_TABLES = (
    ((0.75, 0.95), (-0.45, -0.15), (0.60, 1.00)),  # in front of the robot
    ((0.15, 0.40), (-1.05, -0.90), (0.80, 0.50)),  # to its right
)


def random_scene(
    rng: np.random.Generator,
    n_tables: int = 2,
    table_height: tuple[float, float] = (-0.25, -0.10),
) -> Scene:
    """Draw a workspace: ``n_tables`` tables (1 or 2) and the five objects on their tops.

    Each object picks a table with probability proportional to its area, a uniform position on it
    (kept 3 cm inside the edge) and, for boxes, a uniform yaw.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if n_tables not in (1, 2):
        raise ValueError(f"n_tables must be 1 or 2, got {n_tables}")
    tops, boxes_c, boxes_h, boxes_y = [], [], [], []
    for (xr, yr, (sx, sy)) in _TABLES[:n_tables]:
        top = rng.uniform(*table_height)
        cx, cy = rng.uniform(*xr), rng.uniform(*yr)
        boxes_c.append([cx, cy, 0.5 * (top + FLOOR_Z)])
        boxes_h.append([sx / 2, sy / 2, 0.5 * (top - FLOOR_Z)])
        boxes_y.append(0.0)
        tops.append((cx, cy, sx, sy, top))
    area = np.array([t[2] * t[3] for t in tops])
    cyl_c, cyl_r, cyl_h = [], [], []
    for _, kind, size in _OBJECTS:
        t = tops[int(rng.choice(len(tops), p=area / area.sum()))]
        cx, cy, sx, sy, top = t
        x = rng.uniform(cx - sx / 2 + 0.03, cx + sx / 2 - 0.03)
        y = rng.uniform(cy - sy / 2 + 0.03, cy + sy / 2 - 0.03)
        if kind == "box":
            boxes_c.append([x, y, top + size[2] / 2])
            boxes_h.append([size[0] / 2, size[1] / 2, size[2] / 2])
            boxes_y.append(rng.uniform(-np.pi, np.pi))
        else:
            cyl_c.append([x, y, top + size[1] / 2])
            cyl_r.append(size[0])
            cyl_h.append(size[1] / 2)
    return Scene(
        np.asarray(boxes_c, dtype=np.float64),
        np.asarray(boxes_h, dtype=np.float64),
        np.asarray(boxes_y, dtype=np.float64),
        np.asarray(cyl_c, dtype=np.float64),
        np.asarray(cyl_r, dtype=np.float64),
        np.asarray(cyl_h, dtype=np.float64),
    )
