"""The pick-before-handover task: the human picks an object, then hands it to Pepper
(``HRC-PickHandover-v0``)."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from hrc_envs.envs.observations import ObsField
from hrc_envs.envs.participant import HandoverIntent, PickThenHandoverIntent, reach_intent
from hrc_envs.envs.safety import SafetyReport
from hrc_envs.envs.tasks.base import Evaluation, ObjectSetup
from hrc_envs.envs.tasks.handover import HANDOVER_FIELDS, HandoverRewards, HandoverTask
from hrc_envs.episodes import Episode
from hrc_envs.errors import InvalidInputError

__all__ = ["PickHandoverRewards", "PickHandoverTask"]


class PickHandoverRewards(HandoverRewards):
    """Weights of the pick-before-handover reward terms (``info["reward_<term>"]``): those of
    :class:`~hrc_envs.envs.handover.HandoverRewards`, with ``progress`` counted only once the
    human has picked the object (before it, the human walks to the object, which Pepper cannot
    speed up: no term rewards or charges Pepper for it)."""


class PickHandoverTask(HandoverTask):
    """Pick-before-handover (the manual: :class:`~hrc_envs.envs.pick_handover.PickHandoverEnv`).

    The episode's object rests at its recorded pick position; the human picks it (palm within
    ``pick_distance``), then the task is a handover (:class:`HandoverTask`), with ``progress``
    counted from the step after the pick. The human's goal is the object and the recorded base
    position at the pick before it, the handover goal after it.

    Args:
        facing_angle: facing tolerance (rad, in (0, pi]).
        pick_distance: palm-to-object distance at which the human picks (m, > 0).
        rewards: the reward weights (default :class:`PickHandoverRewards`).
    """

    NAME: ClassVar[str] = "pick_handover"
    FIELDS: ClassVar[tuple[ObsField, ...]] = (
        ObsField("human_goal", 3, "the object to pick (the human's palm target), robot frame (m)"),
        *HANDOVER_FIELDS,
    )
    REWARDS_TYPE: ClassVar[type] = PickHandoverRewards

    def __init__(
        self,
        *,
        facing_angle: float = math.pi / 3,
        pick_distance: float = 0.1,
        rewards: PickHandoverRewards | None = None,
    ) -> None:
        if not (isinstance(facing_angle, int | float) and 0 < facing_angle <= math.pi):
            raise InvalidInputError(f"facing_angle must be in (0, pi] rad, got {facing_angle!r}")
        if not (isinstance(pick_distance, int | float) and pick_distance > 0):
            raise InvalidInputError(
                f"pick_distance must be a distance > 0 in m, got {pick_distance!r}"
            )
        super().__init__(facing_angle=facing_angle, rewards=rewards)
        self.pick_distance = float(pick_distance)
        self._picked = False

    # ------------------------------------------------------------------ episode

    def check_episode(self, index: int, episode: Episode) -> None:
        if episode.human_goal is None or episode.object is None or episode.human_goal_frame is None:
            raise InvalidInputError(
                f"episode_list[{index}] has no human_goal / object; pick_handover episodes need "
                "both"
            )

    def object_setup(self, episode: Episode) -> ObjectSetup:
        """The object rests, anchored, at the recorded pick position until the human picks it."""
        assert episode.human_goal is not None
        return ObjectSetup(episode.object, None, np.asarray(episode.human_goal, dtype=float), True)

    def reset(self, world: Any, episode: Episode) -> None:
        assert episode.human_goal is not None and episode.human_goal_frame is not None
        world.pick_distance = self.pick_distance
        self._picked = False
        super().reset(world, episode)
        frame = min(episode.human_goal_frame, len(episode.future) - 1)
        self._pick_goal = np.concatenate([episode.human_goal, episode.future[frame, :3]])

    # ------------------------------------------------------------------ the human

    def human_goal(self) -> np.ndarray:
        return self.handover_goal() if self._picked else self._pick_goal

    def human_intent(self, episode: Episode, settings: Any) -> Any:
        return PickThenHandoverIntent(reach_intent(episode), HandoverIntent(settings))

    # ------------------------------------------------------------------ observation, reward

    def observe(self, views: dict[str, np.ndarray], x: float, y: float, c: float, s: float) -> None:
        target = self.world.object_position()
        tx, ty, tz = self._pick_goal[:3] if target is None else target
        views["human_goal"][:] = (c * (tx - x) + s * (ty - y), -s * (tx - x) + c * (ty - y), tz)
        self.observe_palms(views, c, s)

    def evaluate(self, report: SafetyReport, action: np.ndarray, steps_left: int) -> Evaluation:
        world = self.world
        was_picked = self._picked
        self._picked = self._picked or world.events.picked or world.holder is not None
        # Pepper can only hold the object after the human picked it: no extra success condition
        return self.handover_evaluation(report, action, steps_left, distance_term=was_picked)

    def metrics(self) -> dict[str, Any]:
        return {**super().metrics(), "picked": self._picked}

    def planner_state(self) -> dict[str, Any]:
        return {"facing_angle": self.facing_angle, "pick_distance": self.pick_distance}
