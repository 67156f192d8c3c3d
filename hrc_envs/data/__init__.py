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

if TYPE_CHECKING:  # the names, for type checkers and editors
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

_EXPORTS: dict[str, tuple[str, str]] = {
    "MOGAZE_FPS": ("hrc_envs.data.mogaze", "MOGAZE_FPS"),
    "MOGAZE_OBJECTS": ("hrc_envs.data.mogaze", "MOGAZE_OBJECTS"),
    "Recording": ("hrc_envs.data.mogaze", "Recording"),
    "Segment": ("hrc_envs.data.mogaze", "Segment"),
    "gaze_directions": ("hrc_envs.data.mogaze", "gaze_directions"),
    "list_recordings": ("hrc_envs.data.mogaze", "list_recordings"),
    "load_recording": ("hrc_envs.data.mogaze", "load_recording"),
    "recording_files": ("hrc_envs.data.mogaze", "recording_files"),
    "write_recording": ("hrc_envs.data.mogaze", "write_recording"),
    "ARM_LINK_LENGTHS": ("hrc_envs.data.toy", "ARM_LINK_LENGTHS"),
    "PlanarArmData": ("hrc_envs.data.toy", "PlanarArmData"),
    "planar_arm_dataset": ("hrc_envs.data.toy", "planar_arm_dataset"),
    "planar_arm_fk": ("hrc_envs.data.toy", "planar_arm_fk"),
    "sinus_dataset": ("hrc_envs.data.toy", "sinus_dataset"),
    "MotionWindows": ("hrc_envs.data.windows", "MotionWindows"),
    "PickPlaceEvent": ("hrc_envs.data.windows", "PickPlaceEvent"),
    "Split": ("hrc_envs.data.windows", "Split"),
    "downsample": ("hrc_envs.data.windows", "downsample"),
    "pick_place_events": ("hrc_envs.data.windows", "pick_place_events"),
    "random_yaw": ("hrc_envs.data.windows", "random_yaw"),
    "sliding_windows": ("hrc_envs.data.windows", "sliding_windows"),
    "split_by_participant": ("hrc_envs.data.windows", "split_by_participant"),
    "to_fps": ("hrc_envs.data.windows", "to_fps"),
}
"""Public name -> (module, attribute): imported on first use, so that importing this package
(the CLI's parsers, ``--help``) does not import torch."""

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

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
