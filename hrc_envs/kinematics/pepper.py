"""Pepper's forward kinematics and the planner's velocity model f^R, in torch.

Batched and differentiable. One source of truth: every number of the kinematic chain (body offsets
and orientations, joint axes, joint ranges) and every limit (arm joint velocity limits, base speed
and yaw-rate limits) is read from the compiled MuJoCo model of ``assets/mjcf/pepper/pepper.xml`` (or
from a scene the robot was composed into), never retyped here. The forward kinematics replays
MuJoCo's own rule (``mj_kinematics``): a body's frame is its parent's frame, then the body offset
``body_pos``/``body_quat``, then its joints in order (slides translate along their axis, hinges
rotate about their axis through their anchor), so it reproduces ``data.xpos``/``data.site_xpos`` to
floating-point precision.

Robot state and controls follow the thesis's velocity model (section 5.5), see
``shared/specs/pepper.md`` and :func:`pepper_dynamics`:

- state ``[..., 8]``: base x (m), base y (m), base yaw (rad), then the five right-arm joints of
  :data:`ARM_JOINTS` (rad);
- control ``[..., 7]``: forward speed v (m/s, along the robot's heading), yaw rate omega (rad/s),
  then the five right-arm joint velocities (rad/s).

Joints that are not part of the state (``KneePitch``, ``HipPitch``, ``HipRoll``, head, left arm,
hands) stay at their values in the model's ``home`` keyframe (legs straight, head level, left arm
hanging, hands closed); :meth:`PepperKinematics.forward_joints` takes a full joint vector instead.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import mujoco
import numpy as np
import torch
from torch import Tensor

from hrc_envs.conventions import DT, ROBOT_CONTROL_DIM, ROBOT_STATE_DIM
from hrc_envs.errors import InvalidInputError, UnknownNameError

__all__ = [
    "ARM_JOINTS",
    "BASE_JOINTS",
    "CONTROL_DIM",
    "STATE_DIM",
    "DynamicsLinearization",
    "FramesLinearization",
    "PepperFrames",
    "PepperKinematics",
    "pepper_dynamics",
    "rollout_dynamics",
]

ARM_JOINTS: tuple[str, ...] = (
    "RShoulderPitch",
    "RShoulderRoll",
    "RElbowYaw",
    "RElbowRoll",
    "RWristYaw",
)
"""The right-arm joints the planner moves, in state order (state columns 3..7)."""

BASE_JOINTS: tuple[str, ...] = ("base_x", "base_y", "base_yaw")
"""The planar base joints: world x slide (m), world y slide (m), yaw hinge about world z (rad)."""

STATE_DIM = ROBOT_STATE_DIM
"""Length of the robot state (x, y, yaw, 5 arm joints)."""

CONTROL_DIM = ROBOT_CONTROL_DIM
"""Length of the robot control (forward speed, yaw rate, 5 arm joint velocities)."""

_ROOT_BODY = "base_link"
_HINGE, _SLIDE = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)


class PepperFrames(NamedTuple):
    """World poses of Pepper's frames, the result of :meth:`PepperKinematics.forward`.

    Attributes:
        names: frame names (bodies of the model, then its sites), without any scene prefix.
        positions: ``[..., F, 3]`` world positions in m, ``F = len(names)``.
        rotations: ``[..., F, 3, 3]`` world rotation matrices (columns: the frame's axes in the
            world).
    """

    names: tuple[str, ...]
    positions: Tensor
    rotations: Tensor

    def _index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise UnknownNameError(
                f"frame {name!r} was not computed; available frames: {', '.join(self.names)}"
            ) from None

    def position(self, name: str) -> Tensor:
        """World position ``[..., 3]`` (m) of the frame ``name``."""
        return self.positions[..., self._index(name), :]

    def rotation(self, name: str) -> Tensor:
        """World rotation matrix ``[..., 3, 3]`` of the frame ``name``."""
        return self.rotations[..., self._index(name), :, :]

    def as_dict(self) -> dict[str, Tensor]:
        """``{name: position [..., 3]}`` for every frame."""
        return {name: self.positions[..., i, :] for i, name in enumerate(self.names)}


class _Step(NamedTuple):
    """One body of the chain: parent slot, constant offset, then its joints."""

    parent: int  # slot of the parent body in the evaluation order, -1 = a fixed world pose
    pos: np.ndarray  # [3] body_pos (or the world position of the parent when parent == -1)
    rot: np.ndarray  # [3, 3] body rotation (likewise)
    # per joint of the body, in order: (joint column, joint type, axis [3], anchor [3])
    joints: tuple[tuple[int, int, np.ndarray, np.ndarray], ...]


def _check_last_dim(x: Tensor, size: int, name: str, extra: str = "") -> None:
    if not isinstance(x, Tensor):
        raise InvalidInputError(f"{name} must be a torch.Tensor, got {type(x).__name__}")
    if not torch.is_floating_point(x):
        raise InvalidInputError(f"{name} must be a floating-point tensor, got dtype {x.dtype}")
    if x.ndim < 1 or x.shape[-1] != size:
        raise InvalidInputError(
            f"{name} must have shape [..., {size}]{extra}, got {tuple(x.shape)}"
        )


def _broadcast(a: Tensor, b: Tensor, names: str) -> tuple[int, ...]:
    try:
        return tuple(torch.broadcast_shapes(a.shape[:-1], b.shape[:-1]))
    except RuntimeError:
        raise InvalidInputError(
            f"the batch shapes of {names} do not broadcast: {tuple(a.shape[:-1])} and "
            f"{tuple(b.shape[:-1])}"
        ) from None


def _check_dt(dt: float) -> float:
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not np.isfinite(dt) or dt <= 0:
        raise InvalidInputError(f"dt must be a positive finite number of seconds, got {dt!r}")
    return float(dt)


def _skew(axis: np.ndarray) -> np.ndarray:
    x, y, z = axis
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _quat_to_mat(quat: np.ndarray) -> np.ndarray:
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=float))
    return mat.reshape(3, 3)


class PepperKinematics:
    """Batched, differentiable forward kinematics of Pepper, built from a compiled MuJoCo model.

    Args:
        model: a compiled model that contains the robot (``pepper.xml`` alone or a composed scene);
            ``None`` loads the shipped ``pepper.xml``.
        prefix: the name prefix the robot carries in ``model`` (e.g. ``"pepper/"`` in composed task
            scenes); every name of this class's API is given without it.

    The joint values not given to :meth:`forward` come from the model's ``home`` keyframe (or from
    ``qpos0`` if the model has none). Inputs may be float32 or float64 on any device; outputs follow
    the input's dtype and device, and gradients flow through every output.

    Raises:
        UnknownNameError: the model has no ``{prefix}base_link`` body or lacks a joint of the API.
        InvalidInputError: the robot uses a joint type the chain does not support (ball, free).
    """

    def __init__(self, model: mujoco.MjModel | None = None, *, prefix: str = "") -> None:
        if model is None:
            from hrc_envs.assets.paths import PEPPER_XML, mjcf_dir

            model = mujoco.MjModel.from_xml_path(str(mjcf_dir() / PEPPER_XML))
        self.prefix = prefix
        root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, prefix + _ROOT_BODY)
        if root < 0:
            bodies = [model.body(i).name for i in range(1, min(model.nbody, 12))]
            raise UnknownNameError(
                f"model has no body {prefix + _ROOT_BODY!r} (prefix={prefix!r}); first bodies: "
                f"{', '.join(bodies)}"
            )
        bodies = [b for b in range(model.nbody) if self._in_subtree(model, b, root)]
        body_names = [self._strip(model.body(b).name, "body") for b in bodies]

        joints = [j for j in range(model.njnt) if model.jnt_bodyid[j] in set(bodies)]
        for j in joints:
            if int(model.jnt_type[j]) not in (_HINGE, _SLIDE):
                raise InvalidInputError(
                    f"joint {model.joint(j).name!r} has type "
                    f"{mujoco.mjtJoint(model.jnt_type[j]).name};"
                    " the Pepper chain supports hinge and slide joints only"
                )
        self.joint_names: tuple[str, ...] = tuple(
            self._strip(model.joint(j).name, "joint") for j in joints
        )
        """All robot joints in model order (the layout of :meth:`forward_joints`)."""
        for name in (*BASE_JOINTS, *ARM_JOINTS):
            if name not in self.joint_names:
                raise UnknownNameError(
                    f"model has no joint {prefix + name!r}; robot joints: "
                    f"{', '.join(self.joint_names)}"
                )
        column = {j: i for i, j in enumerate(joints)}
        qposadr = np.array([model.jnt_qposadr[j] for j in joints])
        self._qpos0 = model.qpos0[qposadr].copy()
        key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
        home = model.key_qpos[key][qposadr] if key >= 0 else self._qpos0
        self._home = np.array(home, dtype=float)

        # The chain: one step per robot body, parents first (MuJoCo orders bodies that way).
        slot = {b: i for i, b in enumerate(bodies)}
        steps: list[_Step] = []
        for b in bodies:
            parent = int(model.body_parentid[b])
            if b == root:
                # the root hangs from a static body outside the robot: start from that pose
                p_pos, p_rot = np.zeros(3), np.eye(3)
                if parent != 0:
                    data = mujoco.MjData(model)
                    mujoco.mj_kinematics(model, data)
                    p_pos, p_rot = data.xpos[parent].copy(), data.xmat[parent].reshape(3, 3).copy()
                pos = p_pos + p_rot @ model.body_pos[b]
                rot = p_rot @ _quat_to_mat(model.body_quat[b])
                parent_slot = -1
            else:
                pos, rot = model.body_pos[b].copy(), _quat_to_mat(model.body_quat[b])
                parent_slot = slot[parent]
            body_joints = tuple(
                (
                    column[j],
                    int(model.jnt_type[j]),
                    model.jnt_axis[j].copy(),
                    model.jnt_pos[j].copy(),
                )
                for j in joints
                if model.jnt_bodyid[j] == b
            )
            steps.append(_Step(parent_slot, pos, rot, body_joints))
        self._steps = steps

        # Frames: every body, then every site of the robot (a site named like a body must coincide).
        sites = [s for s in range(model.nsite) if model.site_bodyid[s] in slot]
        frame_names = list(body_names)
        self._frames: dict[str, tuple[int, np.ndarray, np.ndarray]] = {
            name: (i, np.zeros(3), np.eye(3)) for i, name in enumerate(body_names)
        }
        for s in sites:
            name = self._strip(model.site(s).name, "site")
            pos, rot = model.site_pos[s].copy(), _quat_to_mat(model.site_quat[s])
            owner = slot[model.site_bodyid[s]]
            if name in self._frames:
                same = (
                    self._frames[name][0] == owner
                    and np.allclose(pos, 0)
                    and np.allclose(rot, np.eye(3))
                )
                if not same:
                    raise InvalidInputError(
                        f"site {name!r} shares its name with a different body frame"
                    )
                continue
            self._frames[name] = (owner, pos, rot)
            frame_names.append(name)
        self.frame_names: tuple[str, ...] = tuple(frame_names)
        """Every frame :meth:`forward` can return: the robot's bodies, then its sites."""
        self._plans: dict[tuple[str, ...], list[int]] = {}
        self._cache: dict[tuple[torch.dtype, torch.device], tuple] = {}
        self._folded: dict[tuple[tuple[str, ...], torch.dtype, torch.device, bool], tuple] = {}
        self._numpy_plans: dict[tuple[str, ...], tuple[list[tuple], list[tuple]]] = {}

        # Limits, from the joint ranges and the velocity actuators' control ranges.
        arm_cols = [self.joint_names.index(n) for n in ARM_JOINTS]
        self._arm_cols = arm_cols
        self._base_cols = [self.joint_names.index(n) for n in BASE_JOINTS]
        arm_ids = [joints[c] for c in arm_cols]
        self.arm_lower = torch.tensor(model.jnt_range[arm_ids, 0], dtype=torch.float64)
        """``[5]`` lower limits (rad) of :data:`ARM_JOINTS`."""
        self.arm_upper = torch.tensor(model.jnt_range[arm_ids, 1], dtype=torch.float64)
        """``[5]`` upper limits (rad) of :data:`ARM_JOINTS`."""
        self.arm_velocity_limit = torch.tensor(
            [self._actuator_limit(model, n) for n in ARM_JOINTS], dtype=torch.float64
        )
        """``[5]`` joint speed limits (rad/s) of :data:`ARM_JOINTS`: ``|qdot| <= limit``."""
        self.base_speed_limit = torch.tensor(
            min(self._actuator_limit(model, "base_x"), self._actuator_limit(model, "base_y")),
            dtype=torch.float64,
        )
        """Scalar: the largest forward speed |v| (m/s) of the base."""
        self.yaw_rate_limit = torch.tensor(
            self._actuator_limit(model, "base_yaw"), dtype=torch.float64
        )
        """Scalar: the largest yaw rate |omega| (rad/s) of the base."""
        self.home_arm = torch.tensor(self._home[arm_cols], dtype=torch.float64)
        """``[5]`` the right-arm joints (rad) of the ``home`` keyframe."""

    # ------------------------------------------------------------------ helpers

    @staticmethod
    def _in_subtree(model: mujoco.MjModel, body: int, root: int) -> bool:
        while body > 0 and body != root:
            body = int(model.body_parentid[body])
        return body == root

    def _strip(self, name: str, what: str) -> str:
        if not name:
            raise InvalidInputError(f"the robot has an unnamed {what}; every {what} must be named")
        return name[len(self.prefix) :] if name.startswith(self.prefix) else name

    def _actuator_limit(self, model: mujoco.MjModel, joint: str) -> float:
        """Symmetric control bound of the actuator named like ``joint`` (a velocity actuator)."""
        act = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, self.prefix + joint)
        if act < 0 or not model.actuator_ctrllimited[act]:
            raise UnknownNameError(
                f"model has no control-limited actuator {self.prefix + joint!r}; the velocity "
                "limits are"
                " read from the velocity actuators' ctrlrange"
            )
        lo, hi = model.actuator_ctrlrange[act]
        return float(min(-lo, hi))

    def _plan(self, frames: tuple[str, ...]) -> list[int]:
        """Slots of the bodies needed for ``frames``, parents first."""
        if frames not in self._plans:
            needed: set[int] = set()
            for name in frames:
                if name not in self._frames:
                    raise UnknownNameError(
                        f"unknown Pepper frame {name!r}; available frames: "
                        f"{', '.join(self.frame_names)}"
                    )
                b = self._frames[name][0]
                while b >= 0 and b not in needed:
                    needed.add(b)
                    b = self._steps[b].parent
            self._plans[frames] = sorted(needed)
        return self._plans[frames]

    # ------------------------------------------------------------------ kinematics

    def home_joints(self, like: Tensor | None = None) -> Tensor:
        """The ``home`` keyframe's robot joint vector ``[J]`` in :attr:`joint_names` order."""
        home = torch.tensor(self._home, dtype=torch.float64)
        return home if like is None else home.to(dtype=like.dtype, device=like.device)

    def _constants(self, like: Tensor) -> tuple[list[tuple], dict[str, tuple[Tensor, Tensor]]]:
        """The chain's constant tensors in ``like``'s dtype and device (converted once, cached)."""
        key = (like.dtype, like.device)
        if key not in self._cache:

            def t(x: np.ndarray) -> Tensor:
                return torch.as_tensor(x, dtype=like.dtype, device=like.device)

            steps = []
            for step in self._steps:
                joints = []
                for col, jtype, axis, anchor in step.joints:
                    projector = np.outer(axis, axis)
                    joints.append(
                        (
                            col,
                            jtype,
                            t(axis),
                            t(anchor),
                            t(np.eye(3) - projector),
                            t(projector),
                            t(_skew(axis)),
                        )
                    )
                steps.append((step.parent, t(step.pos), t(step.rot), joints))
            frames = {name: (t(pos), t(rot)) for name, (_, pos, rot) in self._frames.items()}
            self._cache[key] = (steps, frames)
        return self._cache[key]

    def forward_joints(self, joints: Tensor, frames: Sequence[str] | None = None) -> PepperFrames:
        """World frames for a full robot joint vector.

        Args:
            joints: ``[..., J]`` joint values in :attr:`joint_names` order (base slides in m,
                hinges in rad), ``J = len(joint_names)``.
            frames: names of the frames to compute (default: all of :attr:`frame_names`); asking for
                fewer only evaluates the bodies those frames hang from.

        Returns:
            :class:`PepperFrames` with ``positions [..., F, 3]`` and ``rotations [..., F, 3, 3]``.

        Raises:
            InvalidInputError: ``joints`` is not a floating-point ``[..., J]`` tensor.
            UnknownNameError: a name in ``frames`` is not one of :attr:`frame_names`.
        """
        _check_last_dim(
            joints, len(self.joint_names), "joints", f" (J = {len(self.joint_names)} joints)"
        )
        return self._run(frames, joints, fold=False)

    def _folded_plan(
        self, names: tuple[str, ...], like: Tensor, fold: bool
    ) -> tuple[list[tuple], list[tuple]]:
        """The chain for ``names``; with ``fold``, every body whose joints all stay at home (none
        of the base's or the right arm's) is folded into a constant transform relative to its
        nearest moving ancestor, so FK evaluates 6 bodies instead of 10 for ``r_palm`` (cached
        per dtype and device).

        Returns ``(steps, frames)``: per moving body ``(slot, anchor, pos, rot, joints)`` with
        ``anchor`` the moving ancestor's slot (-1: the world) and ``pos``/``rot`` the body's
        frame in the anchor's frame before its own joints; per frame ``(anchor, pos, rot)``."""
        key = (names, like.dtype, like.device, fold)
        if key not in self._folded:
            steps, frame_consts = self._constants(like)
            moving_cols = (
                set(self._base_cols) | set(self._arm_cols)
                if fold
                else set(range(len(self.joint_names)))
            )
            home = torch.as_tensor(self._home - self._qpos0, dtype=like.dtype, device=like.device)
            fixed: dict[int, tuple[int, Tensor, Tensor]] = {}  # slot -> (anchor, pos, rot)
            moving = []
            for b in self._plan(names):
                parent, body_pos, body_rot, body_joints = steps[b]
                if parent in fixed:
                    anchor, p_rel, r_rel = fixed[parent]
                    pos, rot = p_rel + r_rel @ body_pos, r_rel @ body_rot
                else:
                    anchor, pos, rot = parent, body_pos, body_rot
                if any(j[0] in moving_cols for j in body_joints):
                    moving.append((b, anchor, pos, rot, body_joints))
                    continue
                for col, jtype, axis, anchor_pt, perp, projector, skew in body_joints:
                    angle = home[col]
                    if jtype == _SLIDE:
                        pos = pos + (rot @ axis) * angle
                    else:
                        world_anchor = pos + rot @ anchor_pt
                        rot = rot @ (torch.cos(angle) * perp + projector + torch.sin(angle) * skew)
                        pos = world_anchor - rot @ anchor_pt
                fixed[b] = (anchor, pos, rot)
            frames = []
            for name in names:
                b = self._frames[name][0]
                site_pos, site_rot = frame_consts[name]
                if b in fixed:
                    anchor, p_rel, r_rel = fixed[b]
                    frames.append((anchor, p_rel + r_rel @ site_pos, r_rel @ site_rot))
                else:
                    frames.append((b, site_pos, site_rot))
            self._folded[key] = (moving, frames)
        return self._folded[key]

    def _numpy_plan(self, names: tuple[str, ...]) -> tuple[list[tuple], list[tuple]]:
        """:meth:`_folded_plan` (folded, float64) with NumPy constants, for
        :class:`FramesLinearization` (cached per frame names)."""
        if names not in self._numpy_plans:
            moving, frames = self._folded_plan(names, torch.zeros((), dtype=torch.float64), True)

            def arr(x: Any) -> Any:
                return x.numpy() if isinstance(x, Tensor) else x

            steps = [
                (b, anchor, arr(pos), arr(rot), [tuple(arr(v) for v in j) for j in joints])
                for b, anchor, pos, rot, joints in moving
            ]
            self._numpy_plans[names] = (steps, [tuple(arr(v) for v in f) for f in frames])
        return self._numpy_plans[names]

    def frames_linearized(self, states: np.ndarray, names: Sequence[str]) -> FramesLinearization:
        """Positions of the frames ``names`` along robot ``states [T, 8]`` (NumPy), with their
        vector-Jacobian product (:class:`FramesLinearization`)."""
        if isinstance(names, str):
            raise InvalidInputError("names must be a sequence of frame names, not a single string")
        for name in names:
            if name not in self._frames:
                raise UnknownNameError(
                    f"unknown Pepper frame {name!r}; available frames: {', '.join(self.frame_names)}"
                )
        return FramesLinearization(self, states, names)

    def full_joints(self, base: Tensor, arm: Tensor) -> Tensor:
        """Full joint vector ``[..., J]``: ``base [..., 3]``, ``arm [..., 5]``, the rest at home."""
        _check_last_dim(base, 3, "base", " (x m, y m, yaw rad)")
        _check_last_dim(
            arm, len(ARM_JOINTS), "arm", f" (the joints {', '.join(ARM_JOINTS)} in rad)"
        )
        if base.dtype != arm.dtype or base.device != arm.device:
            raise InvalidInputError(
                f"base and arm must share dtype and device, got {base.dtype}/{base.device} and "
                f"{arm.dtype}/{arm.device}"
            )
        batch = _broadcast(base, arm, "base and arm")
        joints = self.home_joints(base).expand(*batch, len(self.joint_names))
        index = torch.tensor(self._base_cols + self._arm_cols, device=base.device)
        values = torch.cat([base.expand(*batch, 3), arm.expand(*batch, len(ARM_JOINTS))], dim=-1)
        return joints.index_copy(-1, index, values)

    def forward(
        self, base: Tensor, arm: Tensor, frames: Sequence[str] | None = None
    ) -> PepperFrames:
        """World frames for a base pose and right-arm joints; the other joints at the home keyframe.

        Args:
            base: ``[..., 3]`` base pose (x m, y m, yaw rad) in the world.
            arm: ``[..., 5]`` right-arm joints (rad) in :data:`ARM_JOINTS` order; the batch shapes
                of ``base`` and ``arm`` broadcast.
            frames: names of the frames to compute (default: all of :attr:`frame_names`, among them
                ``base``, ``torso``, ``Head``, ``CameraTop``, ``RShoulder``, ``RElbow``,
                ``r_wrist``, ``r_gripper``, ``r_palm``).

        Returns:
            :class:`PepperFrames`: ``positions [..., F, 3]`` (m), ``rotations [..., F, 3, 3]``.
        """
        return self._run(frames, self.full_joints(base, arm), fold=True)

    def _run(self, frames: Sequence[str] | None, joints: Tensor, *, fold: bool) -> PepperFrames:
        """FK of ``joints [..., J]`` for ``frames`` (None: all); ``fold``: the joints other than
        the base's and the right arm's are at home (their bodies are constants,
        :meth:`_folded_plan`)."""
        if isinstance(frames, str):
            raise InvalidInputError("frames must be a sequence of frame names, not a single string")
        names = self.frame_names if frames is None else tuple(frames)
        steps, frame_consts = self._folded_plan(names, joints, fold)
        batch = joints.shape[:-1]
        q = joints - torch.as_tensor(self._qpos0, dtype=joints.dtype, device=joints.device)
        pos: dict[int, Tensor] = {}
        rot: dict[int, Tensor] = {}
        for b, anchor, body_pos, body_rot, body_joints in steps:
            if anchor < 0:
                p = body_pos.expand(*batch, 3)
                r = body_rot.expand(*batch, 3, 3)
            else:
                p = pos[anchor] + rot[anchor] @ body_pos
                r = rot[anchor] @ body_rot
            for col, jtype, axis, anchor_pt, perp, projector, skew in body_joints:
                if jtype == _SLIDE:
                    p = p + (r @ axis) * q[..., col, None]
                else:  # hinge: Rodrigues, about the axis through the anchor
                    world_anchor = p + r @ anchor_pt
                    angle = q[..., col, None, None]
                    r = r @ (torch.cos(angle) * perp + projector + torch.sin(angle) * skew)
                    p = world_anchor - r @ anchor_pt
            pos[b], rot[b] = p, r
        out_p, out_r = [], []
        for anchor, site_pos, site_rot in frame_consts:
            if anchor < 0:
                out_p.append(site_pos.expand(*batch, 3))
                out_r.append(site_rot.expand(*batch, 3, 3))
            else:
                out_p.append(pos[anchor] + rot[anchor] @ site_pos)
                out_r.append(rot[anchor] @ site_rot)
        return PepperFrames(names, torch.stack(out_p, dim=-2), torch.stack(out_r, dim=-3))

    def right_palm(self, base: Tensor, arm: Tensor) -> Tensor:
        """World position ``[..., 3]`` (m) of the ``r_palm`` site, the centre of the closed hand."""
        return self.forward(base, arm, ("r_palm",)).positions[..., 0, :]

    @staticmethod
    def facing(base: Tensor) -> Tensor:
        """Unit heading ``[..., 2]`` = (cos yaw, sin yaw) of ``base [..., 3]`` (the base x axis)."""
        _check_last_dim(base, 3, "base", " (x m, y m, yaw rad)")
        yaw = base[..., 2]
        return torch.stack([torch.cos(yaw), torch.sin(yaw)], dim=-1)


# ---------------------------------------------------------------------- velocity model f^R


def pepper_dynamics(state: Tensor, control: Tensor, dt: float = DT) -> Tensor:
    """One step of the thesis's velocity model f^R (section 5.5), explicit Euler.

    ``x' = x + cos(yaw) v dt``, ``y' = y + sin(yaw) v dt``, ``yaw' = yaw + omega dt``,
    ``arm' = arm + qdot dt``. Controls are not clipped to the limits (the planner constrains them).

    Args:
        state: ``[..., 8]`` (x m, y m, yaw rad, 5 arm joints rad).
        control: ``[..., 7]`` (forward speed v m/s, yaw rate omega rad/s, 5 arm joint velocities
            rad/s); its batch shape broadcasts with ``state``'s.
        dt: step length in s (default 0.05, the project's 20 Hz).

    Returns:
        The next state ``[..., 8]``.
    """
    _check_last_dim(state, STATE_DIM, "state", " (x, y, yaw, 5 arm joints)")
    _check_last_dim(control, CONTROL_DIM, "control", " (v, omega, 5 arm joint velocities)")
    _broadcast(state, control, "state and control")
    dt = _check_dt(dt)
    yaw, v = state[..., 2], control[..., 0]
    delta = torch.cat(
        [
            torch.stack([torch.cos(yaw) * v, torch.sin(yaw) * v, control[..., 1]], dim=-1),
            control[..., 2:],
        ],
        dim=-1,
    )
    return state + delta * dt


def rollout_dynamics(state0: Tensor, controls: Tensor, dt: float = DT) -> Tensor:
    """Roll :func:`pepper_dynamics` over a control sequence, vectorised with cumulative sums.

    Args:
        state0: ``[..., 8]`` initial state.
        controls: ``[..., T, 7]`` controls of steps ``0 .. T-1``; the batch shape ``...``
            broadcasts with ``state0``'s.
        dt: step length in s.

    Returns:
        ``[..., T, 8]``: the states after each step (``out[..., t, :]`` is the state at time
        ``(t + 1) dt``; the initial state is not repeated). Equal to applying
        :func:`pepper_dynamics` ``T`` times, to floating-point rounding.
    """
    _check_last_dim(state0, STATE_DIM, "state0", " (x, y, yaw, 5 arm joints)")
    _check_last_dim(controls, CONTROL_DIM, "controls", "")
    if controls.ndim < 2:
        raise InvalidInputError(
            f"controls must have shape [..., T, {CONTROL_DIM}] (a time axis before the control "
            "axis), "
            f"got {tuple(controls.shape)}"
        )
    try:
        batch = tuple(torch.broadcast_shapes(state0.shape[:-1], controls.shape[:-2]))
    except RuntimeError:
        raise InvalidInputError(
            f"the batch shapes of state0 {tuple(state0.shape[:-1])} and controls "
            f"{tuple(controls.shape[:-2])} do not broadcast"
        ) from None
    dt = _check_dt(dt)
    steps = controls.shape[-2]
    controls = controls.expand(*batch, steps, CONTROL_DIM)
    state0 = state0.expand(*batch, STATE_DIM)
    v, omega = controls[..., 0], controls[..., 1]
    turned = torch.cumsum(omega * dt, dim=-1)  # yaw change after each step
    yaw_before = state0[..., 2, None] + torch.cat(
        [torch.zeros_like(turned[..., :1]), turned[..., :-1]], dim=-1
    )
    x = state0[..., 0, None] + torch.cumsum(torch.cos(yaw_before) * v * dt, dim=-1)
    y = state0[..., 1, None] + torch.cumsum(torch.sin(yaw_before) * v * dt, dim=-1)
    yaw = state0[..., 2, None] + turned
    arm = state0[..., None, 3:] + torch.cumsum(controls[..., 2:] * dt, dim=-2)
    return torch.cat([torch.stack([x, y, yaw], dim=-1), arm], dim=-1)


def _cotangent(cotangent: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """``cotangent`` as floats ``[k, *shape]`` (k cotangents of an array of ``shape``), or a clear
    error."""
    lam = np.asarray(cotangent, dtype=float)
    if lam.ndim != len(shape) + 1 or lam.shape[1:] != shape:
        raise InvalidInputError(
            f"cotangent must have shape [k, {', '.join(map(str, shape))}], got {lam.shape}"
        )
    return lam


class DynamicsLinearization:
    """One robot rollout of f^R in NumPy and its vector-Jacobian product (the planner's robot
    half: :meth:`pullback` replaces a batched autograd backward through
    :func:`rollout_dynamics`).

    Attributes:
        states: ``[T, 8]`` the states after each step, as :func:`rollout_dynamics` returns them.
    """

    def __init__(self, state0: np.ndarray, controls: np.ndarray, dt: float) -> None:
        state0 = np.asarray(state0, dtype=float)
        controls = np.asarray(controls, dtype=float)
        if state0.shape != (STATE_DIM,):
            raise InvalidInputError(f"state0 must have shape [{STATE_DIM}], got {state0.shape}")
        if controls.ndim != 2 or controls.shape[1] != CONTROL_DIM:
            raise InvalidInputError(
                f"controls must have shape [T, {CONTROL_DIM}], got {controls.shape}"
            )
        self.dt = dt = _check_dt(dt)
        v, omega = controls[:, 0], controls[:, 1]
        turned = np.cumsum(omega * dt)
        yaw_before = state0[2] + np.concatenate([[0.0], turned[:-1]])
        self._cos, self._sin, self._v = np.cos(yaw_before), np.sin(yaw_before), v
        states = np.empty((controls.shape[0], STATE_DIM))
        states[:, 0] = state0[0] + np.cumsum(self._cos * v * dt)
        states[:, 1] = state0[1] + np.cumsum(self._sin * v * dt)
        states[:, 2] = state0[2] + turned
        states[:, 3:] = state0[3:] + np.cumsum(controls[:, 2:] * dt, axis=0)
        self.states = states

    def pullback(self, cotangent: np.ndarray) -> np.ndarray:
        """``[k, T, 8]`` cotangents of :attr:`states` -> ``[k, T, 7]`` of the controls."""
        lam = _cotangent(cotangent, self.states.shape)
        dt = self.dt
        later = np.flip(np.cumsum(np.flip(lam, 1), 1), 1)  # sum over t >= k of each state's
        lx, ly, lyaw = later[..., 0], later[..., 1], later[..., 2]
        out = np.empty((*lam.shape[:2], CONTROL_DIM))
        out[..., 0] = dt * (self._cos * lx + self._sin * ly)
        # x_t, y_t read the yaw before step k (k <= t), which sums omega_j over j < k
        turn = self._v * dt * (self._cos * ly - self._sin * lx)  # [k, T]
        after = np.flip(np.cumsum(np.flip(turn, 1), 1), 1)
        out[..., 1] = dt * lyaw
        out[:, :-1, 1] += dt * after[:, 1:]
        out[..., 2:] = dt * later[..., 3:]
        return out


class FramesLinearization:
    """World positions of some Pepper frames along a robot trajectory, in NumPy, with their
    vector-Jacobian product to the robot states (what the planner's evaluator pulls the rows
    that read a Pepper frame back with, instead of autograd through :meth:`PepperKinematics.forward`).

    The same chain as :meth:`PepperKinematics.forward` (the joints other than the base's and the
    right arm's at home, folded), in float64.

    Attributes:
        names: the frames, in order.
        positions: ``[T, F, 3]`` world positions (m).
    """

    def __init__(
        self, kinematics: PepperKinematics, states: np.ndarray, names: Sequence[str]
    ) -> None:
        states = np.asarray(states, dtype=float)
        if states.ndim != 2 or states.shape[1] != STATE_DIM:
            raise InvalidInputError(f"states must have shape [T, {STATE_DIM}], got {states.shape}")
        self.names = tuple(names)
        steps, frames = kinematics._numpy_plan(self.names)
        T = states.shape[0]
        # q = joints - qpos0 per joint column: the state's for the base and arm, else home's
        state_of = {c: i for i, c in enumerate(kinematics._base_cols + kinematics._arm_cols)}
        q0 = kinematics._home - kinematics._qpos0
        qpos0 = kinematics._qpos0
        pos: dict[int, np.ndarray] = {}
        rot: dict[int, np.ndarray] = {}
        tape = []
        for b, anchor, body_pos, body_rot, body_joints in steps:
            if anchor < 0:
                p = np.broadcast_to(body_pos, (T, 3)).copy()
                r = np.broadcast_to(body_rot, (T, 3, 3)).copy()
            else:
                p = pos[anchor] + rot[anchor] @ body_pos
                r = rot[anchor] @ body_rot
            records = []
            for col, jtype, axis, anchor_pt, perp, projector, skew in body_joints:
                i = state_of.get(col)
                q = states[:, i] - qpos0[col] if i is not None else np.full(T, q0[col])
                if jtype == _SLIDE:  # the record keeps q in the place of the turn
                    records.append((i, jtype, axis, anchor_pt, r, q, None))
                    p = p + (r @ axis) * q[:, None]
                else:
                    cos, sin = np.cos(q)[:, None, None], np.sin(q)[:, None, None]
                    turn = cos * perp + projector + sin * skew
                    d_turn = cos * skew - sin * perp  # d turn / dq
                    records.append((i, jtype, axis, anchor_pt, r, turn, d_turn))
                    world_anchor = p + r @ anchor_pt
                    r = r @ turn
                    p = world_anchor - r @ anchor_pt
            pos[b], rot[b] = p, r
            tape.append((b, anchor, body_pos, body_rot, records))
        out = np.empty((T, len(frames), 3))
        for f, (anchor, site_pos, _site_rot) in enumerate(frames):
            out[:, f] = site_pos if anchor < 0 else pos[anchor] + rot[anchor] @ site_pos
        self.positions = out
        self._tape, self._frames = tape, frames

    def pullback(self, cotangent: np.ndarray) -> np.ndarray:
        """``[k, T, F, 3]`` cotangents of :attr:`positions` -> ``[k, T, 8]`` of the states."""
        lam = _cotangent(cotangent, self.positions.shape)
        k, T = lam.shape[:2]
        lam_p: dict[int, np.ndarray] = {}
        lam_r: dict[int, np.ndarray] = {}

        def into(slot: int, d_p: np.ndarray, d_r: np.ndarray) -> None:
            if slot in lam_p:
                lam_p[slot] = lam_p[slot] + d_p
                lam_r[slot] = lam_r[slot] + d_r
            else:
                lam_p[slot], lam_r[slot] = d_p, d_r

        for f, (anchor, site_pos, _site_rot) in enumerate(self._frames):
            if anchor >= 0:  # out = p + r s
                into(anchor, lam[:, :, f].copy(), lam[:, :, f, :, None] * site_pos)
        out = np.zeros((k, T, STATE_DIM))
        for b, anchor, body_pos, body_rot, records in reversed(self._tape):
            if b not in lam_p:
                continue
            lp, lr = lam_p.pop(b), lam_r.pop(b)
            for i, jtype, axis, anchor_pt, r_in, turn, d_turn in reversed(records):
                if jtype == _SLIDE:  # p' = p + (r axis) q, with q in the place of the turn
                    if i is not None:
                        out[:, :, i] += np.einsum("ktd,td->kt", lp, r_in @ axis)
                    lr = lr + turn[:, None, None] * lp[..., :, None] * axis
                else:  # r' = r turn, p' = p + r a - r' a
                    lr_out = lr - lp[..., :, None] * anchor_pt
                    if i is not None:
                        lam_turn = np.swapaxes(r_in, -1, -2) @ lr_out
                        out[:, :, i] += np.einsum("ktab,tab->kt", lam_turn, d_turn)
                    lr = lr_out @ np.swapaxes(turn, -1, -2) + lp[..., :, None] * anchor_pt
            if anchor >= 0:  # p = p_a + r_a body_pos, r = r_a body_rot
                into(anchor, lp, lp[..., :, None] * body_pos + lr @ body_rot.T)
        return out
