"""Seeded episode lists of the tasks, drawn from the held-out participant's recordings.

One list serves the planner experiments, the environments (``reset(options={"episode": i})``), the RL
evaluation and the rollout command, so their numbers are comparable. An episode is the observed second
of human motion (the history), the recorded future (ground truth for replay and forecast error), the
chair layout and participant of the recording, and the task's start and goals for the robot.

Task setups (this project's reading of thesis sections 5.6.2-5.6.5):

- ``handover``: the human is carrying an object (a labelled segment runs through the start frame);
  Pepper starts 1.2-2.0 m away, within 60 degrees of the human's heading, facing the human (+-30 deg).
- ``avoidance``: the human walks (base speed > 0.3 m/s) towards a pick or place that happens within
  the horizon (its palm target is the object's position then); Pepper starts and ends on a line that
  crosses the human's recorded path (at 30-150 degrees) at 25-75 % of the horizon, timed so that a
  robot moving at a speed drawn from ``crossing_speed`` (m/s) would be at the crossing point when the
  human is: their paths interfere.
- ``pick_handover``: as avoidance for the human's goal (a pick within the horizon), with Pepper placed
  as for a handover; the human picks first, then hands over (thesis 5.6.5).

Robot start and goal positions keep ``ROBOT_CLEARANCE`` from every obstacle footprint (SDF) and stay
inside the capture area.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from hrc_envs.conventions import FPS
from hrc_envs.data.layout import layout_at
from hrc_envs.data.mogaze import Recording, list_recordings, load_recording
from hrc_envs.data.windows import pick_place_events, split_by_participant, to_fps
from hrc_envs.errors import InvalidInputError, UnknownNameError
from hrc_envs.kinematics.rotations import euler_xyz_to_matrix
from hrc_envs.scene import CAPTURE_X, CAPTURE_Y, SceneSDF

__all__ = [
    "FPS",
    "PARTICIPANT_PLACEMENT",
    "ROBOT_CLEARANCE",
    "TASKS",
    "Episode",
    "Placement",
    "human_heading",
    "iter_episodes",
    "load_episodes",
    "make_episodes",
    "recorded_episode",
    "segment_distance",
]

TASKS: tuple[str, ...] = ("handover", "avoidance", "pick_handover")
ROBOT_CLEARANCE = 0.30
"""Minimum distance (m) from Pepper's base centre to any obstacle footprint at start and goal
(Pepper's base reaches 0.23-0.28 m from its centre)."""
HANDOVER_STANDOFF = 0.8
"""Base-to-base distance (m) at which the participant stops to hand over (the figure and its
source: :class:`hrc_envs.envs.participant.ParticipantSettings`)."""
_TASK_CODES = {name: i for i, name in enumerate(TASKS)}


@dataclass(frozen=True, eq=False)
class Episode:
    """One seeded task instance at 20 fps.

    Attributes:
        task: one of :data:`TASKS`. index: position in its list.
        recording: name of the 20 fps recording it comes from (``"p7_1"``); start: index in it of the
            first predicted frame (the history is frames ``start - history_frames .. start - 1``).
        layout: chair layout at the start frame. offsets: participant's segment vectors ``[21, 3]``.
        history: observed human states ``[history_frames, 66]``. future: recorded human states
            ``[horizon, 66]`` (ground truth).
        robot_start: Pepper's state ``[8]`` (x, y, yaw, five right-arm joints at home).
        robot_goal: Pepper's base goal ``[2]`` (avoidance) or None.
        human_goal: the human's right-palm target ``[3]`` (avoidance, pick_handover) or None.
        human_goal_frame: index into ``future`` when the recorded human reached ``human_goal``.
        object: name of the carried object (handover) or the object picked (pick_handover), or None.
    """

    task: str
    index: int
    recording: str
    start: int
    layout: str
    offsets: np.ndarray
    history: np.ndarray
    future: np.ndarray
    robot_start: np.ndarray
    robot_goal: np.ndarray | None
    human_goal: np.ndarray | None
    human_goal_frame: int | None
    object: str | None

    @property
    def horizon(self) -> int:
        """Number of predicted frames."""
        return int(self.future.shape[0])


def human_heading(states: np.ndarray) -> np.ndarray:
    """Unit heading ``[..., 2]`` of the human's base in the floor plane (the base's local -y axis)."""
    states = np.asarray(states, dtype=float)
    rot = euler_xyz_to_matrix(torch.as_tensor(states[..., 3:6])).numpy()
    forward = -rot[..., :2, 1]
    return forward / np.maximum(np.linalg.norm(forward, axis=-1, keepdims=True), 1e-9)


def _arm_home() -> np.ndarray:
    from hrc_envs.kinematics.pepper import PepperKinematics

    return PepperKinematics().home_arm.numpy().astype(float)


def _free(
    sdf: SceneSDF,
    xy: np.ndarray,
    humans: np.ndarray,
    clearance: float = ROBOT_CLEARANCE,
    human_distance: float = 0.7,
) -> bool:
    inside = (
        CAPTURE_X[0] + 0.3 <= xy[0] <= CAPTURE_X[1] - 0.3
        and CAPTURE_Y[0] + 0.3 <= xy[1] <= CAPTURE_Y[1] - 0.3
    )
    if not inside:
        return False
    if float(sdf(torch.as_tensor(xy, dtype=torch.float64))) < clearance:
        return False
    return bool(np.all(np.linalg.norm(humans - xy, axis=-1) > human_distance))


def _segment_free(sdf: SceneSDF, a: np.ndarray, b: np.ndarray, clearance: float) -> bool:
    """Whether every point of the floor segment a-b keeps ``clearance`` (m) from the furniture."""
    points = a + np.linspace(0.0, 1.0, 21)[:, None] * (b - a)
    return bool(float(sdf(torch.as_tensor(points, dtype=torch.float64)).min()) >= clearance)


def segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Smallest distance (m) of ``points [k, 2]`` to the segment a-b."""
    ab = b - a
    t = np.clip(((points - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    return float(np.min(np.linalg.norm(points - (a + t[:, None] * ab), axis=-1)))


@dataclass(frozen=True)
class Placement:
    """How Pepper is placed in an episode.

    The defaults are the thesis-protocol lists of :func:`load_episodes` (2 s episodes against the
    recorded human); :data:`PARTICIPANT_PLACEMENT` places Pepper for the environments' lists,
    which are played against the participant (:mod:`hrc_envs.envs.participant`) for several
    seconds: more room to the furniture, the human's way to Pepper free of furniture (handover),
    and a crossing whose start and goal keep clear of the human's whole path up to its goal and
    whose line keeps clear of where the human stops (avoidance).

    Attributes:
        clearance: Pepper's base centre to the furniture's footprints at start and goal (m).
        handover_way_clearance: the straight way from the human to Pepper keeps this from the
            furniture (m; None: not checked).
        path_clearance: (avoidance) Pepper's start and goal, (pick-handover) its start, keep
            this from every base position of the human's path up to its goal (m; None: only
            the first / last frame, 0.7 m).
        stop_clearance: Pepper's start-goal line keeps this from the human's base target (m;
            None: not checked).
        crossing_length: (min, max) length of Pepper's start-goal line (m; None: timed by
            ``crossing_speed`` over the horizon).
        goal_clearance: (avoidance) Pepper's goal, where it stays, keeps this (m) from the
            human's stop and from the floor point under its palm target (None: not checked).
        walk_pace: (avoidance, pick-handover) the human's recorded way to its goal, walked at
            this pace (m/s), plus 1.5 s to reach, fits in the horizon (pick-handover: and the
            way back from the pick to ``HANDOVER_STANDOFF`` from Pepper's start plus 1.5 s to
            hand over; None: not checked).
    """

    clearance: float = ROBOT_CLEARANCE
    handover_way_clearance: float | None = None
    path_clearance: float | None = None
    stop_clearance: float | None = None
    crossing_length: tuple[float, float] | None = None
    goal_clearance: float | None = None
    walk_pace: float | None = None


PARTICIPANT_PLACEMENT = Placement(
    clearance=0.38,
    handover_way_clearance=0.2,
    path_clearance=0.6,
    stop_clearance=0.6,
    crossing_length=(1.5, 3.0),
    goal_clearance=1.0,
    walk_pace=0.8,
)
"""Placement of the environments' episode lists (see :class:`Placement`)."""


def _handover_robot(
    rng,
    sdf,
    human: np.ndarray,
    heading: np.ndarray,
    arm: np.ndarray,
    placement: Placement,
    way: np.ndarray | None = None,
) -> np.ndarray | None:
    """Pepper 1.2-2 m ahead of the human, facing it; with ``way`` (pick-handover: the human's
    base positions up to its pick) it also keeps ``placement.path_clearance`` from those."""
    base = human[:2]
    for _ in range(200):
        bearing = math.atan2(heading[1], heading[0]) + rng.uniform(-math.pi / 3, math.pi / 3)
        xy = base + rng.uniform(1.2, 2.0) * np.array([math.cos(bearing), math.sin(bearing)])
        if not _free(sdf, xy, base[None], placement.clearance):
            continue
        if way is not None and placement.path_clearance is not None:
            if float(np.min(np.hypot(*(way - xy).T))) < placement.path_clearance:
                continue
        to_pepper = placement.handover_way_clearance
        if to_pepper is not None and not _segment_free(sdf, base, xy, to_pepper):
            continue
        to_human = base - xy
        yaw = math.atan2(to_human[1], to_human[0]) + rng.uniform(-math.pi / 6, math.pi / 6)
        return np.concatenate([xy, [yaw], arm])
    return None


def _free_cells(sdf: SceneSDF, clearance: float, spacing: float = 0.1) -> np.ndarray:
    """Floor points ``[k, 2]`` on a ``spacing`` grid inside the capture area (0.3 m margin) that
    keep ``clearance`` (m) from every furniture footprint."""
    xs = np.arange(CAPTURE_X[0] + 0.3, CAPTURE_X[1] - 0.3 + 1e-9, spacing)
    ys = np.arange(CAPTURE_Y[0] + 0.3, CAPTURE_Y[1] - 0.3 + 1e-9, spacing)
    points = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    distance = sdf(torch.as_tensor(points, dtype=torch.float64)).numpy()
    return points[distance >= clearance]


def _crossing_robot(
    rng,
    sdf,
    path: np.ndarray,
    arm: np.ndarray,
    crossing_speed: tuple[float, float],
    placement: Placement,
    goal_frame: int | None = None,
    palm_target: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray] | None:
    horizon = path.shape[0]
    if placement.crossing_length is not None:
        return _crossing_on_free_floor(rng, sdf, path, arm, placement, goal_frame, palm_target)
    for _ in range(200):
        k = int(rng.integers(int(0.25 * horizon), int(0.75 * horizon) + 1))
        cross = path[k, :2]
        motion = path[min(k + 1, horizon - 1), :2] - path[max(k - 1, 0), :2]
        if np.linalg.norm(motion) < 1e-6:
            continue
        side = rng.choice([-1.0, 1.0])
        angle = math.atan2(motion[1], motion[0]) + side * rng.uniform(math.pi / 6, 5 * math.pi / 6)
        direction = np.array([math.cos(angle), math.sin(angle)])
        speed = rng.uniform(*crossing_speed)
        t_cross = (k + 1) / FPS
        start = cross - speed * t_cross * direction
        goal = cross + speed * (horizon / FPS - t_cross) * direction
        if _free(sdf, start, path[:1, :2], placement.clearance) and _free(
            sdf, goal, path[-1:, :2], placement.clearance
        ):
            return np.concatenate([start, [angle], arm]), goal
    return None


def _crossing_on_free_floor(
    rng,
    sdf,
    path: np.ndarray,
    arm: np.ndarray,
    placement: Placement,
    goal_frame: int | None,
    palm_target: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray] | None:
    """A start-goal pair drawn from the free floor whose straight line crosses the human's way
    to its goal (after its first 15 %) and keeps clear of the furniture, of the whole way at
    both ends and of the human's stop (see :class:`Placement`)."""
    assert placement.crossing_length is not None
    frames = path.shape[0] if goal_frame is None else min(goal_frame, path.shape[0] - 1) + 1
    walked = path[:frames, :2]
    if frames < 4:
        return None
    cells = _free_cells(sdf, placement.clearance)
    if placement.path_clearance is not None:
        near = np.linalg.norm(cells[:, None] - walked[None], axis=-1).min(axis=1)
        cells = cells[near > placement.path_clearance]
    if len(cells) < 2:
        return None
    lo, hi = placement.crossing_length
    first = max(1, int(0.15 * frames))
    # The 800 draws of the search, in order (each episode has its own generator, so what a
    # draw is depends only on the draws before it); the tests then run on all of them at
    # once and the first draw that passes them all is the crossing.
    cell_x, cell_y = cells[:, 0], cells[:, 1]
    starts, goals = [], []
    for _ in range(800):
        start = cells[int(rng.integers(len(cells)))] + rng.uniform(-0.05, 0.05, 2)
        dx, dy = cell_x - start[0], cell_y - start[1]
        length = np.sqrt(dx * dx + dy * dy)
        options = np.flatnonzero((length >= lo) & (length <= hi))
        if not len(options):
            continue
        starts.append(start)  # (options[integers(n)] is what Generator.choice(options) draws)
        goals.append(cells[options[rng.integers(len(options))]] + rng.uniform(-0.05, 0.05, 2))
    if not starts:
        return None
    start_xy, goal_xy = np.array(starts), np.array(goals)
    passing = _crosses(start_xy, goal_xy, walked[first:])
    crossing = np.flatnonzero(passing)
    if len(crossing):  # the furniture test, on the crossing draws only
        along = np.linspace(0.0, 1.0, 21)[None, :, None]
        points = start_xy[crossing, None] + along * (goal_xy - start_xy)[crossing, None]
        clearance = sdf(torch.as_tensor(points.reshape(-1, 2), dtype=torch.float64))
        free = clearance.numpy().reshape(len(crossing), -1).min(axis=1) >= placement.clearance - 0.1
        passing[crossing] = free
    for k in np.flatnonzero(passing):
        start, goal = start_xy[k], goal_xy[k]
        stop = placement.stop_clearance
        if stop is not None and segment_distance(walked[-1:], start, goal) < stop:
            continue
        if placement.goal_clearance is not None:
            ends = walked[-1:] if palm_target is None else np.stack([walked[-1], palm_target[:2]])
            if float(np.linalg.norm(ends - goal, axis=-1).min()) < placement.goal_clearance:
                continue
        delta = goal - start
        return np.concatenate([start, [math.atan2(delta[1], delta[0])], arm]), goal
    return None


def _crosses(a: np.ndarray, b: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """For each segment ``a[i]-b[i]`` (``[n, 2]`` each), whether it intersects the polyline
    ``[k, 2]`` (proper crossings; touching does not count)."""
    p, q = polyline[None, :-1], polyline[None, 1:]
    a, b = a[:, None], b[:, None]

    def side(u: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
        return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (
            w[..., 0] - u[..., 0]
        )

    d1, d2 = side(a, b, p), side(a, b, q)
    d3, d4 = side(p, q, a), side(p, q, b)
    return np.any((d1 * d2 < 0) & (d3 * d4 < 0), axis=1)


def _candidates(
    recording: Recording, task: str, history: int, horizon: int
) -> list[tuple[int, object]]:
    """(start frame, task detail) pairs at which an episode of ``task`` can begin."""
    frames = recording.num_frames
    lo, hi = history, frames - horizon
    out: list[tuple[int, object]] = []
    if task == "handover":
        for start, end, label in recording.segments:
            if label is None:
                continue
            name = label.split(":", 1)[-1]
            out.extend((f, name) for f in range(max(lo, start), min(hi, end) + 1, 2))
        return out
    speed = np.linalg.norm(np.diff(recording.human[:, :2], axis=0), axis=1) * recording.fps
    for event in pick_place_events(recording, unknown="skip"):
        if task == "pick_handover" and event.kind != "pick":
            continue
        first = max(lo, event.frame - horizon + 1)
        last = min(hi, event.frame - int(0.5 * FPS))  # the goal is at least 0.5 s away
        for f in range(first, last + 1, 2):
            if task == "avoidance" and speed[min(f, frames - 2)] < 0.3:
                continue
            out.append((f, event))
    return out


def make_episodes(
    task: str,
    recordings: Sequence[Recording],
    count: int,
    seed: int = 0,
    *,
    history_frames: int = 20,
    horizon: int = 40,
    crossing_speed: tuple[float, float] = (0.25, 0.45),
    placement: Placement | None = None,
) -> list[Episode]:
    """Draw ``count`` episodes of ``task`` from 20 fps ``recordings`` (seeded, reproducible).

    Raises:
        UnknownNameError: unknown task. InvalidInputError: recordings not at 20 fps, or too few
            candidate start frames for ``count`` episodes.
    """
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise InvalidInputError(f"count must be a positive int, got {count!r}")
    episodes: list[Episode] = []
    for episode in iter_episodes(
        task,
        recordings,
        seed,
        history_frames=history_frames,
        horizon=horizon,
        crossing_speed=crossing_speed,
        placement=placement,
    ):
        episodes.append(episode)
        if len(episodes) == count:
            return episodes
    raise InvalidInputError(
        f"could only place {len(episodes)} of {count} {task} episodes in "
        f"{[r.name for r in recordings]}; use fewer episodes or more data"
    )


def recorded_episode(
    task: str,
    index: int,
    recording: Recording,
    start: int,
    horizon: int,
    history_frames: int = 20,
    *,
    layout: str | None = None,
    **placed: Any,
) -> Episode:
    """The episode of ``recording`` that starts at frame ``start``: its ``history_frames``
    observed frames, ``horizon`` recorded future frames, layout and offsets from the recording;
    ``placed`` are the placement's fields (``robot_start``, ``robot_goal``, ``human_goal``,
    ``human_goal_frame``, ``object``)."""
    return Episode(
        task=task,
        index=index,
        recording=recording.name,
        start=start,
        layout=layout_at(recording, start) if layout is None else layout,
        offsets=recording.offsets(fill_missing=True),
        history=np.array(recording.human[start - history_frames : start]),
        future=np.array(recording.human[start : start + horizon]),
        **placed,
    )


def iter_episodes(
    task: str,
    recordings: Sequence[Recording],
    seed: int = 0,
    *,
    history_frames: int = 20,
    horizon: int = 40,
    crossing_speed: tuple[float, float] = (0.25, 0.45),
    placement: Placement | None = None,
):
    """The episodes of :func:`make_episodes` one by one, in list order (for as long as the
    candidates last); the ``index`` of each is its position in this sequence."""
    placement = placement or Placement()
    if task not in TASKS:
        raise UnknownNameError(f"unknown task {task!r}; valid tasks: {', '.join(TASKS)}")
    for rec in recordings:
        if abs(rec.fps - FPS) > 1e-9:
            raise InvalidInputError(
                f"episodes are drawn from 20 fps recordings; {rec.name!r} is at {rec.fps} fps (use to_fps)"
            )
    pool = [
        (rec, f, detail)
        for rec in recordings
        for f, detail in _candidates(rec, task, history_frames, horizon)
    ]
    if not pool:
        raise InvalidInputError(
            f"no candidate start frames for task {task!r} in {[r.name for r in recordings]}"
        )
    arm = _arm_home()
    sdfs: dict[str, SceneSDF] = {}
    order = np.random.default_rng([seed, _TASK_CODES[task]]).permutation(len(pool))
    placed = 0
    for candidate in order:
        rec, start, detail = pool[int(candidate)]
        if placement.walk_pace is not None and task != "handover":
            way = rec.human[start - 1 : detail.frame + 1, :2]
            length = float(np.linalg.norm(np.diff(way, axis=0), axis=1).sum())
            if length / placement.walk_pace + 1.5 > horizon / FPS:
                continue
            walk = length / placement.walk_pace + 1.5  # the walk and the reach (s)
        rng = np.random.default_rng([seed, _TASK_CODES[task], int(candidate)])
        layout = layout_at(rec, start)
        sdf = sdfs.setdefault(layout, SceneSDF(layout))
        past = rec.human[start - history_frames : start]
        future = rec.human[start : start + horizon]
        robot_goal = human_goal = goal_frame = obj = None
        if task == "avoidance":
            crossing = _crossing_robot(
                rng,
                sdf,
                future,
                arm,
                crossing_speed,
                placement,
                int(detail.frame - start),
                np.asarray(detail.position, dtype=float),
            )
            if crossing is None:
                continue
            robot_start, robot_goal = crossing
        else:
            robot_start = _handover_robot(
                rng,
                sdf,
                past[-1],
                human_heading(past[-1]),
                arm,
                placement,
                rec.human[start - 1 : detail.frame + 1, :2] if task == "pick_handover" else None,
            )
            if robot_start is None:
                continue
            if task == "pick_handover" and placement.walk_pace is not None:
                # and back from the pick to Pepper, and the handover (1.5 s)
                back = float(np.hypot(*(rec.human[detail.frame, :2] - robot_start[:2])))
                walk += max(0.0, back - HANDOVER_STANDOFF) / placement.walk_pace + 1.5
                if walk > horizon / FPS:
                    continue
        if task == "handover":
            obj = str(detail)
        else:
            human_goal = np.asarray(detail.position, dtype=float)
            goal_frame = int(detail.frame - start)
            obj = detail.object if task == "pick_handover" else None
        yield recorded_episode(
            task,
            placed,
            rec,
            int(start),
            horizon,
            history_frames,
            layout=layout,
            robot_start=robot_start,
            robot_goal=robot_goal,
            human_goal=human_goal,
            human_goal_frame=goal_frame,
            object=obj,
        )
        placed += 1


SPLITS: tuple[str, ...] = ("test", "train", "val")
"""Which recordings an episode list is drawn from (see :func:`hrc_envs.data.windows.split_by_participant`)."""


@functools.lru_cache(maxsize=8)
def _split_recordings(directory: str, split: str) -> tuple[Recording, ...]:
    names = list_recordings(directory)
    if not names:
        raise InvalidInputError(f"no MoGaze-format recordings in {directory}")
    parts = split_by_participant([load_recording(directory, n) for n in names])
    return tuple(to_fps(r, FPS) for r in getattr(parts, split))


def load_episodes(
    task: str,
    count: int = 100,
    seed: int = 0,
    data_dir: str | Path | None = None,
    split: str = "test",
    **kwargs,
) -> list[Episode]:
    """The seeded episode list of ``task`` from one split of ``data_dir`` (default: held-out participant).

    Args:
        task: one of :data:`TASKS`. count: number of episodes. seed: list seed.
        split: ``"test"`` (the held-out participant: evaluation, experiments), ``"train"`` (RL
            training) or ``"val"``.
        data_dir: a folder of MoGaze-format recordings; default: the cached default synthetic dataset
            (:func:`hrc_envs.data.synthetic.default_dataset`, generated on first use).
        kwargs: passed to :func:`make_episodes` (``horizon``, ``history_frames``, ``crossing_speed``).
    """
    if data_dir is None:
        from hrc_envs.data.synthetic import default_dataset

        data_dir = default_dataset()
    if split not in SPLITS:
        raise UnknownNameError(f"unknown split {split!r}; valid splits: {', '.join(SPLITS)}")
    recordings = _split_recordings(str(Path(data_dir).resolve()), split)
    return make_episodes(task, recordings, count, seed, **kwargs)
