"""The predictors' inference kernel and stepper (hrc_envs.predict.recurrent): agreement with the
autograd path, controls and goals on the kernel, buffer reuse, the environments' stepper."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from test_predict_models import _goal, _history, _model, _placements_for

from hrc_envs.errors import InvalidInputError
from hrc_envs.predict.recurrent import rotation_6d_to_euler_numpy
from hrc_envs.predict.representation import from_heading_frame, pose6d_to_state

REL = 1e-6
"""Tolerance of fast against autograd path, relative to the largest value: float32 rounding."""


def _close(a: torch.Tensor, b: torch.Tensor, rel: float = REL) -> bool:
    return bool((a - b).abs().max() <= rel * b.abs().max())


@pytest.mark.parametrize("batch", [1, 3])  # 1: the NumPy kernel, 3: the torch kernel
@pytest.mark.parametrize(
    ("arch", "layers"),
    [("basic", 2), ("residual", 1), ("pvred", 1), ("pvred", 2), ("goal_pvred", 2)],
)
def test_kernel_with_controls_and_goal_matches_the_autograd_path_for_every_placement(
    arch: str, layers: int, batch: int
) -> None:
    history, goal = _history(batch), _goal(batch)
    gen = torch.Generator().manual_seed(3)
    for placement in _placements_for(arch):
        model = _model(arch, hidden=13, layers=layers, controls=placement)
        g = goal if model.takes_goal else None
        u = 0.02 * torch.randn(batch, 7, model.controls_dim, generator=gen)
        with torch.inference_mode():
            fast = model.rollout_6d(history, 7, u, g)
        slow = model.rollout_6d(history, 7, u, g)
        assert slow.requires_grad and not fast.requires_grad
        assert _close(fast, slow.detach()), placement
        # the controls really act on the kernel (not silently dropped)
        with torch.inference_mode():
            plain = model.rollout_6d(history, 7, None, g)
        assert not _close(fast, plain, 1e-4), placement


@pytest.mark.parametrize("batch", [1, 2])
def test_kernel_follows_a_time_varying_goal_like_the_autograd_path(batch: int) -> None:
    model = _model("goal_pvred", hidden=13)
    goals = 0.5 * torch.randn(batch, 6, 6, generator=torch.Generator().manual_seed(4))
    with torch.inference_mode():
        fast = model.rollout_6d(_history(batch), 6, goal=goals)
        fixed = model.rollout_6d(_history(batch), 6, goal=goals[:, 0])
    assert _close(fast, model.rollout_6d(_history(batch), 6, goal=goals).detach())
    assert not _close(fast, fixed, 1e-4)  # the goal of every step is read


@pytest.mark.parametrize("batch", [1, 2])
def test_frozen_weights_with_grad_enabled_take_the_kernel_and_tracked_controls_do_not(
    batch: int,
) -> None:
    model = _model("pvred", hidden=13).requires_grad_(False)
    history = _history(batch)
    out = model.rollout(history, 5)  # nothing requires grad: the kernel, no graph
    assert not out.requires_grad
    u = torch.zeros(batch, 5, model.controls_dim, requires_grad=True)
    tracked = model.rollout(history, 5, u)
    assert tracked.requires_grad  # the planner's path: differentiable in the controls
    tracked.sum().backward()
    assert u.grad is not None and torch.isfinite(u.grad).all()
    assert _close(out, tracked.detach())


@pytest.mark.parametrize("batch", [1, 2])
def test_reused_kernel_buffers_give_the_same_rollout_and_see_weight_changes(batch: int) -> None:
    model = _model("pvred", hidden=13)
    history = _history(batch)
    with torch.inference_mode():
        first = model.rollout(history, 6)
        other = model.rollout(_history(batch, seed=5), 6)  # same buffers, other history
        longer = model.rollout(history, 9)  # another horizon, then the first one again
        again = model.rollout(history, 6)
    assert torch.equal(first, again)
    assert torch.equal(longer[:, :6], first)
    assert not torch.equal(first, other)
    with torch.no_grad():
        model.fused_weight[-1].mul_(1.5)  # an in-place change (as an optimiser step)
    with torch.inference_mode():
        changed = model.rollout(history, 6)
    assert not _close(changed, first, 1e-4)
    assert _close(changed, model.rollout(history, 6).detach())


def test_a_rollout_inside_an_open_stepper_does_not_disturb_it() -> None:
    model = _model("goal_pvred", hidden=13)
    history = _history(1)
    goal = np.array([0.5, 1.2, 1.0, 0.9, 1.3, 0.9])
    plain = model.inference_stepper(history)
    mixed = model.inference_stepper(history)
    g = torch.as_tensor(goal, dtype=torch.float32)[None]
    for _ in range(4):
        a = plain.step(goal).copy()
        with torch.inference_mode():
            model.rollout(_history(1, seed=7), 3, goal=g)
        assert np.array_equal(mixed.step(goal), a)


@pytest.mark.parametrize("arch", ["pvred", "goal_pvred", "residual"])
def test_stepper_follows_encode_and_step(arch: str) -> None:
    """Frames (the network's own float32 state) within 1e-6 of the autograd path over 30
    steps; states compared with the same frames converted in float64 (the stepper converts in
    float64), which isolates the network from the float32 rounding of the torch conversion."""
    model = _model(arch, hidden=16, layers=2)
    history = _history(1)
    rng = np.random.default_rng(0)
    stepper = model.inference_stepper(history)
    state = model.encode(history)
    for _ in range(30):
        goal = rng.uniform(-1, 1, 6) if model.takes_goal else None
        g = None if goal is None else torch.as_tensor(goal, dtype=torch.float32)[None]
        out = stepper.step(goal)
        with torch.no_grad():
            _, state = model.step(state, None, g)
        frame = torch.from_numpy(stepper._x[stepper._kernel.k].copy())[None]
        assert _close(frame, state.frame)
        expected = _expected_state(frame, _stepper_heading(stepper, state.heading))
        assert np.allclose(out, expected, rtol=0, atol=1e-9)


def _stepper_heading(stepper, heading):
    """The single stepper's heading frame (float64, from its own float32 history conversion) as a
    HeadingFrame, after checking it against the autograd path's to float32 rounding."""
    if heading is None:
        assert stepper._frame == (0.0, 0.0, 1.0, 0.0)
        return None
    ours = [torch.tensor([v], dtype=torch.float64) for v in stepper._frame]
    for a, b in zip(ours, heading, strict=True):
        assert abs(float(a) - float(b)) <= 4e-7 * max(1.0, abs(float(b)))
    return type(heading)(*ours)


def test_numpy_6d_to_euler_equals_the_torch_conversion_in_float64() -> None:
    gen = torch.Generator().manual_seed(0)
    d6 = torch.randn(24, 126, generator=gen, dtype=torch.float64)  # far from orthonormal
    expected = pose6d_to_state(torch.cat((torch.zeros(24, 3, dtype=torch.float64), d6), -1))
    got = rotation_6d_to_euler_numpy(d6.reshape(-1, 6).numpy())
    assert np.allclose(got, expected[:, 3:].reshape(-1, 3).numpy(), rtol=0, atol=1e-12)
    assert np.abs(got).max() <= math.pi


def test_stepper_rejects_bad_input_with_clear_errors() -> None:
    model = _model("goal_pvred", hidden=13)
    with pytest.raises(InvalidInputError, match=r"one history \[1, k, 66\]"):
        model.inference_stepper(_history(2))
    stepper = model.inference_stepper(_history(1))
    with pytest.raises(InvalidInputError, match="needs a goal"):
        stepper.step(None)
    with pytest.raises(InvalidInputError, match=r"finite \[6\]"):
        stepper.step(np.array([0.0, 1, 2, 3, 4, np.nan]))
    with pytest.raises(InvalidInputError, match=r"finite \[6\]"):
        stepper.step(np.zeros(5))
    with pytest.raises(InvalidInputError, match="takes no goal"):
        _model("pvred", hidden=13).inference_stepper(_history(1)).step(np.zeros(6))
    with pytest.raises(InvalidInputError, match="eval mode"):
        _model("pvred", hidden=13).train().inference_stepper(_history(1))
    with pytest.raises(InvalidInputError, match="float32 or float64"):
        _model("pvred", hidden=13).half().inference_stepper(_history(1).half())


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_single_history_rollout_is_its_frames_converted_in_float64(dtype: torch.dtype) -> None:
    """One history on the CPU: the kernel's frames converted by the NumPy float64 path; equal
    to torch's float64 conversion of the same frames up to the final cast to ``dtype``."""
    model = _model("pvred", hidden=16).to(dtype)
    history = _history(1, dtype=dtype)
    with torch.inference_mode():
        out = model.rollout(history, 9)
        frames = model.rollout_6d(history, 9)
    expected = pose6d_to_state(frames.double())
    assert out.dtype == dtype and out.shape == (1, 9, 66)
    eps = torch.finfo(dtype).eps
    assert (out.double() - expected).abs().max() <= 2 * eps * expected.abs().max()


def _expected_state(frame: torch.Tensor, heading) -> np.ndarray:
    """A model-frame frame ``[1, 129]`` to the MoGaze state in float64 (as the steppers)."""
    world = frame.double()
    if heading is not None:
        world = from_heading_frame(world, type(heading)(*(t.double() for t in heading)))
    return pose6d_to_state(world)[0].numpy()


@pytest.mark.parametrize(("arch", "layers"), [("goal_pvred", 2), ("pvred", 1), ("residual", 2)])
def test_batch_stepper_follows_encode_and_step_per_row_also_after_a_row_reset(
    arch: str, layers: int
) -> None:
    """Every row's frame within float32 rounding of that row's own encode + step, over 24
    steps in which rows 1 and 3 are re-encoded from new histories (at steps 6 and 15); the
    rows not reset keep going undisturbed."""
    model = _model(arch, hidden=16, layers=layers)
    batch = 4
    histories = _history(batch)
    stepper = model.batch_inference_stepper(histories)
    states = [model.encode(histories[i : i + 1]) for i in range(batch)]
    rng = np.random.default_rng(1)
    resets = {6: [1], 15: [1, 3]}
    for t in range(24):
        if t in resets:
            rows = resets[t]
            fresh = _history(len(rows), seed=10 + t)
            mask = np.isin(np.arange(batch), rows)
            stepper.reset_rows(mask, fresh)
            for j, i in enumerate(rows):
                states[i] = model.encode(fresh[j : j + 1])
        goals = rng.uniform(-1, 1, (batch, 6)) if model.takes_goal else None
        out = stepper.step(goals)
        assert out.shape == (batch, 66)
        frames = stepper._x[stepper._kernel.k]
        for i in range(batch):
            g = None if goals is None else torch.as_tensor(goals[i : i + 1], dtype=torch.float32)
            with torch.no_grad():
                _, states[i] = model.step(states[i], None, g)
            frame = torch.from_numpy(frames[i : i + 1].copy())
            assert _close(frame, states[i].frame), (t, i)
            expected = _expected_state(frame, states[i].heading)
            assert np.allclose(out[i], expected, rtol=0, atol=1e-9), (t, i)


def test_batch_stepper_rows_equal_single_steppers() -> None:
    """The batched and the batch-1 stepper agree row by row (float32 rounding of the states)."""
    model = _model("goal_pvred", hidden=16, layers=1)
    histories = _history(3, seed=4)
    batched = model.batch_inference_stepper(histories)
    singles = [model.inference_stepper(histories[i : i + 1]) for i in range(3)]
    goals = np.random.default_rng(2).uniform(-1, 1, (10, 3, 6))
    for g in goals:
        out = batched.step(g)
        for i, single in enumerate(singles):
            expected = single.step(g[i])
            assert np.abs(out[i] - expected).max() <= 1e-5 * np.abs(expected).max()


def test_batch_stepper_rejects_bad_input_with_clear_errors() -> None:
    model = _model("goal_pvred", hidden=13)
    stepper = model.batch_inference_stepper(_history(3))
    with pytest.raises(InvalidInputError, match=r"needs goals \[3, 6\]"):
        stepper.step(None)
    with pytest.raises(InvalidInputError, match=r"finite \[3, 6\]"):
        stepper.step(np.zeros((2, 6)))
    bad = np.zeros((3, 6))
    bad[1, 2] = np.inf
    with pytest.raises(InvalidInputError, match=r"finite \[3, 6\]"):
        stepper.step(bad)
    with pytest.raises(InvalidInputError, match=r"bool array of shape \(3,\)"):
        stepper.reset_rows([1, 0, 0], _history(1))
    with pytest.raises(InvalidInputError, match="2 row"):
        stepper.reset_rows(np.array([True, True, False]), _history(1))
    with pytest.raises(InvalidInputError, match="takes no goal"):
        _model("pvred", hidden=13).batch_inference_stepper(_history(2)).step(np.zeros((2, 6)))
    with pytest.raises(InvalidInputError, match="eval mode"):
        _model("pvred", hidden=13).train().batch_inference_stepper(_history(2))
    # a refused call leaves the stepper as it was
    other = model.batch_inference_stepper(_history(3))
    g = np.full((3, 6), 0.3)
    assert np.array_equal(stepper.step(g), other.step(g))


@pytest.mark.parametrize("arch", ["basic", "pvred", "goal_pvred"])
def test_numpy_history_preparation_matches_the_torch_one(arch: str) -> None:
    """Encoder inputs (without the zero goal columns), first frame, velocity and heading of
    the single-history NumPy path against ``_prepare``, to float32 rounding."""
    model = _model(arch, hidden=13)
    history = _history(1, seed=3)
    inputs, frame, velocity, heading = model._prepare(history)
    np_inputs, np_frame, np_velocity, np_heading = model._prepare_one(history)
    width = np_inputs.shape[1]
    assert inputs.shape[-1] - width == (6 if model.takes_goal else 0)
    assert np.allclose(np_inputs, inputs[0, :, :width].numpy(), rtol=0, atol=1e-6)
    assert np.allclose(np_frame, frame[0].numpy(), rtol=0, atol=1e-6)
    if velocity is None:
        assert np_velocity is None
    else:
        assert np.allclose(np_velocity, velocity[0].numpy(), rtol=0, atol=1e-6)
    if heading is None:
        assert np_heading == (0.0, 0.0, 1.0, 0.0)
    else:
        assert np.allclose(np_heading, [float(t[0]) for t in heading], rtol=0, atol=1e-6)


def test_history_check_accepts_huge_finite_values_and_rejects_nan() -> None:
    """The finiteness test does not sum (it takes the largest and smallest value): values whose
    float32 sum would overflow pass, a single NaN or inf anywhere does not."""
    model = _model("pvred", hidden=13)
    huge = torch.full((1, 20, 66), 3e38)  # finite, but the float32 sum overflows
    assert model._check_history(huge) is huge
    for value in (float("nan"), float("inf"), -float("inf")):
        bad = _history(1).clone()
        bad[0, 4, 10] = value
        with pytest.raises(InvalidInputError, match="NaN/inf"):
            model._check_history(bad)
