"""Human motion data: MoGaze-format I/O, 20 fps windows and splits, and the thesis's toy data sets.

- :mod:`hrc_envs.data.mogaze`: :class:`Recording`, :func:`load_recording`,
  :func:`write_recording`, :func:`list_recordings`, :func:`gaze_directions`.
- :mod:`hrc_envs.data.windows`: :func:`to_fps`, :func:`sliding_windows`,
  :func:`split_by_participant`, :func:`random_yaw`, :class:`MotionWindows`,
  :func:`pick_place_events`.
- :mod:`hrc_envs.data.toy`: :func:`sinus_dataset`, :func:`planar_arm_dataset`,
  :func:`planar_arm_fk`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hrc_envs._lazy import lazy_exports

if TYPE_CHECKING:  # the public names: read by type checkers, editors and lazy_exports
    from hrc_envs.data.mogaze import (
        MOGAZE_FPS,
        MOGAZE_OBJECTS,
        Recording,
        Segment,
        gaze_directions,
        list_recordings,
        load_recording,
        recording_files,
        write_recording,
    )
    from hrc_envs.data.toy import (
        ARM_LINK_LENGTHS,
        PlanarArmData,
        planar_arm_dataset,
        planar_arm_fk,
        sinus_dataset,
    )
    from hrc_envs.data.windows import (
        MotionWindows,
        PickPlaceEvent,
        Split,
        downsample,
        pick_place_events,
        random_yaw,
        sliding_windows,
        split_by_participant,
        to_fps,
    )

__getattr__, __dir__ = lazy_exports(__name__)  # the names imported above, on first use

__all__ = [
    "ARM_LINK_LENGTHS",
    "MOGAZE_FPS",
    "MOGAZE_OBJECTS",
    "MotionWindows",
    "PickPlaceEvent",
    "PlanarArmData",
    "Recording",
    "Segment",
    "Split",
    "downsample",
    "gaze_directions",
    "list_recordings",
    "load_recording",
    "pick_place_events",
    "planar_arm_dataset",
    "planar_arm_fk",
    "random_yaw",
    "recording_files",
    "sinus_dataset",
    "sliding_windows",
    "split_by_participant",
    "to_fps",
    "write_recording",
]
