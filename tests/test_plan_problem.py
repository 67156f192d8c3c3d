"""Tests of the Problem (layout, objective, bounds, shooting, shifts) and the success criteria."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hrc_envs.errors import InvalidInputError
from hrc_envs.kinematics.human import standing_state
from hrc_envs.kinematics.pepper import PepperKinematics, rollout_dynamics
from hrc_envs.plan import (
    ArmLimitConstraint,
    HumanModel,
    Problem,
    SuccessCriteria,
    Weights,
    avoidance_success,
    collision_report,
    handover_success,
    shift_warm_start,
    solve,
)
from hrc_envs.plan.result import WarmStart
from hrc_envs.predict import build_predictor
from hrc_envs.scene import SceneSDF

T = 6
START = np.r_[0.0, 1.2, 0.0, PepperKinematics().home_arm.numpy()]


@pytest.fixture(scope="module")
def human() -> HumanModel:
    torch.manual_seed(0)
    history = np.repeat(standing_state(-0.5, 1.3, np.pi / 2)[None], 20, axis=0)
    history[:, 0] += np.linspace(-0.5, 0.0, 20)
    return HumanModel(build_predictor("pvred", hidden=8), history, T, controls_dim=3)


def test_the_decision_vector_holds_both_agents_controls(human) -> None:  # type: ignore[no-untyped-def]
    p = Problem(human, START)
    assert p.n == T * 3 + T * 7 and p.n_human == T * 3
    assert any(isinstance(c, ArmLimitConstraint) for c in p.constraints)
    xh, xr = p.split(np.arange(p.n, dtype=float))
    assert xh.shape == (T, 3) and xr.shape == (T, 7)
    np.testing.assert_array_equal(p.join(xh, xr), np.arange(p.n))


def test_zero_controls_shoot_the_initial_prediction_and_a_robot_at_rest(human) -> None:  # type: ignore[no-untyped-def]
    p = Problem(human, START)
    traj = p.shoot(p.initial_guess())
    torch.testing.assert_close(traj.human, human.initial())
    np.testing.assert_allclose(traj.robot.numpy(), np.repeat(START[None], T, 0))


def test_the_robot_is_shot_with_f_r(human) -> None:  # type: ignore[no-untyped-def]
    p = Problem(human, START, optimize_human=False)
    x = np.random.default_rng(0).normal(size=p.n) * 0.1
    expected = rollout_dynamics(torch.as_tensor(START), torch.as_tensor(x.reshape(T, 7)))
    torch.testing.assert_close(p.shoot(x).robot, expected)


def test_objective_gradient_matches_finite_differences(human) -> None:  # type: ignore[no-untyped-def]
    p = Problem(human, START, weights=Weights(3.0, 7.0), robot_previous_control=np.ones(7) * 0.1)
    x = np.random.default_rng(1).normal(size=p.n)
    g = p.gradient(x)
    h = 1e-6
    for j in range(0, p.n, 5):
        e = np.zeros(p.n)
        e[j] = h
        assert g[j] == pytest.approx((p.objective(x + e) - p.objective(x - e)) / (2 * h), rel=1e-6)


def test_bounds_are_peppers_velocity_limits_and_the_human_is_free(human) -> None:  # type: ignore[no-untyped-def]
    kin = PepperKinematics()
    p = Problem(human, START)
    lo, hi = p.bounds()
    assert np.all(hi[: p.n_human] > 1e18)
    robot_hi = hi[p.n_human :].reshape(T, 7)
    assert robot_hi[0, 0] == pytest.approx(float(kin.base_speed_limit))
    assert robot_hi[0, 1] == pytest.approx(float(kin.yaw_rate_limit))
    np.testing.assert_allclose(robot_hi[3, 2:], kin.arm_velocity_limit.numpy())
    np.testing.assert_allclose(lo, -hi)


def test_a_per_control_human_bound_is_tiled_over_the_horizon(human) -> None:  # type: ignore[no-untyped-def]
    p = Problem(human, START, human_bound=(1.0, 2.0, 3.0))
    lo, hi = p.bounds()
    np.testing.assert_allclose(hi[: p.n_human].reshape(T, 3), np.tile([1.0, 2.0, 3.0], (T, 1)))
    np.testing.assert_allclose(lo[: p.n_human], -hi[: p.n_human])
    scalar = Problem(human, START, human_bound=0.5)
    assert np.all(scalar.bounds()[1][: scalar.n_human] == 0.5)
    for bad in ((1.0, 2.0), (1.0, -1.0, 1.0), 0.0):
        with pytest.raises(InvalidInputError, match="human_bound"):
            Problem(human, START, human_bound=bad)


def test_shift_moves_the_plan_and_stops_the_robot_at_the_end(human) -> None:  # type: ignore[no-untyped-def]
    p = Problem(human, START)
    xh = np.arange(T * 3, dtype=float).reshape(T, 3)
    xr = np.arange(T * 7, dtype=float).reshape(T, 7) + 100
    sh, sr = p.split(p.shift(p.join(xh, xr), 2))
    np.testing.assert_array_equal(sh[:-2], xh[2:])
    np.testing.assert_array_equal(sh[-2:], np.repeat(xh[-1:], 2, 0))
    np.testing.assert_array_equal(sr[:-2], xr[2:])
    assert np.all(sr[-2:] == 0)
    _, rr = p.split(p.shift(p.join(xh, xr), 1, fill="repeat"))
    np.testing.assert_array_equal(rr[-1], xr[-1])


def test_shift_warm_start_checks_the_sizes(human) -> None:  # type: ignore[no-untyped-def]
    p = Problem(human, START)
    with pytest.raises(InvalidInputError, match="variables"):
        shift_warm_start(p, WarmStart(np.zeros(3)))
    ws = shift_warm_start(p, WarmStart(np.zeros(p.n), np.zeros(p.m), np.zeros(p.n), np.zeros(p.n)))
    assert ws.multipliers.shape == (p.m,) and ws.x.shape == (p.n,)


def test_problem_rejects_inconsistent_arguments(human) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InvalidInputError, match="HumanModel"):
        Problem(np.zeros((T, 66)), START)
    with pytest.raises(InvalidInputError, match="robot_start"):
        Problem(human, np.zeros(5))
    with pytest.raises(InvalidInputError, match="decision vector"):
        Problem(human, START).objective(np.zeros(3))


def test_a_problem_without_variables_is_solved_at_once(human) -> None:  # type: ignore[no-untyped-def]
    p = Problem(human, START, optimize_human=False, optimize_robot=False)
    result = solve(p)
    assert result.status == "solved" and result.iterations == 0 and p.n == 0


# ---------------------------------------------------------------------- success criteria


def _straight(xs: np.ndarray, y: float, size: int) -> np.ndarray:
    out = np.zeros((len(xs), size))
    out[:, 0], out[:, 1] = xs, y
    return out


def test_collision_report_flags_bases_closer_than_the_clearance() -> None:
    sdf = SceneSDF("apart")
    human = np.repeat(standing_state(0.0, 1.4)[None], 5, axis=0)
    robot = _straight(np.linspace(1.0, 0.3, 5), 1.4, 8)
    report = collision_report(human, robot, sdf)
    assert report["min_base_distance"] == pytest.approx(0.3)
    assert report["joint_collision"] and report["collision"]
    assert not report["obstacle_collision"]


def test_avoidance_success_follows_table_5_1_thresholds() -> None:
    sdf = SceneSDF("apart")
    human = np.repeat(standing_state(0.0, 1.4)[None], 5, axis=0)
    robot = _straight(np.linspace(1.2, 1.0, 5), 1.4, 8)
    from hrc_envs.kinematics.human import HumanKinematics

    palm = HumanKinematics().palm_positions(torch.as_tensor(human[2]))[0].numpy()
    ok = avoidance_success(
        human, robot, human_goal=palm + np.array([0.05, 0.0, 0.0]), robot_goal=[1.1, 1.4], sdf=sdf
    )
    assert ok["success"] and ok["hand_goal_distance"] == pytest.approx(0.05, abs=1e-9)
    far = avoidance_success(
        human, robot, human_goal=palm + np.array([0.15, 0.0, 0.0]), robot_goal=[1.1, 1.4], sdf=sdf
    )
    assert not far["success"]
    strict = SuccessCriteria(robot_goal=0.05)
    assert not avoidance_success(
        human, robot, human_goal=palm, robot_goal=[1.1, 1.4], sdf=sdf, criteria=strict
    )["success"]


def test_handover_success_needs_a_small_loss_and_no_obstacle_collision() -> None:
    sdf = SceneSDF("apart")
    human = np.repeat(standing_state(0.0, 1.4)[None], 5, axis=0)
    robot = _straight(np.full(5, 1.2), 1.4, 8)
    result = handover_success(human, robot, sdf=sdf)
    assert result["handover_loss"] > 0.1 and not result["success"]
    inside = _straight(np.full(5, 0.0), 0.3, 8)  # the robot inside the table
    assert handover_success(human, inside, sdf=sdf)["obstacle_collision"]


@pytest.mark.parametrize("arch", ["zerovel", "pvred"])
def test_planar_controls_turn_the_human_to_the_left_for_a_positive_yaw_rate(arch) -> None:  # type: ignore[no-untyped-def]
    from hrc_envs.plan import human_heading

    torch.manual_seed(0)
    kw = {"hidden": 8} if arch == "pvred" else {}
    history = np.repeat(standing_state(0.0, 1.3, 0.3)[None], 20, axis=0)
    model = HumanModel(build_predictor(arch, **kw), history, T, basis="planar")
    assert model.controls_dim == 3
    x = torch.zeros(T, 3, dtype=torch.float64)
    x[:, 2] = 1.0  # 1 rad/s
    x[:, 0] = 0.5  # and 0.5 m/s along world x (the heading frame's, for PVRED)
    free, turned = human_heading(model.initial())[-1], human_heading(model.rollout(x))[-1]
    angle = float(torch.atan2(free[0] * turned[1] - free[1] * turned[0], (free * turned).sum()))
    assert 0.5 * T * 0.05 < angle < 1.5 * T * 0.05  # about dt·T·1 rad: a first-order turn
    moved = (model.rollout(x)[-1, :2] - model.initial()[-1, :2]).norm()
    assert float(moved) == pytest.approx(0.5 * T * 0.05, rel=0.2)


def test_a_robot_control_limit_replaces_peppers_velocity_limits(human) -> None:  # type: ignore[no-untyped-def]
    limit = np.array([0.55, 1.0, 1.5, 1.5, 1.5, 1.5, 1.5])
    p = Problem(human, START, robot_control_limit=limit)
    lo, hi = p.bounds()
    np.testing.assert_allclose(hi[p.n_human :].reshape(T, 7), np.tile(limit, (T, 1)))
    np.testing.assert_allclose(lo, -hi)
    for bad in ((1.0, 2.0), np.zeros(7)):
        with pytest.raises(InvalidInputError, match="robot_control_limit"):
            Problem(human, START, robot_control_limit=bad)
