"""The single-history NumPy helpers of hrc_envs.predict.cpu_kernel: the 6-D -> Euler conversion
(against the torch reference on random, near-singular and gimbal-locked rotations and angles near
+-pi), the conversion of whole predicted sequences, and the history preparation in float64."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import torch
from test_predict_models import _history, _model

from hrc_envs.errors import InvalidInputError
from hrc_envs.kinematics.rotations import (
    euler_xyz_to_matrix,
    euler_xyz_to_rotation_6d,
    rotation_6d_to_matrix,
)
from hrc_envs.predict.cpu_kernel import IDENTITY, poses_to_states, rotation_6d_to_euler_into
from hrc_envs.predict.representation import HeadingFrame, from_heading_frame, pose6d_to_state

EPS64 = float(np.finfo(np.float64).eps)


def _euler(d6: np.ndarray) -> np.ndarray:
    """The fast conversion of ``[N, 6]`` rotations to ``[N, 3]`` angles, with every NumPy
    warning (division by zero, invalid value) raised as an error."""
    out = np.empty((3, d6.shape[0]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rotation_6d_to_euler_into(np.ascontiguousarray(d6.T), out)
    return out.T


def _reference(d6: np.ndarray) -> np.ndarray:
    """``pose6d_to_state``'s angles of ``[N, 6]`` rotations, in float64."""
    n = d6.shape[0]
    pose = torch.cat((torch.zeros(n, 3, dtype=torch.float64), torch.from_numpy(d6)), 1)
    pose = torch.cat((pose, torch.zeros(n, 120, dtype=torch.float64)), 1)  # 21 joints
    return pose6d_to_state(pose)[:, 3:6].numpy()


def _matrix_error(angles: np.ndarray, d6: np.ndarray) -> np.ndarray:
    """Per rotation, the largest entry of ``R(angles) - GramSchmidt(d6)``: the angles' rotation
    against the one the 6-D stands for (well defined at gimbal lock, where the angles are not),
    divided by the conditioning of the problem: a rounding ``eps`` of ``R02`` moves
    ``b = asin(R02)`` by ``eps / cos b`` (by ``sqrt(2 eps)`` at the lock itself), and one of
    the columns moves the second axis by ``eps / sin(angle between the columns)``."""
    ours = euler_xyz_to_matrix(torch.from_numpy(angles))
    expected = rotation_6d_to_matrix(torch.from_numpy(d6))
    error = (ours - expected).abs().amax((-2, -1)).numpy()
    c1, c2 = d6[:, :3], d6[:, 3:]
    sine = np.linalg.norm(np.cross(c1, c2), axis=1) / (
        np.linalg.norm(c1, axis=1) * np.linalg.norm(c2, axis=1)
    )
    lock = np.maximum(np.abs(np.cos(angles[:, 1])), math.sqrt(EPS64))
    return error * lock * sine


def _wrapped(a: np.ndarray) -> np.ndarray:
    """Angle differences folded into [-pi, pi] (an angle of pi and one of -pi are equal)."""
    return np.abs(np.remainder(a + math.pi, 2 * math.pi) - math.pi)


def test_fast_euler_equals_the_reference_on_random_unnormalised_6d() -> None:
    d6 = np.random.default_rng(0).standard_normal((20000, 6)) * 3  # far from orthonormal
    got, expected = _euler(d6), _reference(d6)
    assert np.isfinite(got).all()
    assert np.abs(got).max() <= math.pi
    # rounding of a few operations on numbers of order one, float64
    assert _wrapped(got - expected).max() <= 1e3 * EPS64
    assert _matrix_error(got, d6).max() <= 1e2 * EPS64
    assert _matrix_error(expected, d6).max() <= 1e2 * EPS64  # the bound holds for the reference


def test_fast_euler_on_near_singular_6d() -> None:
    """Nearly parallel columns (angle 1e-6 between them) and columns scaled by 1e-60 or 1e60:
    the rotation Gram-Schmidt gives is recovered to the conditioning of the input (a relative
    perturbation eps of the columns moves the second axis by about eps / 1e-6). (The fast
    conversion squares products of two components, so columns must stay within about 1e-75
    and 1e75 in size, against 1e-150 and 1e150 for the reference; the network's are of order
    one.)"""
    rng = np.random.default_rng(1)
    c1 = rng.standard_normal((2000, 3))
    c2 = c1 + 1e-6 * rng.standard_normal((2000, 3))
    near = np.concatenate((c1, c2), 1)
    got = _euler(near)
    assert _matrix_error(got, near).max() <= 1e3 * EPS64 / 1e-6
    d6 = rng.standard_normal((2000, 6))
    for scale in (1e-60, 1e60):  # same rotations, tiny or huge columns
        assert _wrapped(_euler(scale * d6) - _euler(d6)).max() <= 1e3 * EPS64


def test_fast_euler_of_degenerate_6d_is_finite_and_warning_free() -> None:
    c = np.array([0.3, -0.2, 0.9])
    degenerate = np.array(
        [
            [0, 0, 0, 0, 0, 0],  # no columns at all
            [*c, *(2 * c)],  # parallel columns
            [0, 0, 0, *c],  # a zero first column
            [*c, 0, 0, 0],  # a zero second column
        ],
        dtype=np.float64,
    )
    got = _euler(degenerate)  # raises on a NumPy warning
    assert np.isfinite(got).all()


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_fast_euler_at_and_near_gimbal_lock(sign: float) -> None:
    """b = +-pi/2 (R02 = +-1), exactly and up to 1e-9 away: only a -+ c is defined at the lock,
    so the rotations are compared; b itself is asin of R02 (float64 rounding of R02, about
    1e-16, moves it by at most sqrt(2e-16) = 1.5e-8)."""
    rng = np.random.default_rng(2)
    n = 500
    a = rng.uniform(-math.pi, math.pi, n)
    c = rng.uniform(-math.pi, math.pi, n)
    offset = np.concatenate((np.zeros(n // 2), rng.uniform(-1e-9, 1e-9, n - n // 2)))
    b = sign * (math.pi / 2 - np.abs(offset))
    angles = torch.from_numpy(np.stack((a, b, c), 1))
    d6 = euler_xyz_to_rotation_6d(angles).numpy()
    got = _euler(d6)
    assert np.isfinite(got).all()
    assert np.abs(got[:, 1] - b).max() <= 2e-8
    assert _matrix_error(got, d6).max() <= 1e2 * EPS64
    assert _matrix_error(_reference(d6), d6).max() <= 1e2 * EPS64  # the reference does as well


def test_fast_euler_for_angles_near_plus_minus_pi() -> None:
    """a and c within 1e-12 of +-pi (atan2 near its branch cut), b away from the lock."""
    rng = np.random.default_rng(3)
    n = 1000
    near_pi = math.pi - rng.uniform(0, 1e-12, (n, 2))
    signs = rng.choice([-1.0, 1.0], (n, 2))
    a, c = (signs * near_pi).T
    b = rng.uniform(-1.2, 1.2, n)
    angles = np.stack((a, b, c), 1)
    d6 = euler_xyz_to_rotation_6d(torch.from_numpy(angles)).numpy()
    got = _euler(d6)
    assert np.abs(got).max() <= math.pi
    assert _wrapped(got - angles).max() <= 1e3 * EPS64
    assert _wrapped(got - _reference(d6)).max() <= 1e3 * EPS64


@pytest.mark.parametrize("frame", [IDENTITY, (0.4, -1.3, math.cos(2.5), math.sin(2.5))])
def test_poses_to_states_equals_the_torch_conversion(frame) -> None:
    """Whole sequences with and without a heading frame against from_heading_frame and
    pose6d_to_state in float64; the float32 output is the float64 one rounded; a frame's
    result does not depend on the other frames converted with it."""
    rng = np.random.default_rng(4)
    poses = rng.standard_normal((37, 129)).astype(np.float32)
    world = torch.from_numpy(poses.astype(np.float64))[None]
    if frame != IDENTITY:
        world = from_heading_frame(
            world, HeadingFrame(*(torch.tensor([v], dtype=torch.float64) for v in frame))
        )
    expected = pose6d_to_state(world)[0].numpy()
    got = poses_to_states(poses, frame)
    assert got.dtype == np.float64
    assert np.abs(got[:, :3] - expected[:, :3]).max() <= 1e2 * EPS64
    assert _wrapped(got[:, 3:] - expected[:, 3:]).max() <= 1e3 * EPS64
    single = poses_to_states(poses, frame, np.float32)
    assert single.dtype == np.float32 and np.array_equal(single, got.astype(np.float32))
    assert np.array_equal(poses_to_states(poses[5:9], frame), got[5:9])
    assert np.array_equal(poses_to_states(poses[:1], frame), got[:1])


def test_numpy_history_preparation_matches_the_torch_one_in_float64() -> None:
    """PVRED in float64: encoder inputs, first frame, velocity and heading of the NumPy path
    against ``_prepare`` to float64 rounding."""
    model = _model("pvred", hidden=13).double()
    history = _history(1, seed=6, dtype=torch.float64)
    inputs, frame, velocity, heading = model._prepare(history)
    np_inputs, np_frame, np_velocity, np_heading = model._prepare_one(history)
    assert np_inputs.dtype == np.float64
    assert np.abs(np_inputs - inputs[0].numpy()).max() <= 1e2 * EPS64
    assert np.abs(np_frame - frame[0].numpy()).max() <= 1e2 * EPS64
    assert np.abs(np_velocity - velocity[0].numpy()).max() <= 1e2 * EPS64
    assert np.allclose(np_heading, [float(t[0]) for t in heading], rtol=0, atol=1e2 * EPS64)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_history_check_rejects_any_nan_or_inf_and_accepts_huge_values(dtype) -> None:
    model = _model("pvred", hidden=13).to(dtype)
    huge = torch.full((1, 20, 66), 3e38, dtype=dtype)  # finite; its float32 sum overflows
    assert model._check_history(huge) is huge
    with torch.inference_mode():
        assert torch.isfinite(model.rollout(_history(1, dtype=dtype), 2)).all()
    for row, col in ((0, 0), (7, 40), (19, 65)):
        for value in (float("nan"), float("inf"), -float("inf")):
            bad = _history(1, dtype=dtype).clone()
            bad[0, row, col] = value
            with pytest.raises(InvalidInputError, match="NaN/inf"):
                model._check_history(bad)
            with torch.inference_mode(), pytest.raises(InvalidInputError, match="NaN/inf"):
                model.rollout(bad, 3)  # the single-history path tests its own array


@pytest.mark.parametrize(
    ("arch", "heading", "velocity"), [("pvred", True, True), ("basic", False, False)]
)
def test_kernel_plans_equal_the_free_functions_and_follow_the_length(
    arch: str, heading: bool, velocity: bool
) -> None:
    """A kernel's kept history and conversion plans give what prepare_history and
    poses_to_states give (bit for bit), also when the history length or horizon changes and
    comes back."""
    from hrc_envs.predict.cpu_kernel import prepare_history

    model = _model(arch, hidden=13)
    kernel = model._numpy_kernel(torch.float32)
    rng = np.random.default_rng(5)
    try:
        for frames, steps in ((20, 40), (9, 7), (20, 40)):
            history = _history(1, frames=frames, seed=frames)[0].numpy()
            got = kernel.prepare(history, heading_relative=heading, velocity_input=velocity)
            expected = prepare_history(history, heading_relative=heading, velocity_input=velocity)
            for a, b in zip(got[:3], expected[:3], strict=True):
                assert (a is None and b is None) or np.array_equal(a, b)
            assert got[3] == expected[3]
            poses = rng.standard_normal((steps, 129)).astype(np.float32)
            frame = got[3]
            assert np.array_equal(
                kernel.to_states(poses, frame, np.float32),
                poses_to_states(poses, frame, np.float32),
            )
    finally:
        model._numpy_kernel_done(kernel)
