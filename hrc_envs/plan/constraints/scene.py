"""Scene-collision constraint (thesis eqs. 4.15, 5.13): an agent's base keeps clear of obstacles."""

from __future__ import annotations

from torch import Tensor

from hrc_envs.errors import InvalidInputError
from hrc_envs.plan.aggregate import Aggregation
from hrc_envs.plan.constraints.base import StepConstraint, TimeSpec, check_agent
from hrc_envs.plan.trajectories import Agent, Trajectories
from hrc_envs.scene import SceneSDF

__all__ = ["DEFAULT_RADII", "SceneCollisionConstraint"]

DEFAULT_RADII: dict[str, float] = {"human": 0.2, "robot": 0.3}
"""Base radii (m): the human's torso footprint, Pepper's base shell (enclosing radius 0.26 m)."""


class SceneCollisionConstraint(StepConstraint):
    """``radius - sdf(p_base(t)) <= 0`` at every step: the base disc stays outside the footprints.

    Args:
        agent: ``"human"`` or ``"robot"``.
        sdf: the kitchen's :class:`~hrc_envs.scene.SceneSDF` (signed distance to the obstacle
            footprints, m, positive outside).
        radius: base radius (m); default :data:`DEFAULT_RADII`.
        time: steps checked (default all).
        aggregation: rows per step (``"none"``) or per window (default: smooth max over windows
            of 10 steps, temperature 0.01 m).
    """

    def __init__(
        self,
        agent: Agent,
        sdf: SceneSDF,
        *,
        radius: float | None = None,
        time: TimeSpec = "any",
        aggregation: Aggregation | None = None,
        name: str | None = None,
    ) -> None:
        agent = check_agent(agent)
        if not isinstance(sdf, SceneSDF):
            raise InvalidInputError(f"sdf must be a SceneSDF, got {type(sdf).__name__}")
        radius = DEFAULT_RADII[agent] if radius is None else radius
        if not (isinstance(radius, int | float) and radius >= 0):
            raise InvalidInputError(f"radius must be >= 0 m, got {radius!r}")
        self.agent, self.sdf, self.radius = agent, sdf, float(radius)
        self.robot_frames = ()  # the base only
        self._setup(
            name or f"scene_{agent}",
            (agent,),
            time,
            aggregation or Aggregation("smooth", window=10, temperature=0.01),
        )

    def clearance(self, traj: Trajectories) -> Tensor:
        """``[..., T]`` signed distance (m) of the base centre to the obstacles."""
        return self.sdf(traj.base_xy(self.agent))

    def per_step(self, traj: Trajectories) -> Tensor:
        return self.radius - self.clearance(traj)
