"""The environments: the simulated world, human controllers, Gymnasium tasks and the PettingZoo env.

- :class:`World` (:mod:`~hrc_envs.envs.world`): the composed MuJoCo scene, Pepper's physics, the
  kinematic avatar, the handover of one object; :class:`SafetyReport`, :class:`SSMParameters`
  (:mod:`~hrc_envs.envs.safety`).
- Human controllers by name (:data:`HUMAN_CONTROLLERS`: ``replay``, ``forecast``, ``goal``,
  ``optimized``; :mod:`~hrc_envs.envs.humans`).
- Tasks as public objects over the world (:mod:`~hrc_envs.envs.tasks`): :class:`Task`,
  :class:`HandoverTask`, :class:`AvoidanceTask`, :class:`PickHandoverTask`; each env drives one
  (``env.task``).
- Gymnasium tasks: :class:`HandoverEnv` (``HRC-Handover-v0``), :class:`AvoidanceEnv`
  (``HRC-Avoidance-v0``), :class:`PickHandoverEnv` (``HRC-PickHandover-v0``), thin bindings of
  :class:`HRCEnv` to their task; ids registered by :func:`register_envs`.
- PettingZoo: :class:`HRCParallelEnv`, :func:`parallel_env`, :func:`aec_env`
  (:mod:`~hrc_envs.envs.parallel`).
"""

from __future__ import annotations

import importlib
from typing import Any

# Submodules load on first use: ``import hrc_envs`` registers the Gymnasium ids through
# :mod:`hrc_envs.envs.registration` without importing MuJoCo scenes, torch models and PettingZoo.
_EXPORTS = {
    "ACTION_DIM": "hrc_envs.envs.base",
    "AvoidanceEnv": "hrc_envs.envs.avoidance",
    "AvoidanceRewards": "hrc_envs.envs.avoidance",
    "AvoidanceTask": "hrc_envs.envs.tasks",
    "CONTROL_DT": "hrc_envs.envs.world",
    "DEFAULT_HORIZON": "hrc_envs.envs.base",
    "ENV_IDS": "hrc_envs.envs.registration",
    "Evaluation": "hrc_envs.envs.tasks",
    "HISTORY_FRAMES": "hrc_envs.envs.base",
    "HRCEnv": "hrc_envs.envs.base",
    "HRCParallelEnv": "hrc_envs.envs.parallel",
    "HUMAN_CONTROLLERS": "hrc_envs.envs.humans",
    "HUMAN_KEYPOINTS": "hrc_envs.envs.observations",
    "HandoverEnv": "hrc_envs.envs.handover",
    "HandoverRewards": "hrc_envs.envs.handover",
    "HandoverTask": "hrc_envs.envs.tasks",
    "HumanController": "hrc_envs.envs.humans",
    "ObjectEvents": "hrc_envs.envs.world",
    "ObjectSetup": "hrc_envs.envs.tasks",
    "ObsField": "hrc_envs.envs.observations",
    "PickHandoverEnv": "hrc_envs.envs.pick_handover",
    "PickHandoverRewards": "hrc_envs.envs.pick_handover",
    "PickHandoverTask": "hrc_envs.envs.tasks",
    "SSMParameters": "hrc_envs.envs.safety",
    "SUBSTEPS": "hrc_envs.envs.world",
    "SafetyReport": "hrc_envs.envs.safety",
    "Task": "hrc_envs.envs.tasks",
    "World": "hrc_envs.envs.world",
    "aec_env": "hrc_envs.envs.parallel",
    "compiled_scene": "hrc_envs.envs.world",
    "layout_table": "hrc_envs.envs.observations",
    "make_human": "hrc_envs.envs.humans",
    "parallel_env": "hrc_envs.envs.parallel",
    "protective_separation_distance": "hrc_envs.envs.safety",
    "register_envs": "hrc_envs.envs.registration",
    "resolve_predictor": "hrc_envs.envs.humans",
}


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "ACTION_DIM",
    "CONTROL_DT",
    "DEFAULT_HORIZON",
    "ENV_IDS",
    "HISTORY_FRAMES",
    "HUMAN_CONTROLLERS",
    "HUMAN_KEYPOINTS",
    "SUBSTEPS",
    "AvoidanceEnv",
    "AvoidanceRewards",
    "AvoidanceTask",
    "Evaluation",
    "HRCEnv",
    "HRCParallelEnv",
    "HandoverEnv",
    "HandoverRewards",
    "HandoverTask",
    "HumanController",
    "ObjectEvents",
    "ObjectSetup",
    "ObsField",
    "PickHandoverEnv",
    "PickHandoverRewards",
    "PickHandoverTask",
    "SSMParameters",
    "SafetyReport",
    "Task",
    "World",
    "aec_env",
    "compiled_scene",
    "layout_table",
    "make_human",
    "parallel_env",
    "protective_separation_distance",
    "register_envs",
    "resolve_predictor",
]
