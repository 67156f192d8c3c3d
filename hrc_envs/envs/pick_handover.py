"""``HRC-PickHandover-v0``: the human picks an object, then hands it to Pepper (the Gymnasium
binding of :class:`~hrc_envs.envs.tasks.PickHandoverTask`)."""

from __future__ import annotations

import math
from typing import Any

from hrc_envs.envs.base import HRCEnv, task_setting
from hrc_envs.envs.tasks.pick_handover import PickHandoverRewards, PickHandoverTask

__all__ = ["PickHandoverEnv", "PickHandoverRewards"]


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
    (:class:`~hrc_envs.envs.handover.HandoverEnv`). The task is the public
    :class:`~hrc_envs.envs.tasks.PickHandoverTask` object ``env.task`` (``env.rewards``,
    ``env.facing_angle`` and ``env.pick_distance`` are its).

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

    TASK_CLASS = PickHandoverTask
    task: PickHandoverTask

    def __init__(
        self,
        *,
        facing_angle: float = math.pi / 3,
        pick_distance: float = 0.1,
        rewards: PickHandoverRewards | None = None,
        **kwargs: Any,
    ) -> None:
        task = PickHandoverTask(
            facing_angle=facing_angle, pick_distance=pick_distance, rewards=rewards
        )
        super().__init__(task, **kwargs)

    facing_angle = task_setting(
        "facing_angle", "The facing tolerance (rad; ``env.task.facing_angle``)."
    )

    pick_distance = task_setting(
        "pick_distance",
        "Palm-to-object distance at which the human picks (m; ``env.task.pick_distance``).",
    )
