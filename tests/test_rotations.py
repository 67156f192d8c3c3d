"""Tests of hrc_envs.kinematics.rotations: conversions, round trips, scipy agreement, gradients."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from hrc_envs.data.gaze_synth import joint_poses
from hrc_envs.data.synthetic.geometry import euler_to_matrix, matrix_to_euler
from hrc_envs.errors import InvalidInputError
from hrc_envs.kinematics.rotations import (
    euler_xyz_to_matrix,
    euler_xyz_to_rotation_6d,
    geodesic_angle,
    matrix_to_euler_xyz,
    matrix_to_quaternion,
    matrix_to_rotation_6d,
    quaternion_to_matrix,
    quaternion_wxyz_to_xyzw,
    quaternion_xyzw_to_wxyz,
    rotation_6d_to_euler_xyz,
    rotation_6d_to_euler_xyz_elementwise,
    rotation_6d_to_matrix,
    yaw_matrix,
)

DTYPES = [torch.float32, torch.float64]
TOL = {torch.float32: 2e-5, torch.float64: 1e-12}


def random_angles(n: int, dtype: torch.dtype, seed: int = 0) -> torch.Tensor:
    """Angles over several turns, including a share exactly at and near gimbal lock."""
    gen = torch.Generator().manual_seed(seed)
    angles = (torch.rand(n, 3, generator=gen, dtype=torch.float64) * 2 - 1) * 2 * math.pi
    k = n // 4
    near = torch.tensor([0.0, 1e-9, -1e-7, 1e-5, 1e-3], dtype=torch.float64)
    signs = torch.where(torch.rand(k, generator=gen) < 0.5, -1.0, 1.0).double()
    angles[:k, 1] = signs * (math.pi / 2 - near[torch.arange(k) % len(near)])
    return angles.to(dtype)


def random_matrices(n: int, dtype: torch.dtype, seed: int = 0) -> torch.Tensor:
    return torch.from_numpy(Rotation.random(n, random_state=seed).as_matrix()).to(dtype)


@pytest.mark.parametrize("dtype", DTYPES)
def test_euler_xyz_to_matrix_agrees_with_scipy_intrinsic_xyz(dtype: torch.dtype) -> None:
    angles = random_angles(200, dtype)
    expected = Rotation.from_euler("XYZ", angles.double().numpy()).as_matrix()
    np.testing.assert_allclose(
        euler_xyz_to_matrix(angles).double().numpy(), expected, atol=TOL[dtype]
    )


def test_euler_xyz_to_matrix_is_rx_times_ry_times_rz() -> None:
    a, b, c = 0.3, -1.1, 2.0
    rx = Rotation.from_rotvec([a, 0, 0]).as_matrix()
    ry = Rotation.from_rotvec([0, b, 0]).as_matrix()
    rz = Rotation.from_rotvec([0, 0, c]).as_matrix()
    result = euler_xyz_to_matrix(torch.tensor([a, b, c], dtype=torch.float64)).numpy()
    np.testing.assert_allclose(result, rx @ ry @ rz, atol=1e-14)


@pytest.mark.parametrize("dtype", DTYPES)
def test_matrix_to_euler_round_trip_reproduces_matrix_even_at_gimbal_lock(
    dtype: torch.dtype,
) -> None:
    angles = random_angles(400, dtype)
    matrices = euler_xyz_to_matrix(angles)
    back = euler_xyz_to_matrix(matrix_to_euler_xyz(matrices))
    assert (back - matrices).abs().max().item() < 10 * TOL[dtype] + 1e-15


@pytest.mark.parametrize("dtype", DTYPES)
def test_matrix_to_euler_returns_angles_in_documented_ranges(dtype: torch.dtype) -> None:
    euler = matrix_to_euler_xyz(euler_xyz_to_matrix(random_angles(400, dtype)))
    pi = math.pi + 1e-6
    assert euler[:, 0].abs().max() <= pi
    assert euler[:, 1].abs().max() <= math.pi / 2 + 1e-6
    assert euler[:, 2].abs().max() <= pi


def test_matrix_to_euler_recovers_angles_away_from_gimbal_lock() -> None:
    gen = torch.Generator().manual_seed(3)
    angles = torch.rand(100, 3, generator=gen, dtype=torch.float64) * 2 - 1
    angles *= torch.tensor(
        [math.pi * 0.99, math.pi / 2 * 0.99, math.pi * 0.99], dtype=torch.float64
    )
    torch.testing.assert_close(matrix_to_euler_xyz(euler_xyz_to_matrix(angles)), angles)


def test_matrix_to_euler_at_exact_gimbal_lock_puts_the_rotation_into_the_last_angle() -> None:
    angles = torch.tensor([[0.4, math.pi / 2, 0.3], [0.4, -math.pi / 2, 0.3]], dtype=torch.float64)
    euler = matrix_to_euler_xyz(euler_xyz_to_matrix(angles))
    torch.testing.assert_close(euler[:, 0], torch.zeros(2, dtype=torch.float64))
    torch.testing.assert_close(euler[:, 1], angles[:, 1])
    # b = +pi/2: only a + c is defined; b = -pi/2: only c - a.
    torch.testing.assert_close(euler[:, 2], torch.tensor([0.7, -0.1], dtype=torch.float64))


def test_matrix_to_euler_gradient_is_finite_at_gimbal_lock() -> None:
    angles = torch.tensor([0.4, math.pi / 2, 0.3], dtype=torch.float64)
    matrix = euler_xyz_to_matrix(angles).requires_grad_(True)
    matrix_to_euler_xyz(matrix).sum().backward()
    assert matrix.grad is not None and torch.isfinite(matrix.grad).all()


@pytest.mark.parametrize("dtype", DTYPES)
def test_quaternion_round_trip_and_scipy_agreement(dtype: torch.dtype) -> None:
    matrices = random_matrices(300, dtype)
    q = matrix_to_quaternion(matrices)
    assert (q[:, 0] >= 0).all()
    torch.testing.assert_close(q.norm(dim=-1), torch.ones(300, dtype=dtype))
    expected = quaternion_xyzw_to_wxyz(Rotation.from_matrix(matrices.double().numpy()).as_quat())
    expected *= np.sign(expected[:, :1])
    np.testing.assert_allclose(q.double().numpy(), expected, atol=TOL[dtype])
    back = quaternion_to_matrix(q)
    assert (back - matrices).abs().max().item() < 5 * TOL[dtype]


def test_matrix_to_quaternion_is_accurate_for_half_turns() -> None:
    axes = torch.nn.functional.normalize(torch.randn(50, 3, dtype=torch.float64), dim=-1)
    matrices = torch.from_numpy(Rotation.from_rotvec((math.pi * axes).numpy()).as_matrix())
    q = matrix_to_quaternion(matrices)
    assert q[:, 0].abs().max() < 1e-7
    torch.testing.assert_close(quaternion_to_matrix(q), matrices)


def test_quaternion_to_matrix_normalises_its_input() -> None:
    q = torch.tensor([0.9, 0.1, -0.3, 0.2], dtype=torch.float64)
    torch.testing.assert_close(quaternion_to_matrix(3.0 * q), quaternion_to_matrix(q))
    expected = Rotation.from_quat(quaternion_wxyz_to_xyzw(q.numpy())).as_matrix()
    np.testing.assert_allclose(quaternion_to_matrix(q).numpy(), expected, atol=1e-14)


def test_quaternion_order_helpers_are_inverse_and_keep_the_array_type() -> None:
    xyzw = np.array([[0.1, 0.2, 0.3, 0.9]])
    wxyz = quaternion_xyzw_to_wxyz(xyzw)
    assert isinstance(wxyz, np.ndarray)
    np.testing.assert_array_equal(wxyz, [[0.9, 0.1, 0.2, 0.3]])
    np.testing.assert_array_equal(quaternion_wxyz_to_xyzw(wxyz), xyzw)
    t = quaternion_xyzw_to_wxyz(torch.from_numpy(xyzw))
    assert isinstance(t, torch.Tensor)
    torch.testing.assert_close(quaternion_wxyz_to_xyzw(t), torch.from_numpy(xyzw))


@pytest.mark.parametrize("dtype", DTYPES)
def test_rotation_6d_is_the_first_two_columns_and_round_trips(dtype: torch.dtype) -> None:
    matrices = random_matrices(200, dtype, seed=1)
    d6 = matrix_to_rotation_6d(matrices)
    torch.testing.assert_close(d6[:, :3], matrices[:, :, 0])
    torch.testing.assert_close(d6[:, 3:], matrices[:, :, 1])
    assert (rotation_6d_to_matrix(d6) - matrices).abs().max().item() < 5 * TOL[dtype]


def test_rotation_6d_to_matrix_makes_proper_rotations_from_arbitrary_vectors() -> None:
    d6 = torch.randn(100, 6, dtype=torch.float64, generator=torch.Generator().manual_seed(5))
    matrices = rotation_6d_to_matrix(d6)
    eye = torch.eye(3, dtype=torch.float64).expand(100, 3, 3)
    torch.testing.assert_close(matrices.transpose(-1, -2) @ matrices, eye)
    torch.testing.assert_close(torch.linalg.det(matrices), torch.ones(100, dtype=torch.float64))
    # The first column is the normalised first vector (Gram-Schmidt order).
    torch.testing.assert_close(matrices[:, :, 0], torch.nn.functional.normalize(d6[:, :3], dim=-1))


def test_euler_and_6d_convert_both_ways() -> None:
    angles = random_angles(100, torch.float64, seed=7)
    d6 = euler_xyz_to_rotation_6d(angles)
    assert d6.shape == (100, 6)
    back = euler_xyz_to_matrix(rotation_6d_to_euler_xyz(d6))
    torch.testing.assert_close(back, euler_xyz_to_matrix(angles))


@pytest.mark.parametrize("dtype", DTYPES)
def test_geodesic_angle_agrees_with_scipy_relative_rotation_magnitude(dtype: torch.dtype) -> None:
    r1, r2 = random_matrices(300, dtype, seed=2), random_matrices(300, dtype, seed=3)
    # Also small and near-half-turn relative rotations.
    small = Rotation.from_rotvec(np.random.default_rng(0).normal(size=(50, 3)) * 1e-4)
    r2[:50] = r1[:50] @ torch.from_numpy(small.as_matrix()).to(dtype)
    angle = geodesic_angle(r1, r2)
    rel = Rotation.from_matrix(r1.double().numpy()).inv() * Rotation.from_matrix(
        r2.double().numpy()
    )
    atol = 1e-12 if dtype == torch.float64 else 2e-4
    np.testing.assert_allclose(angle.double().numpy(), rel.magnitude(), atol=atol)


def test_geodesic_angle_is_exact_near_a_half_turn() -> None:
    r1 = random_matrices(20, torch.float64, seed=4)
    axes = torch.nn.functional.normalize(torch.randn(20, 3, dtype=torch.float64), dim=-1)
    angles = math.pi - torch.logspace(-9, -1, 20, dtype=torch.float64)
    rel = torch.from_numpy(Rotation.from_rotvec((angles[:, None] * axes).numpy()).as_matrix())
    torch.testing.assert_close(geodesic_angle(r1, r1 @ rel), angles, atol=1e-12, rtol=0)


def test_geodesic_angle_is_zero_with_finite_gradient_at_identical_rotations() -> None:
    r = random_matrices(4, torch.float64, seed=6).requires_grad_(True)
    angle = geodesic_angle(r, r.detach().clone())
    assert angle.abs().max() < 1e-7
    angle.sum().backward()
    assert r.grad is not None and torch.isfinite(r.grad).all()


def test_geodesic_angle_broadcasts_batch_dimensions() -> None:
    r1 = random_matrices(5, torch.float64)[:, None]  # [5, 1, 3, 3]
    r2 = random_matrices(3, torch.float64, seed=9)[None]  # [1, 3, 3, 3]
    assert geodesic_angle(r1, r2).shape == (5, 3)


def test_yaw_matrix_rotates_about_world_z_counter_clockwise() -> None:
    theta = torch.tensor([0.0, math.pi / 2, -0.7], dtype=torch.float64)
    m = yaw_matrix(theta)
    torch.testing.assert_close(
        m, euler_xyz_to_matrix(torch.stack([0 * theta, 0 * theta, theta], -1))
    )
    x = torch.tensor([1.0, 0.0, 0.0], dtype=torch.float64)
    torch.testing.assert_close(m[1] @ x, torch.tensor([0.0, 1.0, 0.0], dtype=torch.float64))
    assert yaw_matrix(0.3).shape == (3, 3)


def test_functions_accept_leading_batch_dimensions_and_numpy() -> None:
    angles = np.random.default_rng(1).normal(size=(2, 4, 3))
    m = euler_xyz_to_matrix(angles)
    assert m.shape == (2, 4, 3, 3) and m.dtype == torch.float64
    assert matrix_to_quaternion(m).shape == (2, 4, 4)
    assert matrix_to_rotation_6d(m).shape == (2, 4, 6)
    assert matrix_to_euler_xyz(m).shape == (2, 4, 3)
    assert euler_xyz_to_matrix(torch.zeros(3, dtype=torch.float32)).dtype == torch.float32


def test_gradcheck_euler_xyz_to_matrix() -> None:
    angles = random_angles(6, torch.float64, seed=11).requires_grad_(True)
    assert torch.autograd.gradcheck(euler_xyz_to_matrix, (angles,))


def test_gradcheck_rotation_6d_to_matrix() -> None:
    d6 = torch.randn(5, 6, dtype=torch.float64, generator=torch.Generator().manual_seed(12))
    assert torch.autograd.gradcheck(rotation_6d_to_matrix, (d6.requires_grad_(True),))


def test_gradcheck_geodesic_angle() -> None:
    r1 = random_matrices(5, torch.float64, seed=13).requires_grad_(True)
    r2 = random_matrices(5, torch.float64, seed=14).requires_grad_(True)
    assert torch.autograd.gradcheck(geodesic_angle, (r1, r2))


def test_gradcheck_matrix_to_quaternion_and_back() -> None:
    m = random_matrices(4, torch.float64, seed=15).requires_grad_(True)
    assert torch.autograd.gradcheck(matrix_to_quaternion, (m,))
    q = matrix_to_quaternion(m).detach().requires_grad_(True)
    assert torch.autograd.gradcheck(quaternion_to_matrix, (q,))


@pytest.mark.parametrize(
    ("func", "bad", "expected"),
    [
        (
            euler_xyz_to_matrix,
            torch.zeros(4, 2),
            r"angles of shape \[\.\.\., 3\], got shape \[4, 2\]",
        ),
        (matrix_to_euler_xyz, torch.zeros(3, 4), r"matrix of shape \[\.\.\., 3, 3\]"),
        (
            matrix_to_quaternion,
            torch.zeros(9),
            r"matrix of shape \[\.\.\., 3, 3\], got shape \[9\]",
        ),
        (quaternion_to_matrix, torch.zeros(2, 3), r"quaternion of shape \[\.\.\., 4\]"),
        (matrix_to_rotation_6d, torch.zeros(3), r"matrix of shape \[\.\.\., 3, 3\]"),
        (rotation_6d_to_matrix, torch.zeros(5), r"d6 of shape \[\.\.\., 6\], got shape \[5\]"),
        (euler_xyz_to_rotation_6d, torch.zeros(6), r"angles of shape \[\.\.\., 3\]"),
        (rotation_6d_to_euler_xyz, torch.zeros(3), r"d6 of shape \[\.\.\., 6\]"),
        (quaternion_xyzw_to_wxyz, np.zeros(3), r"quaternions of shape \[\.\.\., 4\]"),
        (quaternion_wxyz_to_xyzw, torch.zeros(2, 5), r"quaternions of shape \[\.\.\., 4\]"),
    ],
)
def test_bad_shapes_raise_errors_naming_the_expected_shape(func, bad, expected: str) -> None:
    with pytest.raises(InvalidInputError, match=expected):
        func(bad)


def test_geodesic_angle_rejects_bad_shapes_and_unbroadcastable_batches() -> None:
    with pytest.raises(InvalidInputError, match=r"matrix2 of shape \[\.\.\., 3, 3\]"):
        geodesic_angle(torch.eye(3), torch.zeros(3, 2))
    with pytest.raises(InvalidInputError, match="do not broadcast"):
        geodesic_angle(torch.eye(3).expand(4, 3, 3), torch.eye(3).expand(5, 3, 3))


def test_non_numeric_inputs_raise_invalid_input() -> None:
    with pytest.raises(InvalidInputError, match="real numbers"):
        euler_xyz_to_matrix(torch.zeros(3, dtype=torch.bool))
    with pytest.raises(InvalidInputError, match="tensor or an array of numbers"):
        yaw_matrix("north")


def test_elementwise_6d_to_euler_agrees_with_the_matrix_route_and_ignores_the_rest_of_the_tensor():
    d6 = torch.randn(300, 6, dtype=torch.float64, generator=torch.Generator().manual_seed(11))
    angles = rotation_6d_to_euler_xyz_elementwise(d6)
    torch.testing.assert_close(angles, rotation_6d_to_euler_xyz(d6), rtol=0, atol=1e-12)
    torch.testing.assert_close(euler_xyz_to_matrix(angles), rotation_6d_to_matrix(d6))
    assert all(
        torch.equal(angles[i], rotation_6d_to_euler_xyz_elementwise(d6[i])) for i in range(7)
    )


def test_numpy_euler_twins_agree_with_the_torch_conversions():
    angles = random_angles(400, torch.float64, seed=12)
    m = euler_to_matrix(angles.numpy())
    torch.testing.assert_close(torch.from_numpy(m), euler_xyz_to_matrix(angles), rtol=0, atol=1e-15)
    # small batches (what the synthetic generator converts) are bit for bit the torch result
    assert np.array_equal(
        euler_to_matrix(angles[:21].numpy()), euler_xyz_to_matrix(angles[:21]).numpy()
    )
    away = angles[100:]  # matrix_to_euler is documented for |b| away from pi/2
    back = matrix_to_euler(euler_xyz_to_matrix(away).numpy())
    torch.testing.assert_close(
        torch.from_numpy(back), matrix_to_euler_xyz(euler_xyz_to_matrix(away))
    )


def test_numpy_joint_chain_agrees_with_the_torch_human_kinematics():
    from hrc_envs.kinematics.human import DEFAULT_OFFSETS, JOINT_NAMES, HumanKinematics

    rng = np.random.default_rng(13)
    human = rng.uniform(-1.0, 1.0, (50, 66))
    fk = HumanKinematics(DEFAULT_OFFSETS).forward(torch.from_numpy(human))
    for joint in ("rAnkle", "head", "rWrist"):
        position, rotation = joint_poses(human, DEFAULT_OFFSETS, joint)
        j = JOINT_NAMES.index(joint)
        np.testing.assert_allclose(position, fk.positions[:, j].numpy(), rtol=0, atol=1e-12)
        np.testing.assert_allclose(rotation, fk.rotations[:, j].numpy(), rtol=0, atol=1e-12)
