"""A Baxter scene as a JSON file: :func:`save_scene` writes one atomically, :func:`load_scene` reads and checks it.

The file is ``{"format": SCENE_FORMAT, "box_center": [[x, y, z], ...], "box_half": ..., "box_yaw": ...,
"cyl_center": ..., "cyl_radius": ..., "cyl_half": ...}`` (metres and radians, the fields of
:class:`~torchrl_grmpn.domains.baxter.scene.Scene`).
"""
from __future__ import annotations

import json
import os
import pathlib

import numpy as np

from torchrl_grmpn.data.atomic import write_json_atomic
from torchrl_grmpn.domains.baxter.scene import Scene

__all__ = ["save_scene", "load_scene", "SCENE_FORMAT"]

#: the ``"format"`` entry of a scene JSON file (:func:`save_scene`)
SCENE_FORMAT = "grmpn-baxter-scene/1"
_SCENE_FIELDS = ("box_center", "box_half", "box_yaw", "cyl_center", "cyl_radius", "cyl_half")


def save_scene(scene: Scene, path: str | os.PathLike) -> pathlib.Path:
    """Write ``scene`` as a JSON file (atomically): ``{"format": SCENE_FORMAT, "box_center": [[x, y, z], ...], ...}``.

    Examples:
        >>> import tempfile, numpy as np
        >>> from torchrl_grmpn.domains.baxter.scene import random_scene
        >>> s = random_scene(np.random.default_rng(0))
        >>> with tempfile.TemporaryDirectory() as d:
        ...     np.array_equal(load_scene(save_scene(s, f"{d}/scene.json")).box_half, s.box_half)
        True
    """
    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    obj = {"format": SCENE_FORMAT}
    obj.update({k: np.asarray(getattr(scene, k), dtype=np.float64).tolist() for k in _SCENE_FIELDS})
    write_json_atomic(path, obj, sort_keys=False)
    return pathlib.Path(path)


def load_scene(path: str | os.PathLike) -> Scene:
    """Read a scene written by :func:`save_scene`; a ``ValueError`` naming the file when it is not one."""
    path = pathlib.Path(path)
    try:
        obj = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"scene file {str(path)!r} is not JSON ({err})") from None
    if not isinstance(obj, dict) or obj.get("format") != SCENE_FORMAT:
        raise ValueError(f"scene file {str(path)!r} is not a {SCENE_FORMAT} file (no matching 'format' entry)")
    missing = [k for k in _SCENE_FIELDS if k not in obj]
    if missing:
        raise ValueError(f"scene file {str(path)!r} lacks {missing}")
    shapes = {"box_center": (-1, 3), "box_half": (-1, 3), "box_yaw": (-1,), "cyl_center": (-1, 3),
              "cyl_radius": (-1,), "cyl_half": (-1,)}
    arrays = {}
    for k in _SCENE_FIELDS:
        try:
            a = np.asarray(obj[k], dtype=np.float64).reshape(shapes[k])
        except (TypeError, ValueError) as err:
            raise ValueError(f"scene file {str(path)!r}: {k} is not a numeric array of shape {shapes[k]} "
                             f"({err})") from None
        if not np.isfinite(a).all():
            raise ValueError(f"scene file {str(path)!r}: {k} has non-finite values")
        arrays[k] = a
    if not (len(arrays["box_center"]) == len(arrays["box_half"]) == len(arrays["box_yaw"])
            and len(arrays["cyl_center"]) == len(arrays["cyl_radius"]) == len(arrays["cyl_half"])):
        raise ValueError(f"scene file {str(path)!r}: box or cylinder arrays disagree in length")
    return Scene(**arrays)

