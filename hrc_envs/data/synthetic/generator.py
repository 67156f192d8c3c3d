"""The synthetic generator: a participant works through a task program in the kitchen.

:func:`generate_recording` draws a task program (:mod:`~hrc_envs.data.synthetic.tasks`) and acts it
out move by move: walk to the object (:mod:`~.navigation`, :mod:`~.locomotion`, :mod:`~.gait`),
reach and grasp it (:mod:`~.reach`, mink IK), carry it to its destination, put it down, and so on;
the chair layout changes at a third and at two thirds of the recording (``apart``, ``together``,
``side``), while the human waits where no chair goes. The motion is assembled per frame
(:mod:`~.motion`, :mod:`~.body`, :mod:`~.head`), small smooth noise is added (:mod:`~.noise`), and
eye gaze is synthesised on top (:func:`hrc_envs.data.gaze_synth.synthesize_gaze`).

Conventions of the synthetic files (all MoGaze layout, 120 Hz):

- segments: ``(pick frame, place frame, object)`` for every carry, inclusive, ``null`` segments
  between them (from frame 0 to the last frame); the object moves exactly inside its segment;
- handovers: the segment is labelled ``"handover:<object>"`` (:data:`HANDOVER_PREFIX`) from the
  pick to the last frame the object is held out; from the next frame on the object is back on a
  free spot of its home surface (the receiver took it and put it away), so nothing floats.
  :func:`hrc_envs.data.windows.pick_place_events` with ``unknown="skip"`` ignores these segments;
  :func:`handover_object` reads the label;
- the human file's ``data`` dataset carries ``attrs["source"] = SYNTHETIC_SOURCE`` (written by
  :func:`hrc_envs.data.synthetic.write_synthetic`), so the data are never taken for MoGaze.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from hrc_envs.data.mogaze import MOGAZE_OBJECTS, Recording, Segment
from hrc_envs.data.synthetic.config import GENERATOR_VERSION, SynthConfig
from hrc_envs.data.synthetic.geometry import min_jerk
from hrc_envs.data.synthetic.objects import furniture_pose
from hrc_envs.data.synthetic.participants import Participant, sample_participant
from hrc_envs.data.synthetic.session import HANDOVER_PREFIX, Session
from hrc_envs.errors import InvalidInputError, check_number
from hrc_envs.kinematics.human import (
    JOINT_NAMES,
    HumanKinematics,
    fixed_from_offsets,
)
from hrc_envs.scene import KITCHEN

__all__ = [
    "HANDOVER_PREFIX",
    "SYNTHETIC_SOURCE",
    "GazeHook",
    "generate_recording",
    "handover_object",
    "participant_for",
]

SYNTHETIC_SOURCE = f"hrc_envs synthetic generator v{GENERATOR_VERSION}"
"""The marker stored as ``attrs["source"]`` of synthetic files."""


GazeHook = Callable[[np.ndarray, np.ndarray, list, np.random.Generator], object]
"""``(human [F, 66], offsets [21, 3], targets, rng) -> GazeResult``, as
:func:`hrc_envs.data.gaze_synth.synthesize_gaze`."""

_FURNITURE = ("table", "shelf_laiva", "shelf_vesken")
_CHAIRS = ("red_chair", "blue_chair")
_HEAD = JOINT_NAMES.index("head")
_MAX_FAILURES = 50  # moves in a row that could not be done before the program gives up


def handover_object(label: str | None) -> str | None:
    """The object of a handover segment label (``"handover:jug"`` -> ``"jug"``), else None."""
    if label is not None and label.startswith(HANDOVER_PREFIX):
        return label[len(HANDOVER_PREFIX) :]
    return None


def participant_for(number: int, seed: int, config: SynthConfig | None = None) -> Participant:
    """Participant ``number`` of the data sets of ``seed`` (the same in every session)."""
    cfg = config or SynthConfig()
    return sample_participant(number, np.random.default_rng([seed, number]), cfg.participants)


def _objects(session: Session, human: np.ndarray) -> dict[str, np.ndarray]:
    n = human.shape[0]
    fk = HumanKinematics(session.p.offsets, validate=False)
    with torch.no_grad():
        pos, rot = fk(torch.from_numpy(human))
        palms = fk.palms(pos, rot)[:, 0].numpy()
    pos, rot = pos.numpy(), rot.numpy()
    identity = np.array([0.0, 0.0, 0.0, 1.0])
    objects: dict[str, np.ndarray] = {}
    layout_of = np.zeros(n, dtype=int)
    for frame, layout in session.layout_changes:
        layout_of[frame:] = session.layouts.index(layout)
    for name in _FURNITURE:
        objects[name] = np.repeat(furniture_pose(name, "apart")[None], n, axis=0)
    for name in _CHAIRS:
        poses = np.stack([furniture_pose(name, lay) for lay in session.layouts])
        objects[name] = poses[layout_of]
    for item in KITCHEN.items:
        arr = np.zeros((n, 7))
        arr[:, :3] = item.start
        arr[:, 3:] = identity
        objects[item.name] = arr
    for c in sorted(session.carries, key=lambda v: v.pick):
        arr = objects[c.item]
        span = slice(c.pick, c.end + 1)
        start_off = c.start_pos - palms[c.pick]
        end_off = start_off if c.end_pos is None else c.end_pos - palms[c.end]
        u = min_jerk((np.arange(c.pick, c.end + 1) - c.pick) / max(c.end - c.pick, 1))
        arr[span, :3] = palms[span] + (1 - u)[:, None] * start_off + u[:, None] * end_off
        arr[c.end + 1 :, :3] = c.rest_after
    # Goggles (replaced by the gaze generator's when there is one): on the face, head orientation.
    from scipy.spatial.transform import Rotation

    head_rot = rot[:, _HEAD]
    goggles = np.zeros((n, 7))
    goggles[:, :3] = pos[:, _HEAD] + head_rot @ np.array([0.0, -0.10, 0.08])
    goggles[:, 3:] = Rotation.from_matrix(head_rot).as_quat()
    objects["goggles"] = goggles
    return {name: objects[name] for name in MOGAZE_OBJECTS}


def _default_gaze_hook() -> GazeHook | None:
    try:
        from hrc_envs.data.gaze_synth import synthesize_gaze
    except ImportError:  # the gaze generator is optional; without it gaze stays None
        return None
    return synthesize_gaze


def generate_recording(
    participant: int | Participant,
    session: int,
    minutes: float,
    seed: int,
    *,
    config: SynthConfig | None = None,
    gaze: GazeHook | bool | None = True,
    progress: Callable[[float], None] | None = None,
) -> Recording:
    """One synthetic recording ``p{participant}_{session}`` of ``minutes`` minutes at 120 Hz.

    Deterministic: the same arguments give the same arrays, bit for bit.

    Args:
        participant: participant number (drawn with :func:`participant_for` from ``seed``) or a
            :class:`Participant`.
        session: session number ``S`` of the name ``p{P}_{S}``.
        minutes: length (min); the recording has ``round(minutes * 60 * 120)`` frames (a few more
            only if the last move could not finish earlier).
        seed: the data set's seed; the recording's randomness is ``default_rng([seed, P, S])``.
        config: generator parameters (default :class:`SynthConfig`).
        gaze: ``True`` to synthesise gaze with :func:`hrc_envs.data.gaze_synth.synthesize_gaze`
            (if that module is available), ``False``/``None`` for no gaze, or a callable with the
            same signature.
        progress: called with the seconds of motion added since the last call.

    Returns:
        The :class:`~hrc_envs.data.mogaze.Recording` (human, fixed, objects, gaze, segments).
    """
    cfg = config or SynthConfig()
    if isinstance(participant, Participant):
        person = participant
    else:
        person = participant_for(int(participant), seed, cfg)
    if isinstance(session, bool) or not isinstance(session, int | np.integer) or session < 1:
        raise InvalidInputError(f"session must be an int >= 1, got {session!r}")
    check_number(minutes, "minutes", "a positive number")
    fps = cfg.session.fps
    frames = round(minutes * 60 * fps)
    rng = np.random.default_rng([seed, person.number, int(session)])
    builder = Session(person, frames, rng, cfg, progress)
    builder.run()
    human = builder.assemble()
    objects = _objects(builder, human)
    hook = _default_gaze_hook() if gaze is True else (gaze or None)
    gaze_rows = calibration = None
    if hook is not None:
        from hrc_envs.data.gaze_synth import GazeTarget

        last = human.shape[0] - 1
        targets = [
            GazeTarget(a, min(b, last), point)
            for a, b, point in sorted(builder.looks, key=lambda v: v[0])
            if a <= last
        ]
        result = hook(
            human,
            person.offsets,
            targets,
            np.random.default_rng([seed, person.number, int(session), 1]),
        )
        gaze_rows, calibration = result.gaze, result.calibration
        objects["goggles"] = result.goggles
    segments: list[Segment] = []
    cursor = 0
    for a, b, label in sorted(builder.segments):
        if a > cursor:
            segments.append(Segment(cursor, a - 1, None))
        segments.append(Segment(a, b, label))
        cursor = b + 1
    if cursor < human.shape[0]:
        segments.append(Segment(cursor, human.shape[0] - 1, None))
    keys, values = fixed_from_offsets(person.offsets)
    return Recording(
        name=f"p{person.number}_{int(session)}",
        human=human,
        fixed=dict(zip(keys, values.tolist(), strict=True)),
        objects=objects,
        gaze=gaze_rows,
        gaze_calibration=calibration,
        segments=segments,
    )
