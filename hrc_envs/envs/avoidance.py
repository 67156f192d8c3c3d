"""``HRC-Avoidance-v0``: human and robot cross paths on their way to their goals."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hrc_envs.envs.base import HRCEnv
from hrc_envs.envs.observations import ObsField
from hrc_envs.envs.participant import reach_intent
from hrc_envs.envs.safety import SafetyReport
from hrc_envs.episodes import Episode
from hrc_envs.errors import InvalidInputError, check_number

__all__ = ["AvoidanceEnv", "AvoidanceRewards"]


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


class AvoidanceEnv(HRCEnv):
    """Joint collision avoidance in the MoGaze kitchen (Gymnasium ``HRC-Avoidance-v0``).

    ## Description

    The human walks to a pick or place target (its right palm's target is the object's position
    when the recorded participant reached it); Pepper has to reach its own base goal, 1.5-3 m
    away on a line that crosses the human's way. The lists are placed for the participant and
    certified (see ``HRC-Handover-v0``): Pepper's start and goal keep 0.6 m from the human's
    whole way, its goal 1.0 m from where the human stops and reaches, and the human's way fits in
    the horizon at 0.8 m/s. With the default ``human="goal"`` the human takes part
    (:mod:`hrc_envs.envs.participant`): it walks its recorded way to its stop, around Pepper and
    the furniture (its base never within 0.62 m of Pepper's), then reaches its target with arm
    IK; ``human="blind"`` is the thesis's goal-conditioned predictor alone. A contact the human makes with a
    standing Pepper is the human's (``info["contact_by"] == "human"``) and does not end the
    episode. Physics, safety figures and rendering are those of ``HRC-Handover-v0`` (see
    :class:`~hrc_envs.envs.handover.HandoverEnv`).

    ## Action Space

    ``Box(-1, 1, (8,), float32)``: forward speed (x 0.55 m/s), yaw rate (x 1 rad/s), five right-arm
    joint velocities (x 1.5 rad/s), hand (>= 0 closed); as ``HRC-Handover-v0``.

    ## Observation Space

    A flat ``Box(-inf, inf, (68,), float32)`` (or ``obs_mode="dict"``); the common fields 0:61 as
    ``HRC-Handover-v0`` (robot state, obstacle, human keypoints and velocities, human heading),
    then::

        61:63  robot_goal    Pepper's base goal, robot frame (m)
        63:66  human_goal    the human's right-palm target, robot frame (m)
        66:67  human_reached 1 once the human's palm has been within 0.1 m of its target
        67:68  time_left     fraction of the horizon left

    (``AvoidanceEnv.OBSERVATION_LAYOUT`` maps names to slices.)

    ## Rewards

    Sum of ``progress`` (5 x the decrease of the base distance to the goal in the step: a
    potential difference, so waiting costs nothing and the sum over an episode is five times the
    distance covered; at full speed it outweighs the ssm term, at weight 2 PPO learned to stand
    still: 5 % vs 20 % validation success after 150k steps, ``baselines/results/rl/README.md``), ``success`` (+10), ``control`` (-0.01 |a[:7]|^2), ``collision`` (-(10 + the worst per-step
    cost x the steps left): a crash never pays), ``ssm`` (-0.1 per violating step); weights
    :class:`AvoidanceRewards`, each term in ``info["reward_<term>"]``. No term depends on the
    human's own progress, which Pepper cannot influence.

    ``info["is_success"]`` (thesis Table 5.1): the human's palm has reached its target
    (< ``human_goal_tolerance`` = 0.1 m at some step) and Pepper's base is within
    ``robot_goal_tolerance`` (0.2 m) of its goal, with no collision.

    ## Starting State

    Pepper at the episode's ``robot_start`` (on the crossing line, facing along it), the human at
    the last observed frame of the recorded second; ``reset(options={"episode": i})`` replays
    episode ``i`` exactly.

    ## Episode End

    Terminates on success, a scene collision or a human contact; truncates at ``horizon`` (160).
    ``info["failure"]``: ``"scene_collision"``, ``"human_contact"``, ``"timeout"`` or None;
    ``info["failure_contacts"]``: the bodies that made it (``"robot body-other body"``).

    ## Arguments

    Those of ``HRC-Handover-v0`` (``human``, ``predictor``, ``layout``, ``horizon``, ``obs_mode``,
    ``render_mode``, ``camera``, ``width``, ``height``, ``episodes``, ``episode_count``,
    ``episode_seed``, ``data_dir``, ``episode_list``, ``forecast_every``, ``forecast_horizon``,
    ``predictor_threads``, ``handover_distance``, ``ssm``) and:

    ==========================  ==================  =========================================
    argument                    default             meaning
    ==========================  ==================  =========================================
    ``episode_count``           90                  episodes in the list (the held-out split
                                                    yields 94-97 certified ones)
    ``human_goal_tolerance``    0.1                 palm-to-target distance (m) that counts
    ``robot_goal_tolerance``    0.2                 base-to-goal distance (m) that counts
    ``rewards``                 AvoidanceRewards()  reward weights
    ==========================  ==================  =========================================

    ## Version History

    * v0: initial version.
    """

    TASK = "avoidance"
    TASK_FIELDS = (
        ObsField("robot_goal", 2, "Pepper's base goal, robot frame (m)"),
        ObsField("human_goal", 3, "the human's right-palm target, robot frame (m)"),
        ObsField("human_reached", 1, "1 once the human's palm has reached its target, else 0"),
    )
    EPISODE_COUNT = 90
    """The held-out split yields 94-97 certified avoidance episodes (list seeds 0, 1): the
    default list is 90 (``baselines/results/rl/lists.md``)."""
    REWARD_TERMS = (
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
        **kwargs: Any,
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
        super().__init__(**kwargs)
        self.human_goal_tolerance = float(human_goal_tolerance)
        self.robot_goal_tolerance = float(robot_goal_tolerance)
        self.rewards = rewards or AvoidanceRewards()
        self._reached = False

    def _check_episode_list(self, episode_list: Any) -> tuple[Episode, ...]:
        episodes = super()._check_episode_list(episode_list)
        for i, ep in enumerate(episodes):
            if ep.robot_goal is None or ep.human_goal is None or ep.human_goal_frame is None:
                raise InvalidInputError(
                    f"episode_list[{i}] has no robot_goal / human_goal; avoidance episodes need both"
                )
        return episodes

    def _reset_task(self, episode: Episode) -> None:
        assert episode.human_goal is not None and episode.human_goal_frame is not None
        self._reached = False
        assert self.world is not None and episode.robot_goal is not None
        self._goal_gap = float(np.hypot(*(self.world.robot_state()[:2] - episode.robot_goal)))
        frame = min(episode.human_goal_frame, len(episode.future) - 1)
        self._target = np.concatenate([episode.human_goal, episode.future[frame, :3]])

    def _human_goal(self) -> np.ndarray:
        return self._target

    def _human_intent(self, episode: Episode, settings: Any) -> Any:
        del settings
        return reach_intent(episode)

    def _distances(self) -> tuple[float, float, float]:
        assert self.world is not None and self.episode is not None
        world, ep = self.world, self.episode
        state = world.robot_state()
        robot = float(np.hypot(*(state[:2] - ep.robot_goal)))
        palm = world.data.site_xpos[world.human_palm_site] - self._target[:3]
        human = float(np.sqrt(palm @ palm))
        base = world.data.xpos[world.human_base_body][:2] - state[:2]
        return robot, human, float(np.hypot(*base))

    def _task_observation(
        self, views: dict[str, np.ndarray], x: float, y: float, c: float, s: float
    ) -> None:
        assert self.episode is not None and self.episode.robot_goal is not None
        gx, gy = self.episode.robot_goal
        views["robot_goal"][:] = (c * (gx - x) + s * (gy - y), -s * (gx - x) + c * (gy - y))
        tx, ty, tz = self._target[:3]
        views["human_goal"][:] = (c * (tx - x) + s * (ty - y), -s * (tx - x) + c * (ty - y), tz)
        views["human_reached"][0] = float(self._reached)

    def _evaluate(
        self, report: SafetyReport, action: np.ndarray
    ) -> tuple[dict[str, float], bool, str | None]:
        w = self.rewards
        robot, human, _ = self._now = self._distances()
        self._reached = self._reached or human < self.human_goal_tolerance
        failure = self._safety_failure(report)
        success = failure is None and self._reached and robot < self.robot_goal_tolerance
        terms = {
            "progress": w.progress * (self._goal_gap - robot),
            "success": w.success if success else 0.0,
            "control": -w.control * float(action[:7] @ action[:7]),
            "collision": -self._failure_cost(w.collision) if failure is not None else 0.0,
            "ssm": -w.ssm if report.ssm_violation else 0.0,
        }
        self._goal_gap = robot
        return terms, success, failure

    def _task_metrics(self) -> dict[str, Any]:
        # after a step _evaluate has measured them; at reset measure here
        robot, human, bases = self._distances() if self._t == 0 else self._now
        return {
            "robot_goal_distance": robot,
            "human_goal_distance": human,
            "base_distance": bases,
            "human_reached": self._reached,
        }

    def _task_extra(self) -> dict[str, Any]:
        return {
            "human_goal_tolerance": self.human_goal_tolerance,
            "robot_goal_tolerance": self.robot_goal_tolerance,
        }
