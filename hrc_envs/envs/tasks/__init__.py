"""The tasks as public objects over the simulated world (dm_control's ``Task`` over ``Physics``).

Each task is one object that holds everything the task decides: the episode's object
(:meth:`Task.object_setup`), its per-episode state (:meth:`Task.reset`), its observation fields
(:attr:`Task.FIELDS`, :meth:`Task.observe`), its reward terms, success and failure
(:meth:`Task.evaluate` -> :class:`Evaluation`), its figures (:meth:`Task.metrics`), the human's
goal and intent (:meth:`Task.human_goal`, :meth:`Task.human_intent`) and the contact rules
(:meth:`Task.safety_failure`, :meth:`Task.contact_by`). The environments are shells over them:
:class:`~hrc_envs.envs.base.HRCEnv` composes one task (``env.task``) with the world, the human,
the episode list, the common observation fields and the ``info`` dictionary; the Gymnasium
classes (:class:`~hrc_envs.envs.handover.HandoverEnv`, ...) bind it to their task, and the vector
env and the PettingZoo env drive the same task objects through that env's public methods.

A package with one module per task (as mink's ``tasks/``), because the three tasks share a base
(:mod:`~hrc_envs.envs.tasks.base`) and the pick-before-handover extends the handover; the task
modules are apart from the environment modules (``envs/handover.py`` ...), which keep the
Gymnasium manuals and arguments.

- ``handover``: :class:`HandoverTask` (weights :class:`HandoverRewards`), ``HRC-Handover-v0``;
- ``avoidance``: :class:`AvoidanceTask` (:class:`AvoidanceRewards`), ``HRC-Avoidance-v0``;
- ``pick_handover``: :class:`PickHandoverTask` (:class:`PickHandoverRewards`),
  ``HRC-PickHandover-v0``.
"""

from __future__ import annotations

from hrc_envs.envs.tasks.avoidance import AvoidanceRewards, AvoidanceTask
from hrc_envs.envs.tasks.base import (
    CONTACT_SPEED,
    HAND_CONTACT_BODIES,
    Evaluation,
    ObjectSetup,
    Task,
    human_heading,
)
from hrc_envs.envs.tasks.handover import HANDOVER_FIELDS, HandoverRewards, HandoverTask
from hrc_envs.envs.tasks.pick_handover import PickHandoverRewards, PickHandoverTask

__all__ = [
    "CONTACT_SPEED",
    "HANDOVER_FIELDS",
    "HAND_CONTACT_BODIES",
    "TASKS",
    "AvoidanceRewards",
    "AvoidanceTask",
    "Evaluation",
    "HandoverRewards",
    "HandoverTask",
    "ObjectSetup",
    "PickHandoverRewards",
    "PickHandoverTask",
    "Task",
    "human_heading",
]

TASKS: dict[str, type[Task]] = {
    "handover": HandoverTask,
    "avoidance": AvoidanceTask,
    "pick_handover": PickHandoverTask,
}
"""Task name -> task class."""
