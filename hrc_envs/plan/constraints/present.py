"""Constraints of a handover with a participant who reaches for a presented hand (the env MPC).

The thesis's handover constraint (:class:`~hrc_envs.plan.constraints.HandoverConstraint`) puts
the two palms together at the end of the horizon. Against the environments' participant
(:mod:`hrc_envs.envs.participant`) that target does not work for a receding 2 s horizon: the
participant keeps its arm down until Pepper *presents* its hand (Pepper's palm at least 0.7 m
high and 0.2 m ahead of its base, towards the human) and then reaches for Pepper's palm itself
(at most 0.55 m from its right shoulder). A plan that moves Pepper's palm to the predicted,
hanging human palm never triggers the offer. These two constraints state the handover as that
human takes part in it:

- :class:`PresentHandConstraint` (robot and the human's base): Pepper's right palm at least
  ``height`` high and ``ahead`` in front of its base towards the human's base, and Pepper's
  heading within ``facing`` (cosine) of the line to the human, at the chosen steps;
- :class:`ReachConstraint` (joint): Pepper's right palm within ``reach`` of the human's right
  shoulder, so the human's reach (which ends on Pepper's palm) can get there.

:class:`KeepAwayConstraint` (robot) keeps Pepper's base off a point of the floor (in avoidance,
the human's target until the human has reached it).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import Tensor

from hrc_envs.errors import InvalidInputError
from hrc_envs.plan.aggregate import Aggregation
from hrc_envs.plan.constraints.base import StepConstraint, TimeSpec, safe_norm, select_steps
from hrc_envs.plan.trajectories import Trajectories

__all__ = ["KeepAwayConstraint", "PresentHandConstraint", "ReachConstraint"]


def _towards_human(traj: Trajectories) -> Tensor:
    """``[..., T, 2]`` unit vector from Pepper's base to the human's base."""
    away = traj.human_base_xy() - traj.robot_base_xy()
    return away / safe_norm(away)[..., None]


class PresentHandConstraint(StepConstraint):
    """Pepper presents its right hand to the human at every selected step.

    Three groups of rows (each aggregated over the selected steps as a for-all constraint):
    ``height - z_palm``, ``ahead - (p_palm - p_base) · u`` (``u``: unit vector from Pepper's base
    to the human's, on the floor) and ``facing - f^R · u`` (``f^R``: Pepper's heading).

    Args:
        height: lowest palm height (m); the participant needs 0.7.
        ahead: least palm distance (m) ahead of the base towards the human; it needs 0.2.
        facing: least cosine between Pepper's heading and the line to the human (the env's
            success needs cos(pi/3) = 0.5 for each agent).
        time: the steps (default ``"any"``: all of them).
        aggregation: default smooth max over windows of 10 steps, temperature 0.01.
    """

    def __init__(
        self,
        *,
        height: float = 0.8,
        ahead: float = 0.28,
        facing: float = math.cos(math.pi / 6),
        time: TimeSpec = "any",
        aggregation: Aggregation | None = None,
        robot_hand: str = "r_palm",
        name: str = "present_hand",
    ) -> None:
        for label, value in (("height", height), ("ahead", ahead)):
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise InvalidInputError(f"{label} must be a finite distance in m, got {value!r}")
        if not (isinstance(facing, int | float) and -1.0 <= facing <= 1.0):
            raise InvalidInputError(f"facing must be a cosine in [-1, 1], got {facing!r}")
        self.height, self.ahead, self.facing = float(height), float(ahead), float(facing)
        self.robot_hand = robot_hand
        self.robot_frames = (robot_hand,)
        self._setup(
            name,
            ("human", "robot"),
            time,
            aggregation or Aggregation("smooth", window=10, temperature=0.01),
        )

    def rows(self, steps: int) -> int:
        return 3 * super().rows(steps)

    def terms(self, traj: Trajectories) -> tuple[Tensor, Tensor, Tensor]:
        """Per-step ``(height, ahead, facing)`` rows ``[..., T]`` (``<= 0`` satisfied)."""
        palm = traj.link("robot", self.robot_hand)
        u = _towards_human(traj)
        out = ((palm[..., :2] - traj.robot_base_xy()) * u).sum(-1)
        face = (traj.robot_heading() * u).sum(-1)
        return self.height - palm[..., 2], self.ahead - out, self.facing - face

    def per_step(self, traj: Trajectories) -> Tensor:
        """The largest of the three terms per step (for reports; :meth:`evaluate` keeps them
        apart)."""
        return torch.stack(self.terms(traj), -1).amax(-1)

    def evaluate(self, traj: Trajectories) -> Tensor:
        return torch.cat(
            [
                self.aggregation.apply(select_steps(term, self.time), exists=False)
                for term in self.terms(traj)
            ],
            -1,
        )


class ReachConstraint(StepConstraint):
    """``||p^R_palm - p^H_shoulder|| - reach <= 0`` at every selected step: Pepper's palm within
    the human's reach.

    Args:
        reach: distance (m) from the human's right shoulder joint (the participant reaches at most
            0.55 m from it; the handover needs the palms within 0.1 m).
        time: the steps (default ``-1``: the end of the horizon); a slice or ``"any"``: all of
            them (a for-all constraint).
        human_joint, robot_hand: the links.
        aggregation: default smooth max over windows of 10 steps, temperature 0.01.
    """

    def __init__(
        self,
        reach: float = 0.5,
        *,
        time: TimeSpec = -1,
        human_joint: str = "rShoulder",
        robot_hand: str = "r_palm",
        aggregation: Aggregation | None = None,
        name: str = "reach",
    ) -> None:
        if not (isinstance(reach, int | float) and reach > 0):
            raise InvalidInputError(f"reach must be > 0 m, got {reach!r}")
        self.reach = float(reach)
        self.human_joint, self.robot_hand = human_joint, robot_hand
        self.robot_frames = (robot_hand,)
        self._setup(
            name,
            ("human", "robot"),
            time,
            aggregation or Aggregation("smooth", window=10, temperature=0.01),
        )

    def distance(self, traj: Trajectories) -> Tensor:
        """``[..., T]`` distance (m) of Pepper's palm from the human's shoulder."""
        return safe_norm(traj.link("robot", self.robot_hand) - traj.link("human", self.human_joint))

    def per_step(self, traj: Trajectories) -> Tensor:
        return self.distance(traj) - self.reach


class KeepAwayConstraint(StepConstraint):
    """``distance - ||p^R_base - spot|| <= 0`` at every selected step: Pepper's base keeps off a
    point of the floor (e.g. where the human has to go).

    Args:
        spot: ``[2]`` the point (m).
        distance: the least distance (m).
        time: the steps (default ``"any"``: all).
        aggregation: default smooth max over windows of 10 steps, temperature 0.01.
    """

    def __init__(
        self,
        spot: Sequence[float] | Tensor,
        distance: float,
        *,
        time: TimeSpec = "any",
        aggregation: Aggregation | None = None,
        name: str = "keep_away",
    ) -> None:
        point = torch.as_tensor(spot, dtype=torch.float64).detach().clone().reshape(-1)
        if point.shape != (2,) or not bool(torch.isfinite(point).all()):
            raise InvalidInputError(f"spot must be 2 finite numbers (m), got {spot!r}")
        if not (isinstance(distance, int | float) and distance > 0):
            raise InvalidInputError(f"distance must be > 0 m, got {distance!r}")
        self.spot, self.distance = point, float(distance)
        self.robot_frames = ()  # the base only
        self._setup(
            name,
            ("robot",),
            time,
            aggregation or Aggregation("smooth", window=10, temperature=0.01),
        )

    def per_step(self, traj: Trajectories) -> Tensor:
        base = traj.robot_base_xy()
        return self.distance - safe_norm(base - self.spot.to(base))
