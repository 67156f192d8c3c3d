"""The handover task: the human hands an object to Pepper (``HRC-Handover-v0``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from hrc_envs.envs.observations import ObsField
from hrc_envs.envs.participant import HandoverIntent
from hrc_envs.envs.safety import SafetyReport
from hrc_envs.envs.tasks.base import Evaluation, ObjectSetup, Task, human_heading
from hrc_envs.envs.world import CONTROL_DT
from hrc_envs.episodes import Episode
from hrc_envs.errors import InvalidInputError

__all__ = ["HANDOVER_FIELDS", "HandoverRewards", "HandoverTask"]


@dataclass(frozen=True)
class HandoverRewards:
    """Weights of the handover reward terms (each term is reported as ``info["reward_<term>"]``).

    The two shaping terms are potential differences (Ng et al., 1999): over an episode they sum
    to the change of their potential, so they reward getting closer without paying for time.

    Attributes:
        progress: per step, times the decrease of the palm-to-palm distance (m) in that step.
        facing: per step, times the increase of the mean cosine of the two headings' angles to
            the line between the bases (1 when both face each other exactly).
        success: once, when the handover succeeds.
        control: per step, times minus the squared norm of the normalised robot action (its
            first seven entries): the robot's effort, alpha^R.
        collision: on a scene collision or a Pepper-caused human contact, times minus one, plus
            the most the steps left could cost (7 x ``control`` + ``ssm`` per step): a crash
            never pays.
        ssm: per step, times minus one, while the ISO/TS 15066 separation distance is violated.
        drop: as ``collision``, when the object is dropped.
    """

    progress: float = 2.0
    facing: float = 0.5
    success: float = 10.0
    control: float = 0.01
    collision: float = 10.0
    ssm: float = 0.1
    drop: float = 10.0


HANDOVER_FIELDS: tuple[ObsField, ...] = (
    ObsField("palm_offset", 3, "human right palm minus Pepper's right palm, robot frame (m)"),
    ObsField("palm_velocity", 3, "its rate of change, robot-frame axes (m/s)"),
    ObsField("holding", 2, "1 if the human / Pepper holds the object, else 0"),
)
"""The observation fields of a handover (also the last ones of the pick-before-handover)."""


class HandoverTask(Task):
    """Human-to-robot handover (the manual: :class:`~hrc_envs.envs.handover.HandoverEnv`).

    Success (thesis Table 5.2): Pepper holds the object while both face each other (each
    heading within ``facing_angle`` of the line between the bases), without a failure. The
    human's goal is a point in front of Pepper's palm, half the world's ``handover_distance``
    towards the human. Rewards: :class:`HandoverRewards`.

    Args:
        facing_angle: facing tolerance (rad, in (0, pi]).
        rewards: the reward weights (default :class:`HandoverRewards`).
    """

    NAME: ClassVar[str] = "handover"
    FIELDS: ClassVar[tuple[ObsField, ...]] = HANDOVER_FIELDS
    REWARD_TERMS: ClassVar[tuple[str, ...]] = (
        "progress",
        "facing",
        "success",
        "control",
        "collision",
        "ssm",
        "drop",
    )
    ALLOW_HAND_CONTACT: ClassVar[bool] = True
    REWARDS_TYPE: ClassVar[type] = HandoverRewards

    def __init__(
        self, *, facing_angle: float = math.pi / 3, rewards: HandoverRewards | None = None
    ) -> None:
        if not (isinstance(facing_angle, int | float) and 0 < facing_angle <= math.pi):
            raise InvalidInputError(f"facing_angle must be in (0, pi] rad, got {facing_angle!r}")
        if rewards is not None and not isinstance(rewards, self.REWARDS_TYPE):
            article = "an" if self.REWARDS_TYPE.__name__[0] in "AEIOU" else "a"
            raise InvalidInputError(
                f"rewards must be {article} {self.REWARDS_TYPE.__name__}, got "
                f"{type(rewards).__name__}"
            )
        super().__init__()
        self.facing_angle = float(facing_angle)
        self.rewards = rewards or self.REWARDS_TYPE()
        self._prev_offset = (0.0, 0.0, 0.0)
        self._potential = (0.0, 0.0)
        self._facing_now: bool | None = None

    # ------------------------------------------------------------------ episode

    def object_setup(self, episode: Episode) -> ObjectSetup:
        """The human holds the episode's object (when it has one)."""
        holder = "human" if episode.object is not None else None
        return ObjectSetup(episode.object, holder, None, False)

    def reset(self, world: Any, episode: Episode) -> None:
        super().reset(world, episode)
        self._prev_offset = tuple(world.human_palm() - world.robot_palm())
        self._reset_potential()
        self._facing_now = None

    def _reset_potential(self) -> None:
        """Start the handover shaping: the palm gap and facing cosine at reset."""
        self._potential = (self.world.palm_distance(), self.facing(1.0)[1])

    # ------------------------------------------------------------------ the human

    def human_goal(self) -> np.ndarray:
        return self.handover_goal()

    def human_intent(self, episode: Episode, settings: Any) -> Any:
        return HandoverIntent(settings)

    def handover_goal(self) -> np.ndarray:
        """The handover goal ``[6]``: a point in front of Pepper's palm, half the handover
        distance towards the human, and a base target an arm's reach (0.45 m) behind it."""
        world = self.world
        px, py, pz = world.data.site_xpos[world.robot_palm_site]
        bx, by, bz = world.data.xpos[world.human_base_body]
        ux, uy = float(bx - px), float(by - py)
        norm = math.hypot(ux, uy)
        ux, uy = (ux / norm, uy / norm) if norm > 1e-9 else (1.0, 0.0)
        ahead = 0.5 * world.handover_distance
        gx, gy = px + ahead * ux, py + ahead * uy
        return np.array([gx, gy, pz, gx + 0.45 * ux, gy + 0.45 * uy, bz])

    # ------------------------------------------------------------------ observation, reward

    def observe(self, views: dict[str, np.ndarray], x: float, y: float, c: float, s: float) -> None:
        self.observe_palms(views, c, s)

    def observe_palms(self, views: dict[str, np.ndarray], c: float, s: float) -> None:
        """Fill the handover fields: palm offset and its velocity in the robot frame, who holds."""
        world = self.world
        sites = world.data.site_xpos
        hx, hy, hz = sites[world.human_palm_site].tolist()
        rx, ry, rz = sites[world.robot_palm_site].tolist()
        dx, dy, dz = hx - rx, hy - ry, hz - rz
        views["palm_offset"][:] = (c * dx + s * dy, -s * dx + c * dy, dz)
        px, py, pz = self._prev_offset
        vx, vy, vz = (dx - px) / CONTROL_DT, (dy - py) / CONTROL_DT, (dz - pz) / CONTROL_DT
        views["palm_velocity"][:] = (c * vx + s * vy, -s * vx + c * vy, vz)
        self._prev_offset = (dx, dy, dz)
        holder = world.holder
        views["holding"][:] = (holder == "human", holder == "robot")

    def facing(self, cos_limit: float) -> tuple[bool, float]:
        """(both face each other within the limit, mean of the two cosines)."""
        world = self.world
        state = world.robot_state()
        base = world.data.xpos[world.human_base_body]
        ex, ey = float(state[0] - base[0]), float(state[1] - base[1])
        norm = math.hypot(ex, ey)
        ex, ey = (ex / norm, ey / norm) if norm > 1e-9 else (1.0, 0.0)
        hx, hy = human_heading(world)
        ch = hx * ex + hy * ey  # the human looks at Pepper
        cr = -(math.cos(state[2]) * ex + math.sin(state[2]) * ey)  # Pepper looks at the human
        return (ch >= cos_limit and cr >= cos_limit), 0.5 * (ch + cr)

    def evaluate(self, report: SafetyReport, action: np.ndarray, steps_left: int) -> Evaluation:
        return self.handover_evaluation(report, action, steps_left)

    def handover_evaluation(
        self,
        report: SafetyReport,
        action: np.ndarray,
        steps_left: int,
        *,
        distance_term: bool = True,
    ) -> Evaluation:
        """Reward terms, success and failure of a handover step (handover and pick-handover).

        Success: no failure, Pepper holds the object and both face each other.
        ``distance_term``: whether the palm-to-palm distance is rewarded (pick-handover: only once
        the human has picked the object).
        """
        w, world = self.rewards, self.world
        facing, cosine = self.facing(math.cos(self.facing_angle))
        self._facing_now = facing
        failure = self.safety_failure(report)
        if failure is None and world.events.dropped:
            failure = "object_dropped"
        success = failure is None and world.holder == "robot" and facing
        gap = world.palm_distance()
        terms = {
            "progress": w.progress * (self._potential[0] - gap) if distance_term else 0.0,
            "facing": w.facing * (cosine - self._potential[1]),
            "success": w.success if success else 0.0,
            "control": -w.control * float(action[:7] @ action[:7]),
            "collision": -self.failure_cost(w.collision, steps_left)
            if failure in ("scene_collision", "human_contact")
            else 0.0,
            "ssm": -w.ssm if report.ssm_violation else 0.0,
            "drop": -self.failure_cost(w.drop, steps_left) if failure == "object_dropped" else 0.0,
        }
        self._potential = (gap, cosine)
        return Evaluation(terms, success, failure)

    def metrics(self) -> dict[str, Any]:
        return {"palm_distance": self.world.palm_distance(), "facing": self._facing()}

    def _facing(self) -> bool:
        """Whether both face each other now (after a step :meth:`evaluate` has measured it)."""
        if self._facing_now is None:  # at reset
            self._facing_now, _ = self.facing(math.cos(self.facing_angle))
        return self._facing_now

    def planner_state(self) -> dict[str, Any]:
        return {"facing_angle": self.facing_angle}
