"""The privileged ``oracle``: the controller that certifies an episode list winnable.

It reads everything an environment knows (``info["task"]``: the human's true state and targets,
Pepper's state, the goals) and knows the participant's rules (:mod:`hrc_envs.envs.participant`):

- **handover**: Pepper turns to face the human, drives towards it (to meet it halfway) while
  it is further than ``standoff`` (and creeps closer, to 0.7 m, when the human's offer is
  beyond its arm), presents its right hand (palm 0.85 m high, 0.3 m
  ahead) and, once the human reaches out, moves its palm onto the human's palm with
  damped-least-squares IK on its arm, hand closed.
- **avoidance**: a dynamic window (Fox et al., 1997): of a grid of (speed, yaw rate) commands,
  rolled out for 1.5 s, Pepper takes the one that ends closest to its goal among those that
  keep ``yield_distance`` from the human's base (moved on at its current velocity) and
  ``furniture_clearance`` from the furniture; it stops when none does.
- **pick_handover**: waits with the arm down until the human has the object, then as handover.

Episode lists are certified with it (:mod:`hrc_envs.envs.episode_lists`): an episode the oracle
cannot win is rejected when the list is made.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch

from hrc_envs.data.synthetic.geometry import wrap
from hrc_envs.envs.base import ACTION_DIM, ACTION_SCALE
from hrc_envs.kinematics.human import HumanKinematics
from hrc_envs.kinematics.pepper import PepperKinematics
from hrc_envs.scene import SceneSDF

__all__ = ["OracleController"]


_DT = 0.1
_STEPS = 15  # a 1.5 s look-ahead
_SPEEDS, _RATES = (
    g.reshape(-1, 1)
    for g in np.meshgrid(np.linspace(-0.15, 0.55, 8), np.linspace(-1.0, 1.0, 11), indexing="ij")
)


class OracleController:
    """The privileged controller (see the module's description).

    Args:
        standoff: base-to-base distance (m) above which Pepper drives towards the human.
            yield_distance: (avoidance) Pepper's base keeps this far (m) from the human's
            base moved on at its current velocity for the next 1.5 s. furniture_clearance:
            (avoidance) and this far from the furniture's footprints.
    """

    name = "oracle"

    def __init__(
        self, standoff: float = 1.0, yield_distance: float = 1.0, furniture_clearance: float = 0.3
    ) -> None:
        self.standoff = float(standoff)
        self.yield_distance = float(yield_distance)
        self.furniture_clearance = float(furniture_clearance)
        self._sdfs: dict[str, SceneSDF] = {}
        self._pepper = PepperKinematics()
        self._human: HumanKinematics | None = None

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        del seed
        self._human = HumanKinematics(torch.as_tensor(info["task"]["human_offsets"]))

    # -------------------------------------------------------------- pieces

    @staticmethod
    def _turn(robot: np.ndarray, point: np.ndarray) -> float:
        error = wrap(math.atan2(point[1] - robot[1], point[0] - robot[0]) - robot[2])
        return float(np.clip(2.0 * error / ACTION_SCALE[1], -1.0, 1.0))

    def _reach(self, robot: np.ndarray, target: np.ndarray, gain: float = 4.0) -> np.ndarray:
        """Arm action [5] moving the palm towards ``target`` (damped least squares)."""
        base = torch.as_tensor(robot[:3], dtype=torch.float64)
        arm = torch.as_tensor(robot[3:8], dtype=torch.float64).requires_grad_(True)
        palm = self._pepper.right_palm(base, arm)
        jac = torch.stack(
            [torch.autograd.grad(palm[i], arm, retain_graph=True)[0] for i in range(3)]
        ).numpy()
        error = target - palm.detach().numpy()
        qdot = jac.T @ np.linalg.solve(jac @ jac.T + 0.02 * np.eye(3), gain * error)
        return np.clip(qdot / ACTION_SCALE[2:7], -1.0, 1.0)

    def _handover(self, task: dict[str, Any], robot: np.ndarray, action: np.ndarray) -> None:
        history = task["human_history"]
        human = history[-1, :2]
        away = human - robot[:2]
        dist = float(np.hypot(*away))
        unit = away / max(dist, 1e-9)
        action[1] = self._turn(robot, human)
        if dist > self.standoff:
            heading = abs(wrap(math.atan2(away[1], away[0]) - robot[2]))
            action[0] = float(np.clip((dist - self.standoff) * 2.0, 0.0, 1.0)) * max(
                0.0, math.cos(heading)
            )
            ahead = robot[:2] + 0.25 * np.array([math.cos(robot[2]), math.sin(robot[2])])
            clear = float(self._sdf(task)(torch.as_tensor(ahead[None])).min())
            if clear < self.furniture_clearance:  # the furniture: stop short of it
                action[0] = 0.0
        assert self._human is not None
        palm = self._human.palm_positions(torch.as_tensor(history[-1]))[0].numpy()
        present = np.array([robot[0], robot[1], 0.85]) + np.append(0.3 * unit, 0.0)
        out = float(np.hypot(*(palm[:2] - robot[:2])))
        offering = out < 0.7 and palm[2] > 0.7
        if offering and out > 0.33 and dist > 0.7:  # the offer is beyond the arm: creep closer
            action[0] = 0.3 * max(0.0, math.cos(wrap(math.atan2(away[1], away[0]) - robot[2])))
        action[2:7] = self._reach(robot, palm if offering else present)
        action[7] = 1.0

    def _avoid(self, task: dict[str, Any], robot: np.ndarray, action: np.ndarray) -> None:
        """A dynamic window: every (speed, yaw rate) pair of a grid is rolled out for
        ``lookahead`` s as a unicycle; pairs whose rollout comes within ``yield_distance`` of the
        human (moved on at its current velocity) or within ``furniture_clearance`` of the
        furniture are dropped, the rest scored by the distance left to the goal."""
        goal = np.asarray(task["robot_goal"], dtype=float)
        delta = goal - robot[:2]
        dist = float(np.hypot(*delta))
        if dist < 0.05:
            return
        history = task["human_history"]
        human = history[-1, :2]
        velocity = (history[-1, :2] - history[-5, :2]) / (4 * task["dt"])
        sdf = self._sdf(task)
        times = np.arange(1, _STEPS + 1) * _DT
        v = _SPEEDS * min(1.0, 1.5 * dist)
        w = _RATES
        yaw = robot[2] + w * times[None]  # [k, steps]
        step_x = v * np.cos(yaw) * _DT
        step_y = v * np.sin(yaw) * _DT
        xs = robot[0] + np.cumsum(step_x, axis=1)
        ys = robot[1] + np.cumsum(step_y, axis=1)
        points = np.stack([xs, ys], axis=-1)  # [k, steps, 2]
        furniture = sdf(torch.as_tensor(points.reshape(-1, 2))).numpy().reshape(xs.shape)
        future = human[None] + velocity[None] * times[:, None]  # [steps, 2]
        gap = np.linalg.norm(points - future[None], axis=-1)  # [k, steps]
        now = float(np.hypot(*(human - robot[:2])))
        margin = min(self.yield_distance, now - 0.05)  # never refuse to move away
        ok = (gap.min(axis=1) >= margin) & (furniture.min(axis=1) >= self.furniture_clearance)
        left = np.linalg.norm(points[:, -1] - goal, axis=-1)
        score = left - 0.3 * np.minimum(gap.min(axis=1), 1.5)
        if not ok.any():
            action[1] = self._turn(robot, goal)
            return
        best = int(np.argmin(np.where(ok, score, np.inf)))
        action[0] = float(_SPEEDS[best, 0] * min(1.0, 1.5 * dist)) / ACTION_SCALE[0]
        action[1] = float(_RATES[best, 0]) / ACTION_SCALE[1]

    def _sdf(self, task: dict[str, Any]) -> SceneSDF:
        layout = task["layout"]
        if layout not in self._sdfs:
            self._sdfs[layout] = SceneSDF(footprints=task["footprints"]).double()
        return self._sdfs[layout]

    # -------------------------------------------------------------- protocol

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        del observation
        task = info["task"]
        robot = np.asarray(task["robot_state"], dtype=float)
        action = np.zeros(ACTION_DIM, dtype=np.float32)
        action[7] = 1.0
        if task["task"] == "avoidance":
            self._avoid(task, robot, action)
        elif task["task"] == "pick_handover" and task["object_holder"] is None:
            action[1] = self._turn(robot, task["human_history"][-1, :2])
        else:
            self._handover(task, robot, action)
        return action
