"""Tests of the ipopt solver: a known optimum, limits, infeasibility, warm starts, fallbacks."""

from __future__ import annotations

import numpy as np
import pytest

from hrc_envs.errors import InvalidInputError
from hrc_envs.kinematics.human import standing_state
from hrc_envs.kinematics.pepper import PepperKinematics
from hrc_envs.plan import (
    GoalConstraint,
    HumanModel,
    Problem,
    SolverOptions,
    SolverUnavailableError,
    Weights,
    fd_metric_matrix,
    shift_warm_start,
    solve,
)
from hrc_envs.plan import solver as solver_module
from hrc_envs.predict import build_predictor

DT = 0.05
START = np.r_[0.0, 0.0, 0.0, PepperKinematics().home_arm.numpy()]


def _reach(distance: float, steps: int = 40, tolerance: float = 0.05, **kw) -> Problem:  # type: ignore[no-untyped-def]
    """Pepper drives its base to (distance, 0); a zero-velocity human stands aside."""
    history = np.repeat(standing_state(0.0, 2.0)[None], 5, axis=0)
    human = HumanModel(build_predictor("zerovel"), history, steps)
    goal = GoalConstraint("robot", "base", [distance, 0.0], tolerance=tolerance)
    return Problem(human, START, [goal], optimize_human=False, weights=Weights(robot=10.0), **kw)


def _closed_form(distance: float, steps: int = 40) -> np.ndarray:
    """min ||v||²_A  s.t.  dt·Σ v = distance (a straight drive, no turning): v ∝ A⁻¹ 1."""
    A = fd_metric_matrix(steps)
    v = np.linalg.solve(A, np.ones(steps))
    return v * distance / (DT * v.sum())


def test_robot_goal_reach_matches_the_closed_form_optimum() -> None:
    result = solve(_reach(0.5))
    assert result.success and result.converged
    # the base stops at the tolerance circle's near edge: 0.45 m driven straight ahead
    np.testing.assert_allclose(result.controls_robot[:, 0], _closed_form(0.45), atol=2e-3)
    assert np.abs(result.controls_robot[:, 1:]).max() < 2e-3
    assert result.robot[-1, 0] == pytest.approx(0.45, abs=1e-3)
    assert result.max_violation <= 1e-3


@pytest.mark.parametrize("order", [7, 5])
def test_mumps_orderings_find_the_same_optimum(order) -> None:  # type: ignore[no-untyped-def]
    tight = {"tol": 1e-7, "acceptable_obj_change_tol": 1e-9, "max_iter": 500}
    a = solve(_reach(0.5), SolverOptions(**tight))  # AMD, the default
    b = solve(_reach(0.5), SolverOptions(mumps_pivot_order=order, **tight))
    np.testing.assert_allclose(a.controls_robot, b.controls_robot, atol=1e-6)


@pytest.mark.parametrize(
    "bad",
    [
        {"max_iter": -1},
        {"max_wall_time": 0.0},
        {"tol": 0.0},
        {"backend": "snopt"},
        {"variables": "states"},
        {"mumps_pivot_order": 8},
        {"mumps_pivot_order": True},
        {"mu_strategy": "fast"},
    ],
)
def test_solver_options_reject_bad_values_with_a_clear_error(bad) -> None:  # type: ignore[no-untyped-def]
    name = next(iter(bad))
    with pytest.raises(InvalidInputError, match=name):
        SolverOptions(**bad)


def test_increments_and_controls_variables_find_the_same_optimum() -> None:
    tight = {"tol": 1e-7, "acceptable_obj_change_tol": 1e-9, "max_iter": 500}
    a = solve(_reach(0.5), SolverOptions(variables="increments", **tight))
    b = solve(_reach(0.5), SolverOptions(variables="controls", **tight))
    np.testing.assert_allclose(a.controls_robot, b.controls_robot, atol=2e-3)
    assert a.objective == pytest.approx(b.objective, rel=1e-3)


def test_returned_controls_respect_the_velocity_limits() -> None:
    kin = PepperKinematics()
    result = solve(_reach(1.0, tolerance=0.02))  # 1 m in 2 s: needs the speed limit
    assert result.success
    limit = float(kin.base_speed_limit)
    assert np.abs(result.controls_robot[:, 0]).max() <= limit + 1e-8
    assert np.abs(result.controls_robot[:, 0]).max() > 0.9 * limit  # the bound is active
    assert np.abs(result.controls_robot[:, 1]).max() <= float(kin.yaw_rate_limit) + 1e-8
    assert (np.abs(result.controls_robot[:, 2:]) <= kin.arm_velocity_limit.numpy() + 1e-8).all()


def test_an_infeasible_problem_ends_without_success_within_its_time_limit() -> None:
    options = SolverOptions(max_wall_time=2.0, max_iter=10_000)
    result = solve(_reach(10.0), options)  # 10 m in 2 s at 0.55 m/s: impossible
    assert not result.success
    assert result.status in ("infeasible", "time_limit", "max_iter", "failed")
    assert result.max_violation > 1.0
    assert result.solve_time_s < 2.0 + 1.5


def test_the_iteration_limit_stops_the_solver() -> None:
    result = solve(_reach(0.5), SolverOptions(max_iter=3))
    assert result.status == "max_iter" and result.iterations == 3


def test_a_warm_start_needs_fewer_iterations_than_a_cold_one() -> None:
    first = solve(_reach(0.5))
    problem = _reach(0.48, robot_previous_control=first.controls_robot[0])
    cold = solve(problem)
    warm = solve(problem, warm=shift_warm_start(problem, first, 1))
    assert warm.success and cold.success
    assert warm.iterations < cold.iterations


def test_opposite_linear_rows_are_paired_into_two_sided_rows() -> None:
    a, b = np.array([1.0, 0.0, -2.0]), np.array([0.0, 3.0, 0.0])
    kept, partner = solver_module._pair_rows(np.stack([a, b, -a, a, np.zeros(3), np.zeros(3)]))
    assert kept.tolist() == [0, 1, 3, 4]
    assert partner.tolist() == [2, -1, -1, 5]


def test_arm_limits_become_two_sided_rows_with_the_same_feasible_set_and_multipliers() -> None:
    """Pepper's arm limits reach ipopt as one two-sided row per joint and step: the feasible set
    and the multipliers (of the active side) are the problem's."""
    kin = PepperKinematics()
    problem = _reach(0.3)
    cb = solver_module._IpoptCallbacks(problem, deadline=np.inf, increments=True)
    m_arm = 2 * 5 * problem.horizon
    assert cb.m == problem.m - m_arm // 2 + cb.inc.bounded.size
    rng = np.random.default_rng(0)
    lam = np.zeros(problem.m)
    lam[-m_arm // 2 :] = rng.uniform(0.0, 1.0, m_arm // 2)  # upper-limit rows active
    lower, upper_m = np.zeros(problem.n), np.zeros(problem.n)
    back, _, _ = cb.problem_multipliers(cb.ipopt_multipliers(lam, lower, upper_m))
    np.testing.assert_allclose(back, lam)
    # each merged row holds exactly where both of its problem rows hold
    x = np.zeros(problem.n)
    x[problem.n_human + 2 :: 7] = float(kin.arm_velocity_limit[0])  # joint 0 at full speed
    v = cb.inc.to_z(x)
    g = problem.constraint_values(x)
    m_nl = problem.evaluator.nonlinear_rows.size
    merged = cb.constraints(v)[m_nl : m_nl + cb._kept.size]
    cl, cu = (b[m_nl : m_nl + cb._kept.size] for b in cb.bounds_g())
    lin = problem.evaluator.linear_rows
    holds = (g[lin[cb._kept]] <= 1e-12) & (g[lin[cb._partner]] <= 1e-12)
    assert (cb._partner >= 0).all()
    np.testing.assert_array_equal((merged >= cl - 1e-12) & (merged <= cu + 1e-12), holds)
    assert 0 < holds.sum() < holds.size  # joint 0 passes its upper limit late in the horizon


def test_missing_ipopt_raises_an_error_naming_the_package(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setattr(solver_module, "ipopt_available", lambda: False)
    with pytest.raises(SolverUnavailableError, match="cyipopt-wheels"):
        solve(_reach(0.5, steps=10))


def test_auto_backend_falls_back_to_slsqp_without_ipopt(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setattr(solver_module, "ipopt_available", lambda: False)
    result = solve(_reach(0.2, steps=10), SolverOptions(backend="auto"))
    assert result.success
    assert result.robot[-1, 0] == pytest.approx(0.15, abs=2e-3)
