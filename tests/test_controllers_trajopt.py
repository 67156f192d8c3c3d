"""The planner as an MPC controller: protocol, actions, re-planning with warm starts, failed solves,
plan ghosts in rendered frames, and driving both agents of the PettingZoo env."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
import torch
from test_envs_support import env_kwargs, goal_predictor, human_palm, reaching_human

import hrc_envs.plan.solver as solver_module
from hrc_envs.controllers import Controller, TrajOptController
from hrc_envs.controllers.trajopt import ROLLOUT_SETTINGS, PlanPreview, task_from_state
from hrc_envs.envs import HandoverEnv
from hrc_envs.envs.parallel import parallel_env
from hrc_envs.envs.rendering import Ghosts, plan_ghosts
from hrc_envs.errors import InvalidInputError, UnknownNameError
from hrc_envs.eval.rollout import run_episode
from hrc_envs.kinematics.human import DEFAULT_OFFSETS, PARENTS
from hrc_envs.kinematics.pepper import PepperKinematics
from hrc_envs.plan import ipopt_available
from hrc_envs.predict import build_predictor

pytestmark = pytest.mark.skipif(not ipopt_available(), reason="needs ipopt (cyipopt-wheels)")

ENV_STEPS = 6


@functools.lru_cache(maxsize=1)
def planning_pvred():
    """A small untrained PVRED with its default (pose-space) controls: the planar basis fits."""
    torch.manual_seed(0)
    return build_predictor("pvred", hidden=16, dropout=0.0, recurrent_dropout=0.0).eval()


THESIS_PLANNER = {
    "method": "ours",
    "horizon": None,
    "handover": "thesis",
    "env_limits": False,
    "clearance": None,
    "arm_clearance": None,
    "time_limit": 30.0,
}
"""The thesis's planner (what these tests were written for); the constructor's defaults are the
rollout settings."""


def controller(**extra) -> TrajOptController:
    kwargs = {**THESIS_PLANNER, "predictor": planning_pvred(), "max_iter": 3, "first_max_iter": 4}
    return TrajOptController(**{**kwargs, **extra})


def test_the_constructors_defaults_are_the_rollout_settings():
    import inspect

    params = inspect.signature(TrajOptController).parameters
    for name, value in ROLLOUT_SETTINGS.items():
        assert params[name].default == value, name


@pytest.fixture(scope="module")
def env():
    e = HandoverEnv(**env_kwargs("handover", "goal", horizon=ENV_STEPS))
    yield e
    e.close()


def run(env, ctrl, episode: int = 0):
    obs, info = env.reset(seed=episode, options={"episode": episode})
    ctrl.reset(episode, info)
    actions = []
    for _ in range(ENV_STEPS):
        action = ctrl.act(obs, info)
        actions.append(action)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    return np.array(actions)


def test_trajopt_controller_follows_the_controller_protocol():
    ctrl = controller()
    assert isinstance(ctrl, Controller)
    assert ctrl.name == "trajopt"
    assert ctrl.plan_preview() is None


def test_actions_are_finite_in_range_with_the_hand_closed(env):
    actions = run(env, controller(replan_every=2))
    assert actions.shape[1] == 8 and actions.dtype == np.float32
    assert np.all(np.isfinite(actions))
    assert np.all(np.abs(actions) <= 1.0)
    assert np.all(actions[:, 7] == 1.0)  # Pepper receives with a closed hand
    assert np.abs(actions[:, :7]).max() > 0  # the plan moves the robot


def test_replans_every_k_steps_warm_started_and_executes_the_plan(env):
    ctrl = controller(replan_every=2)
    obs, info = env.reset(seed=0, options={"episode": 0})
    ctrl.reset(0, info)
    executed = []
    for _ in range(ENV_STEPS):
        step = info["task"]["step"]
        action = ctrl.act(obs, info)
        plan = ctrl._plan
        expected = np.clip(plan.controls_robot[step - ctrl._plan_step] / ctrl._scale, -1, 1)
        np.testing.assert_allclose(action[:7], expected, rtol=1e-6, atol=1e-7)
        executed.append(step)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    steps = [s.step for s in ctrl.solves]
    assert steps == [s for s in executed if s % 2 == 0]
    assert [s.warm for s in ctrl.solves] == [False] + [True] * (len(steps) - 1)
    assert ctrl.solves[0].iterations <= 4 and all(s.iterations <= 3 for s in ctrl.solves[1:])
    assert all(s.iterations >= 1 for s in ctrl.solves)
    # the shrinking horizon plans to end_margin steps before the episode's end
    assert [s.horizon for s in ctrl.solves] == [max(5, ENV_STEPS - s - 2) for s in steps]


def test_fixed_horizon_uses_the_shifted_warm_start_with_multipliers(env, monkeypatch):
    seen = []
    original = solver_module.solve

    def spy(problem, options=None, *, warm=None, **kwargs):
        seen.append(warm)
        return original(problem, options, warm=warm, **kwargs)

    monkeypatch.setattr(solver_module, "solve", spy)
    ctrl = controller(replan_every=3, horizon=5)
    run(env, ctrl)
    assert seen[0] is None and len(seen) >= 2
    assert seen[1].multipliers is not None  # same structure: shift_warm_start's full warm start
    assert [s.horizon for s in ctrl.solves] == [5] * len(ctrl.solves)


def test_a_failed_solve_keeps_the_last_plan_and_never_raises(env, monkeypatch):
    ctrl = controller(replan_every=2)
    obs, info = env.reset(seed=0, options={"episode": 0})
    ctrl.reset(0, info)
    first = ctrl._plan
    assert first is not None

    def broken(*args, **kwargs):
        raise RuntimeError("ipopt exploded")

    monkeypatch.setattr(solver_module, "solve", broken)
    for _ in range(4):
        step = info["task"]["step"]
        action = ctrl.act(obs, info)
        assert ctrl._plan is first  # still executing the first plan
        expected = np.clip(first.controls_robot[step] / ctrl._scale, -1, 1)
        np.testing.assert_allclose(action[:7], expected, rtol=1e-6, atol=1e-7)
        obs, *_, info = env.step(action)
    failed = [s for s in ctrl.solves if s.status == "error"]
    assert len(failed) == 2 and not any(s.used for s in failed)
    assert "ipopt exploded" in failed[0].message


def test_without_any_plan_the_robot_stands_still_with_its_hand_closed(env, monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("no solver today")

    monkeypatch.setattr(solver_module, "solve", broken)
    actions = run(env, controller(replan_every=1))
    np.testing.assert_array_equal(actions[:, :7], 0.0)
    np.testing.assert_array_equal(actions[:, 7], 1.0)


def test_same_seed_gives_the_same_actions(env):
    np.testing.assert_array_equal(
        run(env, controller(replan_every=3)), run(env, controller(replan_every=3))
    )


def test_predict_then_plan_with_a_goal_conditioned_predictor_and_a_clearance(env):
    from hrc_envs.plan.constraints import JointCollisionConstraint

    ctrl = controller(method="initial", predictor=goal_predictor(), replan_every=2, clearance=0.5)
    actions = run(env, ctrl)
    assert np.all(np.isfinite(actions)) and np.all(np.abs(actions) <= 1.0)
    problem = ctrl._plan_problem
    assert not problem.optimize_human and problem.optimize_robot  # the human is its prediction
    assert problem.human_model.goal is not None  # bound to the env's human goal
    joint = [c for c in problem.constraints if isinstance(c, JointCollisionConstraint)]
    assert len(joint) == 1 and joint[0].distance == 0.5
    assert [s.warm for s in ctrl.solves] == [False] + [True] * (len(ctrl.solves) - 1)


def test_arm_clearance_adds_the_arm_constraints_around_the_predicted_human(env):
    from hrc_envs.plan.constraints import ArmHumanConstraint, ArmSceneConstraint
    from hrc_envs.scene import FurnitureSDF

    ctrl = controller(method="initial", predictor=goal_predictor(), arm_clearance=0.03)
    actions = run(env, ctrl)
    assert np.all(np.isfinite(actions))
    problem = ctrl._plan_problem
    scene = [c for c in problem.constraints if isinstance(c, ArmSceneConstraint)]
    human = [c for c in problem.constraints if isinstance(c, ArmHumanConstraint)]
    assert len(scene) == 1 and len(human) == 1
    assert scene[0].margin == human[0].margin == 0.03
    assert isinstance(scene[0].sdf, FurnitureSDF) and scene[0].sdf.layout == env.episode.layout
    # the plan's rows include them: their values are finite and the solve used them
    values = problem.constraint_values(ctrl._plan.warm_start.x)
    assert values.shape == (problem.m,) and np.all(np.isfinite(values))
    without = controller(method="initial", predictor=goal_predictor())
    run(env, without)
    assert not any(
        isinstance(c, ArmSceneConstraint | ArmHumanConstraint)
        for c in without._plan_problem.constraints
    )


def test_present_handover_plans_the_presented_hand_and_the_reach_within_the_env_limits(env):
    from hrc_envs.controllers.base import ACTION_SCALE
    from hrc_envs.plan.constraints import (
        HandoverConstraint,
        PresentHandConstraint,
        ReachConstraint,
    )

    ctrl = controller(
        method="initial", predictor=goal_predictor(), horizon=8, handover="present",
        present_from=2, reach_from=5, env_limits=True,
    )  # fmt: skip
    actions = run(env, ctrl)
    assert np.all(np.isfinite(actions)) and np.all(np.abs(actions) <= 1.0)
    problem = ctrl._plan_problem
    kinds = [type(c) for c in problem.constraints]
    assert HandoverConstraint not in kinds
    present = [c for c in problem.constraints if isinstance(c, PresentHandConstraint)]
    reach = [c for c in problem.constraints if isinstance(c, ReachConstraint)]
    assert len(present) == 1 and present[0].time == slice(2, None)
    assert len(reach) == 1 and reach[0].time == slice(5, None) and reach[0].reach == 0.5
    _, upper = problem.bounds()
    np.testing.assert_allclose(upper.reshape(8, 7), np.tile(ACTION_SCALE, (8, 1)))
    thesis = controller(method="initial", predictor=goal_predictor(), horizon=8)
    run(env, thesis)
    assert any(isinstance(c, HandoverConstraint) for c in thesis._plan_problem.constraints)
    assert thesis._plan_problem.bounds()[1][2] > 7.0  # Pepper's model limits


def test_an_offered_palm_replaces_the_reach_by_meeting_it(env):
    from hrc_envs.plan.constraints import GoalConstraint, ReachConstraint

    _, info = env.reset(seed=0, options={"episode": 0})
    human = reaching_human(0.0, 0.0)  # faces +x, palm about 0.95 m high, 0.5 m ahead
    palm = human_palm(human)
    state = dict(info["task"])
    state["human_history"] = np.repeat(human[None], 20, axis=0)
    state["human_offsets"] = np.array(DEFAULT_OFFSETS)
    state["robot_state"] = np.array([1.1, 0.0, math.pi, 0.0, -0.05, 1.2, 0.05, 0.0])
    ctrl = controller(method="initial", predictor=goal_predictor(), horizon=8, handover="present")
    state["robot_palm"] = palm + np.array([0.3, 0.0, 0.0])
    np.testing.assert_allclose(ctrl._offered_palm(state), palm, atol=1e-9)
    ctrl.reset(0, {"task": state})
    meet = [c for c in ctrl._plan_problem.constraints if c.name == "meet_offer"]
    assert [c.time for c in meet] == [7]  # meet_from (20) and the last step of 8
    assert isinstance(meet[0], GoalConstraint)
    np.testing.assert_allclose(meet[0].target.numpy(), palm, atol=1e-9)
    assert not any(isinstance(c, ReachConstraint) for c in ctrl._plan_problem.constraints)
    state["robot_palm"] = palm + np.array([0.6, 0.0, 0.0])  # Pepper's palm too far: no offer
    assert ctrl._offered_palm(state) is None


def test_the_avoidance_options_change_the_goal_the_clearance_and_the_arm():
    from hrc_envs.envs import AvoidanceEnv
    from hrc_envs.plan.constraints import (
        GoalConstraint,
        JointCollisionConstraint,
        KeepAwayConstraint,
    )

    avoid = AvoidanceEnv(**env_kwargs("avoidance", "goal", horizon=ENV_STEPS))
    try:
        _, info = avoid.reset(seed=0, options={"episode": 0})
        state = info["task"]
        left = float(np.hypot(*(state["robot_state"][:2] - state["robot_goal"])))

        def base_goal(**extra):
            ctrl = controller(method="initial", predictor=goal_predictor(), horizon=8, **extra)
            ctrl.reset(0, info)
            (goal,) = [
                c
                for c in ctrl._plan_problem.constraints
                if isinstance(c, GoalConstraint) and c.agent == "robot"
            ]
            return goal

        assert base_goal().tolerance == 0.1
        assert base_goal(goal_progress=0.3).tolerance == pytest.approx(max(0.1, left - 0.3))
        # yield_target: the base keeps off the human's target (until the human has reached it)
        spot = np.asarray(state["human_palm_target"])[:2]
        far = float(np.hypot(*(state["robot_goal"] - spot))) + 0.5
        ctrl = controller(method="initial", predictor=goal_predictor(), horizon=8, yield_target=far)
        ctrl.reset(0, info)
        (keep,) = [c for c in ctrl._plan_problem.constraints if isinstance(c, KeepAwayConstraint)]
        np.testing.assert_allclose(keep.spot.numpy(), spot)
        assert keep.distance == far
        (goal,) = [
            c
            for c in ctrl._plan_problem.constraints
            if isinstance(c, GoalConstraint) and c.agent == "robot"
        ]
        assert float(np.hypot(*(goal.target.numpy() - spot))) == pytest.approx(far)
        # avoid_clearance and avoid_arm: the avoidance's base clearance, a frozen arm
        ctrl = controller(
            method="initial", predictor=goal_predictor(), horizon=8, avoid_clearance=0.9,
            avoid_arm=False,
        )  # fmt: skip
        ctrl.reset(0, info)
        problem = ctrl._plan_problem
        (joint,) = [c for c in problem.constraints if isinstance(c, JointCollisionConstraint)]
        assert joint.distance == 0.9
        upper = problem.bounds()[1].reshape(8, 7)
        assert np.all(upper[:, 2:] < 1e-6) and np.all(upper[:, :2] > 0.5)
        # avoid_goal="task": the planning predictor is given the human's palm target
        ctrl = controller(
            method="initial", predictor=goal_predictor(), horizon=8, avoid_goal="task"
        )
        ctrl.reset(0, info)
        goal = np.asarray(ctrl._plan_problem.human_model.goal, dtype=float).reshape(-1)
        target = np.asarray(state["human_palm_target"])
        np.testing.assert_allclose(goal[:5], [*target, *target[:2]])
        assert goal[5] == pytest.approx(float(state["human_goal"][5]))
    finally:
        avoid.close()


def test_human_bound_reaches_the_co_optimised_problem(env):
    ctrl = controller(human_bound=(1.0, 1.0, 1.5))
    run(env, ctrl)
    problem = ctrl._plan_problem
    assert problem.optimize_human
    np.testing.assert_array_equal(problem.human_bound, [1.0, 1.0, 1.5])
    lower, upper = problem.bounds()
    human = slice(0, problem.n_human)
    np.testing.assert_array_equal(
        upper[human].reshape(-1, 3), np.tile([1.0, 1.0, 1.5], (problem.horizon, 1))
    )
    np.testing.assert_array_equal(lower[human], -upper[human])


def test_bad_arguments_name_what_is_valid():
    with pytest.raises(UnknownNameError, match="ours"):
        TrajOptController("our")
    with pytest.raises(InvalidInputError, match="replan_every"):
        TrajOptController(replan_every=0)
    with pytest.raises(InvalidInputError, match="horizon"):
        TrajOptController(horizon=0)
    with pytest.raises(InvalidInputError, match="time_limit"):
        TrajOptController(time_limit=-1.0)
    with pytest.raises(InvalidInputError, match="clearance"):
        TrajOptController(clearance=0.0)
    with pytest.raises(InvalidInputError, match="arm_clearance"):
        TrajOptController(arm_clearance=-0.01)
    for bad in ((1.0, 2.0), -1.0, "fast", (1.0, 1.0, 0.0)):
        with pytest.raises(InvalidInputError, match="human_bound"):
            TrajOptController(human_bound=bad)
    with pytest.raises(InvalidInputError, match="predictor"):
        TrajOptController(predictor=3)
    with pytest.raises(UnknownNameError, match="thesis, present"):
        TrajOptController(handover="presented")
    with pytest.raises(InvalidInputError, match="reach_from"):
        TrajOptController(reach_from=-1)
    with pytest.raises(InvalidInputError, match="present_facing"):
        TrajOptController(present_facing=1.5)
    with pytest.raises(InvalidInputError, match="goal_progress"):
        TrajOptController(goal_progress=0.0)
    with pytest.raises(InvalidInputError, match="yield_target"):
        TrajOptController(yield_target=-1.0)
    with pytest.raises(InvalidInputError, match="avoid_clearance"):
        TrajOptController(avoid_clearance=0.0)
    with pytest.raises(UnknownNameError, match="env, task"):
        TrajOptController(avoid_goal="far")
    with pytest.raises(InvalidInputError, match="info\\['task'\\]"):
        controller().reset(0, {})
    with pytest.raises(UnknownNameError, match="valid: handover, avoidance"):
        task_from_state({"task": "juggling"}, planning_pvred())


def test_plan_preview_holds_the_predicted_human_and_the_robot_plan(env):
    ctrl = controller(replan_every=2)
    _, info = env.reset(seed=0, options={"episode": 1})
    ctrl.reset(1, info)
    preview = ctrl.plan_preview()
    assert isinstance(preview, PlanPreview)
    T = ctrl.solves[0].horizon
    assert preview.step == 0
    assert preview.human.shape == (T, 66) and preview.robot.shape == (T, 8)
    assert np.all(np.isfinite(preview.human)) and np.all(np.isfinite(preview.robot))
    np.testing.assert_allclose(preview.robot, ctrl._plan.robot)


def test_plan_ghosts_draw_a_skeleton_per_pose_and_the_robot_paths():
    T = 9
    human = np.zeros((T, 66))
    human[:, 0] = np.linspace(0, 1, T)
    robot = np.zeros((T, 8))
    robot[:, 0] = np.linspace(1, 2, T)
    robot[:, 3:] = PepperKinematics().home_arm.numpy()
    ghosts = plan_ghosts(human, robot, first=2, every=3)
    poses = len(range(2, T, 3)) + (0 if (T - 1 - 2) % 3 == 0 else 1)
    bones = sum(p >= 0 for p in PARENTS)
    future = T - 2
    assert len(ghosts.capsules) == poses * bones + (future - 1)  # bones + palm path segments
    assert len(ghosts.spheres) == future + len(range(0, future, 2)) + 1
    assert np.all(ghosts.capsule_rgba[:, 3] < 1) and np.all(ghosts.sphere_rgba[:, 3] < 1)
    assert plan_ghosts(human, robot, first=T).count == 0
    with pytest.raises(InvalidInputError, match="every"):
        plan_ghosts(human, robot, every=0)
    with pytest.raises(InvalidInputError, match="spheres"):
        Ghosts(spheres=np.zeros((2, 2)))


def _project(model, data, camera: str, point: np.ndarray, width: int, height: int):
    cam = model.camera(camera).id
    pos, rot = data.cam_xpos[cam], data.cam_xmat[cam].reshape(3, 3)
    local = rot.T @ (point - pos)  # camera frame: x right, y up, looking along -z
    f = 0.5 * height / math.tan(math.radians(model.cam_fovy[cam]) / 2)
    return 0.5 * width + f * local[0] / -local[2], 0.5 * height - f * local[1] / -local[2]


WIDTH, HEIGHT = 240, 180


@pytest.fixture(scope="module")
def render_env():
    e = HandoverEnv(
        **env_kwargs("handover", "goal", horizon=3),
        render_mode="rgb_array",
        camera="top",
        width=WIDTH,
        height=HEIGHT,
    )
    yield e
    e.close()


def test_ghosts_change_the_frame_only_around_where_they_are(render_env):
    env = render_env
    env.reset(seed=0, options={"episode": 0})
    world = env.world
    plain = env.render_camera("top")
    np.testing.assert_array_equal(plain, env.render_camera("top", ghosts=Ghosts()))
    target = np.array([0.0, -1.6, 0.8])  # open floor south of the table, in view
    ghost = Ghosts(spheres=target[None], sphere_radius=[0.1], sphere_rgba=[[1, 0, 1, 0.5]])
    drawn = env.render_camera("top", ghosts=ghost)
    changed = np.abs(drawn.astype(int) - plain.astype(int)).sum(-1) > 30
    assert changed.sum() > 20
    u, v = _project(world.model, world.data, "top", target, WIDTH, HEIGHT)
    rows, cols = np.nonzero(changed)
    assert abs(cols.mean() - u) < 6 and abs(rows.mean() - v) < 6
    assert np.mean(np.hypot(cols - u, rows - v) < 30) > 0.9  # (a faint shadow falls beside it)
    far = Ghosts(spheres=[[0.0, 0.0, 40.0]], sphere_radius=[0.1], sphere_rgba=[[1, 0, 1, 0.5]])
    np.testing.assert_array_equal(plain, env.render_camera("top", ghosts=far))


def test_recorded_rollout_frames_show_the_plan_as_ghosts(render_env):
    ctrl = controller(replan_every=2)
    result = run_episode(render_env, ctrl, 0, record=True)
    assert len(result.frames) == result.steps + 1
    plain = render_env.render()  # the same final state without ghosts
    assert np.abs(result.frames[-1].astype(int) - plain.astype(int)).sum() > 0
    assert result.controller_stats["solves"] == len(ctrl.solves) >= 2
    assert result.controller_stats["warm_solves"] == len(ctrl.solves) - 1


def test_in_the_pettingzoo_env_it_drives_both_agents():
    kwargs = env_kwargs("handover", "optimized", horizon=4)
    kwargs.pop("human")
    kwargs["predictor"] = planning_pvred()  # the human agent's predictor is the planner's
    penv = parallel_env("handover", "controls", **kwargs)
    ctrl = controller(replan_every=2)
    observations, infos = penv.reset(seed=0, options={"episode": 0})
    ctrl.reset(0, infos["robot"])
    space = penv.action_space("human")
    human_actions = []
    while penv.agents:
        robot = ctrl.act(observations["robot"], infos["robot"])
        human = ctrl.human_action(infos["human"], scale=penv.human_control_scale)
        assert human.shape == space.shape and space.contains(human)
        human_actions.append(human)
        observations, _, _, _, infos = penv.step({"robot": robot, "human": human})
    assert np.abs(np.array(human_actions)).max() > 0  # the plan's human controls reach the agent
    penv.close()


def test_the_rollout_registry_builds_it_with_the_rollout_settings_and_overrides():
    from hrc_envs.controllers.trajopt import ROLLOUT_SETTINGS
    from hrc_envs.eval.rollout import make_controller

    ctrl = make_controller("trajopt", max_iter=2)
    assert isinstance(ctrl, TrajOptController)
    assert ctrl.max_iter == 2
    assert ctrl.method == ROLLOUT_SETTINGS["method"]
    assert ctrl.replan_every == ROLLOUT_SETTINGS["replan_every"]


def test_an_unknown_controller_option_is_refused_with_the_valid_ones():
    from hrc_envs.errors import InvalidInputError
    from hrc_envs.eval.rollout import controller_options, make_controller

    assert {"replan_every", "max_iter", "method"} <= set(controller_options("trajopt"))
    assert set(controller_options("scripted")) == {"standoff", "arm_gain", "heading_gain"}
    assert "deterministic" in controller_options("ppo") and "path" not in controller_options("ppo")
    with pytest.raises(InvalidInputError, match=r"no option 'replan_evry'.*replan_every"):
        make_controller("trajopt", replan_evry=2)


def test_the_rollout_cli_reads_controller_options_as_literals(capsys):
    from hrc_envs.cli import _controller_options, main

    options = _controller_options(
        "trajopt", ["replan_every=2", "max_iter=4", "method=initial", "horizon=None"]
    )
    assert options == {"replan_every": 2, "max_iter": 4, "method": "initial", "horizon": None}
    assert main(["rollout", "--controller", "trajopt", "--controller-option", "max_iter"]) == 2
    assert "KEY=VALUE" in capsys.readouterr().err
    assert main(["rollout", "--controller", "scripted", "--controller-option", "gain=1"]) == 2
    assert "valid options: standoff, arm_gain, heading_gain" in capsys.readouterr().err


def test_a_rollout_runs_with_a_controller_option_from_the_command_line(tmp_path, capsys):
    import json

    from hrc_envs.cli import main

    out = tmp_path / "run.json"
    argv = ["rollout", "--controller", "scripted", "--controller-option", "standoff=0.6"]
    assert main([*argv, "--episodes", "1", "--forecast-every", "0", "--out", str(out)]) == 0
    record = json.loads(out.read_text())
    assert "--controller-option standoff=0.6" in record["command"]
    assert record["summary"]["episodes"] == 1
    assert "| scripted | 1 |" in capsys.readouterr().out
