"""Synthetic eye gaze in the MoGaze file layout, from a human motion and a list of gaze targets.

:func:`synthesize_gaze` turns a 120 Hz human motion ``[F, 66]`` into what an eye tracker on goggles
would have recorded:

- **goggles pose** ``[F, 7]`` (x, y, z, qx, qy, qz, qw): rigidly mounted on the head, at
  :attr:`GazeConfig.mount_offset` in the head frame, with the head's orientation (so the goggles'
  local -y is the head's forward direction, +z its up);
- **gaze rows** ``[F, 6]``: columns 0:2 the gaze point projected on the eye camera's image plane
  (``x / z``, ``y / z``, focal length 1; a stand-in for a tracker's 2-D gaze position), columns 2:5
  the 3-D gaze point ``p`` in the eye camera's frame (m: the fixated point, or a point
  :attr:`GazeConfig.ahead_distance` along the gaze when no point is fixated) and column 5 the
  confidence (0..1);
- a **calibration** quaternion (x, y, z, w) from the camera frame to the goggles frame: the
  camera's optical axis (+z) points forward, +x to the wearer's right, +y down (the usual camera
  convention), plus a small random deviation per recording, so it is never the identity.

The world gaze direction is ``d = normalise(R(q_goggles) · R(q_calib) · p)``, the reading of
:func:`hrc_envs.data.mogaze.gaze_directions` with ``subtract_position=False`` (the project's
default), and the ray starts at the goggles' position.

Behaviour (the figures are :class:`GazeConfig` fields):

- during a :class:`GazeTarget` interval the eyes fixate its point; the gaze gets there with a
  saccade (minimum-jerk, 30-50 ms depending on the amplitude) starting at the interval's first
  frame. Targets are applied in order of ``start_frame``; where two overlap, the later-starting one
  wins (the gaze moves on to the next target);
- outside the targets the gaze looks ahead: along the walking direction when walking, along the
  head's heading when standing, a little below the horizon; now and then (a Poisson process over
  the free time) it glances for 0.2-0.6 s at a random kitchen point in front of the head;
- the eyes turn at most :attr:`GazeConfig.max_eccentricity` (80 degrees) from the head's forward
  direction; a target farther off is looked at from the edge of that cone;
- fixational drift (a slow random process, ~0.5 degrees per axis) and tracker noise everywhere;
- blinks: short runs of low confidence (near 0, with a noisy gaze point) in about 2 % of the
  frames. Readers should drop frames whose confidence is low.

:func:`pick_place_targets` derives the usual targets (look at the object 0.5-1 s before the pick, at
the destination 0.5-1 s before the place) from a recording's segments. Everything is vectorised
numpy (a 220 000-frame recording takes well under a second) and deterministic for a given
``np.random.Generator`` state.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np
from scipy.ndimage import uniform_filter1d
from scipy.signal import lfilter
from scipy.spatial.transform import Rotation

from hrc_envs.data.mogaze import MOGAZE_FPS, Segment
from hrc_envs.data.synthetic.geometry import euler_to_matrix
from hrc_envs.errors import InvalidInputError, check_number
from hrc_envs.kinematics.human import (
    JOINT_NAMES,
    NUM_JOINTS,
    PARENTS,
    STATE_DIM,
    joint_index,
    validate_offsets,
)
from hrc_envs.scene.kitchen import CAPTURE_X, CAPTURE_Y, surfaces

__all__ = [
    "GAZE_COLUMNS",
    "GazeConfig",
    "GazeResult",
    "GazeTarget",
    "head_poses",
    "joint_poses",
    "pick_place_targets",
    "synthesize_gaze",
]

GAZE_COLUMNS: tuple[str, ...] = (
    "image_x",
    "image_y",
    "point_x",
    "point_y",
    "point_z",
    "confidence",
)
"""Meaning of the six columns :func:`synthesize_gaze` writes (columns 2:5 and the last one are the
MoGaze layout; 0:2 are the pinhole projection ``x / z``, ``y / z`` of the point)."""

_CAMERA_IN_GOGGLES = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, -1.0, 0.0]])
"""Nominal camera-to-goggles rotation: camera +z (optical axis) -> goggles -y (forward), camera +y
(image down) -> goggles -z, camera +x (image right) -> goggles -x (the wearer's right)."""

_HEAD = JOINT_NAMES.index("head")
_UP = np.array([0.0, 0.0, 1.0])


class GazeTarget(NamedTuple):
    """A point the eyes fixate during frames ``start_frame .. end_frame`` (inclusive).

    Attributes:
        start_frame: first frame of the fixation (the saccade towards the point starts here).
        end_frame: last frame, inclusive.
        point: ``[3]`` world position of the fixated point (m).
    """

    start_frame: int
    end_frame: int
    point: np.ndarray


class GazeResult(NamedTuple):
    """Output of :func:`synthesize_gaze`.

    Attributes:
        gaze: ``[F, 6]`` gaze rows in the MoGaze layout (see :data:`GAZE_COLUMNS`).
        calibration: ``[4]`` quaternion (x, y, z, w) from the eye camera frame to the goggles frame.
        goggles: ``[F, 7]`` goggles pose per frame: position (m) and quaternion (x, y, z, w), the
            ``goggles`` body of a MoGaze objects file; the gaze ray starts at its position.
    """

    gaze: np.ndarray
    calibration: np.ndarray
    goggles: np.ndarray


@dataclass(frozen=True)
class GazeConfig:
    """Parameters of :func:`synthesize_gaze` (SI units, angles in rad).

    Attributes:
        mount_offset: goggles origin in the head joint's frame (m): 10 cm forward (-y), 8 cm up.
        calibration_deviation: angle of the random per-recording deviation of the calibration from
            the nominal camera mounting (rad).
        saccade_duration: (shortest, longest) saccade duration (s); the longest is reached at
            :attr:`saccade_full_amplitude`, in between it grows linearly with the amplitude.
        saccade_full_amplitude: amplitude from which saccades take the longest duration (rad).
        drift_std: standard deviation per axis of the slow fixational drift (rad).
        drift_time: correlation time of the drift (s).
        tracker_noise: standard deviation per axis of the white tracker noise (rad).
        ahead_pitch: how far below the horizon the gaze looks when looking ahead (rad).
        ahead_distance: depth of the gaze point when looking ahead (m).
        walking_speed: base speed from which the walking direction (rather than the head's
            heading) sets the looking-ahead direction (m/s); below it the two are blended.
        heading_window: smoothing window of the base velocity (s).
        glance_rate: glances per second of time outside the targets (1/s).
        glance_duration: (min, max) duration of a glance (s), uniform.
        glance_gap: minimum time between a glance and the next target or glance (s).
        glance_max_angle: glance points farther than this from the head's forward direction are
            not chosen (rad).
        max_eccentricity: the eyes turn at most this far from the head's forward direction (rad);
            a target farther off is looked at from the edge of that cone (the head must turn).
            Below 90 degrees, so the gaze point is in front of the camera (z > 0) but in blinks.
        low_confidence_fraction: expected fraction of frames in blinks.
        blink_duration: (min, max) duration of a blink (s), uniform.
        blink_noise: standard deviation per axis of the gaze-point error during a blink (rad).
        confidence: (min, max) confidence of normal frames, uniform.
        blink_confidence: maximum confidence during a blink (uniform from 0).
    """

    mount_offset: tuple[float, float, float] = (0.0, -0.10, 0.08)
    calibration_deviation: float = math.radians(3.0)
    saccade_duration: tuple[float, float] = (0.030, 0.050)
    saccade_full_amplitude: float = math.radians(40.0)
    drift_std: float = math.radians(0.5)
    drift_time: float = 0.3
    tracker_noise: float = math.radians(0.15)
    ahead_pitch: float = math.radians(15.0)
    ahead_distance: float = 2.0
    walking_speed: float = 0.3
    heading_window: float = 0.25
    glance_rate: float = 0.25
    glance_duration: tuple[float, float] = (0.2, 0.6)
    glance_gap: float = 0.3
    glance_max_angle: float = math.radians(60.0)
    max_eccentricity: float = math.radians(80.0)
    low_confidence_fraction: float = 0.02
    blink_duration: tuple[float, float] = (0.08, 0.25)
    blink_noise: float = math.radians(5.0)
    confidence: tuple[float, float] = (0.8, 1.0)
    blink_confidence: float = 0.05

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            values = value if isinstance(value, tuple) else (value,)
            if not all(isinstance(v, int | float) and math.isfinite(v) for v in values):
                raise InvalidInputError(
                    f"GazeConfig.{f.name} must be finite numbers, got {value!r}"
                )
        if len(self.mount_offset) != 3:
            raise InvalidInputError(
                f"GazeConfig.mount_offset must be (x, y, z) in m, got {self.mount_offset!r}"
            )
        for name in ("saccade_duration", "glance_duration", "blink_duration", "confidence"):
            pair = getattr(self, name)
            if len(pair) != 2 or not 0 <= pair[0] <= pair[1]:
                raise InvalidInputError(
                    f"GazeConfig.{name} must be (min, max) with 0 <= min <= max, got {pair!r}"
                )
        if self.saccade_duration[1] <= 0 or self.blink_duration[1] <= 0:
            raise InvalidInputError("GazeConfig: saccade and blink durations must be positive")
        if self.confidence[1] > 1 or not 0 <= self.blink_confidence <= 1:
            raise InvalidInputError("GazeConfig: confidences must lie in [0, 1]")
        if not 0 < self.max_eccentricity < math.pi / 2:
            raise InvalidInputError(
                f"GazeConfig.max_eccentricity must be in (0, pi/2) rad, got {self.max_eccentricity}"
            )
        if not 0 <= self.low_confidence_fraction < 0.5:
            raise InvalidInputError(
                "GazeConfig.low_confidence_fraction must be in [0, 0.5), got "
                f"{self.low_confidence_fraction}"
            )
        positive = (
            "saccade_full_amplitude", "drift_time", "ahead_distance", "walking_speed",
            "heading_window", "glance_max_angle",
        )  # fmt: skip
        for name in positive:
            if getattr(self, name) <= 0:
                raise InvalidInputError(f"GazeConfig.{name} must be > 0, got {getattr(self, name)}")
        nonnegative = (
            "calibration_deviation", "drift_std", "tracker_noise", "glance_rate", "glance_gap",
            "blink_noise",
        )  # fmt: skip
        for name in nonnegative:
            if getattr(self, name) < 0:
                raise InvalidInputError(
                    f"GazeConfig.{name} must be >= 0, got {getattr(self, name)}"
                )


# --------------------------------------------------------------------------- geometry helpers


def _normalise(v: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(norm, 1e-12)


def _slerp(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Spherical interpolation of unit vectors ``a``, ``b`` ``[N, 3]`` at ``t`` ``[N]`` in [0, 1]."""
    dot = np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)
    omega = np.arccos(dot)
    sin = np.sin(omega)
    small = sin < 1e-6
    safe = np.where(small, 1.0, sin)
    wa = np.where(small, 1.0 - t, np.sin((1.0 - t) * omega) / safe)
    wb = np.where(small, t, np.sin(t * omega) / safe)
    return _normalise(wa[:, None] * a + wb[:, None] * b)


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle (rad) between unit vectors ``a`` and ``b`` ``[..., 3]``."""
    return np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0))


def _tangent_basis(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors ``[N, 3]`` orthogonal to the unit directions ``d`` and to each other
    (the first horizontal unless ``d`` is vertical)."""
    e1 = np.cross(d, _UP)
    vertical = np.linalg.norm(e1, axis=-1) < 1e-6
    if vertical.any():
        e1[vertical] = np.cross(d[vertical], np.array([1.0, 0.0, 0.0]))
    e1 = _normalise(e1)
    return e1, np.cross(e1, d)


def joint_poses(
    human: np.ndarray, offsets: np.ndarray, joint: str | int
) -> tuple[np.ndarray, np.ndarray]:
    """World position ``[F, 3]`` (m) and frame ``[F, 3, 3]`` (columns = axes) of one joint.

    The forward kinematics of :class:`~hrc_envs.kinematics.human.HumanKinematics`, evaluated in
    numpy along the base-to-``joint`` chain only (fast for long recordings).

    Args:
        human: ``[F, 66]`` MoGaze states (m, rad).
        offsets: ``[21, 3]`` segment vectors (m).
        joint: a name of :data:`~hrc_envs.kinematics.human.JOINT_NAMES` or its index.
    """
    index = joint_index(joint) if isinstance(joint, str) else int(joint)
    chain = [index]
    while PARENTS[chain[-1]] >= 0:
        chain.append(PARENTS[chain[-1]])
    chain.reverse()
    angles = human[:, 3:].reshape(-1, NUM_JOINTS, 3)
    position = human[:, :3].copy()
    rotation = np.broadcast_to(np.eye(3), (human.shape[0], 3, 3))
    for j in chain:
        if j != chain[0]:
            position = position + np.einsum("fij,j->fi", rotation, offsets[j])
        rotation = rotation @ euler_to_matrix(angles[:, j])
    return position, rotation


def head_poses(human: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Head joint positions ``[F, 3]`` (m) and frames ``[F, 3, 3]`` (:func:`joint_poses` of
    ``"head"``); the head faces its local -y axis."""
    return joint_poses(human, offsets, _HEAD)


# --------------------------------------------------------------------------- targets


def _check_frame(value: object, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InvalidInputError(f"{what} must be an int frame index, got {value!r}")
    return int(value)


def pick_place_targets(
    segments: Sequence[Segment],
    objects: Mapping[str, np.ndarray],
    num_frames: int,
    rng: np.random.Generator,
    *,
    fps: float = MOGAZE_FPS,
    lead: tuple[float, float] = (0.5, 1.0),
    hold: float = 0.2,
) -> list[GazeTarget]:
    """Gaze targets for a recording's pick and place actions.

    For each segment whose label is one of ``objects``: the object's position at the pick (the
    segment's start frame) is fixated from ``lead`` s before the pick (uniform in the range) until
    ``hold`` s after it; its position at the place (the end frame) from ``lead`` s before the place
    until ``hold`` s after it. Other labels (e.g. handovers) and ``None`` give no target.

    Args:
        segments: the recording's :class:`~hrc_envs.data.mogaze.Segment` rows.
        objects: ``{name: [F, 7]}`` object poses (m, quaternion x, y, z, w).
        num_frames: F, the number of frames (targets are clipped to ``0 .. F - 1``).
        rng: random generator for the leads.
        fps: frame rate (Hz).
        lead: (min, max) time the gaze arrives before the hand (s).
        hold: time the gaze stays after the pick or place (s).

    Returns:
        Targets ordered by start frame, to pass to :func:`synthesize_gaze`.
    """
    if not (len(lead) == 2 and 0 <= lead[0] <= lead[1]) or hold < 0:
        raise InvalidInputError(
            f"lead must be (min, max) with 0 <= min <= max and hold >= 0 (s), got {lead}, {hold}"
        )
    targets = []
    for start, end, label in segments:
        if label is None or label not in objects:
            continue
        pose = objects[label]
        for frame in (start, end):
            point = pose[frame, :3]
            if not np.all(np.isfinite(point)):
                continue
            first = max(0, frame - round(float(rng.uniform(*lead)) * fps))
            last = min(num_frames - 1, frame + round(hold * fps))
            targets.append(GazeTarget(int(first), int(last), point.astype(np.float64).copy()))
    targets.sort(key=lambda t: t.start_frame)
    return targets


# --------------------------------------------------------------------------- synthesis


def _ahead_directions(
    human: np.ndarray, head_rot: np.ndarray, fps: float, config: GazeConfig
) -> np.ndarray:
    """``[F, 3]`` unit directions of looking ahead (walking direction / heading, pitched down)."""
    window = max(1, round(config.heading_window * fps))
    base = uniform_filter1d(human[:, :2], size=window, axis=0, mode="nearest")
    velocity = np.gradient(base, axis=0) * fps if len(base) > 1 else np.zeros_like(base)
    speed = np.linalg.norm(velocity, axis=1)
    walk = velocity / np.maximum(speed, 1e-9)[:, None]
    heading = -head_rot[:, :2, 1]  # the head's forward (-y axis) projected on the floor
    heading_norm = np.linalg.norm(heading, axis=1)
    base_yaw = human[:, 5]  # fallback when the head looks straight up or down
    fallback = np.stack([np.sin(base_yaw), -np.cos(base_yaw)], axis=1)
    heading = np.where(
        heading_norm[:, None] > 1e-3, heading / np.maximum(heading_norm, 1e-9)[:, None], fallback
    )
    w = np.clip(speed / config.walking_speed, 0.0, 1.0)[:, None]
    blend = w * walk + (1.0 - w) * heading
    blend_norm = np.linalg.norm(blend, axis=1)
    yaw_dir = np.where(
        blend_norm[:, None] > 1e-3, blend / np.maximum(blend_norm, 1e-9)[:, None], heading
    )
    c, s = math.cos(config.ahead_pitch), math.sin(config.ahead_pitch)
    return np.concatenate([c * yaw_dir, np.full((len(yaw_dir), 1), -s)], axis=1)


def _glance_points(rng: np.random.Generator, n: int) -> np.ndarray:
    """``[n, 3]`` random kitchen points: half on the fixed furniture's surfaces, half in the room."""
    fixed = [s for s in surfaces("apart") if not s.owner.endswith("chair")]
    which = rng.integers(len(fixed), size=n)
    local = rng.uniform(-1.0, 1.0, size=(n, 2))
    lift = rng.uniform(0.0, 0.1, size=n)
    room = np.stack(
        [
            rng.uniform(*CAPTURE_X, size=n),
            rng.uniform(*CAPTURE_Y, size=n),
            rng.uniform(0.2, 1.8, n),
        ],
        axis=1,
    )
    on_surface = rng.random(n) < 0.5
    out = room
    for i in np.flatnonzero(on_surface):
        surface = fixed[which[i]]
        fp = surface.footprint
        offset = (local[i, 0] * fp.half_extents_xy[0], local[i, 1] * fp.half_extents_xy[1])
        x, y = surface.to_world(offset)
        out[i] = (x, y, surface.height + lift[i])
    return out


def _glances(
    free: np.ndarray,
    head_pos: np.ndarray,
    forward: np.ndarray,
    fps: float,
    rng: np.random.Generator,
    config: GazeConfig,
) -> tuple[list[tuple[int, int]], np.ndarray]:
    """Glance intervals ``[(start, stop)]`` (stop exclusive) inside the free frames, and their
    points ``[G, 3]``."""
    frames = len(free)
    free_frames = np.flatnonzero(free)
    n = int(rng.poisson(config.glance_rate * len(free_frames) / fps))
    candidates = 6
    starts = (
        np.sort(rng.choice(free_frames, size=n)) if n and len(free_frames) else np.zeros(0, int)
    )
    durations = np.round(rng.uniform(*config.glance_duration, size=n) * fps).astype(int)
    points = _glance_points(rng, n * candidates).reshape(n, candidates, 3)
    gap = round(config.glance_gap * fps)
    # free frames counted with a margin: a glance keeps `gap` frames away from every target
    busy = np.convolve((~free).astype(np.int64), np.ones(2 * gap + 1, np.int64), mode="same") > 0
    busy_count = np.concatenate([[0], np.cumsum(busy)])
    intervals: list[tuple[int, int]] = []
    chosen = []
    last_stop = -(10**9)
    for start, duration, options in zip(starts, durations, points, strict=True):
        stop = min(frames, int(start) + max(1, int(duration)))
        if start < last_stop + gap or busy_count[stop] - busy_count[start] > 0:
            continue
        direction = _normalise(options - head_pos[start])
        ok = np.flatnonzero(_angle(direction, forward[start]) < config.glance_max_angle)
        if len(ok) == 0:
            continue
        intervals.append((int(start), stop))
        chosen.append(options[ok[0]])
        last_stop = stop
    return intervals, np.array(chosen, dtype=np.float64).reshape(-1, 3)


def _blinks(frames: int, fps: float, rng: np.random.Generator, config: GazeConfig) -> np.ndarray:
    """``[F]`` bool, True in blink frames (about ``low_confidence_fraction`` of them)."""
    mean_duration = 0.5 * (config.blink_duration[0] + config.blink_duration[1])
    rate = config.low_confidence_fraction / mean_duration  # blinks per s
    n = int(rng.poisson(rate * frames / fps))
    starts = rng.integers(0, frames, size=n)
    lengths = np.maximum(1, np.round(rng.uniform(*config.blink_duration, size=n) * fps)).astype(int)
    edges = np.zeros(frames + 1, dtype=np.int64)
    np.add.at(edges, starts, 1)
    np.add.at(edges, np.minimum(starts + lengths, frames), -1)
    return np.cumsum(edges[:-1]) > 0


def _drift(frames: int, fps: float, rng: np.random.Generator, config: GazeConfig) -> np.ndarray:
    """``[F, 2]`` fixational drift (an Ornstein-Uhlenbeck process, rad) plus white tracker noise."""
    a = math.exp(-1.0 / (config.drift_time * fps))
    white = rng.standard_normal((frames, 2))
    start = rng.standard_normal(2) * config.drift_std
    b = [config.drift_std * math.sqrt(1.0 - a * a)]
    drift = np.stack(
        [lfilter(b, [1.0, -a], white[:, k], zi=[a * start[k]])[0] for k in range(2)], axis=1
    )
    return drift + rng.standard_normal((frames, 2)) * config.tracker_noise


def _calibration(rng: np.random.Generator, config: GazeConfig) -> Rotation:
    axis = _normalise(rng.standard_normal(3))
    deviation = Rotation.from_rotvec(axis * config.calibration_deviation * rng.uniform(0.5, 1.0))
    return Rotation.from_matrix(_CAMERA_IN_GOGGLES) * deviation


def _continuous_quaternions(quat: np.ndarray) -> np.ndarray:
    """Flip quaternion signs so that consecutive rows have a non-negative dot product."""
    if len(quat) < 2:
        return quat
    flips = np.sum(quat[1:] * quat[:-1], axis=1) < 0
    sign = np.concatenate([[1.0], np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)])
    return quat * sign[:, None]


def synthesize_gaze(
    human: np.ndarray,
    offsets: np.ndarray,
    targets: Sequence[GazeTarget],
    rng: np.random.Generator,
    config: GazeConfig = GazeConfig(),
    *,
    fps: float = MOGAZE_FPS,
) -> GazeResult:
    """Synthetic eye-tracker data for a human motion (see the module docstring for the behaviour).

    Args:
        human: ``[F, 66]`` MoGaze states at ``fps`` (m, rad), F >= 1.
        offsets: ``[21, 3]`` segment vectors of the participant (m), e.g. ``Recording.offsets()``.
        targets: points to fixate and when (:class:`GazeTarget`; frames within ``0 .. F - 1``);
            see :func:`pick_place_targets`.
        rng: the random generator; the same state gives the same result.
        config: behaviour parameters.
        fps: frame rate of ``human`` (Hz); MoGaze files are 120 Hz.

    Returns:
        :class:`GazeResult` ``(gaze [F, 6], calibration [4], goggles [F, 7])``: store ``gaze`` and
        ``calibration`` in the recording's gaze fields and ``goggles`` as its ``goggles`` object.

    Raises:
        InvalidInputError: wrong shapes, non-finite values, targets outside the frames.
    """
    human = np.asarray(human, dtype=np.float64)
    if human.ndim != 2 or human.shape[1] != STATE_DIM or human.shape[0] < 1:
        raise InvalidInputError(f"human must be [frames >= 1, 66], got shape {list(human.shape)}")
    if not np.all(np.isfinite(human)):
        raise InvalidInputError("human must be finite (NaN/inf found)")
    offsets = validate_offsets(offsets)
    if not isinstance(rng, np.random.Generator):
        raise InvalidInputError(f"rng must be a np.random.Generator, got {type(rng).__name__}")
    check_number(fps, "fps", "a positive number (Hz)")
    frames = human.shape[0]

    # Targets: labels per frame (-1 = free), later-starting targets override earlier ones.
    checked = []
    for i, target in enumerate(targets):
        try:
            start, end, point = target
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"targets[{i}] is not (start_frame, end_frame, point)"
            ) from None
        start = _check_frame(start, f"targets[{i}].start_frame")
        end = _check_frame(end, f"targets[{i}].end_frame")
        if not 0 <= start <= end < frames:
            raise InvalidInputError(
                f"targets[{i}] covers frames {start}..{end}; need 0 <= start_frame <= end_frame "
                f"<= {frames - 1} (the recording has {frames} frames)"
            )
        point = np.asarray(point, dtype=np.float64)
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            raise InvalidInputError(f"targets[{i}].point must be 3 finite numbers (m), got {point}")
        checked.append((start, end, point))
    order = sorted(range(len(checked)), key=lambda k: checked[k][0])
    labels = np.full(frames, -1, dtype=np.int64)
    for k in order:
        start, end, _ = checked[k]
        labels[start : end + 1] = k
    target_points = np.array([c[2] for c in checked], dtype=np.float64).reshape(-1, 3)

    # Goggles pose: rigidly on the head.
    head_pos, head_rot = head_poses(human, offsets)
    goggles_pos = head_pos + head_rot @ np.asarray(config.mount_offset, dtype=np.float64)
    goggles_quat = _continuous_quaternions(Rotation.from_matrix(head_rot).as_quat())
    forward = -head_rot[:, :, 1]

    calibration = _calibration(rng, config)
    glance_intervals, glance_points = _glances(labels < 0, goggles_pos, forward, fps, rng, config)
    for g, (start, stop) in enumerate(glance_intervals):
        labels[start:stop] = len(checked) + g
    points = np.concatenate([target_points, glance_points])

    # Intended direction and depth per frame.
    ahead = _ahead_directions(human, head_rot, fps, config)
    direction = ahead.copy()
    depth = np.full(frames, config.ahead_distance)
    fixating = labels >= 0
    if fixating.any():
        to_point = points[labels[fixating]] - goggles_pos[fixating]
        distance = np.linalg.norm(to_point, axis=1)
        direction[fixating] = np.where(
            distance[:, None] > 1e-6,
            to_point / np.maximum(distance, 1e-9)[:, None],
            ahead[fixating],
        )
        depth[fixating] = np.maximum(distance, 0.05)

    # Saccades: at each change of fixation, a minimum-jerk rotation from the previous direction.
    run_starts = np.flatnonzero(np.diff(labels) != 0) + 1
    if len(run_starts):
        run_id = np.cumsum(np.isin(np.arange(frames), run_starts))  # 0 before the first change
        d0 = direction[run_starts - 1]
        z0 = depth[run_starts - 1]
        amplitude = _angle(d0, direction[run_starts])
        lo, hi = config.saccade_duration
        duration = lo + (hi - lo) * np.minimum(amplitude / config.saccade_full_amplitude, 1.0)
        n = np.maximum(1, np.round(duration * fps)).astype(np.int64)
        index = np.arange(frames)
        r = np.maximum(run_id - 1, 0)
        tau = index - run_starts[r]
        moving = (run_id > 0) & (tau < n[r])
        if moving.any():
            rm, t = r[moving], (tau[moving] + 0.5) / n[r][moving]
            s = t**3 * (10.0 - 15.0 * t + 6.0 * t * t)
            direction[moving] = _slerp(d0[rm], direction[moving], s)
            depth[moving] = z0[rm] + s * (depth[moving] - z0[rm])

    # The eyes' range: pull directions beyond max_eccentricity back onto the cone's edge.
    eccentricity = _angle(direction, forward)
    beyond = eccentricity > config.max_eccentricity
    if beyond.any():
        direction[beyond] = _slerp(
            forward[beyond], direction[beyond], config.max_eccentricity / eccentricity[beyond]
        )

    # Noise, blinks and confidence.
    blink = _blinks(frames, fps, rng, config)
    noise = _drift(frames, fps, rng, config)
    noise[blink] += rng.standard_normal((int(blink.sum()), 2)) * config.blink_noise
    e1, e2 = _tangent_basis(direction)
    direction = _normalise(direction + noise[:, :1] * e1 + noise[:, 1:] * e2)
    confidence = rng.uniform(*config.confidence, size=frames)
    confidence[blink] = rng.uniform(0.0, config.blink_confidence, size=int(blink.sum()))

    # World direction -> goggles frame -> camera frame.
    in_goggles = np.einsum("fji,fj->fi", head_rot, direction)
    point = calibration.inv().apply(in_goggles) * depth[:, None]
    z = np.where(np.abs(point[:, 2]) > 1e-9, point[:, 2], 1e-9)
    gaze = np.column_stack([point[:, 0] / z, point[:, 1] / z, point, confidence])
    goggles = np.column_stack([goggles_pos, goggles_quat])
    return GazeResult(gaze=gaze, calibration=calibration.as_quat(), goggles=goggles)
