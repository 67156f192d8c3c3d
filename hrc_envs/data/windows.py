"""From recordings to training samples: 20 fps, sliding windows, splits, yaw augmentation.

The pipeline for the predictors (DESIGN: 20 frames per second, 1 s history, 2 s horizon)::

    recordings = [load_recording(d, n) for n in list_recordings(d)]      # 120 Hz
    split = split_by_participant(recordings)                            # whole recordings -> pieces
    train = MotionWindows(split.train, yaw_augmentation=True, seed=0)   # converts to 20 fps itself
    history, future = train[0]                                          # [20, 66], [40, 66] float32

Splits cut recordings into pieces *before* windowing, so no window crosses a split boundary.
Segment queries (:func:`pick_place_events`) give the pick and place actions with their frame, object
and the object's position, for goal-conditioned experiments.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Literal, NamedTuple, TypeVar

import numpy as np
import torch
from torch.utils.data import Dataset

from hrc_envs.conventions import FPS
from hrc_envs.data.mogaze import Recording, Segment
from hrc_envs.errors import InvalidInputError, UnknownNameError, check_number
from hrc_envs.kinematics.human import STATE_DIM
from hrc_envs.kinematics.rotations import euler_xyz_to_matrix, matrix_to_euler_xyz, yaw_matrix

__all__ = [
    "MotionWindows",
    "PickPlaceEvent",
    "Split",
    "downsample",
    "pick_place_events",
    "random_yaw",
    "sliding_windows",
    "split_by_participant",
    "to_fps",
]

_ArrayT = TypeVar("_ArrayT", np.ndarray, torch.Tensor)


def _positive_int(value: object, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise InvalidInputError(f"{name} must be a positive int, got {value!r}")
    return int(value)


# --------------------------------------------------------------------------- frame rate


def downsample(array: _ArrayT, factor: int = 6, *, offset: int = 0) -> _ArrayT:
    """Every ``factor``-th frame of ``array`` (along axis 0), starting at frame ``offset``.

    Exact frame picking, no filtering or averaging: output frame ``k`` is input frame
    ``offset + k * factor`` (120 Hz -> 20 Hz with the default ``factor=6``: frames 0, 6, 12, ...).

    Args:
        array: ``[T, ...]`` numpy array or torch tensor.
        factor: positive integer step.
        offset: first frame kept, ``0 <= offset < factor``.

    Returns:
        ``[ceil((T - offset) / factor), ...]``, a contiguous copy of the same type.
    """
    factor = _positive_int(factor, "factor")
    if isinstance(offset, bool) or not isinstance(offset, int | np.integer):
        raise InvalidInputError(f"offset must be an int, got {offset!r}")
    if not 0 <= offset < factor:
        raise InvalidInputError(f"offset must satisfy 0 <= offset < factor={factor}, got {offset}")
    if isinstance(array, torch.Tensor):
        return array[offset::factor].contiguous()
    return np.ascontiguousarray(np.asarray(array)[offset::factor])


def _resample_segments(
    segments: Sequence[Segment], factor: int, offset: int, frames: int
) -> list[Segment]:
    """Segments in output frames ``k`` (input ``offset + k * factor``): [s, e] -> [ceil, floor]."""
    out = []
    for start, end, label in segments:
        new_start = max(0, -(-(start - offset) // factor))
        new_end = min(frames - 1, (end - offset) // factor)
        if new_start <= new_end:  # segments shorter than one output frame may contain no sample
            out.append(Segment(new_start, new_end, label))
    return out


def to_fps(recording: Recording, fps: float = FPS, *, offset: int = 0) -> Recording:
    """``recording`` at ``fps`` by frame picking (:func:`downsample`), with objects, gaze, segments.

    ``recording.fps / fps`` must be an integer (120 -> 20: factor 6). Output frame ``k`` is input
    frame ``offset + k * factor``. A segment ``[s, e]`` (inclusive) becomes the output frames whose
    input frame lies in it, ``[ceil((s - offset) / f), floor((e - offset) / f)]``; contiguous
    segments stay contiguous, and a segment that contains no kept frame (shorter than ``factor``)
    is dropped. ``startframe`` becomes ``(startframe + offset) // factor`` (output frame units). A
    recording already at ``fps`` is returned unchanged.
    """
    if not isinstance(recording, Recording):
        raise InvalidInputError(f"recording must be a Recording, got {type(recording).__name__}")
    check_number(fps, "fps", "a positive number")
    ratio = recording.fps / fps
    factor = round(ratio)
    if factor < 1 or abs(ratio - factor) > 1e-9 * ratio:
        raise InvalidInputError(
            f"cannot convert {recording.name!r} from {recording.fps:g} to {fps:g} fps: the ratio "
            f"{ratio:g} must be a positive integer (valid targets: {recording.fps:g} / n)"
        )
    if factor == 1 and offset == 0:
        return recording
    human = downsample(recording.human, factor, offset=offset)
    return replace(
        recording,
        human=human,
        fps=recording.fps / factor,
        startframe=(recording.startframe + offset) // factor,
        objects={k: downsample(v, factor, offset=offset) for k, v in recording.objects.items()},
        gaze=None if recording.gaze is None else downsample(recording.gaze, factor, offset=offset),
        segments=_resample_segments(recording.segments, factor, offset, human.shape[0]),
    )


# --------------------------------------------------------------------------- windows


def sliding_windows(
    sequence: _ArrayT, input_frames: int = 20, output_frames: int = 40, stride: int = 10
) -> _ArrayT:
    """All windows of ``input_frames + output_frames`` consecutive frames, every ``stride`` frames.

    Args:
        sequence: ``[T, D]`` numpy array or torch tensor.
        input_frames: history length (frames); ``output_frames``: horizon (frames, >= 0).
        stride: step between window starts (frames).

    Returns:
        ``[N, L, D]`` with ``L = input_frames + output_frames``, window ``i`` =
        ``sequence[i * stride : i * stride + L]`` and ``N = (T - L) // stride + 1`` (0 when
        ``T < L``). A view (no copy): read-only for numpy, sharing memory for torch; copy before
        writing.
    """
    input_frames = _positive_int(input_frames, "input_frames")
    if isinstance(output_frames, bool) or not isinstance(output_frames, int) or output_frames < 0:
        raise InvalidInputError(f"output_frames must be an int >= 0, got {output_frames!r}")
    stride = _positive_int(stride, "stride")
    if sequence.ndim != 2:
        raise InvalidInputError(f"sequence must be [T, D], got shape {tuple(sequence.shape)}")
    length = input_frames + output_frames
    frames, dim = sequence.shape
    if isinstance(sequence, torch.Tensor):
        if frames < length:
            return sequence.new_empty((0, length, dim))
        return sequence.unfold(0, length, stride).transpose(1, 2)
    sequence = np.asarray(sequence)
    if frames < length:
        return np.empty((0, length, dim), dtype=sequence.dtype)
    view = np.lib.stride_tricks.sliding_window_view(sequence, length, axis=0)[::stride]
    return view.transpose(0, 2, 1)


# --------------------------------------------------------------------------- splits


class Split(NamedTuple):
    """Recordings (or contiguous pieces of them) for training, validation and test."""

    train: list[Recording]
    val: list[Recording]
    test: list[Recording]


def split_by_participant(
    recordings: Sequence[Recording],
    test_participant: int | None = None,
    val_fraction: float = 0.2,
    seed: int | None = None,
) -> Split:
    """Split by participant (thesis 3.5.3): one held out for test, part of the rest for validation.

    - **test**: every recording of ``test_participant`` (default: the highest participant number),
      whole.
    - **val**: of every other recording, one contiguous chunk of ``round(val_fraction * frames)``
      frames: the final chunk when ``seed`` is None (default), else a chunk at a random position
      drawn from ``np.random.default_rng([seed, participant, session])`` (independent of the order
      of ``recordings``).
    - **train**: the rest of each recording, one or two pieces (before and after the chunk).

    Pieces are :meth:`Recording.slice` s, so windows built from them never cross a split boundary;
    segments cut by a boundary are dropped from the pieces. Empty pieces are left out.

    Raises:
        InvalidInputError: for an empty list, ``val_fraction`` outside [0, 1), or a default test
            participant when all recordings are of one participant.
        UnknownNameError: if ``test_participant`` has no recording.
    """
    recordings = list(recordings)
    if not recordings:
        raise InvalidInputError("split_by_participant needs at least one recording")
    for rec in recordings:
        if not isinstance(rec, Recording):
            raise InvalidInputError(f"recordings must be Recordings, got {type(rec).__name__}")
    if not (isinstance(val_fraction, int | float) and 0 <= val_fraction < 1):
        raise InvalidInputError(f"val_fraction must be in [0, 1), got {val_fraction!r}")
    participants = sorted({rec.participant for rec in recordings})
    if test_participant is None:
        if len(participants) < 2:
            raise InvalidInputError(
                f"all recordings are of participant {participants[0]}: holding it out would leave "
                "nothing to train on; pass test_participant explicitly"
            )
        test_participant = participants[-1]
    elif test_participant not in participants:
        raise UnknownNameError(
            f"test_participant {test_participant!r} has no recording; participants: "
            f"{', '.join(map(str, participants))}"
        )
    split = Split([], [], [])
    for rec in recordings:
        if rec.participant == test_participant:
            split.test.append(rec)
            continue
        frames = rec.num_frames
        n_val = round(val_fraction * frames)
        if seed is None:
            start = frames - n_val
        else:
            rng = np.random.default_rng([seed, rec.participant, rec.session])
            start = int(rng.integers(0, frames - n_val + 1))
        if start > 0:
            split.train.append(rec.slice(0, start))
        if n_val > 0:
            split.val.append(rec.slice(start, start + n_val))
        if start + n_val < frames:
            split.train.append(rec.slice(start + n_val, frames))
    return split


# --------------------------------------------------------------------------- augmentation


def _nearest(angles: torch.Tensor, reference: torch.Tensor) -> torch.Tensor:
    """``angles`` shifted by multiples of 2π to lie within π of ``reference``."""
    return reference + torch.remainder(angles - reference + math.pi, 2 * math.pi) - math.pi


def _turn(
    x: torch.Tensor, y: torch.Tensor, theta: torch.Tensor, cx: torch.Tensor, cy: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Points (x, y) turned by ``theta`` about (cx, cy)."""
    cos, sin = torch.cos(theta), torch.sin(theta)
    dx, dy = x - cx, y - cy
    return cos * dx - sin * dy + cx, sin * dx + cos * dy + cy


def random_yaw(
    states: _ArrayT,
    angles: torch.Tensor | np.ndarray | float,
    center: torch.Tensor | np.ndarray | Sequence[float] | None = None,
) -> _ArrayT:
    """Rotate human states about a vertical axis by ``angles`` (the yaw augmentation).

    The base position turns about the vertical axis through ``center`` (the world origin when None):
    ``p' = Rz(δ) (p - c) + c`` (z unchanged); the base rotation becomes ``R' = Rz(δ) R_base``,
    converted back to intrinsic XYZ Euler. The other joints' angles are relative to their parents
    and are unchanged. Of the two Euler solutions of ``R'`` the one closest to (original roll,
    original pitch, original yaw + δ) is taken, each angle shifted by multiples of 2π to be within π
    of that reference, so time series stay continuous (with zero roll and pitch, baseRotZ just
    grows by δ). Draw the angles yourself (e.g. ``rng.uniform(-np.pi, np.pi)``);
    :class:`MotionWindows` does. Differentiable for torch input.

    Args:
        states: ``[..., 66]`` MoGaze states (numpy array or torch tensor).
        angles: δ in rad, broadcastable to ``states.shape[:-1]`` (a scalar, or e.g. ``[N, 1]`` for
            ``[N, T, 66]`` windows).
        center: ``[..., 2]`` or ``[..., 3]`` (x, y[, z ignored]) in m, broadcastable to
            ``states.shape[:-1] + (2,)``; None for the origin.

    Returns:
        The rotated states, same shape and type (numpy computed in float64, returned in its dtype).
    """
    if states.shape[-1:] != (STATE_DIM,):
        raise InvalidInputError(f"states must be [..., {STATE_DIM}], got {tuple(states.shape)}")
    is_numpy = not isinstance(states, torch.Tensor)
    x = torch.as_tensor(np.asarray(states, dtype=np.float64)) if is_numpy else states
    if not x.is_floating_point():
        x = x.to(torch.get_default_dtype())
    batch = x.shape[:-1]
    try:
        theta = torch.broadcast_to(torch.as_tensor(angles, dtype=x.dtype, device=x.device), batch)
    except RuntimeError:
        raise InvalidInputError(
            f"angles of shape {tuple(np.shape(angles))} do not broadcast to {tuple(batch)}"
        ) from None
    if center is None:
        cx = cy = torch.zeros((), dtype=x.dtype, device=x.device)
    else:
        c = torch.as_tensor(center, dtype=x.dtype, device=x.device)
        if c.ndim < 1 or c.shape[-1] not in (2, 3):
            raise InvalidInputError(f"center must be [..., 2] or [..., 3], got {tuple(c.shape)}")
        try:
            c = torch.broadcast_to(c[..., :2], (*batch, 2))
        except RuntimeError:
            raise InvalidInputError(
                f"center of shape {tuple(c.shape)} does not broadcast to {(*batch, 2)}"
            ) from None
        cx, cy = c[..., 0], c[..., 1]
    new_x, new_y = _turn(x[..., 0], x[..., 1], theta, cx, cy)
    rotation = yaw_matrix(theta) @ euler_xyz_to_matrix(x[..., 3:6])
    euler = matrix_to_euler_xyz(rotation)
    reference = x[..., 3:6] + torch.stack([torch.zeros_like(theta)] * 2 + [theta], dim=-1)
    other = torch.stack(
        [euler[..., 0] + math.pi, math.pi - euler[..., 1], euler[..., 2] + math.pi], dim=-1
    )
    first, second = _nearest(euler, reference), _nearest(other, reference)
    use_second = ((second - reference) ** 2).sum(-1) < ((first - reference) ** 2).sum(-1)
    euler = torch.where(use_second.unsqueeze(-1), second, first)
    out = torch.cat([new_x[..., None], new_y[..., None], x[..., 2:3], euler, x[..., 6:]], dim=-1)
    if is_numpy:
        dtype = np.asarray(states).dtype
        return out.numpy().astype(dtype if dtype.kind == "f" else np.float64, copy=False)
    return out


# --------------------------------------------------------------------------- segment queries


class PickPlaceEvent(NamedTuple):
    """A pick (start of an object's segment) or place (its end).

    Attributes:
        kind: ``"pick"`` or ``"place"``.
        frame: frame index in the recording.
        object: name of the object picked or placed.
        position: ``[3]`` position of the object at that frame (m, world frame).
    """

    kind: Literal["pick", "place"]
    frame: int
    object: str
    position: np.ndarray


def pick_place_events(
    recording: Recording, *, unknown: Literal["raise", "skip"] = "raise"
) -> list[PickPlaceEvent]:
    """All pick and place actions of ``recording``, ordered by frame.

    A segment with a label (an object moves from its start to its end frame, inclusive) gives a pick
    at its start frame and a place at its end frame, each with the object's position at that frame.

    Args:
        recording: any :class:`Recording` (120 Hz or converted by :func:`to_fps`).
        unknown: what to do with a segment whose label is not an object of the recording (e.g. a
            handover label): ``"raise"`` (default) or ``"skip"`` the segment.

    Raises:
        UnknownNameError: for an unknown label with ``unknown="raise"``.
    """
    if unknown not in ("raise", "skip"):
        raise InvalidInputError(f"unknown must be 'raise' or 'skip', got {unknown!r}")
    events = []
    for start, end, label in recording.segments:
        if label is None:
            continue
        if label not in recording.objects:
            if unknown == "skip":
                continue
            raise UnknownNameError(
                f"segment ({start}, {end}) of {recording.name!r} moves {label!r}, which is not an "
                f"object of the recording; objects: {', '.join(recording.objects) or 'none'} "
                "(pass unknown='skip' to ignore such segments)"
            )
        pose = recording.objects[label]
        events.append(PickPlaceEvent("pick", start, label, pose[start, :3].copy()))
        events.append(PickPlaceEvent("place", end, label, pose[end, :3].copy()))
    events.sort(key=lambda e: e.frame)
    return events


# --------------------------------------------------------------------------- torch dataset


class MotionWindows(Dataset):
    """Windows of human motion as a torch ``Dataset``: ``(history, future)`` or with a goal.

    Item ``i`` is ``(history [input_frames, 66], future [output_frames, 66])`` float32 tensors (m,
    rad), or ``(history, future, goal [3])`` with ``goals=True``, where the goal is the position of
    the object of the first pick or place event (:func:`pick_place_events`) after the last history
    frame; windows without such an event are left out then. (A fixed tuple length keeps torch's
    default collate working.)

    Args:
        recordings: recordings or split pieces; converted to ``fps`` with :func:`to_fps` if needed.
        input_frames: history length (20 = 1 s at 20 fps).
        output_frames: horizon (40 = 2 s).
        stride: step between window starts (frames).
        fps: frame rate of the windows (Hz).
        yaw_augmentation: rotate each window about a vertical axis by δ ~ U(-max_yaw, max_yaw)
            (:func:`random_yaw`; the goal turns with it).
        max_yaw: bound of δ (rad).
        yaw_center: ``"origin"`` (the world z axis, default) or ``"last_input"`` (the vertical axis
            through the base position at the last history frame).
        seed: int or ``np.random.Generator`` (one int is drawn from it). δ of item ``i`` comes from
            ``np.random.default_rng([seed, epoch, i])``: deterministic per seed, epoch and index,
            whatever the sampler order or number of workers. Call :meth:`set_epoch` to vary it.
        goals: also return the goal (see above).

    Attributes:
        recordings: the recordings at ``fps``.
        index: ``[N, 2]`` int array of (recording number, first frame) per item.
    """

    def __init__(
        self,
        recordings: Sequence[Recording],
        *,
        input_frames: int = 20,
        output_frames: int = 40,
        stride: int = 10,
        fps: float = FPS,
        yaw_augmentation: bool = False,
        max_yaw: float = math.pi,
        yaw_center: Literal["origin", "last_input"] = "origin",
        seed: int | np.random.Generator = 0,
        goals: bool = False,
    ) -> None:
        self.input_frames = _positive_int(input_frames, "input_frames")
        self.output_frames = _positive_int(output_frames, "output_frames")
        self.stride = _positive_int(stride, "stride")
        if yaw_center not in ("origin", "last_input"):
            raise InvalidInputError(
                f"yaw_center must be 'origin' or 'last_input', got {yaw_center!r}"
            )
        if not (isinstance(max_yaw, int | float) and 0 <= max_yaw <= math.pi):
            raise InvalidInputError(f"max_yaw must be in [0, pi] rad, got {max_yaw!r}")
        if isinstance(seed, np.random.Generator):
            seed = int(seed.integers(2**63))
        elif isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise InvalidInputError(
                f"seed must be an int >= 0 or a np.random.Generator, got {seed!r}"
            )
        self.seed = int(seed)
        self.yaw_augmentation = bool(yaw_augmentation)
        self.max_yaw = float(max_yaw)
        self.yaw_center = yaw_center
        self.goals = bool(goals)
        self.epoch = 0
        self.recordings = [to_fps(rec, fps) for rec in recordings]
        length = self.input_frames + self.output_frames
        self._human = [torch.from_numpy(rec.human.astype(np.float32)) for rec in self.recordings]
        rows: list[tuple[int, int]] = []
        goal_rows: list[np.ndarray] = []
        for r, rec in enumerate(self.recordings):
            starts = range(0, rec.num_frames - length + 1, self.stride)
            if not self.goals:
                rows.extend((r, s) for s in starts)
                continue
            events = pick_place_events(rec, unknown="skip")
            frames = np.array([e.frame for e in events], dtype=np.int64)
            for s in starts:
                k = int(np.searchsorted(frames, s + self.input_frames - 1, side="right"))
                if k < len(events):
                    rows.append((r, s))
                    goal_rows.append(events[k].position)
        self.index = np.array(rows, dtype=np.int64).reshape(-1, 2)
        self._goal = torch.from_numpy(np.array(goal_rows, dtype=np.float32).reshape(-1, 3))

    def __len__(self) -> int:
        return len(self.index)

    def set_epoch(self, epoch: int) -> None:
        """Use the augmentation angles of ``epoch`` (an int >= 0) from now on."""
        if isinstance(epoch, bool) or not isinstance(epoch, int | np.integer) or epoch < 0:
            raise InvalidInputError(f"epoch must be an int >= 0, got {epoch!r}")
        self.epoch = int(epoch)

    def yaw_angle(self, i: int) -> float:
        """The augmentation angle δ (rad) of item ``i`` in this epoch (0 if not augmented)."""
        if not self.yaw_augmentation:
            return 0.0
        rng = np.random.default_rng([self.seed, self.epoch, int(i)])
        return float(rng.uniform(-self.max_yaw, self.max_yaw))

    def __getitem__(self, i: int) -> tuple[torch.Tensor, ...]:
        if isinstance(i, torch.Tensor):
            i = int(i)
        if not -len(self) <= i < len(self):
            raise IndexError(f"index {i} out of range for {len(self)} windows")
        i %= len(self)
        r, s = (int(v) for v in self.index[i])
        window = self._human[r][s : s + self.input_frames + self.output_frames]
        goal = self._goal[i] if self.goals else None
        if self.yaw_augmentation:
            delta = torch.tensor(self.yaw_angle(i), dtype=torch.float64)
            center = torch.zeros(2, dtype=torch.float64)
            if self.yaw_center == "last_input":
                center = window[self.input_frames - 1, :2].double()
            window = random_yaw(window.double(), delta, center).float()
            if goal is not None:
                gx, gy = _turn(goal[0].double(), goal[1].double(), delta, center[0], center[1])
                goal = torch.stack([gx.float(), gy.float(), goal[2]])
        else:
            window = window.clone()
            goal = None if goal is None else goal.clone()
        history, future = window[: self.input_frames], window[self.input_frames :]
        if goal is None:
            return history, future
        return history, future, goal
