"""Rotation conversions in torch: Euler XYZ, matrices, quaternions and the 6-D representation.

Every function is batched over leading dimensions (``[..., dims]``), keeps gradients, works in
float32 and float64 on any device, and has no Python loop over the batch. Inputs that are not
tensors (numpy arrays, lists) are converted with :func:`torch.as_tensor`; integer inputs become the
default float dtype.

Conventions:

- **Euler XYZ** is *intrinsic* X, then Y, then Z: ``R = Rx(a) · Ry(b) · Rz(c)`` for angles
  ``(a, b, c)`` in rad, the MoGaze convention (scipy: ``Rotation.from_euler('XYZ', [a, b, c])``).
- **Quaternions** are unit quaternions in MuJoCo's scalar-first order ``(w, x, y, z)``. MoGaze
  object files (and scipy, pybullet) store ``(x, y, z, w)``: convert with
  :func:`quaternion_xyzw_to_wxyz` / :func:`quaternion_wxyz_to_xyzw`.
- **6-D** (Zhou et al., *On the Continuity of Rotation Representations in Neural Networks*, CVPR
  2019): the first two *columns* of the matrix, concatenated ``(R[:, 0], R[:, 1])``; mapped back by
  Gram–Schmidt.
- Rotation matrices act on column vectors (``v_world = R @ v_local``).
"""

from __future__ import annotations

import math
from typing import Any, TypeVar

import numpy as np
import torch

from hrc_envs.errors import InvalidInputError

__all__ = [
    "GRAM_SCHMIDT_EPS",
    "euler_xyz_to_matrix",
    "euler_xyz_to_rotation_6d",
    "geodesic_angle",
    "matrix_to_euler_xyz",
    "matrix_to_quaternion",
    "matrix_to_rotation_6d",
    "quaternion_to_matrix",
    "quaternion_wxyz_to_xyzw",
    "quaternion_xyzw_to_wxyz",
    "rotation_6d_to_euler_xyz",
    "rotation_6d_to_euler_xyz_elementwise",
    "rotation_6d_to_matrix",
    "yaw_matrix",
]

_ArrayT = TypeVar("_ArrayT", torch.Tensor, np.ndarray)


def _as_float_tensor(x: Any, name: str, func: str) -> torch.Tensor:
    """``x`` as a floating tensor (non-tensors through ``torch.as_tensor``, integers to float)."""
    if not isinstance(x, torch.Tensor):
        try:
            x = torch.as_tensor(x)
        except (TypeError, ValueError, RuntimeError) as exc:
            raise InvalidInputError(
                f"{func}: {name} must be a tensor or an array of numbers, got {type(x).__name__}"
            ) from exc
    if x.is_complex() or x.dtype == torch.bool:
        raise InvalidInputError(f"{func}: {name} must hold real numbers, got dtype {x.dtype}")
    if not x.is_floating_point():
        x = x.to(torch.get_default_dtype())
    return x


def _checked(x: Any, trailing: tuple[int, ...], name: str, func: str) -> torch.Tensor:
    """``x`` as a floating tensor whose last dimensions are ``trailing``, else a clear error."""
    t = _as_float_tensor(x, name, func)
    n = len(trailing)
    if t.ndim < n or tuple(t.shape[-n:]) != trailing:
        expected = "[..., " + ", ".join(str(d) for d in trailing) + "]"
        raise InvalidInputError(
            f"{func}: expected {name} of shape {expected}, got shape {list(t.shape)}"
        )
    return t


def _stack_matrix(entries: list[torch.Tensor]) -> torch.Tensor:
    """Nine ``[...]`` tensors in row-major order -> ``[..., 3, 3]``."""
    m = torch.stack(entries, dim=-1)
    return m.reshape(*m.shape[:-1], 3, 3)


def euler_xyz_to_matrix(angles: torch.Tensor) -> torch.Tensor:
    """Rotation matrices from intrinsic XYZ Euler angles.

    Args:
        angles: ``[..., 3]`` angles ``(a, b, c)`` in rad about x, then the new y, then the new z.

    Returns:
        ``[..., 3, 3]`` matrices ``Rx(a) · Ry(b) · Rz(c)``.
    """
    angles = _checked(angles, (3,), "angles", "euler_xyz_to_matrix")
    s = torch.sin(angles)
    c = torch.cos(angles)
    sa, sb, sc = s.unbind(-1)
    ca, cb, cc = c.unbind(-1)
    return _stack_matrix(
        [
            cb * cc, -cb * sc, sb,
            ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb,
            sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb,
        ]
    )  # fmt: skip


def matrix_to_euler_xyz(matrix: torch.Tensor) -> torch.Tensor:
    """Intrinsic XYZ Euler angles of rotation matrices (inverse of :func:`euler_xyz_to_matrix`).

    Ranges: ``a`` in [-π, π], ``b`` in [-π/2, π/2], ``c`` in [-π, π]. The third angle is computed
    from the matrix *after* removing the first rotation, so ``euler_xyz_to_matrix`` of the result
    reproduces the input to rounding error everywhere, including at and near gimbal lock. At gimbal
    lock (``|b| = π/2``, where only ``a ± c`` is defined) the result has ``a = 0`` and ``c``
    carries the whole rotation about the common axis; there the angles (not the matrix) are
    discontinuous, as for any Euler convention.

    Args:
        matrix: ``[..., 3, 3]`` rotation matrices.

    Returns:
        ``[..., 3]`` angles ``(a, b, c)`` in rad.
    """
    m = _checked(matrix, (3, 3), "matrix", "matrix_to_euler_xyz")
    r02, r10, r11 = m[..., 0, 2], m[..., 1, 0], m[..., 1, 1]
    r12, r20, r21, r22 = m[..., 1, 2], m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    # cos(b)^2 from the last column; below ~10 eps cos(b) is treated as 0 (gimbal lock). Safe
    # substitutes keep atan2/sqrt off (0, 0) so gradients stay finite in the untaken branch.
    cb2 = r12 * r12 + r22 * r22
    locked = cb2 < (10.0 * torch.finfo(m.dtype).eps) ** 2
    one = torch.ones_like(cb2)
    a = torch.atan2(torch.where(locked, torch.zeros_like(r12), -r12), torch.where(locked, one, r22))
    cb = torch.where(locked, torch.zeros_like(cb2), torch.sqrt(torch.where(locked, one, cb2)))
    b = torch.atan2(r02, cb)
    # Rx(a)^T R = Ry(b) Rz(c), whose second row is (sin c, cos c, 0).
    sa, ca = torch.sin(a), torch.cos(a)
    c = torch.atan2(ca * r10 + sa * r20, ca * r11 + sa * r21)
    return torch.stack((a, b, c), dim=-1)


def matrix_to_quaternion(matrix: torch.Tensor) -> torch.Tensor:
    """Unit quaternions ``(w, x, y, z)`` of rotation matrices, with ``w >= 0``.

    Uses the numerically best of the four standard formulas per matrix (largest diagonal term), so
    it is accurate for every rotation, including half turns.

    Args:
        matrix: ``[..., 3, 3]`` rotation matrices.

    Returns:
        ``[..., 4]`` unit quaternions in MuJoCo's ``(w, x, y, z)`` order, ``w >= 0``.
    """
    m = _checked(matrix, (3, 3), "matrix", "matrix_to_quaternion")
    r00, r01, r02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    r10, r11, r12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    r20, r21, r22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    # 4 w^2, 4 x^2, 4 y^2, 4 z^2 (they sum to 4, so the largest is >= 1).
    t = torch.stack(
        (1 + r00 + r11 + r22, 1 + r00 - r11 - r22, 1 - r00 + r11 - r22, 1 - r00 - r11 + r22),
        dim=-1,
    )
    sx, sy, sz = r21 - r12, r02 - r20, r10 - r01  # 4 w x, 4 w y, 4 w z
    pxy, pxz, pyz = r01 + r10, r02 + r20, r12 + r21  # 4 x y, 4 x z, 4 y z
    # Row k is 4 q_k * q: divided by 2 sqrt(t_k) = 4 |q_k| it is q (up to sign).
    rows = torch.stack(
        (
            torch.stack((t[..., 0], sx, sy, sz), dim=-1),
            torch.stack((sx, t[..., 1], pxy, pxz), dim=-1),
            torch.stack((sy, pxy, t[..., 2], pyz), dim=-1),
            torch.stack((sz, pxz, pyz, t[..., 3]), dim=-1),
        ),
        dim=-2,
    )
    # Only the chosen row (t >= 1) is used; the clamp keeps the other rows finite for autograd.
    candidates = rows / (2.0 * torch.sqrt(t.clamp(min=0.1))).unsqueeze(-1)
    best = t.argmax(dim=-1, keepdim=True)
    index = best.unsqueeze(-1).expand(*best.shape, 4)
    q = torch.gather(candidates, -2, index).squeeze(-2)
    q = torch.nn.functional.normalize(q, dim=-1)
    return torch.where(q[..., :1] < 0, -q, q)


def quaternion_to_matrix(quaternion: torch.Tensor) -> torch.Tensor:
    """Rotation matrices of quaternions in MuJoCo's ``(w, x, y, z)`` order.

    Args:
        quaternion: ``[..., 4]`` non-zero quaternions ``(w, x, y, z)``; they are normalised here,
            so ``q`` and ``k q`` (``k != 0``) give the same matrix.

    Returns:
        ``[..., 3, 3]`` rotation matrices.
    """
    q = _checked(quaternion, (4,), "quaternion", "quaternion_to_matrix")
    w, x, y, z = q.unbind(-1)
    s = 2.0 / (q * q).sum(dim=-1)
    xx, yy, zz = s * x * x, s * y * y, s * z * z
    xy, xz, yz = s * x * y, s * x * z, s * y * z
    wx, wy, wz = s * w * x, s * w * y, s * w * z
    return _stack_matrix(
        [
            1 - yy - zz, xy - wz, xz + wy,
            xy + wz, 1 - xx - zz, yz - wx,
            xz - wy, yz + wx, 1 - xx - yy,
        ]
    )  # fmt: skip


def _check_quaternion_array(q: Any, func: str) -> torch.Tensor | np.ndarray:
    if not isinstance(q, torch.Tensor | np.ndarray):
        q = np.asarray(q, dtype=float)
    if q.ndim < 1 or q.shape[-1] != 4:
        raise InvalidInputError(
            f"{func}: expected quaternions of shape [..., 4], got shape {list(q.shape)}"
        )
    return q


def quaternion_xyzw_to_wxyz(quaternion: _ArrayT) -> _ArrayT:
    """Reorder ``(x, y, z, w)`` quaternions (MoGaze object files, scipy) to ``(w, x, y, z)``.

    Args:
        quaternion: ``[..., 4]`` tensor or numpy array (lists become numpy arrays).

    Returns:
        ``[..., 4]`` of the same type, scalar first.
    """
    q = _check_quaternion_array(quaternion, "quaternion_xyzw_to_wxyz")
    return q[..., [3, 0, 1, 2]]


def quaternion_wxyz_to_xyzw(quaternion: _ArrayT) -> _ArrayT:
    """Reorder ``(w, x, y, z)`` quaternions (MuJoCo, this package) to ``(x, y, z, w)``.

    Args:
        quaternion: ``[..., 4]`` tensor or numpy array (lists become numpy arrays).

    Returns:
        ``[..., 4]`` of the same type, scalar last.
    """
    q = _check_quaternion_array(quaternion, "quaternion_wxyz_to_xyzw")
    return q[..., [1, 2, 3, 0]]


def matrix_to_rotation_6d(matrix: torch.Tensor) -> torch.Tensor:
    """The 6-D representation of Zhou et al. (2019): the first two columns of ``R``.

    Args:
        matrix: ``[..., 3, 3]`` rotation matrices.

    Returns:
        ``[..., 6]`` = ``(R[..., :, 0], R[..., :, 1])``.
    """
    m = _checked(matrix, (3, 3), "matrix", "matrix_to_rotation_6d")
    return torch.cat((m[..., :, 0], m[..., :, 1]), dim=-1)


def rotation_6d_to_matrix(d6: torch.Tensor) -> torch.Tensor:
    """Rotation matrices from (not necessarily orthonormal) 6-D vectors by Gram–Schmidt.

    With ``d6 = (a1, a2)``: ``b1 = a1 / |a1|``, ``b2`` = the part of ``a2`` orthogonal to ``b1``,
    normalised, ``b3 = b1 × b2``; ``R = [b1 b2 b3]`` (columns). ``a1`` must be non-zero and ``a2``
    not parallel to it (as for any network output almost surely); degenerate inputs give a finite
    but arbitrary result.

    Args:
        d6: ``[..., 6]``.

    Returns:
        ``[..., 3, 3]`` rotation matrices.
    """
    d6 = _checked(d6, (6,), "d6", "rotation_6d_to_matrix")
    a1, a2 = d6[..., :3], d6[..., 3:]
    b1 = torch.nn.functional.normalize(a1, dim=-1)
    b2 = torch.nn.functional.normalize(a2 - (b1 * a2).sum(dim=-1, keepdim=True) * b1, dim=-1)
    b3 = torch.linalg.cross(b1, b2, dim=-1)
    return torch.stack((b1, b2, b3), dim=-1)


def euler_xyz_to_rotation_6d(angles: torch.Tensor) -> torch.Tensor:
    """6-D representation of intrinsic XYZ Euler angles: ``[..., 3]`` rad -> ``[..., 6]``."""
    angles = _checked(angles, (3,), "angles", "euler_xyz_to_rotation_6d")
    # the first two columns of euler_xyz_to_matrix, by the same expressions (bit for bit) but
    # without the third column and the intermediate matrix
    s = torch.sin(angles)
    c = torch.cos(angles)
    sa, sb, sc = s.unbind(-1)
    ca, cb, cc = c.unbind(-1)
    sab, cab = sa * sb, ca * sb
    return torch.stack(
        (
            cb * cc,
            ca * sc + sab * cc,
            sa * sc - cab * cc,
            -cb * sc,
            ca * cc - sab * sc,
            sa * cc + cab * sc,
        ),
        dim=-1,
    )


def rotation_6d_to_euler_xyz(d6: torch.Tensor) -> torch.Tensor:
    """Intrinsic XYZ Euler angles (rad, ranges of :func:`matrix_to_euler_xyz`) of 6-D vectors.

    ``[..., 6]`` -> ``[..., 3]``.
    """
    d6 = _checked(d6, (6,), "d6", "rotation_6d_to_euler_xyz")
    return matrix_to_euler_xyz(rotation_6d_to_matrix(d6))


GRAM_SCHMIDT_EPS = 1e-12
"""The smallest norm Gram-Schmidt divides by (as ``torch.nn.functional.normalize``)."""


def _atan2(y: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """``atan2(y, x)`` from ``torch.atan`` (element-wise exact, gradients finite off (0, 0))."""
    swap = y.abs() > x.abs()
    num = torch.where(swap, x, y)
    den = torch.where(swap, y, x)
    den = torch.where(den == 0, torch.ones_like(den), den)
    t = torch.atan(num / den)  # |num / den| <= 1
    half_pi = torch.full_like(t, math.pi / 2)
    pi = torch.full_like(t, math.pi)
    return torch.where(
        swap,
        torch.copysign(half_pi, y) - t,
        torch.where(x < 0, t + torch.copysign(pi, y), t),
    )


def rotation_6d_to_euler_xyz_elementwise(d6: torch.Tensor) -> torch.Tensor:
    """Intrinsic XYZ Euler angles of 6-D vectors by element-wise operations only: the
    predictors' output conversion (``[..., 6]``, not necessarily orthonormal, -> ``[..., 3]``).

    Gram-Schmidt as :func:`rotation_6d_to_matrix` (norms clamped at 1e-12), then
    ``b = asin(R02)``, ``a = atan2(-R12, R22)``, ``c = atan2(-R01, R00)``, with ``atan2`` built
    from ``torch.atan`` (:func:`_atan2`), so that the result for one vector does not depend on what
    else is in the tensor (``torch.atan2``'s CPU kernel rounds differently in the vectorised body
    and the tail of a tensor). It agrees with :func:`rotation_6d_to_euler_xyz` to rounding error
    away from gimbal lock; at gimbal lock (``|b| = pi/2``) only that one keeps the rotation about
    the common axis. The NumPy kernels of the predictor (``predict/cpu_kernel.py``,
    ``predict/adjoint.py``) are tested against this definition.
    """
    x1, y1, z1, x2, y2, z2 = d6.unbind(-1)
    n1 = torch.sqrt(x1 * x1 + y1 * y1 + z1 * z1).clamp_min(GRAM_SCHMIDT_EPS)
    x1, y1, z1 = x1 / n1, y1 / n1, z1 / n1
    dot = x1 * x2 + y1 * y2 + z1 * z2
    x2, y2, z2 = x2 - dot * x1, y2 - dot * y1, z2 - dot * z1
    n2 = torch.sqrt(x2 * x2 + y2 * y2 + z2 * z2).clamp_min(GRAM_SCHMIDT_EPS)
    x2, y2, z2 = x2 / n2, y2 / n2, z2 / n2
    # third column b1 x b2 = (R02, R12, R22)
    r02 = y1 * z2 - z1 * y2
    r12 = z1 * x2 - x1 * z2
    r22 = x1 * y2 - y1 * x2
    a = _atan2(-r12, r22)
    b = torch.asin(r02.clamp(-1.0, 1.0))
    c = _atan2(-x2, x1)
    return torch.stack((a, b, c), dim=-1)


def geodesic_angle(matrix1: torch.Tensor, matrix2: torch.Tensor) -> torch.Tensor:
    """Angle of the relative rotation ``R1ᵀ R2`` in rad, in [0, π].

    Equals ``2 arccos |<q1, q2>|`` but is computed as ``atan2(|vee(R - Rᵀ)|, tr(R) - 1)`` with
    ``R = R1ᵀ R2``, which is accurate at small angles and near π (``arccos`` is not). The gradient
    is finite everywhere; at identical rotations (a minimum of the angle, like ``|x|`` at 0) it is
    0.

    Args:
        matrix1: ``[..., 3, 3]`` rotation matrices.
        matrix2: ``[..., 3, 3]`` rotation matrices, broadcastable with ``matrix1``.

    Returns:
        ``[...]`` angles in rad.
    """
    m1 = _checked(matrix1, (3, 3), "matrix1", "geodesic_angle")
    m2 = _checked(matrix2, (3, 3), "matrix2", "geodesic_angle")
    try:
        r = m1.transpose(-1, -2) @ m2
    except RuntimeError as exc:
        raise InvalidInputError(
            f"geodesic_angle: batch shapes {list(m1.shape[:-2])} and {list(m2.shape[:-2])} "
            "do not broadcast"
        ) from exc
    # vee(R - R^T) = 2 sin(theta) axis; tr(R) - 1 = 2 cos(theta).
    v = torch.stack(
        (r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]),
        dim=-1,
    )
    sq = (v * v).sum(dim=-1)
    positive = sq > 0
    sin2 = torch.where(positive, torch.sqrt(torch.where(positive, sq, torch.ones_like(sq))), 0.0)
    cos2 = r.diagonal(dim1=-2, dim2=-1).sum(dim=-1) - 1.0
    return torch.atan2(sin2, cos2)


def yaw_matrix(theta: torch.Tensor | float) -> torch.Tensor:
    """Rotation about the world z axis by ``theta`` (rad, counter-clockwise seen from above).

    Args:
        theta: ``[...]`` angles (a Python float gives one matrix in the default dtype).

    Returns:
        ``[..., 3, 3]`` matrices ``Rz(theta)``.
    """
    t = _as_float_tensor(theta, "theta", "yaw_matrix")
    s, c = torch.sin(t), torch.cos(t)
    zero, one = torch.zeros_like(t), torch.ones_like(t)
    return _stack_matrix([c, -s, zero, s, c, zero, zero, zero, one])
