"""Rendering of an environment's world: headless RGB frames (EGL) and MuJoCo's interactive viewer.

``import hrc_envs`` selects MuJoCo's EGL backend when no display is set, so ``rgb_array`` works on
servers; the viewer (``render_mode="human"``) needs a display and says so when there is none.

Frames can carry *ghosts* (:class:`Ghosts`): translucent capsules and spheres added to MuJoCo's
``MjvScene`` after ``mjv_updateScene``, so they are drawn but are no part of the model (no physics,
no contacts). :func:`plan_ghosts` turns a planner's plan (the predicted human ``[T, 66]`` and the
robot's planned states ``[T, 8]``) into a few future human skeletons and the robot's base and palm
paths, as the thesis's figures show them.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from hrc_envs.errors import HrcEnvsError, InvalidInputError

__all__ = [
    "HUMAN_GHOST_RGBA",
    "ROBOT_GHOST_RGBA",
    "Ghosts",
    "WorldRenderer",
    "has_display",
    "plan_ghosts",
    "render_modes",
]

HUMAN_GHOST_RGBA = (0.25, 0.55, 1.0, 0.3)
"""Colour of the predicted human's ghost skeletons (RGBA)."""
ROBOT_GHOST_RGBA = (1.0, 0.55, 0.1, 0.35)
"""Colour of the robot plan's ghosts (base and palm paths, RGBA)."""


def _rows(values: Any, width: int, name: str) -> np.ndarray:
    a = np.asarray(values, dtype=np.float64)
    if a.size == 0:
        return np.zeros((0, width))
    if a.ndim != 2 or a.shape[1] != width or not np.all(np.isfinite(a)):
        raise InvalidInputError(f"Ghosts.{name} must be finite [N, {width}], got shape {a.shape}")
    return a


@dataclass(frozen=True, eq=False)
class Ghosts:
    """Translucent primitives to draw over a frame (world frame, m).

    Attributes:
        capsules: ``[N, 6]`` segment end points (from x, y, z, to x, y, z).
        capsule_radius: ``[N]`` radii.
        capsule_rgba: ``[N, 4]`` colours (alpha < 1: translucent).
        spheres: ``[M, 3]`` centres.
        sphere_radius: ``[M]`` radii.
        sphere_rgba: ``[M, 4]`` colours.
    """

    capsules: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    capsule_radius: np.ndarray = field(default_factory=lambda: np.zeros(0))
    capsule_rgba: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    spheres: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    sphere_radius: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sphere_rgba: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))

    def __post_init__(self) -> None:
        for name, width in (
            ("capsules", 6),
            ("capsule_rgba", 4),
            ("spheres", 3),
            ("sphere_rgba", 4),
        ):
            object.__setattr__(self, name, _rows(getattr(self, name), width, name))
        for name, rows in (("capsule_radius", "capsules"), ("sphere_radius", "spheres")):
            r = np.asarray(getattr(self, name), dtype=np.float64).reshape(-1)
            if r.shape != (len(getattr(self, rows)),) or not np.all(r > 0):
                raise InvalidInputError(
                    f"Ghosts.{name} must be {len(getattr(self, rows))} positive radii (one per "
                    f"row of {rows}), got shape {r.shape}"
                )
            object.__setattr__(self, name, r)
        for colour, rows in (("capsule_rgba", "capsules"), ("sphere_rgba", "spheres")):
            if len(getattr(self, colour)) != len(getattr(self, rows)):
                raise InvalidInputError(f"Ghosts.{colour} needs one row per row of {rows}")

    @property
    def count(self) -> int:
        """Number of geoms drawn."""
        return len(self.capsules) + len(self.spheres)

    def __add__(self, other: Ghosts) -> Ghosts:
        return Ghosts(
            np.concatenate([self.capsules, other.capsules]),
            np.concatenate([self.capsule_radius, other.capsule_radius]),
            np.concatenate([self.capsule_rgba, other.capsule_rgba]),
            np.concatenate([self.spheres, other.spheres]),
            np.concatenate([self.sphere_radius, other.sphere_radius]),
            np.concatenate([self.sphere_rgba, other.sphere_rgba]),
        )


def add_ghosts(scene: mujoco.MjvScene, ghosts: Ghosts) -> int:
    """Append ``ghosts`` to ``scene`` (after ``mjv_updateScene``); returns how many fitted.

    Geoms beyond the scene's ``maxgeom`` are left out.
    """
    eye = np.eye(3).reshape(-1)
    added = 0
    for i in range(len(ghosts.capsules)):
        if scene.ngeom >= scene.maxgeom:
            return added
        a, b = ghosts.capsules[i, :3], ghosts.capsules[i, 3:]
        if float(np.linalg.norm(b - a)) < 1e-6:
            continue
        geom = scene.geoms[scene.ngeom]
        rgba = ghosts.capsule_rgba[i].astype(np.float32)
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), a, eye, rgba)
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, ghosts.capsule_radius[i], a, b)
        scene.ngeom += 1
        added += 1
    for i in range(len(ghosts.spheres)):
        if scene.ngeom >= scene.maxgeom:
            return added
        geom = scene.geoms[scene.ngeom]
        size = np.array([ghosts.sphere_radius[i], 0.0, 0.0])
        rgba = ghosts.sphere_rgba[i].astype(np.float32)
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_SPHERE, size, ghosts.spheres[i], eye, rgba)
        scene.ngeom += 1
        added += 1
    return added


@functools.lru_cache(maxsize=1)
def _pepper() -> Any:
    from hrc_envs.kinematics.pepper import PepperKinematics

    return PepperKinematics()


def plan_ghosts(
    human: np.ndarray | None,
    robot: np.ndarray | None,
    *,
    human_offsets: np.ndarray | None = None,
    first: int = 0,
    every: int = 8,
    human_rgba: tuple[float, float, float, float] = HUMAN_GHOST_RGBA,
    robot_rgba: tuple[float, float, float, float] = ROBOT_GHOST_RGBA,
    bone_radius: float = 0.025,
) -> Ghosts:
    """Ghosts of a plan from row ``first`` on: human skeletons and the robot's paths.

    Args:
        human: ``[T, 66]`` planned/predicted human states (m, rad), or None.
        robot: ``[T, 8]`` planned Pepper states (x, y, yaw, five arm joints), or None.
        human_offsets: ``[21, 3]`` the participant's segment vectors (None: default body).
        first: the first plan row still in the future (earlier rows are not drawn).
        every: draw every ``every``-th future human pose, and always the plan's last one.
        human_rgba, robot_rgba: colours (alpha ~0.3: translucent).
        bone_radius: capsule radius of the human's bones (m).

    Returns:
        :class:`Ghosts`: one capsule per bone of each drawn human pose, the robot's base path as
        small spheres on the floor and its right-palm path as spheres joined by thin capsules.
    """
    import torch

    from hrc_envs.kinematics.human import PARENTS, HumanKinematics

    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise InvalidInputError(f"every must be an int >= 1 (plan rows), got {every!r}")
    out = Ghosts()
    if human is not None and len(human) > first:
        states = np.asarray(human, dtype=np.float64)
        rows = list(range(first, len(states), every))
        if rows[-1] != len(states) - 1:
            rows.append(len(states) - 1)
        fk = HumanKinematics(human_offsets, validate=False)
        with torch.no_grad():
            joints = fk.forward(torch.as_tensor(states[rows])).positions.numpy()  # [K, 21, 3]
        bones = [(p, j) for j, p in enumerate(PARENTS) if p >= 0]
        segments = np.array([[*pose[p], *pose[j]] for pose in joints for p, j in bones])
        fade = np.repeat(np.linspace(1.0, 0.6, len(rows)), len(bones))
        rgba = np.tile(np.asarray(human_rgba, dtype=float), (len(segments), 1))
        rgba[:, 3] *= fade
        out = out + Ghosts(segments, np.full(len(segments), bone_radius), rgba)
    if robot is not None and len(robot) > first:
        states = np.asarray(robot, dtype=np.float64)[first:]
        with torch.no_grad():
            palms = (
                _pepper()
                .right_palm(torch.as_tensor(states[:, :3]), torch.as_tensor(states[:, 3:]))
                .numpy()
            )
        base = np.column_stack([states[:, :2], np.full(len(states), 0.02)])
        colour = np.asarray(robot_rgba, dtype=float)
        path = np.concatenate([palms[:-1], palms[1:]], axis=1) if len(palms) > 1 else None
        spheres = np.concatenate([base, palms[::2], palms[-1:]])
        radius = np.concatenate([np.full(len(base), 0.03), np.full(len(palms[::2]), 0.02), [0.035]])
        out = out + Ghosts(
            np.zeros((0, 6)) if path is None else path,
            np.full(0 if path is None else len(path), 0.006),
            np.tile(colour, (0 if path is None else len(path), 1)),
            spheres,
            radius,
            np.tile(colour, (len(spheres), 1)),
        )
    return out


def has_display() -> bool:
    """Whether a display is set (``DISPLAY`` or ``WAYLAND_DISPLAY``)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def render_modes() -> list[str]:
    """The render modes that work here (an env's ``metadata["render_modes"]``): ``rgb_array``
    always, ``human`` (MuJoCo's viewer) where a display is set, so that Gymnasium's and
    PettingZoo's checkers pass on a headless machine."""
    return ["rgb_array", "human"] if has_display() else ["rgb_array"]


class WorldRenderer:
    """Renders a world's ``(model, data)``; keeps one renderer and one viewer per model.

    Args:
        width, height: RGB frame size in pixels.
    """

    def __init__(self, width: int, height: int) -> None:
        self.width, self.height = int(width), int(height)
        self._renderer: mujoco.Renderer | None = None
        self._renderer_model: mujoco.MjModel | None = None
        self._viewer: Any = None
        self._viewer_model: mujoco.MjModel | None = None

    def rgb(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        camera: str,
        ghosts: Ghosts | None = None,
    ) -> np.ndarray:
        """An RGB frame ``[height, width, 3]`` uint8 from the named camera, with optional
        translucent :class:`Ghosts` drawn into the scene."""
        if self._renderer is None or self._renderer_model is not model:
            self._close_renderer()
            try:
                self._renderer = mujoco.Renderer(model, height=self.height, width=self.width)
            except Exception as exc:  # GL context creation: no EGL, GLFW without display ...
                raise HrcEnvsError(
                    f"could not create a MuJoCo renderer ({exc}); headless rendering needs EGL: "
                    "export MUJOCO_GL=egl before importing mujoco (import hrc_envs first does it) "
                    "and install libegl1"
                ) from exc
            self._renderer_model = model
        self._renderer.update_scene(data, camera=camera)
        if ghosts is not None:
            if not isinstance(ghosts, Ghosts):
                raise InvalidInputError(
                    f"ghosts must be a Ghosts or None, got {type(ghosts).__name__}"
                )
            add_ghosts(self._renderer.scene, ghosts)
        return self._renderer.render()

    def show(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Open (once per model) or refresh MuJoCo's passive viewer on ``(model, data)``."""
        if not has_display():
            raise HrcEnvsError(
                "render_mode='human' opens MuJoCo's viewer, which needs a display, and none is "
                "set (DISPLAY / WAYLAND_DISPLAY); use render_mode='rgb_array' to render headless"
            )
        if self._viewer is None or self._viewer_model is not model:
            if self._viewer is not None:
                self._viewer.close()
            import mujoco.viewer

            self._viewer = mujoco.viewer.launch_passive(model, data)
            self._viewer_model = model
        if self._viewer.is_running():
            self._viewer.sync()

    def close(self) -> None:
        """Release the renderer and close the viewer."""
        self._close_renderer()
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
            self._viewer_model = None

    def _close_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
            self._renderer_model = None
