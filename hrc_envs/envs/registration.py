"""Registration of the Gymnasium environment ids, in one place, with entry-point strings."""

from __future__ import annotations

import gymnasium

__all__ = ["ENV_IDS", "ENV_TASKS", "VECTOR_ENTRY_POINTS", "register_envs"]

ENV_IDS: dict[str, str] = {
    "HRC-Handover-v0": "hrc_envs.envs.handover:HandoverEnv",
    "HRC-Avoidance-v0": "hrc_envs.envs.avoidance:AvoidanceEnv",
    "HRC-PickHandover-v0": "hrc_envs.envs.pick_handover:PickHandoverEnv",
}
"""Environment id -> entry point."""

ENV_TASKS: dict[str, str] = {
    "HRC-Handover-v0": "handover",
    "HRC-Avoidance-v0": "avoidance",
    "HRC-PickHandover-v0": "pick_handover",
}
"""The task name (``env.TASK``, the policy files' ``<algo>_<task>``) of each registered env."""

VECTOR_ENTRY_POINTS: dict[str, str] = {
    "HRC-Handover-v0": "hrc_envs.envs.vector:handover_vector",
    "HRC-Avoidance-v0": "hrc_envs.envs.vector:avoidance_vector",
    "HRC-PickHandover-v0": "hrc_envs.envs.vector:pick_handover_vector",
}
"""Environment id -> the native vector env's creator (``gymnasium.make_vec``; see
:mod:`hrc_envs.envs.vector`)."""

MAX_EPISODE_STEPS = None
"""No registered time limit: each environment truncates itself at its ``horizon`` argument
(default 160 steps = 8 s), so ``gymnasium.make(id, horizon=n)`` ends at step n."""


def register_envs() -> None:
    """Register :data:`ENV_IDS` with Gymnasium (idempotent; nothing is imported until ``make``)."""
    for env_id, entry_point in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point=entry_point,
            vector_entry_point=VECTOR_ENTRY_POINTS[env_id],
            max_episode_steps=MAX_EPISODE_STEPS,
        )
