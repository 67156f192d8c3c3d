"""The controller protocol shared by every robot controller, and the trivial ``zero`` controller.

A controller is reset with the episode's first ``info`` and then maps each observation (and the
step's ``info``) to an action of the environment's robot action space: ``[8]`` in [-1, 1] = forward
speed, yaw rate, five right-arm joint velocities (each scaled by Pepper's limit) and the hand
(>= 0 closed/hold). Controllers that need structured state (the planner, scripted baselines) read it
from ``info["task"]`` only; RL policies see only the observation.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from hrc_envs.conventions import ACTION_DIM
from hrc_envs.envs.base import ACTION_SCALE

__all__ = ["ACTION_DIM", "ACTION_SCALE", "Controller", "ZeroController"]


@runtime_checkable
class Controller(Protocol):
    """What the rollout harness needs from a robot controller."""

    name: str

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        """Start an episode; ``info`` is what ``env.reset`` returned."""

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        """The action ``[8]`` in [-1, 1] for this step."""


class ZeroController:
    """Pepper stands still with its hand closed: the lower bound every controller must beat."""

    name = "zero"

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        del seed, info

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        del observation, info
        return np.zeros(ACTION_DIM, dtype=np.float32)
