"""Rendering a MoGaze-format recording headless in the kitchen: the avatar, the objects and the gaze ray.

:func:`render_clip` writes an mp4 (H.264 through imageio-ffmpeg); :func:`render_frames` yields the
RGB frames for other uses (a PNG, a notebook). The scene is
:func:`hrc_envs.scene.compose_scene` without Pepper, with the avatar built from the recording's
segment offsets (:meth:`Recording.offsets <hrc_envs.data.mogaze.Recording.offsets>`). Per frame:

- the avatar's qpos block (the 66-vector starting at joint ``human/baseTransX``) is the recorded
  state;
- every item body with a free joint named like a recorded object (``cup_red``, ...) is moved to the
  recorded pose (file quaternion x, y, z, w -> MuJoCo's w, x, y, z); untracked (NaN) poses keep the
  last valid one;
- the static furniture comes from the kitchen description, the chairs placed by the layout valid
  at that frame (:func:`hrc_envs.data.layout.infer_layouts`);
- the gaze ray (:func:`hrc_envs.data.mogaze.gaze_directions`, the default reading) is drawn as a
  thin yellow capsule from the goggles' position to the first scene geom it hits (the avatar is
  ignored) or :data:`GAZE_RAY_LENGTH`, with a small sphere where it hits; frames with confidence
  below :data:`GAZE_MIN_CONFIDENCE` show no ray.

Cameras: the model's fixed cameras (``overview``, ``top``, ``side``) or ``follow``, a free camera
3.2 m from the avatar's base, 25 degrees from above, at a fixed azimuth, that moves with the base.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import NamedTuple

import mujoco
import numpy as np

from hrc_envs.data.mogaze import Recording, gaze_directions
from hrc_envs.data.quality import infer_layouts
from hrc_envs.errors import InvalidInputError, UnknownNameError, check_number
from hrc_envs.files import atomic_write
from hrc_envs.kinematics.human import STATE_DIM
from hrc_envs.scene import HUMAN_PREFIX, LAYOUTS, chair_poses, compose_scene

__all__ = [
    "FOLLOW_CAMERA",
    "GAZE_MIN_CONFIDENCE",
    "GAZE_RAY_LENGTH",
    "Clip",
    "check_frames",
    "clip_frames",
    "render_clip",
    "render_frames",
]

GAZE_RAY_LENGTH = 4.0
"""Longest drawn gaze ray (m), when it hits nothing."""
GAZE_MIN_CONFIDENCE = 0.5
"""Gaze samples below this confidence are not drawn."""
FOLLOW_CAMERA = "follow"
"""Name of the free camera that follows the avatar."""

_RAY_RGBA = np.array([1.0, 0.85, 0.1, 1.0], dtype=np.float32)
_RAY_RADIUS = 0.008  # m
_HIT_RADIUS = 0.03  # m
_SHADOW_SIZE = 1024  # px; the kitchen's 4096 costs 2.5x the time in software (EGL/Mesa) rendering
_SCENE_GROUPS = np.array(
    [1, 1, 0, 1, 1, 1], dtype=np.uint8
)  # geom groups the ray can hit (2 = avatar)


class Clip(NamedTuple):
    """What :func:`render_clip` wrote.

    Attributes:
        path: the mp4 file.
        frames: recording frame index of every video frame, ``[N]``.
        fps: video frame rate (Hz).
        width: image width (px).
        height: image height (px).
    """

    path: Path
    frames: np.ndarray
    fps: float
    width: int
    height: int


def clip_frames(
    recording: Recording, start: int = 0, seconds: float | None = None, fps: float = 30.0
) -> np.ndarray:
    """Recording frames ``[N]`` of a clip of ``seconds`` s from frame ``start`` at ``fps``.

    ``N = max(1, round(seconds * fps))``; frame ``k`` shows recording frame
    ``start + round(k * recording.fps / fps)``. ``seconds=None`` runs to the end.

    Raises:
        InvalidInputError: ``start`` or the clip's end lies outside the recording (the message
            gives the valid range), or a non-positive ``seconds`` / ``fps``.
    """
    frames = recording.num_frames
    last = frames - 1
    valid = f"{recording.name!r} has frames 0..{last} ({recording.duration:.2f} s at {recording.fps:g} Hz)"
    check_number(fps, "fps", "a positive number (Hz)")
    if isinstance(start, bool) or not isinstance(start, int | np.integer):
        raise InvalidInputError(f"start must be an int frame index, got {start!r}")
    if not 0 <= start <= last:
        raise InvalidInputError(f"start frame {start} is outside the recording: {valid}")
    step = recording.fps / fps  # recording frames per video frame
    candidates = np.round(np.arange(int((last - start) / step) + 2) * step)
    most = int(np.count_nonzero(candidates <= last - start))  # video frames that fit
    if seconds is None:
        return start + candidates[:most].astype(np.int64)
    if not (isinstance(seconds, int | float) and math.isfinite(seconds) and seconds > 0):
        raise InvalidInputError(f"seconds must be a positive number, got {seconds!r}")
    count = max(1, round(seconds * fps))
    index = start + np.round(np.arange(count) * step).astype(np.int64)
    if count > most:
        raise InvalidInputError(
            f"frames {start}..{int(index[-1])} ({seconds:g} s from frame {start}) run past the end "
            f"of the recording: {valid}; from frame {start} at most {most / fps:.2f} s remain"
        )
    return index


def check_frames(recording: Recording, frames: Sequence[int] | np.ndarray) -> np.ndarray:
    """``frames`` as an int array, or an error naming the valid range."""
    index = np.asarray(frames)
    if index.ndim != 1 or len(index) == 0 or index.dtype.kind not in "iu":
        raise InvalidInputError(f"frames must be a non-empty 1-D sequence of ints, got {frames!r}")
    bad = (index < 0) | (index >= recording.num_frames)
    if bad.any():
        raise InvalidInputError(
            f"frame {int(index[bad][0])} is outside the recording: {recording.name!r} has frames "
            f"0..{recording.num_frames - 1}"
        )
    return index.astype(np.int64)


class _Player:
    """Poses a composed scene at recording frames and renders them."""

    def __init__(
        self, recording: Recording, camera: str, width: int, height: int, gaze: bool
    ) -> None:
        for name, value in (("width", width), ("height", height)):
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 16:
                raise InvalidInputError(f"{name} must be an int >= 16 (px), got {value!r}")
        self.recording = recording
        self.layouts = infer_layouts(recording)
        self.scene = compose_scene(
            LAYOUTS[int(self.layouts[0])], robot=False, human_offsets=recording.offsets()
        )
        model = self.scene.model
        model.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)  # we pose every body
        model.vis.quality.shadowsize = _SHADOW_SIZE
        model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), int(width))
        model.vis.global_.offheight = max(int(model.vis.global_.offheight), int(height))
        self.model = model
        self.data = self.scene.home_data()
        self.human_adr = int(model.jnt_qposadr[model.joint(HUMAN_PREFIX + "baseTransX").id])
        self.items: dict[str, int] = {}
        for name in recording.objects:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid >= 0 and model.jnt_type[jid] == mujoco.mjtJoint.mjJNT_FREE:
                self.items[name] = int(model.jnt_qposadr[jid])
        self.chairs = {
            name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
            for name in chair_poses(LAYOUTS[0])
        }
        self.camera = self._camera(camera)
        self.width, self.height = int(width), int(height)
        self.gaze: np.ndarray | None = None
        if gaze and recording.gaze is not None and "goggles" in recording.objects:
            self.gaze = gaze_directions(recording)
            self.confidence = recording.gaze[:, -1]
            self.origin = recording.objects["goggles"][:, :3]

    def _camera(self, camera: str) -> int | mujoco.MjvCamera:
        if camera == FOLLOW_CAMERA:
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            cam.distance, cam.azimuth, cam.elevation = 3.2, 135.0, -25.0
            return cam
        cam_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam_id < 0:
            names = [self.model.camera(i).name for i in range(self.model.ncam)]
            raise UnknownNameError(
                f"unknown camera {camera!r}; valid cameras: {', '.join([*names, FOLLOW_CAMERA])}"
            )
        return cam_id

    def pose(self, frame: int) -> None:
        """Set the scene to recording ``frame`` (qpos, chairs) and run the kinematics."""
        model, data, rec = self.model, self.data, self.recording
        data.qpos[self.human_adr : self.human_adr + STATE_DIM] = rec.human[frame]
        for name, adr in self.items.items():
            pose = rec.objects[name][frame]
            if np.all(np.isfinite(pose)) and np.linalg.norm(pose[3:7]) > 0:
                data.qpos[adr : adr + 3] = pose[:3]
                quat = pose[[6, 3, 4, 5]]
                data.qpos[adr + 3 : adr + 7] = quat / np.linalg.norm(quat)
        for name, pose in chair_poses(LAYOUTS[int(self.layouts[frame])]).items():
            body = self.chairs[name]
            if body >= 0:
                model.body_pos[body] = (pose.x, pose.y, 0.0)
                model.body_quat[body] = (math.cos(pose.yaw / 2), 0.0, 0.0, math.sin(pose.yaw / 2))
        data.qvel[:] = 0.0
        mujoco.mj_forward(model, data)
        if isinstance(self.camera, mujoco.MjvCamera):
            self.camera.lookat[:] = (rec.human[frame, 0], rec.human[frame, 1], 0.9)

    def add_gaze(self, scene: mujoco.MjvScene, frame: int) -> None:
        """Append the gaze ray of ``frame`` (and its hit marker) to ``scene`` as user geoms."""
        if self.gaze is None or scene.ngeom + 2 > scene.maxgeom:
            return
        direction, origin = self.gaze[frame], self.origin[frame]
        if not (
            self.confidence[frame] >= GAZE_MIN_CONFIDENCE
            and np.all(np.isfinite(direction))
            and np.all(np.isfinite(origin))
        ):
            return
        geomid = np.array([-1], dtype=np.int32)
        distance = mujoco.mj_ray(
            self.model, self.data, origin, direction, _SCENE_GROUPS, 1, -1, geomid
        )
        hit = 0 < distance < GAZE_RAY_LENGTH
        end = origin + direction * (distance if hit else GAZE_RAY_LENGTH)
        ray = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            ray,
            mujoco.mjtGeom.mjGEOM_CAPSULE,
            np.zeros(3),
            np.zeros(3),
            np.eye(3).ravel(),
            _RAY_RGBA,
        )
        mujoco.mjv_connector(ray, mujoco.mjtGeom.mjGEOM_CAPSULE, _RAY_RADIUS, origin, end)
        scene.ngeom += 1
        if hit:
            mujoco.mjv_initGeom(
                scene.geoms[scene.ngeom],
                mujoco.mjtGeom.mjGEOM_SPHERE,
                np.array([_HIT_RADIUS, 0.0, 0.0]),
                end,
                np.eye(3).ravel(),
                _RAY_RGBA,
            )
            scene.ngeom += 1


def render_frames(
    recording: Recording,
    frames: Sequence[int] | np.ndarray,
    *,
    camera: str = "overview",
    width: int = 640,
    height: int = 480,
    gaze: bool = True,
) -> Iterator[np.ndarray]:
    """Yield ``[height, width, 3]`` uint8 RGB images of ``recording`` at ``frames``.

    Args:
        recording: any MoGaze-format recording.
        frames: recording frame indices (each within ``0 .. num_frames - 1``).
        camera: ``overview``, ``top``, ``side`` or ``follow``.
        width: image width (px).
        height: image height (px).
        gaze: draw the gaze ray (when the recording has gaze and goggles).

    Raises:
        InvalidInputError: a frame outside the recording, bad sizes. UnknownNameError: camera.
    """
    from hrc_envs.render import _check_backend

    index = check_frames(recording, frames)
    player = _Player(recording, camera, width, height, gaze)
    _check_backend()
    with mujoco.Renderer(player.model, height=player.height, width=player.width) as renderer:
        for frame in index:
            player.pose(int(frame))
            renderer.update_scene(player.data, camera=player.camera)
            player.add_gaze(renderer.scene, int(frame))
            yield renderer.render().copy()


def render_clip(
    recording: Recording,
    out: str | os.PathLike[str],
    *,
    start: int = 0,
    seconds: float | None = None,
    camera: str = "overview",
    fps: float = 30.0,
    width: int = 640,
    height: int = 480,
    gaze: bool = True,
    snapshot: str | os.PathLike[str] | None = None,
) -> Clip:
    """Render ``seconds`` s of ``recording`` from frame ``start`` to an mp4 at ``out``.

    The video is written to a temporary file next to ``out`` and moved into place when complete,
    so a failure leaves no broken file. ``snapshot``: also write the first frame as a PNG there.
    Width and height must be even (H.264, yuv420p). Other arguments: :func:`clip_frames`,
    :func:`render_frames`.

    Returns:
        :class:`Clip` ``(path, frames, fps, width, height)``.
    """
    import imageio.v2 as imageio

    index = clip_frames(recording, start, seconds, fps)
    if width % 2 or height % 2:
        raise InvalidInputError(
            f"width and height must be even for H.264 video, got {width}x{height}"
        )
    out = Path(out)

    def write(tmp: Path) -> None:
        writer = imageio.get_writer(
            tmp,
            format="FFMPEG",
            mode="I",
            fps=fps,
            codec="libx264",
            pixelformat="yuv420p",
            macro_block_size=2,
            ffmpeg_log_level="error",
        )
        with writer:
            for k, image in enumerate(
                render_frames(
                    recording, index, camera=camera, width=width, height=height, gaze=gaze
                )
            ):
                if k == 0 and snapshot is not None:
                    from hrc_envs.render import save_png

                    Path(snapshot).parent.mkdir(parents=True, exist_ok=True)
                    save_png(image, snapshot)
                writer.append_data(image)

    atomic_write(out, write)
    return Clip(out, index, float(fps), int(width), int(height))
