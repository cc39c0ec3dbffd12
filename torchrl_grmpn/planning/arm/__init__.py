"""Plan a Baxter right-arm motion with a learned graph planner (:func:`plan_arm_motion`), in four rooms:
:mod:`~torchrl_grmpn.planning.arm.roadmap` (PRM* holding the query), :mod:`~torchrl_grmpn.planning.arm.rollout`
(the planner's greedy policy), :mod:`~torchrl_grmpn.planning.arm.check` (the exact FCL check) and
:mod:`~torchrl_grmpn.planning.arm.baselines` (Dijkstra, OMPL PRM*); :mod:`~torchrl_grmpn.planning.arm.inputs`
checks the arguments and :mod:`~torchrl_grmpn.planning.arm.plan` puts them together."""
from torchrl_grmpn.planning.arm.check import path_is_collision_free
from torchrl_grmpn.planning.arm.inputs import Configuration, random_free_configuration
from torchrl_grmpn.planning.arm.plan import ArmPlan, format_arm_plan, plan_arm_motion

__all__ = ["ArmPlan", "plan_arm_motion", "format_arm_plan", "path_is_collision_free", "random_free_configuration",
           "Configuration"]
