"""Task-scene composition: the kitchen with Pepper and the human avatar, for a chair layout and a body size.

The three models are separate MJCF files (``assets/mjcf/{kitchen,pepper,human}``); a task scene is
composed from them with :class:`mujoco.MjSpec` so that the layout, the participant's segment lengths
and the start poses are arguments, not copies of XML. Attached models are prefixed: every name of
Pepper's model appears as ``pepper/<name>`` (``pepper/RShoulderPitch``, ``pepper/r_palm``) and every
name of the avatar as ``human/<name>`` (``human/rWrist``, ``human/baseTransX``); the kitchen's names
stay as they are (``table``, ``cup_red``).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from hrc_envs.assets.human import human_mjcf
from hrc_envs.assets.paths import PEPPER_XML, mjcf_dir
from hrc_envs.errors import InvalidInputError, UnknownNameError
from hrc_envs.kinematics.human import DEFAULT_OFFSETS, STATE_DIM, standing_state
from hrc_envs.scene.mjcf import apply_layout, kitchen_mjcf

__all__ = [
    "HUMAN_PREFIX",
    "ROBOT_PREFIX",
    "Scene",
    "compose_scene",
]

ROBOT_PREFIX = "pepper/"
HUMAN_PREFIX = "human/"

DEFAULT_ROBOT_POSE = (0.75, 1.25, np.pi)
"""Pepper's default base pose (x [m], y [m], yaw [rad]): north of the table, facing -x."""
DEFAULT_HUMAN_POSE = (-0.45, 1.25, np.pi / 2)
"""The avatar's default base pose (x [m], y [m], heading yaw [rad]): facing Pepper (+x)."""


@dataclass(frozen=True)
class Scene:
    """A compiled task scene and the facts a user of it needs.

    Attributes:
        model: the compiled :class:`mujoco.MjModel`; its ``home`` keyframe holds the start state.
        layout: the chair layout name.
        human_offsets: ``[21, 3]`` segment vectors (m) the avatar was built with, or None without one.
        has_robot: whether Pepper is in the scene.
    """

    model: mujoco.MjModel
    layout: str
    human_offsets: np.ndarray | None
    has_robot: bool

    def home_data(self) -> mujoco.MjData:
        """A fresh :class:`mujoco.MjData` at the ``home`` keyframe, forward kinematics computed."""
        data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, data, self.model.key("home").id)
        mujoco.mj_forward(self.model, data)
        return data


@functools.lru_cache(maxsize=1)
def _pepper_home() -> tuple[dict[str, float], dict[str, tuple[np.ndarray, np.ndarray]]]:
    """Pepper's ``home`` keyframe: each joint's angle, and each body's pose in its parent's frame
    (position, quaternion) at that keyframe."""
    model = mujoco.MjModel.from_xml_path(str(mjcf_dir() / PEPPER_XML))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_kinematics(model, data)
    angles = {
        model.joint(j).name: float(data.qpos[model.jnt_qposadr[j]]) for j in range(model.njnt)
    }
    frames: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    inverse, pos, quat = np.zeros(4), np.zeros(3), np.zeros(4)
    for b in range(1, model.nbody):
        parent = model.body_parentid[b]
        mujoco.mju_negQuat(inverse, data.xquat[parent])
        mujoco.mju_rotVecQuat(pos, data.xpos[b] - data.xpos[parent], inverse)
        mujoco.mju_mulQuat(quat, inverse, data.xquat[b])
        frames[model.body(b).name] = (pos.copy(), quat.copy())
    return angles, frames


def _pepper_spec(fixed_joints: Sequence[str] = ()) -> mujoco.MjSpec:
    """Pepper's model; each joint in ``fixed_joints`` is removed with its actuators and its body
    welded to its parent at the ``home`` keyframe's angle."""
    spec = mujoco.MjSpec.from_file(str(mjcf_dir() / PEPPER_XML))
    if not fixed_joints:
        return spec
    angles, frames = _pepper_home()
    for name in fixed_joints:
        if name not in angles:
            raise UnknownNameError(
                f"unknown Pepper joint {name!r}; valid: {', '.join(sorted(angles))}"
            )
        joint = spec.joint(name)
        body = joint.parent
        body.pos, body.quat = frames[body.name]
        body.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT
        for actuator in [a for a in spec.actuators if a.target == name]:
            spec.delete(actuator)
        spec.delete(joint)
    for key in list(spec.keys):  # its qpos no longer fits; compose_scene writes its own
        spec.delete(key)
    return spec


def _check_pose(pose: Sequence[float], what: str) -> tuple[float, float, float]:
    values = np.asarray(pose, dtype=float)
    if values.shape != (3,) or not np.all(np.isfinite(values)):
        raise InvalidInputError(
            f"{what} must be three finite numbers (x [m], y [m], yaw [rad]), got {pose!r}"
        )
    return float(values[0]), float(values[1]), float(values[2])


def compose_scene(
    layout: str = "apart",
    *,
    robot: bool = True,
    human: bool = True,
    human_offsets: np.ndarray | None = None,
    robot_pose: Sequence[float] = DEFAULT_ROBOT_POSE,
    human_pose: Sequence[float] = DEFAULT_HUMAN_POSE,
    robot_fixed_joints: Sequence[str] = (),
) -> Scene:
    """Compose and compile the kitchen with (optionally) Pepper and the human avatar.

    Args:
        layout: chair layout, one of :data:`hrc_envs.scene.LAYOUTS` (``apart``, ``together``, ``side``).
        robot: include Pepper (names prefixed ``pepper/``).
        human: include the avatar (names prefixed ``human/``); its qpos block is the MoGaze 66-vector.
        human_offsets: ``[21, 3]`` segment vectors (m) of the participant; default: the typical one.
        robot_pose: Pepper's start base pose (x [m], y [m], yaw [rad]) in the ``home`` keyframe.
        human_pose: the avatar's start (x [m], y [m], baseRotZ [rad]) in the ``home`` keyframe
            (baseRotZ = 0 faces -y; +pi/2 faces +x).
        robot_fixed_joints: Pepper joints to weld at their ``home`` angle (removed with their
            actuators): the environments fix the joints no task moves (:data:`hrc_envs.envs.world.UNTASKED_JOINTS`),
            which makes each physics step about a fifth cheaper.

    Returns:
        A :class:`Scene` whose model has a ``home`` keyframe with items resting at their start poses.

    Raises:
        UnknownNameError: unknown layout. InvalidInputError: malformed poses or offsets.
    """
    robot_xyyaw = _check_pose(robot_pose, "robot_pose")
    human_xyyaw = _check_pose(human_pose, "human_pose")
    spec = mujoco.MjSpec.from_string(kitchen_mjcf(layout))
    apply_layout(spec, layout)
    spec.modelname = f"hrc_kitchen_{layout}"

    offsets = None
    if human:
        human_spec = mujoco.MjSpec.from_string(human_mjcf(human_offsets))
        offsets = np.array(DEFAULT_OFFSETS if human_offsets is None else human_offsets, dtype=float)
        base = spec.worldbody.add_frame().attach_body(human_spec.body("base"), HUMAN_PREFIX, "")
        # its pose is written from outside every step
        base.sleep = mujoco.mjtSleepPolicy.mjSLEEP_NEVER
    if robot:
        pepper = _pepper_spec(robot_fixed_joints)
        spec.worldbody.add_frame().attach_body(pepper.body("base_link"), ROBOT_PREFIX, "")
    # Resting items fall asleep (MuJoCo islands): a scene of ten resting items then steps ~5x faster.
    spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    for key in list(spec.keys):
        spec.delete(key)
    spec.add_key(name="home")  # compiled as qpos0; filled in below (one compile, not two)
    model = spec.compile()

    qpos = model.key_qpos[0]
    if robot:
        angles, _ = _pepper_home()
        for name, angle in angles.items():
            if name not in robot_fixed_joints:
                qpos[model.jnt_qposadr[model.joint(ROBOT_PREFIX + name).id]] = angle
        for name, value in zip(("base_x", "base_y", "base_yaw"), robot_xyyaw, strict=True):
            qpos[model.jnt_qposadr[model.joint(ROBOT_PREFIX + name).id]] = value
    if human:
        start = model.jnt_qposadr[model.joint(HUMAN_PREFIX + "baseTransX").id]
        qpos[start : start + STATE_DIM] = standing_state(*human_xyyaw, offsets=offsets)
    return Scene(model=model, layout=layout, human_offsets=offsets, has_robot=robot)
