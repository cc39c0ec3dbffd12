"""Deprecated: moved to :mod:`torchrl_grmpn.planning.arm`; this name re-exports it for old code."""
import warnings

from torchrl_grmpn.domains.baxter.scene_file import SCENE_FORMAT, load_scene, save_scene
from torchrl_grmpn.planning import (ArmPlan, format_arm_plan, path_is_collision_free, plan_arm_motion,
                                    random_free_configuration)

__all__ = ["ArmPlan", "format_arm_plan", "path_is_collision_free", "plan_arm_motion", "random_free_configuration",
           "SCENE_FORMAT", "load_scene", "save_scene"]

warnings.warn("torchrl_grmpn.trainers.arm_planning moved to torchrl_grmpn.planning", DeprecationWarning, stacklevel=2)
