"""Joint-collision constraint (thesis eq. 5.14): the two bases keep a clearance ``d``."""

from __future__ import annotations

from torch import Tensor

from hrc_envs.errors import InvalidInputError
from hrc_envs.plan.aggregate import Aggregation
from hrc_envs.plan.constraints.base import StepConstraint, TimeSpec, safe_norm
from hrc_envs.plan.trajectories import Trajectories

__all__ = ["JointCollisionConstraint", "base_distance"]


def base_distance(traj: Trajectories) -> Tensor:
    """``[..., T]`` distance (m) between the human's and the robot's base on the floor."""
    return safe_norm(traj.human_base_xy() - traj.robot_base_xy())


class JointCollisionConstraint(StepConstraint):
    """``d - ||p^H(t) - p^R(t)|| <= 0`` on the bases' floor positions, at every step.

    Args:
        distance: clearance ``d`` (m) between the base centres (default 0.5).
        time: steps checked (default all).
        aggregation: default smooth max over windows of 10 steps, temperature 0.01 m.
    """

    def __init__(
        self,
        distance: float = 0.5,
        *,
        time: TimeSpec = "any",
        aggregation: Aggregation | None = None,
        name: str = "joint_collision",
    ) -> None:
        if not (isinstance(distance, int | float) and distance > 0):
            raise InvalidInputError(f"distance must be > 0 m, got {distance!r}")
        self.distance = float(distance)
        self.robot_frames = ()  # the base only
        self._setup(
            name,
            ("human", "robot"),
            time,
            aggregation or Aggregation("smooth", window=10, temperature=0.01),
        )

    def per_step(self, traj: Trajectories) -> Tensor:
        return self.distance - base_distance(traj)
