"""Receding-horizon continuation: the human model keeps its recurrent state between re-solves."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hrc_envs.errors import InvalidInputError
from hrc_envs.kinematics.human import standing_state
from hrc_envs.plan import HumanModel, planning_predictor
from hrc_envs.predict import build_predictor

T = 8


def _history() -> np.ndarray:
    history = np.repeat(standing_state(-0.5, 1.3, np.pi / 2)[None], 20, axis=0)
    history[:, 0] += np.linspace(-0.5, 0.0, 20)
    return history


@pytest.fixture(scope="module")
def predictor():  # type: ignore[no-untyped-def]
    torch.manual_seed(0)
    return planning_predictor(build_predictor("pvred", hidden=16))


@pytest.mark.parametrize(
    "arch, placement",
    [("pvred", "fd_input"), ("pvred", "pose"), ("pvred", "hidden_fd"), ("residual", "pose_fd")],
)
def test_rollout_from_continues_a_controlled_rollout_exactly(predictor, arch, placement) -> None:  # type: ignore[no-untyped-def]
    base = predictor if arch == "pvred" else planning_predictor(build_predictor(arch, hidden=16))
    model = base.with_controls(placement)
    history = torch.as_tensor(_history())[None]
    u = 0.05 * torch.randn(
        1, T, model.controls_dim, dtype=torch.float64, generator=torch.Generator().manual_seed(1)
    )
    u.requires_grad_(
        True
    )  # the planner's (autograd) path, which the fast no-grad one matches to 1e-7
    full = model.rollout(history, T, u)
    state = model.encode(history)
    assert torch.equal(model.rollout_from(state, T, u), full)
    for k in range(3):
        frame, state = model.step(state, u[:, k])
        assert torch.equal(frame, full[:, k])
    assert torch.equal(model.rollout_from(state, T - 3, u[:, 3:]), full[:, 3:])
    # without controls the finite-difference placements see the last control drop to zero
    free = model.rollout_from(state, T - 3)
    stepped = state
    for k in range(T - 3):
        frame, stepped = model.step(stepped)
        assert torch.allclose(frame, free[:, k], atol=1e-12)


def test_observing_the_prediction_changes_nothing_and_an_observation_moves_the_start(
    predictor,
) -> None:  # type: ignore[no-untyped-def]
    history = torch.as_tensor(_history())[None]
    state = predictor.encode(history)
    frame, state = predictor.step(state)
    same = predictor.observe(state, frame)
    assert torch.allclose(
        predictor.rollout_from(same, T), predictor.rollout_from(state, T), atol=1e-12
    )
    moved = frame.clone()
    moved[:, 0] += 0.2  # the human is observed 20 cm further along x
    shifted = predictor.rollout_from(predictor.observe(state, moved), T)
    base = predictor.rollout_from(state, T)
    assert float(shifted[0, 0, 0] - base[0, 0, 0]) == pytest.approx(0.2, abs=0.05)
    with pytest.raises(InvalidInputError, match="observed must have shape"):
        predictor.observe(state, moved[0])
    with pytest.raises(InvalidInputError, match="needs a state"):
        predictor.rollout_from(moved, T)


@pytest.mark.parametrize("arch", ["pvred", "zerovel"])
def test_an_advanced_human_model_reproduces_the_shifted_plan(predictor, arch) -> None:  # type: ignore[no-untyped-def]
    pred = predictor if arch == "pvred" else build_predictor("zerovel")
    model = HumanModel(pred, _history(), T, basis="planar")
    x = 0.3 * torch.randn(T, 3, dtype=torch.float64, generator=torch.Generator().manual_seed(2))
    plan = model.rollout(x)
    later = model.advanced(x[:2].numpy())
    shifted = torch.cat([x[2:], x[-1:].repeat(2, 1)])
    assert torch.allclose(later.rollout(shifted)[: T - 2], plan[2:], atol=1e-10)
    assert later.history.shape == model.history.shape
    assert torch.allclose(later.history[0, -2:], plan[:2])
    # gradients flow through the continued rollout
    z = shifted.clone().requires_grad_(True)
    later.rollout(z).sum().backward()
    assert z.grad is not None and float(z.grad.abs().sum()) > 0


def test_advanced_with_an_observation_starts_from_it(predictor) -> None:  # type: ignore[no-untyped-def]
    model = HumanModel(predictor, _history(), T, basis="planar")
    x = torch.zeros(T, 3, dtype=torch.float64)
    observed = model.initial()[0].numpy().copy()
    observed[1] += 0.1
    later = model.advanced(x[:1].numpy(), observed)
    planned = model.advanced(x[:1].numpy())
    gap = later.initial()[0, 1] - planned.initial()[0, 1]
    assert float(gap) == pytest.approx(0.1, abs=0.03)
    assert np.allclose(later.history[0, -1].numpy(), observed)


def test_advanced_checks_its_arguments(predictor) -> None:  # type: ignore[no-untyped-def]
    model = HumanModel(predictor, _history(), T, basis="planar")
    with pytest.raises(InvalidInputError, match=r"executed controls must have shape \[k, 3\]"):
        model.advanced(np.zeros((1, 4)))
    with pytest.raises(InvalidInputError, match="executed controls"):
        model.advanced(np.zeros((T + 1, 3)))
    with pytest.raises(InvalidInputError, match="observed must be one MoGaze state"):
        model.advanced(np.zeros((1, 3)), np.zeros(3))


def test_a_shrinking_re_solve_starts_on_the_tail_of_the_previous_plan(predictor) -> None:  # type: ignore[no-untyped-def]
    from hrc_envs.kinematics.pepper import PepperKinematics
    from hrc_envs.plan import Problem, shift_warm_start
    from hrc_envs.plan.result import WarmStart

    start = np.r_[0.0, 1.2, 0.0, PepperKinematics().home_arm.numpy()]
    model = HumanModel(predictor, _history(), T, basis="planar")
    problem = Problem(model, start, [])
    rng = np.random.default_rng(3)
    x = 0.2 * rng.standard_normal(problem.n)
    before = problem.shoot(x)
    xh, xr = problem.split(x)
    later = model.advanced(xh.reshape(T, 3)[:1], shrink=True)
    assert later.horizon == T - 1
    assert np.allclose(later.previous_control, xh.reshape(T, 3)[0])
    p2 = Problem(later, before.robot[0].numpy(), [], robot_previous_control=xr.reshape(T, 7)[0])
    moved = shift_warm_start(p2, WarmStart(x, np.zeros(problem.m), None, None), 1)
    after = p2.shoot(moved.x)
    assert torch.allclose(after.human, before.human[1:], atol=1e-10)
    assert torch.allclose(after.robot, before.robot[1:], atol=1e-10)
    # the objective's first differences are taken against the executed controls
    rest_h, rest_r = xh.reshape(T, 3)[1:], xr.reshape(T, 7)[1:]
    expected = 10.0 * (
        np.sum(np.diff(xh.reshape(T, 3), axis=0) ** 2) + problem.epsilon * np.sum(rest_h**2)
    ) + 10.0 * (
        np.sum(np.diff(xr.reshape(T, 7), axis=0) ** 2) + problem.epsilon * np.sum(rest_r**2)
    )
    assert p2.objective(moved.x) == pytest.approx(expected, rel=1e-12)
    with pytest.raises(InvalidInputError, match="leaves nothing to plan"):
        model.advanced(np.zeros((T, 3)), shrink=True)
    with pytest.raises(InvalidInputError, match="variables"):
        shift_warm_start(p2, WarmStart(np.zeros(problem.n + 10), None, None, None), 1)


def test_warm_start_options_are_checked() -> None:
    from hrc_envs.plan import SolverOptions

    with pytest.raises(InvalidInputError, match="unknown warm_mu_strategy 'fast'"):
        SolverOptions(warm_mu_strategy="fast")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="warm_hessian_init must be > 0"):
        SolverOptions(warm_hessian_init=0.0)
