"""Tiny synthetic 20 fps recordings and episode lists for tests, examples and benchmarks.

A participant walks back and forth in the free strip of the kitchen north of the table
(``y ≈ 1.3 m``) at 0.7 m/s, pausing at each end, and carries a cup (a labelled segment) that it
picks up and puts down at the turns. That is enough for every task of
:func:`hrc_envs.episodes.make_episodes` (handover: a carried object; avoidance and pick_handover:
pick and place events ahead while walking). Two participants are generated so that the
held-out split exists; :func:`toy_episodes` draws from the highest one, as :func:`load_episodes`
would. Not a model of human motion — use the default synthetic dataset or MoGaze for results.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import torch

from hrc_envs.conventions import FPS
from hrc_envs.data.mogaze import Recording, Segment
from hrc_envs.episodes import Episode, make_episodes
from hrc_envs.kinematics.human import STATE_NAMES, HumanKinematics, standing_state

__all__ = ["toy_episodes", "toy_recording"]


def toy_recording(name: str = "p2_1", seconds: float = 60.0, seed: int = 0) -> Recording:
    """A 20 fps recording of the back-and-forth walk (see the module docstring)."""
    rng = np.random.default_rng(seed)
    frames = int(seconds * FPS)
    x_lo, x_hi, y0 = -1.0, 1.0, 1.3 + 0.03 * rng.standard_normal()
    speed, pause = 0.7, int(1.0 * FPS)
    walk = int((x_hi - x_lo) / speed * FPS)
    states = []
    segments: list[Segment] = []
    x, direction, t, phase_start = x_lo, 1.0, 0, 0
    fk = HumanKinematics()
    template = standing_state()  # the pose; only x, y and the heading change below
    yaw_col = STATE_NAMES.index("baseRotZ")

    def standing(x: float, y: float, yaw: float) -> np.ndarray:
        s = template.copy()
        s[0], s[1], s[yaw_col] = x, y, yaw
        return s

    while t < frames:
        # pause (turning towards the next direction), then walk
        yaw = math.pi / 2 if direction > 0 else -math.pi / 2
        for _ in range(pause):
            states.append(standing(x, y0, yaw))
        t += pause
        for k in range(walk):
            x += direction * speed / FPS
            s = standing(x, y0, yaw)
            s[3 + 3 * 10 + 1] += 0.15 * math.sin(2 * math.pi * k / 20)  # rShoulder swing
            states.append(s)
        t += walk
        segments.append(
            Segment(phase_start, min(t, frames) - 1, "cup_red" if direction > 0 else None)
        )
        phase_start = min(t, frames)
        direction = -direction
    human = np.array(states[:frames])
    palms = fk.palm_positions(torch.as_tensor(human)).numpy()[:, 0]
    cup = np.zeros((frames, 7))
    cup[:, :3] = palms
    cup[:, 6] = 1.0
    segs = [s for s in segments if s.start < frames]
    return Recording(name=name, human=human, fps=FPS, objects={"cup_red": cup}, segments=segs)


@functools.lru_cache(maxsize=8)
def _recordings(seed: int) -> tuple[Recording, ...]:
    return (toy_recording("p1_1", seed=seed), toy_recording("p2_1", seed=seed + 1))


def toy_episodes(task: str, count: int = 4, seed: int = 0, **kwargs: object) -> list[Episode]:
    """``count`` episodes of ``task`` from the toy participant ``p2`` (seeded)."""
    return make_episodes(task, [_recordings(seed)[1]], count, seed, **kwargs)  # type: ignore[arg-type]
