"""The :class:`Task` interface and what every task shares (contact rules, failure costs).

A task is one object over a :class:`~hrc_envs.envs.world.World` (in the manner of dm_control's
``Task`` over a ``Physics``): it sets up the episode's object, resets its own flags once the world
is reset, fills its observation fields, evaluates each step (reward terms, success, failure),
reports its figures, and gives the human its goal and its intent. The shells
(:class:`~hrc_envs.envs.base.HRCEnv` and through it the vector env and the PettingZoo env) own
the world, the human, the episode list, the common observation fields and the ``info``
dictionary, and call the task at these points of an episode::

    setup = task.object_setup(episode)       # before World.reset
    world.reset(..., obj=setup.object, ...)
    task.reset(world, episode)               # after it: the task binds to this world and episode
    human.bind(world, task.human_intent, ...)
    task.observe(views, x, y, c, s)          # at reset and after every step
    task.metrics(), task.planner_state()     # into info and info["task"]
    # each step: goal = human.next_goal(task.human_goal()); the world steps; then
    terms, success, failure = task.evaluate(report, action, steps_left)
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, NamedTuple

import numpy as np

from hrc_envs.envs.observations import ObsField
from hrc_envs.envs.safety import SafetyReport
from hrc_envs.episodes import Episode

__all__ = [
    "CONTACT_SPEED",
    "HAND_CONTACT_BODIES",
    "Evaluation",
    "ObjectSetup",
    "Task",
    "human_heading",
]

CONTACT_SPEED = 0.05
"""A human contact is Pepper's failure only while Pepper's closest geom moves towards the human
faster than this (m/s). ISO/TS 15066's speed-and-separation monitoring asks the robot to be at
standstill when the separation runs out; a human who walks or reaches into a Pepper that is
standing (or backing away) caused the contact. Such a contact does not end the episode; it is
reported as ``info["contact_by"] == "human"``."""

HAND_CONTACT_BODIES: tuple[str, ...] = ("rWrist", "lWrist", "rElbow", "lElbow")
"""The avatar's hands and forearms (the elbow bodies carry the forearm geoms): where Pepper's
hand may touch the human in a task with :attr:`Task.ALLOW_HAND_CONTACT` (the handovers)."""


class ObjectSetup(NamedTuple):
    """The episode's object at reset (the arguments of :meth:`World.reset`).

    Attributes:
        object: the tracked kitchen item, or None (no object).
        holder: ``"human"``, ``"robot"`` or None (resting).
        position: ``[3]`` world position of a resting object (m), or None.
        human_picks: whether the human picks it up (it rests, anchored, until then).
    """

    object: str | None = None
    holder: str | None = None
    position: np.ndarray | None = None
    human_picks: bool = False


class Evaluation(NamedTuple):
    """What :meth:`Task.evaluate` says of one step.

    Attributes:
        terms: reward term name -> value (the reward is their sum; each is reported as
            ``info["reward_<term>"]``).
        success: the task succeeded in this step (the episode terminates).
        failure: ``"scene_collision"``, ``"human_contact"``, ``"object_dropped"`` or None (a
            failure terminates the episode).
    """

    terms: dict[str, float]
    success: bool
    failure: str | None


def human_heading(world: Any) -> tuple[float, float]:
    """The avatar's unit heading (x, y) on the floor in ``world`` (its base's local -y axis)."""
    xmat = world.data.xmat[world.human_base_body]
    hx, hy = -float(xmat[1]), -float(xmat[4])
    norm = math.hypot(hx, hy)
    return (hx / norm, hy / norm) if norm > 1e-9 else (1.0, 0.0)


class Task:
    """One HRC task over a :class:`~hrc_envs.envs.world.World` (see the module description).

    A subclass sets the class attributes and implements :meth:`human_goal`,
    :meth:`human_intent`, :meth:`observe` and :meth:`evaluate` (and where it needs them
    :meth:`check_episode`, :meth:`object_setup`, :meth:`reset`, :meth:`metrics`,
    :meth:`planner_state`). A task object serves one environment: it holds the state of the
    episode it was last reset to (its flags, shaping potentials and the world it is bound to).

    Attributes:
        NAME: the task's name (``episode.task`` of its episodes).
        FIELDS: its observation fields, placed after the common fields and before ``time_left``.
        REWARD_TERMS: the names of its reward terms, in ``info`` order.
        ALLOW_HAND_CONTACT: whether Pepper's hand may touch the human's hands and forearms
            (:data:`HAND_CONTACT_BODIES`) without it counting as a contact.
        rewards: the reward weights (a frozen dataclass with at least ``control`` and ``ssm``).
        world, episode: what :meth:`reset` bound the task to (None before).
    """

    NAME: ClassVar[str]
    FIELDS: ClassVar[tuple[ObsField, ...]] = ()
    REWARD_TERMS: ClassVar[tuple[str, ...]] = ()
    ALLOW_HAND_CONTACT: ClassVar[bool] = False

    rewards: Any

    def __init__(self) -> None:
        self.world: Any = None
        self.episode: Episode | None = None

    # ------------------------------------------------------------------ episode

    def check_episode(self, index: int, episode: Episode) -> None:
        """Raise :class:`~hrc_envs.errors.InvalidInputError` if ``episode`` (``episode_list[index]``)
        lacks what the task needs (the task name and shapes are checked by the env)."""

    def object_setup(self, episode: Episode) -> ObjectSetup:
        """The episode's object at reset (before the world is reset)."""
        return ObjectSetup()

    def reset(self, world: Any, episode: Episode) -> None:
        """Bind to ``world`` (just reset to ``episode``'s start) and reset the task's flags."""
        self.world, self.episode = world, episode

    # ------------------------------------------------------------------ the human

    def human_goal(self) -> np.ndarray:
        """The task's goal ``[6]`` for the human predictor now (palm target, base target, world
        frame, m): the ``blind`` human's goal; the participant takes it as a default."""
        raise NotImplementedError

    def human_intent(self, episode: Episode, settings: Any) -> Any:
        """The ``goal`` human's intent for ``episode``, a participant with ``settings``
        (:mod:`hrc_envs.envs.participant`)."""
        raise NotImplementedError

    # ------------------------------------------------------------------ observation, reward

    def observe(self, views: dict[str, np.ndarray], x: float, y: float, c: float, s: float) -> None:
        """Fill the task's :attr:`FIELDS` of ``views`` (float64 views into the observation);
        ``(x, y)`` is Pepper's base position (m) and ``(c, s)`` the cosine and sine of its yaw."""
        raise NotImplementedError

    def evaluate(self, report: SafetyReport, action: np.ndarray, steps_left: int) -> Evaluation:
        """Reward terms, success and failure of the step just taken (called once per step, after
        the world stepped). ``action``: the checked, normalised action ``[8]``; ``steps_left``:
        control steps left to the horizon (what a failure's cost covers)."""
        raise NotImplementedError

    def metrics(self) -> dict[str, Any]:
        """Task figures added to ``info`` (at reset and after every step)."""
        return {}

    def planner_state(self) -> dict[str, Any]:
        """Task entries added to ``info["task"]`` (its settings)."""
        return {}

    # ------------------------------------------------------------------ shared rules

    def human_violations(self, report: SafetyReport) -> tuple[tuple[str, str], ...]:
        """The report's human contacts that count (hand-to-hand is allowed in handovers)."""
        return tuple(
            (robot_body, human_body)
            for robot_body, human_body in report.human_contacts
            if not (
                self.ALLOW_HAND_CONTACT
                and robot_body in ("r_wrist", "r_gripper")
                and human_body in HAND_CONTACT_BODIES
            )
        )

    def contact_by(self, report: SafetyReport) -> str | None:
        """Who caused this step's human contact (see :data:`CONTACT_SPEED`): ``"robot"``,
        ``"human"``, or None without one."""
        if not self.human_violations(report):
            return None
        return "robot" if report.robot_speed > CONTACT_SPEED else "human"

    def safety_failure(self, report: SafetyReport) -> str | None:
        """``"scene_collision"``, ``"human_contact"`` (caused by Pepper) or None."""
        if report.scene_collisions:
            return "scene_collision"
        if self.contact_by(report) == "robot":
            return "human_contact"
        return None

    def failure_contacts(self, failure: str | None, report: SafetyReport | None) -> list[str]:
        """``"robot body-other body"`` of the contacts that made ``failure`` (else empty)."""
        if report is None:
            return []
        if failure == "scene_collision":
            pairs = report.scene_collisions
        elif failure == "human_contact":
            pairs = self.human_violations(report)
        else:
            return []
        return [f"{robot_body}-{other}" for robot_body, other in pairs]

    def step_cost_bound(self) -> float:
        """The most the per-step cost terms can take from one step: control (7 x weight) and
        ssm; tasks with more per-step costs add theirs."""
        w = self.rewards
        return 7.0 * w.control + w.ssm

    def failure_cost(self, weight: float, steps_left: int) -> float:
        """What a failure (collision, contact, drop) costs: its weight plus the per-step cost
        bound over the steps left, so that ending an episode early never pays more than
        playing it out (the shaping terms are potential differences and telescope)."""
        return weight + max(0, steps_left) * self.step_cost_bound()
