"""The planner's constraints (``g <= 0`` rows over the shot trajectories), one module each."""

from __future__ import annotations

from hrc_envs.plan.constraints.arm import (
    ARM_SPHERES,
    BODY_CAPSULES,
    ArmHumanConstraint,
    ArmSceneConstraint,
)
from hrc_envs.plan.constraints.base import (
    Constraint,
    StepConstraint,
    TimeSpec,
    safe_norm,
    select_steps,
)
from hrc_envs.plan.constraints.goal import GoalConstraint
from hrc_envs.plan.constraints.handover import (
    DEFAULT_FACING_WEIGHT,
    DEFAULT_HANDOVER_DISTANCE,
    HandoverConstraint,
    handover_loss,
    handover_terms,
)
from hrc_envs.plan.constraints.joint_collision import JointCollisionConstraint, base_distance
from hrc_envs.plan.constraints.joint_goal import JointGoalConstraint
from hrc_envs.plan.constraints.limits import ArmLimitConstraint
from hrc_envs.plan.constraints.present import (
    KeepAwayConstraint,
    PresentHandConstraint,
    ReachConstraint,
)
from hrc_envs.plan.constraints.scene import DEFAULT_RADII, SceneCollisionConstraint

__all__ = [
    "ARM_SPHERES",
    "BODY_CAPSULES",
    "DEFAULT_FACING_WEIGHT",
    "DEFAULT_HANDOVER_DISTANCE",
    "DEFAULT_RADII",
    "ArmHumanConstraint",
    "ArmLimitConstraint",
    "ArmSceneConstraint",
    "Constraint",
    "GoalConstraint",
    "HandoverConstraint",
    "JointCollisionConstraint",
    "JointGoalConstraint",
    "KeepAwayConstraint",
    "PresentHandConstraint",
    "ReachConstraint",
    "SceneCollisionConstraint",
    "StepConstraint",
    "TimeSpec",
    "base_distance",
    "handover_loss",
    "handover_terms",
    "safe_norm",
    "select_steps",
]
