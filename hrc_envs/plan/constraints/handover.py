"""Handover constraint (thesis eqs. 5.17-5.18): palms meet at a handover distance, agents face.

The handover loss at a step (this project's reading of eqs. 5.17-5.18)::

    q^H = p^H_palm + (d_h / 2) f^H          (palms pushed forward, along each agent's heading,
    q^R = p^R_palm + (d_h / 2) f^R           by half the handover distance d_h)
    palm = ||q^H - q^R||                                                    (m)
    facing = (1 + f^H · f^R) / 2                                            (0 .. 1)
    loss = palm + w_facing · facing

so the loss is zero when the palms are ``d_h`` apart along the agents' headings (the object between
them) and the agents face each other (antiparallel headings); ``f`` are the agents' floor headings
(as 3-D vectors with z = 0). The facing term compares the headings rather than each heading with
the line between the bases: two right hands meet beside the bases' line (Pepper's right palm is
0.18 m right of its base, a hanging human palm 0.2 m right of the pelvis), so base-to-base facing
would forbid the very poses a handover needs. With the default ``w_facing = 0.5`` a loss below 0.1
(Table 5.2's success threshold) allows the headings to be up to 53 degrees from antiparallel when
the palms meet (37 degrees at the constraint's tolerance 0.05).
"""

from __future__ import annotations

import torch
from torch import Tensor

from hrc_envs.errors import InvalidInputError
from hrc_envs.plan.aggregate import Aggregation
from hrc_envs.plan.constraints.base import StepConstraint, TimeSpec, safe_norm
from hrc_envs.plan.trajectories import Trajectories

__all__ = [
    "DEFAULT_FACING_WEIGHT",
    "DEFAULT_HANDOVER_DISTANCE",
    "HandoverConstraint",
    "handover_loss",
    "handover_terms",
]

DEFAULT_HANDOVER_DISTANCE = 0.10
"""Distance (m) between the two palm centres at the handover (the object between them)."""
DEFAULT_FACING_WEIGHT = 0.5
"""Weight of the facing term in the handover loss."""


def _flat3(v: Tensor) -> Tensor:
    return torch.cat([v, torch.zeros_like(v[..., :1])], dim=-1)


def handover_terms(
    traj: Trajectories,
    *,
    distance: float = DEFAULT_HANDOVER_DISTANCE,
    human_hand: str = "rPalm",
    robot_hand: str = "r_palm",
) -> tuple[Tensor, Tensor]:
    """``(palm [..., T] m, facing [..., T] in [0, 1])`` of the handover loss at every step."""
    f_h, f_r = traj.human_heading(), traj.robot_heading()
    q_h = traj.link("human", human_hand) + 0.5 * distance * _flat3(f_h)
    q_r = traj.link("robot", robot_hand) + 0.5 * distance * _flat3(f_r)
    palm = safe_norm(q_h - q_r)
    facing = 0.5 * (1.0 + (f_h * f_r).sum(-1))
    return palm, facing


def handover_loss(
    traj: Trajectories,
    *,
    distance: float = DEFAULT_HANDOVER_DISTANCE,
    facing_weight: float = DEFAULT_FACING_WEIGHT,
    human_hand: str = "rPalm",
    robot_hand: str = "r_palm",
) -> Tensor:
    """Handover loss ``[..., T]`` (see the module docstring) at every step."""
    palm, facing = handover_terms(
        traj, distance=distance, human_hand=human_hand, robot_hand=robot_hand
    )
    return palm + facing_weight * facing


class HandoverConstraint(StepConstraint):
    """``handover_loss(t) - tolerance <= 0`` at the handover step.

    Args:
        time: the handover step (default ``-1``: the end of the horizon), or a slice / ``"any"``:
            at some step of it (smooth min over the steps).
        distance: handover distance ``d_h`` (m) between the palm centres.
        facing_weight: weight of the facing term.
        tolerance: allowed loss (default 0.05, half of Table 5.2's success threshold 0.1).
        human_hand, robot_hand: the hands that meet.
    """

    exists = True

    def __init__(
        self,
        *,
        time: TimeSpec = -1,
        distance: float = DEFAULT_HANDOVER_DISTANCE,
        facing_weight: float = DEFAULT_FACING_WEIGHT,
        tolerance: float = 0.05,
        human_hand: str = "rPalm",
        robot_hand: str = "r_palm",
        aggregation: Aggregation | None = None,
        name: str = "handover",
    ) -> None:
        for label, value in (("distance", distance), ("facing_weight", facing_weight)):
            if not (isinstance(value, int | float) and value >= 0):
                raise InvalidInputError(f"{label} must be >= 0, got {value!r}")
        if not (isinstance(tolerance, int | float) and tolerance >= 0):
            raise InvalidInputError(f"tolerance must be >= 0, got {tolerance!r}")
        self.distance, self.facing_weight = float(distance), float(facing_weight)
        self.tolerance = float(tolerance)
        self.human_hand, self.robot_hand = human_hand, robot_hand
        self.robot_frames = (robot_hand,)
        self._setup(
            name, ("human", "robot"), time, aggregation or Aggregation("smooth", temperature=0.005)
        )

    def loss(self, traj: Trajectories) -> Tensor:
        """Handover loss ``[..., T]`` at every step with this constraint's parameters."""
        return handover_loss(
            traj,
            distance=self.distance,
            facing_weight=self.facing_weight,
            human_hand=self.human_hand,
            robot_hand=self.robot_hand,
        )

    def per_step(self, traj: Trajectories) -> Tensor:
        return self.loss(traj) - self.tolerance
