"""Plug in a controller of your own and evaluate it like the shipped ones.

    python examples/own_controller.py [--episodes 5]
    PYTHONPATH=examples hrc-envs rollout --controller own_controller:FaceAndApproach --episodes 5

A controller is any object with ``reset(seed, info)`` and ``act(observation, info)`` returning
the ``[8]`` action in [-1, 1] (:class:`hrc_envs.controllers.base.Controller`). This one reads the
planner's structured state in ``info["task"]``: it turns Pepper towards the human and drives up
to one metre from them, arm down. It does not hand anything over, so expect 0 % success: the
point is the plumbing.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from hrc_envs.eval.rollout import evaluate, format_table, summarize


class FaceAndApproach:
    """Turn towards the human and stop ``distance`` metres from them."""

    name = "face_and_approach"

    def __init__(self, distance: float = 1.0) -> None:
        self.distance = distance

    def reset(self, seed, info) -> None:
        pass

    def act(self, observation, info) -> np.ndarray:
        task = info["task"]
        x, y, yaw = task["robot_state"][:3]
        hx, hy = task["human_history"][-1][:2]  # the human's base (the state's first entries)
        bearing = math.atan2(hy - y, hx - x)
        turn = (bearing - yaw + math.pi) % (2 * math.pi) - math.pi
        gap = math.hypot(hx - x, hy - y) - self.distance
        action = np.zeros(8, dtype=np.float32)
        action[0] = np.clip(gap, 0.0, 1.0) * max(0.0, math.cos(turn))  # forward speed
        action[1] = np.clip(2.0 * turn, -1.0, 1.0)  # yaw rate
        return action


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--env", default="HRC-Handover-v0")
    p.add_argument("--episodes", type=int, default=5)
    args = p.parse_args(argv)
    results = evaluate(args.env, FaceAndApproach(), args.episodes)
    print(format_table([summarize(results)]))


if __name__ == "__main__":
    main()
