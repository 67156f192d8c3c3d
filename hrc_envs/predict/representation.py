"""The predictors' internal pose representation (thesis 3.4.4) and the heading-relative frame.

Inside every learned predictor a MoGaze state (66 = base position + 21 joints x intrinsic XYZ Euler)
is a 129-vector, ``[base position (3, m), 21 x 6-D rotation]``; the 6-D of a rotation is its matrix's
first two columns (Zhou et al. 2019, :func:`hrc_envs.kinematics.rotations.matrix_to_rotation_6d`).
:class:`Rotation6DLayer` converts at the model's input and output, so public APIs take and return
66-vectors. The output conversion (Gram-Schmidt, then Euler) is
:func:`hrc_envs.kinematics.rotations.rotation_6d_to_euler_xyz_elementwise`: element-wise operations
only, so that a frame converted alone and the same frame converted inside a whole predicted
sequence agree bit for bit.

PVRED works in a *heading frame* (:class:`HeadingFrame`): the world translated so that the base of
the last observed frame is at x = y = 0 and turned about the vertical axis so that the base's
heading is zero. The heading is the direction of the base's local x axis (the body's left,
``R_base[:, 0]``, the first three numbers of the base's 6-D) projected on the floor, which stays
horizontal when the person bends forward. The frame is fixed for a whole rollout, so converting the
prediction back to the world costs one element-wise pass over the output sequence.
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch import Tensor, nn

from hrc_envs.kinematics.human import JOINT_NAMES, STATE_DIM
from hrc_envs.kinematics.rotations import (
    euler_xyz_to_rotation_6d,
    rotation_6d_to_euler_xyz_elementwise,
)

__all__ = [
    "POSE6D_DIM",
    "HeadingFrame",
    "Rotation6DLayer",
    "from_heading_frame",
    "heading_frame",
    "points_to_heading_frame",
    "pose6d_to_state",
    "state_to_pose6d",
    "to_heading_frame",
]

NUM_JOINTS = len(JOINT_NAMES)
POSE6D_DIM = 3 + 6 * NUM_JOINTS
"""Size of the internal pose vector: base position (3) + 21 joints x 6-D (126) = 129."""


def state_to_pose6d(state: Tensor) -> Tensor:
    """MoGaze states to internal poses: ``[..., 66]`` (m, rad) -> ``[..., 129]``."""
    angles = state[..., 3:].unflatten(-1, (NUM_JOINTS, 3))
    rot6d = euler_xyz_to_rotation_6d(angles).flatten(-2)
    return torch.cat((state[..., :3], rot6d), dim=-1)


def pose6d_to_state(pose: Tensor) -> Tensor:
    """Internal poses to MoGaze states: ``[..., 129]`` -> ``[..., 66]`` (m, rad).

    The 6-D parts are orthonormalised (Gram-Schmidt) first, so raw network outputs are fine.
    Element-wise: the result for one frame does not depend on what else is in the tensor.
    """
    d6 = pose[..., 3:].unflatten(-1, (NUM_JOINTS, 6))
    angles = rotation_6d_to_euler_xyz_elementwise(d6).flatten(-2)
    return torch.cat((pose[..., :3], angles), dim=-1)


class Rotation6DLayer(nn.Module):
    """The conversion layer between MoGaze 66-vectors and the internal 129-vectors (no weights).

    ``layer(state)`` and :meth:`encode` map ``[..., 66] -> [..., 129]``; :meth:`decode` maps back.
    """

    in_dim = STATE_DIM
    out_dim = POSE6D_DIM

    def forward(self, state: Tensor) -> Tensor:
        """Same as :meth:`encode`."""
        return state_to_pose6d(state)

    def encode(self, state: Tensor) -> Tensor:
        """``[..., 66]`` -> ``[..., 129]`` (:func:`state_to_pose6d`)."""
        return state_to_pose6d(state)

    def decode(self, pose: Tensor) -> Tensor:
        """``[..., 129]`` -> ``[..., 66]`` (:func:`pose6d_to_state`)."""
        return pose6d_to_state(pose)


class HeadingFrame(NamedTuple):
    """A frame on the floor: origin at a base position, x axis along the base's heading.

    Attributes:
        x: ``[B]`` world x of the origin (m).
        y: ``[B]`` world y of the origin (m).
        cos: ``[B]`` cosine of the heading angle (the frame's rotation about world z).
        sin: ``[B]`` sine of the heading angle.
    """

    x: Tensor
    y: Tensor
    cos: Tensor
    sin: Tensor


def heading_frame(pose: Tensor) -> HeadingFrame:
    """The heading frame of internal poses ``[B, 129]`` (origin below the base, heading zero).

    The heading is ``atan2(R10, R00)`` of the base rotation (its local x axis on the floor); for a
    base whose x axis is vertical (never for a standing or walking person) the heading is 0.
    """
    ax, ay = pose[..., 3], pose[..., 4]
    norm = torch.sqrt(ax * ax + ay * ay)
    ok = norm > 1e-9
    safe = torch.where(ok, norm, torch.ones_like(norm))
    cos = torch.where(ok, ax / safe, torch.ones_like(norm))
    sin = torch.where(ok, ay / safe, torch.zeros_like(norm))
    return HeadingFrame(pose[..., 0], pose[..., 1], cos, sin)


def _broadcast(frame: HeadingFrame, ndim: int) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    """The frame's ``[B]`` tensors reshaped to ``[B, 1, ..., 1]`` with ``ndim`` dimensions."""
    shape = (frame.cos.shape[0],) + (1,) * (ndim - 1)
    return tuple(t.reshape(shape) for t in frame)  # type: ignore[return-value]


def _rotated(pose: Tensor, cos: Tensor, sin: Tensor, px: Tensor, py: Tensor) -> Tensor:
    """``pose`` with base position (px, py) and both base 6-D columns turned by (cos, sin)."""
    x = torch.cat((px.unsqueeze(-1), pose[..., 3:9:3]), dim=-1)  # x of position, col 1, col 2
    y = torch.cat((py.unsqueeze(-1), pose[..., 4:9:3]), dim=-1)
    z = pose[..., 2:9:3]
    rx = cos * x - sin * y
    ry = sin * x + cos * y
    base = torch.stack((rx, ry, z), dim=-1).flatten(-2)  # [..., 9] = pos, col 1, col 2
    return torch.cat((base, pose[..., 9:]), dim=-1)


def to_heading_frame(pose: Tensor, frame: HeadingFrame) -> Tensor:
    """World internal poses ``[B, ..., 129]`` expressed in ``frame`` (same shape)."""
    ox, oy, cos, sin = _broadcast(frame, pose.dim() - 1)
    return _rotated(
        pose, cos.unsqueeze(-1), -sin.unsqueeze(-1), pose[..., 0] - ox, pose[..., 1] - oy
    )


def from_heading_frame(pose: Tensor, frame: HeadingFrame) -> Tensor:
    """Inverse of :func:`to_heading_frame`: poses in ``frame`` back to the world frame."""
    ox, oy, cos, sin = _broadcast(frame, pose.dim() - 1)
    out = _rotated(pose, cos.unsqueeze(-1), sin.unsqueeze(-1), pose[..., 0], pose[..., 1])
    return torch.cat(
        ((out[..., 0] + ox).unsqueeze(-1), (out[..., 1] + oy).unsqueeze(-1), out[..., 2:]), -1
    )


def points_to_heading_frame(points: Tensor, frame: HeadingFrame) -> Tensor:
    """World points ``[B, ..., 3]`` (m) expressed in ``frame`` (same shape)."""
    ox, oy, cos, sin = _broadcast(frame, points.dim() - 1)
    dx, dy = points[..., 0] - ox, points[..., 1] - oy
    return torch.stack((cos * dx + sin * dy, cos * dy - sin * dx, points[..., 2]), dim=-1)
