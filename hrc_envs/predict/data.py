"""Datasets for the predictors that :mod:`hrc_envs.data.windows` does not provide.

:class:`GoalWindows` gives the goal-conditioned PVRED its training targets (thesis 6.4.1): for each
window, where the right palm and the base will be at the next pick or place.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch import Tensor
from torch.utils.data import Dataset

from hrc_envs.conventions import FPS
from hrc_envs.data.mogaze import Recording
from hrc_envs.data.windows import MotionWindows, pick_place_events

__all__ = ["GoalWindows"]


class GoalWindows(Dataset):
    """Windows ``(history [k, 66], future [H, 66], goal [6])`` for goal-conditioned predictors.

    The goal of a window is its next pick or place action after the last history frame (the first
    event of :func:`hrc_envs.data.windows.pick_place_events` with a later frame): the right-palm
    target is the object's position at that frame, the base target the human's base position at
    that frame (both world frame, m). Windows with no later event are left out. No augmentation
    here (the trainer turns history, future and goal together).

    Args:
        recordings: recordings or split pieces (any frame rate ``fps`` divides).
        input_frames: history length (frames at ``fps``).
        output_frames: future length.
        stride: step between window starts.
        fps: frame rate of the windows (Hz).

    Attributes:
        windows: the underlying :class:`~hrc_envs.data.MotionWindows` (all windows).
        items: ``[N]`` indices into ``windows`` of the windows kept.
        goals: ``[N, 6]`` float32 goals.
    """

    def __init__(
        self,
        recordings: Sequence[Recording],
        *,
        input_frames: int = 20,
        output_frames: int = 40,
        stride: int = 10,
        fps: float = FPS,
    ) -> None:
        self.windows = MotionWindows(
            recordings,
            input_frames=input_frames,
            output_frames=output_frames,
            stride=stride,
            fps=fps,
        )
        events = []
        for rec in self.windows.recordings:
            evs = pick_place_events(rec, unknown="skip")
            frames = np.array([e.frame for e in evs], dtype=np.int64)
            targets = np.array(
                [np.concatenate([e.position, rec.human[e.frame, :3]]) for e in evs],
                dtype=np.float32,
            ).reshape(-1, 6)
            events.append((frames, targets))
        items, goals = [], []
        last = self.windows.input_frames - 1
        for i, (r, s) in enumerate(self.windows.index):
            frames, targets = events[int(r)]
            k = int(np.searchsorted(frames, int(s) + last, side="right"))
            if k < len(frames):
                items.append(i)
                goals.append(targets[k])
        self.items = np.array(items, dtype=np.int64)
        self.goals = torch.from_numpy(np.array(goals, dtype=np.float32).reshape(-1, 6))

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, i: int) -> tuple[Tensor, Tensor, Tensor]:
        if not -len(self) <= int(i) < len(self):
            raise IndexError(f"index {i} out of range for {len(self)} goal windows")
        i = int(i) % len(self)
        history, future = self.windows[int(self.items[i])][:2]
        return history, future, self.goals[i].clone()
