"""Scripted baselines: drive to the goal (avoidance) or to a handover point and reach (handover;
in a pick-before-handover, once the human holds the object).

They use no prediction: the handover point is placed in front of the human's *current* right palm and
the robot ignores where the human is going. They are the baselines the planner must beat.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch

from hrc_envs.controllers.base import ACTION_DIM, ACTION_SCALE
from hrc_envs.kinematics.human import HumanKinematics
from hrc_envs.kinematics.pepper import PepperKinematics

__all__ = ["ScriptedController"]


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


class ScriptedController:
    """Go-to-goal / go-to-handover-point baseline.

    Args:
        standoff: distance (m) between Pepper's base and the human's palm at which it stops for a
            handover. arm_gain: proportional gain (1/s) of the palm's Cartesian reach (damped
            least squares on Pepper's arm Jacobian). heading_gain: yaw-rate gain (1/s).
    """

    name = "scripted"

    def __init__(self, standoff: float = 0.45, arm_gain: float = 3.0, heading_gain: float = 2.0):
        self.standoff = standoff
        self.arm_gain = arm_gain
        self.heading_gain = heading_gain
        self._pepper = PepperKinematics()
        self._v_max = float(ACTION_SCALE[0])
        self._w_max = float(ACTION_SCALE[1])
        self._arm_limit = ACTION_SCALE[2:7]
        self._human: HumanKinematics | None = None

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        del seed
        self._human = HumanKinematics(torch.as_tensor(info["task"]["human_offsets"]))

    def _human_palm(self, task: dict[str, Any]) -> np.ndarray:
        assert self._human is not None, "call reset() first"
        state = torch.as_tensor(task["human_history"][-1], dtype=torch.float64)
        return self._human.palm_positions(state)[0].numpy()

    def _drive(
        self, robot: np.ndarray, target_xy: np.ndarray, face_xy: np.ndarray | None
    ) -> tuple[float, float]:
        delta = target_xy - robot[:2]
        distance = float(np.linalg.norm(delta))
        heading = math.atan2(delta[1], delta[0])
        if distance < 0.05 and face_xy is not None:
            heading = math.atan2(face_xy[1] - robot[1], face_xy[0] - robot[0])
        error = _wrap(heading - robot[2])
        speed = (
            min(self._v_max, 1.5 * distance) * max(0.0, math.cos(error))
            if distance >= 0.05
            else 0.0
        )
        return speed / self._v_max, float(np.clip(self.heading_gain * error / self._w_max, -1, 1))

    def _reach(self, robot: np.ndarray, target: np.ndarray) -> np.ndarray:
        base = torch.as_tensor(robot[:3], dtype=torch.float64)
        arm = torch.as_tensor(robot[3:8], dtype=torch.float64).requires_grad_(True)
        palm = self._pepper.right_palm(base, arm)
        jac = torch.stack(
            [torch.autograd.grad(palm[i], arm, retain_graph=True)[0] for i in range(3)]
        )
        error = torch.as_tensor(target, dtype=torch.float64) - palm.detach()
        j = jac.numpy()
        qdot = j.T @ np.linalg.solve(j @ j.T + 0.05 * np.eye(3), self.arm_gain * error.numpy())
        return np.clip(qdot / self._arm_limit, -1.0, 1.0)

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        del observation
        task = info["task"]
        robot = np.asarray(task["robot_state"], dtype=float)
        action = np.zeros(ACTION_DIM, dtype=np.float32)
        if task["task"] == "avoidance":
            action[0], action[1] = self._drive(robot, np.asarray(task["robot_goal"]), None)
            return action
        palm = self._human_palm(task)
        if task["task"] == "pick_handover" and task.get("object_holder") is None:
            # the pick is the human's: face it and wait until it holds the object
            _, action[1] = self._drive(robot, robot[:2], palm[:2])
            return action
        away = robot[:2] - palm[:2]
        stop = palm[:2] + self.standoff * away / max(float(np.linalg.norm(away)), 1e-6)
        action[0], action[1] = self._drive(robot, stop, palm[:2])
        action[2:7] = self._reach(robot, palm)
        return action
