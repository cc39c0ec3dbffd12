"""2D mobile-robot navigation on PRM roadmaps (paper §4.3, Table 4).

* :mod:`.scene` -- random workspaces: the unit square with boxes (axis-aligned, rotated) and discs;
* :mod:`.collision` -- vectorised torch collision checks of a point or disc robot (validated against
  python-fcl in the tests);
* :mod:`.prm` -- batched roadmaps in torch: PRM* (every free edge to the k nearest) or LaValle's basic
  PRM (edges across components only: a forest);
* :mod:`.ompl_prm` -- the OMPL PRM* reference on the same scene;
* :mod:`.generator` -- the ``"prm2d"`` dataset generator (registered on import).

The number of processing steps for a roadmap is chosen with the planners
(:mod:`torchrl_grmpn.modules.steps`).
"""
from torchrl_grmpn.domains.prm2d.collision import (
    clearance,
    motions_in_collision,
    points_in_collision,
    segment_clearance,
    segments_in_collision,
)
from torchrl_grmpn.domains.prm2d.generator import pick_start_goal, prm2d
from torchrl_grmpn.domains.prm2d.ompl_prm import ompl_available, ompl_roadmap
from torchrl_grmpn.domains.prm2d.prm import Roadmap, build_roadmaps, prm_star_k, sample_free
from torchrl_grmpn.domains.prm2d.scene import BOX, DISC, Scene, random_scene

__all__ = [
    "BOX",
    "DISC",
    "Scene",
    "random_scene",
    "clearance",
    "points_in_collision",
    "segment_clearance",
    "segments_in_collision",
    "motions_in_collision",
    "Roadmap",
    "prm_star_k",
    "sample_free",
    "build_roadmaps",
    "ompl_available",
    "ompl_roadmap",
    "prm2d",
    "pick_start_goal",
]
