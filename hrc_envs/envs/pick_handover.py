"""``HRC-PickHandover-v0``: the human picks an object, then hands it to Pepper."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hrc_envs.envs.base import HRCEnv
from hrc_envs.envs.handover import HandoverRewards
from hrc_envs.envs.observations import ObsField
from hrc_envs.envs.participant import HandoverIntent, PickThenHandoverIntent, reach_intent
from hrc_envs.envs.safety import SafetyReport
from hrc_envs.episodes import Episode
from hrc_envs.errors import InvalidInputError

__all__ = ["PickHandoverEnv", "PickHandoverRewards"]


class PickHandoverRewards(HandoverRewards):
    """Weights of the pick-before-handover reward terms (``info["reward_<term>"]``): those of
    :class:`~hrc_envs.envs.handover.HandoverRewards`, with ``progress`` counted only once the
    human has picked the object (before it, the human walks to the object, which Pepper cannot
    speed up: no term rewards or charges Pepper for it)."""


class PickHandoverEnv(HRCEnv):
    """Pick-before-handover in the MoGaze kitchen (Gymnasium ``HRC-PickHandover-v0``).

    ## Description

    Thesis section 5.6.5: a joint-goal constraint, then a handover. The episode's object rests at
    the position where the recorded participant picked it (``episode.human_goal``); the human
    first picks it (its right palm comes within ``pick_distance`` = 0.1 m: the object then
    follows the palm) and then hands it to Pepper as in ``HRC-Handover-v0``: the object passes to
    Pepper when the palms are within ``handover_distance`` with Pepper's hand closed. With
    ``human="goal"`` the goal-conditioned predictor is steered to the object (palm target) and
    the recorded base position at the pick (base target) before the pick, and to a point in front
    of Pepper's right hand after it. Physics, safety and rendering as ``HRC-Handover-v0``
    (:class:`~hrc_envs.envs.handover.HandoverEnv`).

    ## Action Space

    ``Box(-1, 1, (8,), float32)``, as ``HRC-Handover-v0``.

    ## Observation Space

    A flat ``Box(-inf, inf, (73,), float32)`` (or ``obs_mode="dict"``): the common fields 0:61
    as ``HRC-Handover-v0``, then::

        61:64  human_goal     the object (the human's pick target), robot frame (m)
        64:67  palm_offset    human right palm - Pepper's right palm, robot frame (m)
        67:70  palm_velocity  its rate of change (m/s)
        70:72  holding        human holds, Pepper holds (0/1)
        72:73  time_left      fraction of the horizon left

    ## Rewards

    The terms of ``HRC-Handover-v0`` (weights :class:`PickHandoverRewards`, each in
    ``info["reward_<term>"]``), with ``progress`` (2 x the decrease of the palm-to-palm distance)
    counted from the step after the human picked the object; nothing is paid or charged for the
    human's walk to the object, which Pepper cannot speed up.

    ``info["is_success"]``: the human picked the object and Pepper holds it while both face each
    other (as ``HRC-Handover-v0``), without an obstacle collision.

    ## Starting State

    Pepper placed as for a handover (1.2-2.0 m from the human, facing it), the human at the last
    observed frame, the object resting at its recorded pick position.

    ## Episode End

    As ``HRC-Handover-v0``: success, scene collision, human contact or dropped object terminate;
    the horizon (160 steps) truncates.

    ## Arguments

    Those of ``HRC-Handover-v0`` (including ``facing_angle``) and ``pick_distance`` (0.1 m),
    ``rewards`` (:class:`PickHandoverRewards`).

    ## Version History

    * v0: initial version.
    """

    TASK = "pick_handover"
    TASK_FIELDS = (
        ObsField("human_goal", 3, "the object to pick (the human's palm target), robot frame (m)"),
        ObsField("palm_offset", 3, "human right palm minus Pepper's right palm, robot frame (m)"),
        ObsField("palm_velocity", 3, "its rate of change, robot-frame axes (m/s)"),
        ObsField("holding", 2, "1 if the human / Pepper holds the object, else 0"),
    )
    REWARD_TERMS = ("progress", "facing", "success", "control", "collision", "ssm", "drop")
    ALLOW_HAND_CONTACT = True

    def __init__(
        self,
        *,
        facing_angle: float = math.pi / 3,
        pick_distance: float = 0.1,
        rewards: PickHandoverRewards | None = None,
        **kwargs: Any,
    ) -> None:
        if not (isinstance(facing_angle, int | float) and 0 < facing_angle <= math.pi):
            raise InvalidInputError(f"facing_angle must be in (0, pi] rad, got {facing_angle!r}")
        if not (isinstance(pick_distance, int | float) and pick_distance > 0):
            raise InvalidInputError(
                f"pick_distance must be a distance > 0 in m, got {pick_distance!r}"
            )
        if rewards is not None and not isinstance(rewards, PickHandoverRewards):
            raise InvalidInputError(
                f"rewards must be a PickHandoverRewards, got {type(rewards).__name__}"
            )
        super().__init__(**kwargs)
        self.facing_angle = float(facing_angle)
        self.pick_distance = float(pick_distance)
        self.rewards = rewards or PickHandoverRewards()
        self._prev_offset = (0.0, 0.0, 0.0)
        self._picked = False

    def _check_episode_list(self, episode_list: Any) -> tuple[Episode, ...]:
        episodes = super()._check_episode_list(episode_list)
        for i, ep in enumerate(episodes):
            if ep.human_goal is None or ep.object is None or ep.human_goal_frame is None:
                raise InvalidInputError(
                    f"episode_list[{i}] has no human_goal / object; pick_handover episodes need both"
                )
        return episodes

    def _object_setup(self, episode: Episode) -> tuple[str | None, str | None, np.ndarray, bool]:
        assert episode.human_goal is not None
        return episode.object, None, np.asarray(episode.human_goal, dtype=float), True

    def _reset_task(self, episode: Episode) -> None:
        assert self.world is not None and episode.human_goal is not None
        assert episode.human_goal_frame is not None
        self.world.pick_distance = self.pick_distance
        self._picked = False
        self._prev_offset = tuple(self.world.human_palm() - self.world.robot_palm())
        self._reset_potential()
        frame = min(episode.human_goal_frame, len(episode.future) - 1)
        self._pick_goal = np.concatenate([episode.human_goal, episode.future[frame, :3]])

    def _human_goal(self) -> np.ndarray:
        return self._handover_goal() if self._picked else self._pick_goal

    def _human_intent(self, episode: Episode, settings: Any) -> Any:
        return PickThenHandoverIntent(reach_intent(episode), HandoverIntent(settings))

    def _task_observation(
        self, views: dict[str, np.ndarray], x: float, y: float, c: float, s: float
    ) -> None:
        assert self.world is not None
        target = self.world.object_position()
        tx, ty, tz = self._pick_goal[:3] if target is None else target
        views["human_goal"][:] = (c * (tx - x) + s * (ty - y), -s * (tx - x) + c * (ty - y), tz)
        self._palm_observation(views, c, s)

    def _evaluate(
        self, report: SafetyReport, action: np.ndarray
    ) -> tuple[dict[str, float], bool, str | None]:
        assert self.world is not None
        world = self.world
        was_picked = self._picked
        self._picked = self._picked or world.events.picked or world.holder is not None
        # Pepper can only hold the object after the human picked it: no extra success condition
        terms, success, failure = self._handover_evaluation(
            report, action, distance_term=was_picked
        )
        return terms, success, failure

    def _task_metrics(self) -> dict[str, Any]:
        assert self.world is not None
        if self._t == 0:  # at reset; after a step _evaluate has computed it
            self._facing_now, _ = self._facing(math.cos(self.facing_angle))
        facing = self._facing_now
        return {
            "palm_distance": self.world.palm_distance(),
            "facing": facing,
            "picked": self._picked,
        }

    def _task_extra(self) -> dict[str, Any]:
        return {"facing_angle": self.facing_angle, "pick_distance": self.pick_distance}
