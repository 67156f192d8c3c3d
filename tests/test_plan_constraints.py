"""Every constraint's value and Jacobian against central finite differences (float64).

The problems shoot a small untrained PVRED (hidden 8) over 8 steps from a toy episode, so the
Jacobians run through the predictor, Pepper's FK and f^R exactly as in a real solve.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hrc_envs.errors import InvalidInputError
from hrc_envs.plan import (
    Aggregation,
    ArmHumanConstraint,
    ArmLimitConstraint,
    ArmSceneConstraint,
    GoalConstraint,
    HandoverConstraint,
    JointCollisionConstraint,
    JointGoalConstraint,
    SceneCollisionConstraint,
    TaskConfig,
    handover_loss,
    handover_task,
)
from hrc_envs.plan.toy import toy_episodes
from hrc_envs.predict import build_predictor

T = 8


@pytest.fixture(scope="module")
def task():  # type: ignore[no-untyped-def]
    torch.manual_seed(0)
    predictor = build_predictor("pvred", hidden=8)
    episode = toy_episodes("handover", 1)[0]
    return handover_task(episode, predictor, TaskConfig(horizon=T))


def _point(problem, seed: int = 0) -> np.ndarray:  # type: ignore[no-untyped-def]
    x = 0.1 * np.random.default_rng(seed).standard_normal(problem.n)
    return x


def _check(task, constraint, *, optimize_human=True, optimize_robot=True, h=1e-6) -> None:  # type: ignore[no-untyped-def]
    problem = task.problem(
        [constraint], optimize_human=optimize_human, optimize_robot=optimize_robot
    )
    bound = problem.bind(constraint)
    x = _point(problem)
    value = bound.value(x)
    assert value.shape == (constraint.rows(T),)
    jac = problem.evaluator.jacobian_dense(x)
    own = slice(0, constraint.rows(T))
    # directional derivatives along random directions and along the first and last variable of
    # each agent's block (cheaper than every column, and as sensitive to a wrong Jacobian)
    rng = np.random.default_rng(1)
    directions = [rng.standard_normal(problem.n) for _ in range(3)]
    for j in {0, problem.n_human - 1, problem.n_human, problem.n - 1} - {-1}:
        if 0 <= j < problem.n:
            e = np.zeros(problem.n)
            e[j] = 1.0
            directions.append(e)
    for d in directions:
        fd = (bound.value(x + h * d) - bound.value(x - h * d)) / (2 * h)
        np.testing.assert_allclose(jac[own] @ d, fd, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(problem.evaluator.values(x)[own], value, rtol=0, atol=1e-12)
    # the one-backward-per-row Jacobian (the thesis's way) agrees with the batched one
    np.testing.assert_allclose(bound.jacobian(x), jac[own], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(
    ("agent", "link", "time"),
    [
        ("human", "rPalm", -1),
        ("human", "base", "any"),
        ("robot", "r_palm", 3),
        ("robot", "base", -1),
    ],
)
def test_goal_constraint_jacobian_matches_finite_differences(task, agent, link, time) -> None:  # type: ignore[no-untyped-def]
    target = [0.5, 1.0, 0.8] if link != "base" else [0.5, 1.0]
    _check(task, GoalConstraint(agent, link, target, time=time))


@pytest.mark.parametrize("agent", ["human", "robot"])
@pytest.mark.parametrize("kind", ["none", "smooth", "hard"])
def test_scene_collision_jacobian_matches_finite_differences(task, agent, kind) -> None:  # type: ignore[no-untyped-def]
    agg = Aggregation(kind, window=3, temperature=0.02)  # type: ignore[arg-type]
    _check(task, SceneCollisionConstraint(agent, task.sdf, radius=0.3, aggregation=agg))


def test_joint_collision_jacobian_matches_finite_differences(task) -> None:  # type: ignore[no-untyped-def]
    _check(task, JointCollisionConstraint(0.5, aggregation=Aggregation("none")))
    _check(task, JointCollisionConstraint(0.5))


def test_joint_goal_jacobian_matches_finite_differences(task) -> None:  # type: ignore[no-untyped-def]
    _check(task, JointGoalConstraint([0.6, 1.1, 0.8], time=slice(0, 6)))


def test_handover_jacobian_matches_finite_differences(task) -> None:  # type: ignore[no-untyped-def]
    _check(task, HandoverConstraint())
    _check(task, HandoverConstraint(time="any"))


@pytest.mark.parametrize("kind", ["none", "smooth"])
def test_arm_scene_jacobian_matches_finite_differences(task, kind) -> None:  # type: ignore[no-untyped-def]
    from hrc_envs.scene import FurnitureSDF

    agg = Aggregation(kind, window=3, temperature=0.02)  # type: ignore[arg-type]
    _check(task, ArmSceneConstraint(FurnitureSDF(task.episode.layout), aggregation=agg))


@pytest.mark.parametrize("optimize_human", [True, False])
def test_arm_human_jacobian_matches_finite_differences(task, optimize_human) -> None:  # type: ignore[no-untyped-def]
    agg = Aggregation("none")
    _check(task, ArmHumanConstraint(aggregation=agg), optimize_human=optimize_human)
    _check(task, ArmHumanConstraint(), optimize_human=optimize_human)


def test_arm_clearances_are_the_distances_of_the_spheres(task) -> None:  # type: ignore[no-untyped-def]
    from hrc_envs.plan import Trajectories
    from hrc_envs.scene import FurnitureSDF

    problem = task.problem([], optimize_human=False, optimize_robot=False)
    traj = problem.shoot(np.zeros(0))
    sdf = FurnitureSDF(task.episode.layout)
    scene = ArmSceneConstraint(sdf, spheres=(("r_palm", 0.05),), margin=0.0)
    palm = traj.robot_frame("r_palm")
    torch.testing.assert_close(scene.clearance(traj)[..., 0], sdf(palm) - 0.05)
    # Pepper's palm 0.3 m from the human's pelvis, perpendicular to the pelvis-torso segment
    # (the nearest point of that capsule's axis is the pelvis) and 0.6 m beyond the torso joint
    # along the segment (the nearest point is the torso joint)
    joints = traj.human_positions()
    pelvis, torso = joints[..., 1, :], joints[..., 2, :]
    axis = torso - pelvis
    side = torch.linalg.cross(axis, torch.tensor([1.0, 0.0, 0.0], dtype=axis.dtype).expand_as(axis))
    side = side / side.norm(dim=-1, keepdim=True)
    unit = axis / axis.norm(dim=-1, keepdim=True)
    for palm, distance in ((pelvis + 0.3 * side, 0.3), (torso + 0.6 * unit, 0.6)):
        moved = Trajectories(traj.human, traj.robot, task.human_kinematics, task.robot_kinematics)
        moved.provide_robot_frames(("r_palm",), palm.unsqueeze(-2))
        near = ArmHumanConstraint(spheres=(("r_palm", 0.05),), capsules=(("pelvis", "torso", 0.1),))
        gap = near.clearance(moved)[..., 0, 0]
        torch.testing.assert_close(gap, torch.full_like(gap, distance - 0.15))
        torch.testing.assert_close(near.per_step(moved), 0.02 - gap)


def test_arm_constraints_take_batches_of_trajectories(task) -> None:  # type: ignore[no-untyped-def]
    # the sampling baseline scores a batch of human futures against one robot plan
    from hrc_envs.plan import Trajectories
    from hrc_envs.scene import FurnitureSDF

    problem = task.problem([], optimize_human=False, optimize_robot=False)
    traj = problem.shoot(np.zeros(0))
    shifted = traj.human.clone()
    shifted[..., :2] += 0.3
    humans = torch.stack([traj.human, shifted])
    kin_h, kin_r = task.human_kinematics, task.robot_kinematics
    scene = ArmSceneConstraint(FurnitureSDF(task.episode.layout))
    for robot in (traj.robot, torch.stack([traj.robot, traj.robot])):
        batch = Trajectories(humans, robot, kin_h, kin_r)
        # the scene rows read the robot only: they are batched when the robot is
        for c in (ArmHumanConstraint(), *((scene,) if robot.ndim == 3 else ())):
            rows = c.evaluate(batch)
            assert rows.shape == (2, c.rows(T))
            for i in range(2):
                one = Trajectories(humans[i], traj.robot, kin_h, kin_r)
                torch.testing.assert_close(rows[i], c.evaluate(one))


def test_declared_robot_frames_are_the_frames_the_rows_read(task) -> None:  # type: ignore[no-untyped-def]
    # the evaluator skips its probe when every robot-reading constraint declares its frames, so
    # a declaration must list exactly what the constraint reads, in the order it reads them
    from hrc_envs.scene import FurnitureSDF

    problem = task.problem([], optimize_human=False, optimize_robot=False)
    traj = problem.shoot(np.zeros(0))
    declared = [
        ArmSceneConstraint(FurnitureSDF(task.episode.layout)),
        ArmHumanConstraint(spheres=(("r_wrist", 0.05), ("LElbow", 0.04))),
        HandoverConstraint(robot_hand="l_palm"),
        SceneCollisionConstraint("robot", task.sdf),
        JointCollisionConstraint(0.5),
    ]
    for c in declared:
        probe = problem.trajectories(traj.human, traj.robot)
        with torch.no_grad():
            c.evaluate(probe)
        assert probe.robot_frames_computed() == c.robot_frames, c
    # an evaluator over them finds the same frames as its probe would, and the same rows
    with_declarations = task.problem(declared)
    x = _point(with_declarations, seed=5)
    values = with_declarations.evaluator.values(x)
    jac = with_declarations.evaluator.nonlinear_jacobian(x)
    undeclared = task.problem(declared)
    for c in declared:
        c.robot_frames = None
    np.testing.assert_array_equal(undeclared.evaluator.values(x), values)
    np.testing.assert_array_equal(undeclared.evaluator.nonlinear_jacobian(x), jac)
    assert undeclared.evaluator._robot_frames == with_declarations.evaluator._robot_frames


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda sdf: ArmSceneConstraint(sdf, spheres=(("r_hand", 0.05),)), "unknown Pepper frame"),
        (lambda sdf: ArmSceneConstraint(sdf, spheres=()), "at least one"),
        (lambda sdf: ArmSceneConstraint(sdf, margin=-0.1), "margin"),
        (lambda sdf: ArmSceneConstraint(None), "FurnitureSDF"),  # type: ignore[arg-type]
        (
            lambda sdf: ArmHumanConstraint(capsules=(("pelvis", "belly", 0.1),)),
            "unknown human joint",
        ),
        (lambda sdf: ArmHumanConstraint(spheres=(("r_palm", -1.0),)), "radius"),
    ],
)
def test_arm_constraints_refuse_bad_arguments(make, match) -> None:  # type: ignore[no-untyped-def]
    from hrc_envs.scene import FurnitureSDF

    with pytest.raises(InvalidInputError, match=match):
        make(FurnitureSDF())


def test_arm_limits_are_linear_and_match_finite_differences(task) -> None:  # type: ignore[no-untyped-def]
    c = ArmLimitConstraint(task.robot_kinematics)
    assert c.linear
    _check(task, c, optimize_human=False)


@pytest.mark.parametrize("optimize_human", [True, False])
def test_linear_rows_read_off_unit_controls_equal_autograd(task, optimize_human) -> None:  # type: ignore[no-untyped-def]
    c = ArmLimitConstraint(task.robot_kinematics, margin=0.1)
    problem = task.problem([c], optimize_human=optimize_human)
    ev = problem.evaluator
    x = _point(problem, seed=3)
    rows = np.arange(c.rows(T))
    assert set(rows) <= set(ev.linear_rows)
    np.testing.assert_allclose(ev.values(x)[rows], problem.bind(c).value(x), rtol=0, atol=1e-12)
    thesis = ev.jacobian_one_backward_per_row(x)[rows]  # autograd, one backward per row
    np.testing.assert_allclose(ev.jacobian_dense(x)[rows], thesis, rtol=0, atol=1e-12)
    assert not ev.jacobian_dense(x)[rows, : problem.n_human].any()


def test_linear_rows_of_a_fixed_robot_are_constant(task) -> None:  # type: ignore[no-untyped-def]
    c = ArmLimitConstraint(task.robot_kinematics, margin=0.1)
    problem = task.problem([c], optimize_robot=False)
    x = _point(problem)
    rows = np.arange(c.rows(T))
    np.testing.assert_allclose(
        problem.evaluator.values(x)[rows], problem.bind(c).value(x), rtol=0, atol=1e-12
    )
    assert not problem.evaluator.jacobian_dense(x)[rows].any()


def test_a_linear_constraint_reading_the_human_is_refused(task) -> None:  # type: ignore[no-untyped-def]
    class LinearHumanGoal(GoalConstraint):
        linear = True

    c = LinearHumanGoal("human", "rPalm", [0.5, 1.0, 0.8])
    with pytest.raises(InvalidInputError, match="marked linear but reads the human"):
        task.problem([c]).evaluator  # noqa: B018


def test_a_human_only_problem_has_no_robot_columns(task) -> None:  # type: ignore[no-untyped-def]
    c = GoalConstraint("human", "rPalm", [0.5, 1.0, 0.8])
    problem = task.problem([c], optimize_robot=False)
    assert problem.n == T * task.human.controls_dim
    _check(task, c, optimize_robot=False)


def test_scene_collision_is_the_radius_minus_the_sdf(task) -> None:  # type: ignore[no-untyped-def]
    c = SceneCollisionConstraint("robot", task.sdf, radius=0.3, aggregation=Aggregation("none"))
    problem = task.problem([c], optimize_human=False, optimize_robot=False)
    g = problem.constraint_values(np.zeros(0))
    start = torch.as_tensor(task.robot_start[:2])
    assert g[0] == pytest.approx(0.3 - float(task.sdf(start)))


def test_handover_loss_is_zero_for_palms_meeting_face_to_face(task) -> None:  # type: ignore[no-untyped-def]
    from hrc_envs.plan import Trajectories

    problem = task.problem([], optimize_human=False, optimize_robot=False)
    traj = problem.shoot(np.zeros(0))
    # put the robot where its palm, pushed forward by 5 cm, meets the human's pushed palm
    f_h = traj.human_heading()[-1]
    q_h = traj.human_palms()[-1, 0] + 0.05 * torch.cat([f_h, torch.zeros(1, dtype=f_h.dtype)])
    robot = traj.robot.clone()
    yaw = torch.atan2(-f_h[1], -f_h[0])
    robot[:, 2] = yaw
    fk = task.robot_kinematics
    palm_local = fk.right_palm(
        torch.cat([torch.zeros(2, dtype=yaw.dtype), yaw[None]]), robot[-1, 3:]
    )
    f_r = torch.stack([torch.cos(yaw), torch.sin(yaw)])
    target = q_h - 0.05 * torch.cat([f_r, torch.zeros(1, dtype=yaw.dtype)])
    robot[:, :2] = (target - palm_local)[:2]
    height = (target - palm_local)[2]
    loss = handover_loss(Trajectories(traj.human, robot, task.human_kinematics, fk))[-1]
    assert float(loss) == pytest.approx(abs(float(height)), abs=1e-9)  # only the height differs


def test_all_constraints_together_match_finite_differences(task) -> None:  # type: ignore[no-untyped-def]
    # several groups (human-only, robot-only, both) sharing cached features (palms, headings)
    constraints = [
        GoalConstraint("human", "rPalm", [0.5, 1.0, 0.8], time="any"),
        SceneCollisionConstraint("robot", task.sdf),
        HandoverConstraint(),
        JointCollisionConstraint(0.5),
    ]
    problem = task.problem(constraints)
    x = _point(problem, seed=3)
    jac = problem.constraint_jacobian(x)
    rng = np.random.default_rng(4)
    h = 1e-6
    for _ in range(3):
        d = rng.standard_normal(problem.n)
        fd = (problem.constraint_values(x + h * d) - problem.constraint_values(x - h * d)) / (2 * h)
        np.testing.assert_allclose(jac @ d, fd, rtol=1e-5, atol=1e-7)
    ev = problem.evaluator
    rows, cols = ev.structure()
    np.testing.assert_allclose(ev.jacobian(x), jac[rows, cols])


def test_with_robot_shares_the_humans_features_and_not_the_robots(task) -> None:  # type: ignore[no-untyped-def]
    problem = task.problem([HandoverConstraint()], optimize_human=False)
    traj = problem.shoot(problem.initial_guess())
    palms, frame = traj.human_palms(), traj.robot_frame("r_palm")
    moved = traj.robot.clone()
    moved[..., 0] += 0.3
    other = traj.with_robot(moved)
    assert other.human_palms() is palms  # computed once, shared
    assert other.human is traj.human and other.robot is moved
    torch.testing.assert_close(other.robot_frame("r_palm")[..., 0], frame[..., 0] + 0.3)
    fresh = problem.trajectories(traj.human, moved)
    torch.testing.assert_close(handover_loss(other), handover_loss(fresh), rtol=0, atol=0)


def test_a_fixed_human_problem_gives_the_same_rows_as_a_fresh_evaluator(task) -> None:  # type: ignore[no-untyped-def]
    constraints = [
        HandoverConstraint(),
        SceneCollisionConstraint("human", task.sdf, radius=0.3),
        JointCollisionConstraint(0.5),
    ]
    problem = task.problem(constraints, optimize_human=False)
    rng = np.random.default_rng(4)
    points = [0.1 * rng.standard_normal(problem.n) for _ in range(3)]
    ev = problem.evaluator
    for x in points:  # one evaluator over several iterates (the human's features shared)
        values, jac = ev.values(x), ev.jacobian_dense(x)
        ev_fresh = task.problem(constraints, optimize_human=False).evaluator
        np.testing.assert_allclose(values, ev_fresh.values(x), rtol=0, atol=1e-14)
        np.testing.assert_allclose(jac, ev_fresh.jacobian_dense(x), rtol=0, atol=1e-14)
        np.testing.assert_allclose(jac, ev.jacobian_one_backward_per_row(x), rtol=1e-9, atol=1e-12)


def test_present_hand_and_reach_jacobians_match_finite_differences(task) -> None:  # type: ignore[no-untyped-def]
    from hrc_envs.plan import PresentHandConstraint, ReachConstraint

    _check(task, PresentHandConstraint(time=slice(2, None)))
    _check(task, PresentHandConstraint(aggregation=Aggregation("none")))
    _check(task, ReachConstraint(0.5))
    _check(task, ReachConstraint(0.5, time=slice(4, None)))


def test_keep_away_is_the_distance_minus_the_base_gap(task) -> None:  # type: ignore[no-untyped-def]
    from hrc_envs.plan import KeepAwayConstraint

    _check(task, KeepAwayConstraint([0.5, 1.0], 0.9), optimize_human=False)
    problem = task.problem([], optimize_human=False, optimize_robot=False)
    traj = problem.shoot(problem.initial_guess())
    rows = KeepAwayConstraint([0.5, 1.0], 0.9, aggregation=Aggregation("none")).evaluate(traj)
    gap = torch.linalg.norm(traj.robot_base_xy() - torch.tensor([0.5, 1.0]), dim=-1)
    torch.testing.assert_close(rows, 0.9 - gap)
    with pytest.raises(InvalidInputError, match="spot"):
        KeepAwayConstraint([0.5, 1.0, 2.0], 0.9)


def test_present_hand_rows_are_height_ahead_and_facing_of_the_palm(task) -> None:  # type: ignore[no-untyped-def]
    from hrc_envs.plan import PresentHandConstraint, ReachConstraint

    problem = task.problem([], optimize_human=False, optimize_robot=False)
    traj = problem.shoot(problem.initial_guess())
    c = PresentHandConstraint(height=0.8, ahead=0.28, facing=0.5, aggregation=Aggregation("none"))
    rows = c.evaluate(traj)
    assert rows.shape == (3 * T,)
    palm = traj.link("robot", "r_palm")
    base, human = traj.robot_base_xy(), traj.human_base_xy()
    u = (human - base) / torch.linalg.norm(human - base, dim=-1, keepdim=True)
    torch.testing.assert_close(rows[:T], 0.8 - palm[:, 2])
    torch.testing.assert_close(rows[T : 2 * T], 0.28 - ((palm[:, :2] - base) * u).sum(-1))
    torch.testing.assert_close(rows[2 * T :], 0.5 - (traj.robot_heading() * u).sum(-1))
    assert bool((rows[:T] > 0).all())  # Pepper's home palm (0.55 m high) is not presented
    reach = ReachConstraint(0.5, time="any", aggregation=Aggregation("none")).evaluate(traj)
    shoulder = traj.link("human", "rShoulder")
    torch.testing.assert_close(reach, torch.linalg.norm(palm - shoulder, dim=-1) - 0.5)
    with pytest.raises(InvalidInputError, match="facing"):
        PresentHandConstraint(facing=2.0)
    with pytest.raises(InvalidInputError, match="reach"):
        ReachConstraint(0.0)
