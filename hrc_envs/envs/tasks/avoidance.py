"""The joint collision-avoidance task: human and Pepper cross paths (``HRC-Avoidance-v0``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from hrc_envs.envs.observations import ObsField
from hrc_envs.envs.participant import reach_intent
from hrc_envs.envs.safety import SafetyReport
from hrc_envs.envs.tasks.base import Evaluation, Task
from hrc_envs.episodes import Episode
from hrc_envs.errors import InvalidInputError, check_number

__all__ = ["AvoidanceRewards", "AvoidanceTask"]


@dataclass(frozen=True)
class AvoidanceRewards:
    """Weights of the avoidance reward terms (each reported as ``info["reward_<term>"]``).

    Attributes:
        progress: per step, times the decrease of Pepper's base distance to its goal (m) in that
            step (a potential difference: over an episode it sums to the distance covered).
        success: once, when the task succeeds.
        control: per step, times minus the squared norm of the normalised robot action (alpha^R).
        collision: on a scene collision or a Pepper-caused human contact, times minus one, plus
            the most the steps left could cost (control and ssm at their worst): a
            crash never pays.
        ssm: per step, times minus one, while the ISO/TS 15066 separation distance is violated.

    There is no term for the human's progress: Pepper cannot make the human faster, only not
    block it, and blocking it shows as ssm steps and contacts. There is no base-clearance term
    either: the participant keeps 0.62 m between the bases on its own, so closer than that only
    Pepper's approach brings them, which the ssm term charges and a contact ends.
    """

    progress: float = 5.0
    success: float = 10.0
    control: float = 0.01
    collision: float = 10.0
    ssm: float = 0.1


class AvoidanceTask(Task):
    """Joint collision avoidance (the manual: :class:`~hrc_envs.envs.avoidance.AvoidanceEnv`).

    Success (thesis Table 5.1): the human's palm has reached its target (within
    ``human_goal_tolerance`` at some step) and Pepper's base is within ``robot_goal_tolerance``
    of its goal, without a failure. The human's goal is the episode's palm target and the
    recorded base position when the participant reached it. Rewards: :class:`AvoidanceRewards`.

    Args:
        human_goal_tolerance: palm-to-target distance that counts (m, >= 0).
        robot_goal_tolerance: base-to-goal distance that counts (m, >= 0).
        rewards: the reward weights (default :class:`AvoidanceRewards`).
    """

    NAME: ClassVar[str] = "avoidance"
    FIELDS: ClassVar[tuple[ObsField, ...]] = (
        ObsField("robot_goal", 2, "Pepper's base goal, robot frame (m)"),
        ObsField("human_goal", 3, "the human's right-palm target, robot frame (m)"),
        ObsField("human_reached", 1, "1 once the human's palm has reached its target, else 0"),
    )
    REWARD_TERMS: ClassVar[tuple[str, ...]] = (
        "progress",
        "success",
        "control",
        "collision",
        "ssm",
    )

    def __init__(
        self,
        *,
        human_goal_tolerance: float = 0.1,
        robot_goal_tolerance: float = 0.2,
        rewards: AvoidanceRewards | None = None,
    ) -> None:
        for name, value in (
            ("human_goal_tolerance", human_goal_tolerance),
            ("robot_goal_tolerance", robot_goal_tolerance),
        ):
            check_number(value, name, "a distance >= 0 in m", at_least=True)
        if rewards is not None and not isinstance(rewards, AvoidanceRewards):
            raise InvalidInputError(
                f"rewards must be an AvoidanceRewards, got {type(rewards).__name__}"
            )
        super().__init__()
        self.human_goal_tolerance = float(human_goal_tolerance)
        self.robot_goal_tolerance = float(robot_goal_tolerance)
        self.rewards = rewards or AvoidanceRewards()
        self._reached = False
        self._now: tuple[float, float, float] | None = None

    # ------------------------------------------------------------------ episode

    def check_episode(self, index: int, episode: Episode) -> None:
        if (
            episode.robot_goal is None
            or episode.human_goal is None
            or episode.human_goal_frame is None
        ):
            raise InvalidInputError(
                f"episode_list[{index}] has no robot_goal / human_goal; avoidance episodes need "
                "both"
            )

    def reset(self, world: Any, episode: Episode) -> None:
        assert episode.human_goal is not None and episode.human_goal_frame is not None
        super().reset(world, episode)
        self._reached = False
        self._now = None
        assert episode.robot_goal is not None
        self._goal_gap = float(np.hypot(*(world.robot_state()[:2] - episode.robot_goal)))
        frame = min(episode.human_goal_frame, len(episode.future) - 1)
        self._target = np.concatenate([episode.human_goal, episode.future[frame, :3]])

    # ------------------------------------------------------------------ the human

    def human_goal(self) -> np.ndarray:
        return self._target

    def human_intent(self, episode: Episode, settings: Any) -> Any:
        del settings
        return reach_intent(episode)

    # ------------------------------------------------------------------ observation, reward

    def distances(self) -> tuple[float, float, float]:
        """(Pepper's base to its goal, the human's palm to its target, base to base), m."""
        world, ep = self.world, self.episode
        assert ep is not None
        state = world.robot_state()
        robot = float(np.hypot(*(state[:2] - ep.robot_goal)))
        palm = world.data.site_xpos[world.human_palm_site] - self._target[:3]
        human = float(np.sqrt(palm @ palm))
        base = world.data.xpos[world.human_base_body][:2] - state[:2]
        return robot, human, float(np.hypot(*base))

    def observe(self, views: dict[str, np.ndarray], x: float, y: float, c: float, s: float) -> None:
        assert self.episode is not None and self.episode.robot_goal is not None
        gx, gy = self.episode.robot_goal
        views["robot_goal"][:] = (c * (gx - x) + s * (gy - y), -s * (gx - x) + c * (gy - y))
        tx, ty, tz = self._target[:3]
        views["human_goal"][:] = (c * (tx - x) + s * (ty - y), -s * (tx - x) + c * (ty - y), tz)
        views["human_reached"][0] = float(self._reached)

    def evaluate(self, report: SafetyReport, action: np.ndarray, steps_left: int) -> Evaluation:
        w = self.rewards
        robot, human, _ = self._now = self.distances()
        self._reached = self._reached or human < self.human_goal_tolerance
        failure = self.safety_failure(report)
        success = failure is None and self._reached and robot < self.robot_goal_tolerance
        terms = {
            "progress": w.progress * (self._goal_gap - robot),
            "success": w.success if success else 0.0,
            "control": -w.control * float(action[:7] @ action[:7]),
            "collision": -self.failure_cost(w.collision, steps_left)
            if failure is not None
            else 0.0,
            "ssm": -w.ssm if report.ssm_violation else 0.0,
        }
        self._goal_gap = robot
        return Evaluation(terms, success, failure)

    def metrics(self) -> dict[str, Any]:
        # after a step evaluate has measured them; at reset measure here
        robot, human, bases = self.distances() if self._now is None else self._now
        return {
            "robot_goal_distance": robot,
            "human_goal_distance": human,
            "base_distance": bases,
            "human_reached": self._reached,
        }

    def planner_state(self) -> dict[str, Any]:
        return {
            "human_goal_tolerance": self.human_goal_tolerance,
            "robot_goal_tolerance": self.robot_goal_tolerance,
        }
