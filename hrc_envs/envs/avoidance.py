"""``HRC-Avoidance-v0``: human and robot cross paths on their way to their goals (the
Gymnasium binding of :class:`~hrc_envs.envs.tasks.AvoidanceTask`)."""

from __future__ import annotations

from typing import Any

from hrc_envs.envs.base import HRCEnv
from hrc_envs.envs.tasks.avoidance import AvoidanceRewards, AvoidanceTask

__all__ = ["AvoidanceEnv", "AvoidanceRewards"]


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
    :class:`~hrc_envs.envs.handover.HandoverEnv`). The task is the public
    :class:`~hrc_envs.envs.tasks.AvoidanceTask` object ``env.task`` (``env.rewards``,
    ``env.human_goal_tolerance`` and ``env.robot_goal_tolerance`` are its).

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

    | argument | default | meaning |
    |---|---|---|
    | ``human_goal_tolerance`` | 0.1 | palm-to-target distance (m) that counts |
    | ``robot_goal_tolerance`` | 0.2 | base-to-goal distance (m) that counts |
    | ``rewards`` | AvoidanceRewards() | reward weights |

    ## Version History

    * v0: initial version.
    """

    TASK_CLASS = AvoidanceTask
    task: AvoidanceTask

    def __init__(
        self,
        *,
        human_goal_tolerance: float = 0.1,
        robot_goal_tolerance: float = 0.2,
        rewards: AvoidanceRewards | None = None,
        **kwargs: Any,
    ) -> None:
        task = AvoidanceTask(
            human_goal_tolerance=human_goal_tolerance,
            robot_goal_tolerance=robot_goal_tolerance,
            rewards=rewards,
        )
        super().__init__(task, **kwargs)

    @property
    def human_goal_tolerance(self) -> float:
        """Palm-to-target distance that counts (m; ``env.task.human_goal_tolerance``)."""
        return self.task.human_goal_tolerance

    @human_goal_tolerance.setter
    def human_goal_tolerance(self, value: float) -> None:
        self.task.human_goal_tolerance = float(value)

    @property
    def robot_goal_tolerance(self) -> float:
        """Base-to-goal distance that counts (m; ``env.task.robot_goal_tolerance``)."""
        return self.task.robot_goal_tolerance

    @robot_goal_tolerance.setter
    def robot_goal_tolerance(self, value: float) -> None:
        self.task.robot_goal_tolerance = float(value)
