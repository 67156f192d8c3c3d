"""The decoder's hand-written vector-Jacobian product against autograd (float64).

:func:`hrc_envs.predict.adjoint.decode_linearized` replaces autograd in the planner's Jacobians,
so its frames and its pullback must equal the autograd path's for every architecture, control
placement, layer count and control size, from a fresh and from a continued state.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from hrc_envs.plan import HumanModel
from hrc_envs.plan.toy import toy_episodes
from hrc_envs.predict import build_predictor
from hrc_envs.predict.adjoint import StatesLinearization, decode_linearized, supports_linearized
from hrc_envs.predict.controls import PLACEMENTS
from hrc_envs.predict.representation import HeadingFrame, from_heading_frame, pose6d_to_state

T = 6
CASES = [
    (arch, layers, name, dim)
    for arch in ("basic", "residual", "pvred")
    for layers in (1, 2)
    for name, placement in PLACEMENTS.items()
    if placement.velocity is None or arch == "pvred"
    for dim in (None, 3)
]


@pytest.fixture(scope="module")
def history() -> torch.Tensor:
    episode = toy_episodes("handover", 1)[0]
    return torch.as_tensor(episode.history, dtype=torch.float64)[None]


def _model(arch: str, layers: int, placement: str, dim: int | None):  # type: ignore[no-untyped-def]
    torch.manual_seed(layers)
    base = build_predictor(arch, hidden=12, layers=layers).double().eval()
    with torch.no_grad():  # larger weights than the init: gates away from their linear range
        for p in base.parameters():
            p.mul_(3.0)
    model = base.with_controls(placement, dim)
    for p in model.parameters():
        p.requires_grad_(False)
    return model


@pytest.mark.parametrize(("arch", "layers", "placement", "dim"), CASES)
@pytest.mark.parametrize("continued", [False, True])
def test_frames_and_pullback_equal_autograd(
    history, arch, layers, placement, dim, continued
) -> None:  # type: ignore[no-untyped-def]
    model = _model(arch, layers, placement, dim)
    gen = torch.Generator().manual_seed(7)
    state = model.encode(history)
    if continued:  # a previous control: the first finite difference is taken against it
        first = 0.2 * torch.randn(1, model.controls_dim, generator=gen, dtype=torch.float64)
        _, state = model.step(state, first)
    u = 0.2 * torch.randn(T, model.controls_dim, generator=gen, dtype=torch.float64)
    u.requires_grad_(True)
    reference = model._decode(state, T, u[None], None, from_state=True)[0]  # world frame

    lin = decode_linearized(model, state, u.detach().numpy(), T)
    frames = torch.from_numpy(lin.frames).requires_grad_(True)
    world = frames if state.heading is None else from_heading_frame(frames[None], state.heading)[0]
    torch.testing.assert_close(world, reference, rtol=0, atol=1e-12)

    cotangent = torch.randn(5, T, world.shape[-1], generator=gen, dtype=torch.float64)
    # rows that end early (a constraint on a window) or start late, and an all-zero row, out of
    # order: the pullback carries only the rows still nonzero at each step
    cotangent[1, 3:] = 0.0
    cotangent[2, :4] = 0.0
    cotangent[3] = 0.0
    cotangent[4, 1:] = 0.0
    (expected,) = torch.autograd.grad(reference, u, cotangent, is_grads_batched=True)
    (d_frames,) = torch.autograd.grad(world, frames, cotangent, is_grads_batched=True)
    got = lin.pullback(d_frames.numpy())
    assert got.shape == (5, T, model.controls_dim)
    assert np.abs(expected.numpy()).max() > 1e-3  # the controls do move the frames
    assert not got[3].any() and not got[4, 1:].any()
    np.testing.assert_allclose(got, expected.numpy(), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("arch", ["basic", "residual", "pvred"])
@pytest.mark.parametrize("placement", ["fd_input", "pose", "hidden_fd"])
@pytest.mark.parametrize("per_step", [False, True])
def test_goal_conditioned_frames_and_pullback_equal_autograd(
    history, arch, placement, per_step
) -> None:  # type: ignore[no-untyped-def]
    if placement == "fd_input" and arch != "pvred":
        placement = "pose_fd"  # fd_input needs the velocity input
    torch.manual_seed(2)
    base = build_predictor(arch, hidden=12, goal=True).double().eval()
    with torch.no_grad():
        for p in base.parameters():
            p.mul_(3.0)
    model = base.with_controls(placement, 3)
    for p in model.parameters():
        p.requires_grad_(False)
    gen = torch.Generator().manual_seed(4)
    state = model.encode(history)
    shape = (1, T, 6) if per_step else (1, 6)
    goal = torch.randn(shape, generator=gen, dtype=torch.float64)
    u = (0.2 * torch.randn(T, 3, generator=gen, dtype=torch.float64)).requires_grad_(True)
    reference = model._decode(state, T, u[None], goal, from_state=True)[0]
    lin = decode_linearized(model, state, u.detach().numpy(), T, goal)
    frames = torch.from_numpy(lin.frames).requires_grad_(True)
    world = frames if state.heading is None else from_heading_frame(frames[None], state.heading)[0]
    torch.testing.assert_close(world, reference, rtol=0, atol=1e-12)
    cotangent = torch.randn(3, T, 129, generator=gen, dtype=torch.float64)
    (expected,) = torch.autograd.grad(reference, u, cotangent, is_grads_batched=True)
    (d_frames,) = torch.autograd.grad(world, frames, cotangent, is_grads_batched=True)
    np.testing.assert_allclose(
        lin.pullback(d_frames.numpy()), expected.numpy(), rtol=1e-10, atol=1e-12
    )
    with pytest.raises(Exception, match="goal-conditioned"):
        decode_linearized(model, state, None, T)


def test_pullback_rejects_a_wrong_cotangent_shape(history) -> None:  # type: ignore[no-untyped-def]
    model = _model("pvred", 1, "fd_input", 3)
    lin = decode_linearized(model, model.encode(history), None, T)
    with pytest.raises(ValueError, match=r"cotangent must have shape \[k, 6, 129\]"):
        lin.pullback(np.zeros((2, T + 1, 129)))


def test_training_mode_is_not_linearized(history) -> None:  # type: ignore[no-untyped-def]
    model = build_predictor("pvred", hidden=8).double()
    assert not supports_linearized(model)  # training mode (dropout)
    assert supports_linearized(model.eval())
    assert supports_linearized(build_predictor("pvred", hidden=8, goal=True).eval())
    state = model.encode(history)
    with pytest.raises(ValueError, match=r"eval mode \(model.eval\(\)\)"):
        decode_linearized(model.train(), state, None, T)


@pytest.mark.parametrize(
    ("arch", "goal", "basis"),
    [("pvred", False, "planar"), ("pvred", False, None), ("pvred", True, "planar"),
     ("residual", False, "planar"), ("zerovel", False, "planar")],
)  # fmt: skip
def test_human_model_linearized_equals_its_autograd_rollout(history, arch, goal, basis) -> None:  # type: ignore[no-untyped-def]
    """The hand-written path (PVRED, residual, goal-conditioned PVRED) and the autograd fallback
    (zerovel) give the states and cotangent products of :meth:`HumanModel.rollout` under
    autograd."""
    torch.manual_seed(3)
    predictor = build_predictor(arch, hidden=10) if arch != "zerovel" else build_predictor(arch)
    if goal:
        predictor = build_predictor(arch, hidden=10, goal=True)
    hm = HumanModel(
        predictor, history[0].numpy(), T, basis=basis,
        goal=[1.0, 0.5, 1.0, 0.8, 0.2, 0.0] if goal else None,
    )  # fmt: skip
    x = 0.5 * np.random.default_rng(0).standard_normal((T, hm.controls_dim))
    states, pullback = hm.linearized(x)
    xt = torch.from_numpy(x).requires_grad_(True)
    reference = hm.rollout(xt)
    torch.testing.assert_close(states.detach(), reference.detach(), rtol=0, atol=1e-12)
    cotangent = torch.randn(4, T, 66, dtype=torch.float64)
    (expected,) = torch.autograd.grad(reference, xt, cotangent, is_grads_batched=True)
    np.testing.assert_allclose(pullback(cotangent).numpy(), expected.numpy(), rtol=1e-9, atol=1e-12)
    # a continued model (HumanModel.advanced) linearizes from its kept recurrent state
    later = hm.advanced(x[:2], history[0, -1].numpy())
    states, pullback = later.linearized(x)
    xt = torch.from_numpy(x).requires_grad_(True)
    reference = later.rollout(xt)
    torch.testing.assert_close(states.detach(), reference.detach(), rtol=0, atol=1e-12)
    (expected,) = torch.autograd.grad(reference, xt, cotangent, is_grads_batched=True)
    np.testing.assert_allclose(pullback(cotangent).numpy(), expected.numpy(), rtol=1e-9, atol=1e-12)
    with pytest.raises(Exception, match=r"human controls must have shape"):
        hm.linearized(x[1:])


@pytest.mark.parametrize("turned", [False, True])
def test_states_conversion_and_pullback_equal_autograd(turned) -> None:  # type: ignore[no-untyped-def]
    """Raw (not orthonormal) network poses, with and without PVRED's heading turn, including a
    joint at gimbal lock and one with parallel 6-D columns (the clamped branches)."""
    gen = torch.Generator().manual_seed(11)
    frames = torch.randn(T, 129, generator=gen, dtype=torch.float64)
    frames[2, 9:15] = torch.tensor([0.0, 2.0, 0.0, 0.0, 0.0, 0.5], dtype=torch.float64)  # R02 = 1
    frames[3, 15:21] = torch.tensor([1.0, 2.0, 3.0, 2.0, 4.0, 6.0], dtype=torch.float64)  # parallel
    heading = (0.4, -1.1, math.cos(2.5), math.sin(2.5)) if turned else None
    leaf = frames.clone().requires_grad_(True)
    world = leaf
    if heading is not None:
        frame = HeadingFrame(*(torch.tensor([v], dtype=torch.float64) for v in heading))
        world = from_heading_frame(leaf[None], frame)[0]
    reference = pose6d_to_state(world)
    conversion = StatesLinearization(frames.numpy(), heading)
    np.testing.assert_allclose(conversion.states, reference.detach().numpy(), rtol=0, atol=1e-12)
    cotangent = torch.randn(4, T, 66, generator=gen, dtype=torch.float64)
    (expected,) = torch.autograd.grad(reference, leaf, cotangent, is_grads_batched=True)
    got = conversion.pullback(cotangent.numpy())
    # autograd's derivative is not finite at the two degenerate joints (asin'(1), 0/0): compare
    # everything else, and require finite values there from the hand-written pullback
    compare = np.ones(got.shape, dtype=bool)
    compare[:, 2, 9:15] = compare[:, 3, 15:21] = False
    assert np.isfinite(expected.numpy()[compare]).all()
    np.testing.assert_allclose(got[compare], expected.numpy()[compare], rtol=1e-9, atol=1e-9)
    assert np.isfinite(got).all()
    with pytest.raises(ValueError, match=r"cotangent must have shape \[k, 6, 66\]"):
        conversion.pullback(np.zeros((1, T, 65)))
