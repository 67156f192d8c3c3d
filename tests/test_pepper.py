"""Tests of the Pepper MJCF model (assets/mjcf/pepper) and of hrc_envs.kinematics.pepper.

The reference numbers are the forward-kinematics checks of ``shared/specs/pepper.md`` (computed from
the source URDF and verified there against MuJoCo's URDF importer). The spec prints most positions
with 4 decimals and ``r_gripper`` with 6; each value is checked to 1e-5 or to its printed precision
(half a unit of the last digit), whichever is looser.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import torch

from hrc_envs.assets.paths import PEPPER_XML, mjcf_dir
from hrc_envs.errors import InvalidInputError, UnknownNameError
from hrc_envs.kinematics.pepper import (
    ARM_JOINTS,
    BASE_JOINTS,
    CONTROL_DIM,
    STATE_DIM,
    DynamicsLinearization,
    PepperFrames,
    PepperKinematics,
    pepper_dynamics,
    rollout_dynamics,
)

PEPPER_PATH = mjcf_dir() / PEPPER_XML
SCENE_PATH = mjcf_dir() / "pepper" / "scene.xml"

SPEC_BODIES = (
    "base_link", "Tibia", "WheelFL_link", "WheelFR_link", "WheelB_link", "Pelvis", "Hip", "torso",
    "Neck", "Head", "RShoulder", "RBicep", "RElbow", "RForeArm", "r_wrist", "r_gripper",
    "LShoulder", "LBicep", "LElbow", "LForeArm", "l_wrist", "l_gripper",
)  # fmt: skip
SPEC_PARENT = {
    "Tibia": "base_link", "Pelvis": "Tibia", "Hip": "Pelvis", "torso": "Hip", "Neck": "torso",
    "Head": "Neck", "RShoulder": "torso", "RBicep": "RShoulder", "RElbow": "RBicep",
    "RForeArm": "RElbow", "r_wrist": "RForeArm", "r_gripper": "r_wrist", "LShoulder": "torso",
    "LBicep": "LShoulder", "LElbow": "LBicep", "LForeArm": "LElbow", "l_wrist": "LForeArm",
    "l_gripper": "l_wrist", "WheelFL_link": "Tibia", "WheelFR_link": "Tibia",
    "WheelB_link": "Tibia",
}  # fmt: skip
VELOCITY_ACTUATED = (*BASE_JOINTS, *ARM_JOINTS, *(("L" + j[1:]) for j in ARM_JOINTS))
POSITION_ACTUATED = ("KneePitch", "HipPitch", "HipRoll", "HeadYaw", "HeadPitch", "RHand", "LHand")
URDF_VELOCITY = {"RShoulderPitch": 7.33998, "RShoulderRoll": 9.22756, "RElbowYaw": 7.33998,
                 "RElbowRoll": 9.22756, "RWristYaw": 17.3835}  # fmt: skip

# (joints, {frame: (position, printed decimals)}, r_gripper quaternion (x, y, z, w) and matrix)
CHECK_1 = (
    {},
    {
        "torso": ((0.0000, 0.0000, 0.6810), 4),
        "RShoulder": ((-0.057, -0.14974, 0.90682), 5),  # the spec's heights table
        "RElbow": ((0.1242, -0.1647, 0.9070), 4),
        "r_wrist": ((0.2724, -0.1647, 0.9304), 4),
        "CameraTop": ((0.04801, 0.0, 1.15274), 5),  # CameraTop_frame, the spec's heights table
        "r_gripper": ((0.297045, -0.164740, 0.934326), 6),
    },
    (0.000000, -0.078459, 0.000000, 0.996917),
    ((0.987688, 0.0, -0.156434), (0.0, 1.0, 0.0), (0.156434, 0.0, 0.987688)),
)
CHECK_2 = (
    {"KneePitch": 0.1, "HipPitch": -0.2, "HipRoll": 0.05, "RShoulderPitch": 0.5,
     "RShoulderRoll": -0.3, "RElbowYaw": 1.0, "RElbowRoll": 0.8, "RWristYaw": -0.5, "RHand": 0.5},
    {
        "torso": ((-0.0189, 0.0000, 0.6793), 4),
        "RShoulder": ((-0.0523, -0.1383, 0.9168), 4),
        "RElbow": ((0.0873, -0.2101, 0.8252), 4),
        "r_wrist": ((0.2313, -0.1787, 0.8532), 4),
        "CameraTop": ((0.0759, 0.0236, 1.1433), 4),
        "r_gripper": ((0.255284, -0.173490, 0.857889), 6),
    },
    (0.407411, -0.042616, 0.135175, 0.902180),
    ((0.959823, -0.278628, 0.033249), (0.209179, 0.631488, -0.746637),
     (0.187037, 0.723595, 0.664400)),
)  # fmt: skip


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(PEPPER_PATH))


@pytest.fixture(scope="module")
def kin(model) -> PepperKinematics:
    return PepperKinematics(model)


def _tol(decimals: int) -> float:
    return max(1e-5, 0.5 * 10.0**-decimals + 1e-9)


def _frame_pose(model, data, name):
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) >= 0:
        return data.body(name).xpos, data.body(name).xmat.reshape(3, 3)
    return data.site(name).xpos, data.site(name).xmat.reshape(3, 3)


def _home(model) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    return data


def _names(model, objtype, count):
    return [mujoco.mj_id2name(model, objtype, i) for i in range(count)]


# ---------------------------------------------------------------------- the MJCF model


def test_model_has_the_spec_tree_with_urdf_names(model):
    assert model.names.split(b"\0")[0] == b"pepper"
    for body, parent in SPEC_PARENT.items():
        assert model.body(model.body_parentid[model.body(body).id]).name == parent, body
    assert set(SPEC_BODIES) <= set(_names(model, mujoco.mjtObj.mjOBJ_BODY, model.nbody))
    assert model.body_parentid[model.body("base_link").id] == 0
    joint_body = {
        model.joint(j).name: model.body(model.jnt_bodyid[j]).name for j in range(model.njnt)
    }
    assert joint_body["KneePitch"] == "Pelvis" and joint_body["RElbowRoll"] == "RForeArm"
    assert joint_body["RHand"] == "r_gripper" and joint_body["base_yaw"] == "base_link"
    for name, axis in (
        ("base_x", (1, 0, 0)),
        ("base_y", (0, 1, 0)),
        ("base_yaw", (0, 0, 1)),
        ("KneePitch", (0, -1, 0)),
        ("HipRoll", (-1, 0, 0)),
        ("RElbowYaw", (1, 0, 0)),
    ):
        np.testing.assert_allclose(model.joint(name).axis, axis)  # fmt: skip
    assert model.jnt_type[model.joint("base_x").id] == mujoco.mjtJoint.mjJNT_SLIDE


def test_no_body_joint_actuator_site_or_camera_is_unnamed(model):
    t = mujoco.mjtObj
    for objtype, count in ((t.mjOBJ_BODY, model.nbody), (t.mjOBJ_JOINT, model.njnt),
                           (t.mjOBJ_ACTUATOR, model.nu), (t.mjOBJ_SITE, model.nsite),
                           (t.mjOBJ_CAMERA, model.ncam), (t.mjOBJ_GEOM, model.ngeom)):  # fmt: skip
        names = _names(model, objtype, count)
        first = 1 if objtype == t.mjOBJ_BODY else 0  # the world body
        assert all(names[first:]), f"unnamed {objtype.name}: {names}"
    sites = set(_names(model, t.mjOBJ_SITE, model.nsite))
    assert {"base", "r_gripper", "l_gripper", "r_palm", "l_palm", "CameraTop"} <= sites
    assert model.camera("CameraTop").id >= 0


def test_actuators_are_named_like_their_joints_with_the_chosen_types(model):
    assert model.nu == len(VELOCITY_ACTUATED) + len(POSITION_ACTUATED) == model.njnt
    for a in range(model.nu):
        joint = model.joint(model.actuator_trnid[a, 0]).name
        assert model.actuator(a).name == joint
    for name in VELOCITY_ACTUATED:  # velocity servo: force = kv (ctrl - qdot)
        act = model.actuator(name)
        assert act.gainprm[0] > 0 and act.biasprm[2] == -act.gainprm[0] and act.biasprm[1] == 0
    for name in POSITION_ACTUATED:  # position servo: force = kp (ctrl - q) - kd qdot
        act = model.actuator(name)
        assert act.biasprm[1] == -act.gainprm[0] < 0
        np.testing.assert_allclose(act.ctrlrange, model.joint(name).range)
    for name, limit in URDF_VELOCITY.items():
        np.testing.assert_allclose(model.actuator(name).ctrlrange, (-limit, limit))
    np.testing.assert_allclose(model.actuator("base_x").ctrlrange, (-0.55, 0.55))
    np.testing.assert_allclose(model.actuator("base_yaw").ctrlrange, (-1.0, 1.0))
    assert np.all(model.actuator_forcelimited) and np.all(model.actuator_ctrllimited)


def test_inertials_follow_the_spec_with_naoqi_consistent_coms(model):
    assert model.body_mass.sum() == pytest.approx(28.681184, abs=1e-5)
    np.testing.assert_allclose(model.body("torso").ipos, (0.00322, 0, 0.12871))
    np.testing.assert_allclose(model.body("Hip").ipos, (0.00032, 0, 0.01861))
    np.testing.assert_allclose(model.body("Pelvis").ipos, (0.00237, 0, 0.17146))
    assert np.all(model.body_gravcomp[1:] == 1)


def test_collision_and_visual_geoms_use_the_project_bits(model):
    collision = model.geom_group == 3
    visual = model.geom_group == 2
    assert np.all(collision | visual)
    assert np.all(model.geom_contype[collision] == 8) and np.all(
        model.geom_conaffinity[collision] == 1
    )
    assert np.all(model.geom_contype[visual] == 0) and np.all(model.geom_conaffinity[visual] == 0)
    for body in ("Tibia", "torso", "Head", "RBicep", "RForeArm", "r_wrist", "l_wrist"):
        geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == model.body(body).id]
        assert any(collision[g] for g in geoms), body


@pytest.mark.parametrize("check", [CHECK_1, CHECK_2], ids=["zero", "general"])
def test_mujoco_reproduces_the_spec_fk_checks(model, check):
    joints, frames, quat_xyzw, matrix = check
    data = mujoco.MjData(model)
    for name, value in joints.items():
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = value
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    for name, (position, decimals) in frames.items():
        np.testing.assert_allclose(
            _frame_pose(model, data, name)[0], position, atol=_tol(decimals), err_msg=name
        )
    x, y, z, w = quat_xyzw
    q = data.body("r_gripper").xquat
    assert np.allclose(q, (w, x, y, z), atol=1e-5) or np.allclose(-q, (w, x, y, z), atol=1e-5)
    np.testing.assert_allclose(data.site("r_gripper").xmat.reshape(3, 3), matrix, atol=1e-5)
    np.testing.assert_allclose(data.cam("CameraTop").xpos, data.site("CameraTop").xpos)


def test_camera_top_looks_forward_with_the_image_up_being_world_up(model):
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    cam = data.cam("CameraTop").xmat.reshape(3, 3)
    np.testing.assert_allclose(-cam[:, 2], (1, 0, 0), atol=1e-12)  # MuJoCo cameras look along -z
    np.testing.assert_allclose(cam[:, 1], (0, 0, 1), atol=1e-12)


def test_palm_site_is_0_05_m_beyond_the_gripper_along_its_x_axis(model):
    data = _home(model)
    for side in ("r", "l"):
        gripper = data.site(f"{side}_gripper")
        offset = data.site(f"{side}_palm").xpos - gripper.xpos
        np.testing.assert_allclose(offset, 0.05 * gripper.xmat.reshape(3, 3)[:, 0], atol=1e-12)


def test_home_keyframe_is_within_limits_and_has_the_arms_hanging(model):
    key = model.key("home")
    for j in range(model.njnt):
        if model.jnt_limited[j]:
            lo, hi = model.jnt_range[j]
            assert lo <= key.qpos[model.jnt_qposadr[j]] <= hi, model.joint(j).name
    lo, hi = model.actuator_ctrlrange.T
    assert np.all((lo <= key.ctrl) & (key.ctrl <= hi))
    data = _home(model)
    for side in ("r", "l"):
        hand, shoulder = data.site(f"{side}_palm").xpos, data.body(side.upper() + "Shoulder").xpos
        assert hand[2] < shoulder[2] - 0.25  # hanging down
        assert abs(hand[1]) > abs(shoulder[1])  # a little away from the body
    for name in POSITION_ACTUATED:  # the position servos hold the home pose
        assert (
            key.ctrl[model.actuator(name).id] == key.qpos[model.jnt_qposadr[model.joint(name).id]]
        )


def test_home_pose_has_no_self_contact_between_non_adjacent_links():
    spec = mujoco.MjSpec.from_file(str(PEPPER_PATH))
    for geom in spec.geoms:
        if geom.group == 3:
            geom.conaffinity = 1 | 8  # let the robot's geoms collide with each other
    model = spec.compile()
    data = _home(model)
    pairs = [
        (model.geom(c.geom1).name, model.geom(c.geom2).name) for c in data.contact[: data.ncon]
    ]
    assert not pairs


def test_scene_has_a_floor_the_robot_does_not_touch():
    model = mujoco.MjModel.from_xml_path(str(SCENE_PATH))
    data = _home(model)
    assert model.geom("floor").type == mujoco.mjtGeom.mjGEOM_PLANE
    assert data.ncon == 0
    assert model.nlight >= 1


@pytest.mark.parametrize("timestep", [0.002, 0.005])
def test_model_steps_one_second_under_random_controls_without_warnings(timestep):
    model = mujoco.MjModel.from_xml_path(str(SCENE_PATH))
    model.opt.timestep = timestep
    data = _home(model)
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange.T
    hold = round(0.05 / timestep)
    for i in range(round(1.0 / timestep)):
        if i % hold == 0:
            data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    warnings = [
        (mujoco.mjtWarning(i).name, w.number) for i, w in enumerate(data.warning) if w.number
    ]
    assert not warnings
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    for j in range(model.njnt):  # joint limits hold, within the soft-constraint slack
        if model.jnt_limited[j]:
            q = data.qpos[model.jnt_qposadr[j]]
            lo_j, hi_j = model.jnt_range[j]
            assert lo_j - 0.1 <= q <= hi_j + 0.1, model.joint(j).name


def _step_response(model, actuator, command, duration):
    data = _home(model)
    joint = model.actuator_trnid[model.actuator(actuator).id, 0]
    dof, adr = model.jnt_dofadr[joint], model.jnt_qposadr[joint]
    data.ctrl[model.actuator(actuator).id] = command
    q0 = data.qpos[adr]
    for _ in range(round(duration / model.opt.timestep)):
        mujoco.mj_step(model, data)
    return data.qvel[dof], data.qpos[adr] - q0


@pytest.mark.parametrize(
    ("actuator", "command"), [("base_x", 0.55), ("base_y", -0.55), ("base_yaw", 1.0)]
)
def test_base_velocity_step_reaches_90_percent_within_50_ms(model, actuator, command):
    velocity, _ = _step_response(model, actuator, command, 0.05)
    assert 0.9 * abs(command) <= abs(velocity) <= 1.02 * abs(command)
    assert np.sign(velocity) == np.sign(command)


@pytest.mark.parametrize("joint", ARM_JOINTS)
def test_arm_velocity_command_is_tracked_within_10_percent(model, joint):
    # 30 % of the joint's speed limit, towards the inside of the range from the home pose
    key = model.key("home")
    q = key.qpos[model.jnt_qposadr[model.joint(joint).id]]
    lo, hi = model.joint(joint).range
    command = 0.3 * model.actuator(joint).ctrlrange[1] * (1.0 if hi - q > q - lo else -1.0)
    velocity, _ = _step_response(model, joint, command, 0.05)
    assert abs(velocity - command) <= 0.1 * abs(command)
    velocity, moved = _step_response(model, joint, command, 0.1)
    _, moved_first = _step_response(model, joint, command, 0.05)
    assert abs((moved - moved_first) / 0.05 - command) <= 0.1 * abs(command)  # second 50 ms step


def test_arm_joints_track_together_while_the_base_drives(model):
    data = _home(model)
    command = {"base_x": 0.4, "base_yaw": 0.8, "RShoulderPitch": -1.0, "RShoulderRoll": -1.0,
               "RElbowYaw": 1.0, "RElbowRoll": 1.0, "RWristYaw": 1.0}  # fmt: skip
    for name, value in command.items():
        data.ctrl[model.actuator(name).id] = value
    for _ in range(round(0.1 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    for name, value in command.items():
        velocity = data.qvel[model.jnt_dofadr[model.joint(name).id]]
        assert abs(velocity - value) <= 0.1 * abs(value), name


# ---------------------------------------------------------------------- torch kinematics


@pytest.mark.parametrize("check", [CHECK_1, CHECK_2], ids=["zero", "general"])
def test_torch_fk_reproduces_the_spec_fk_checks(kin, check):
    joints, frames, _, matrix = check
    q = torch.zeros(len(kin.joint_names), dtype=torch.float64)
    for name, value in joints.items():
        q[kin.joint_names.index(name)] = value
    out = kin.forward_joints(q)
    for name, (position, decimals) in frames.items():
        np.testing.assert_allclose(
            out.position(name).numpy(), position, atol=_tol(decimals), err_msg=name
        )
    np.testing.assert_allclose(out.rotation("r_gripper").numpy(), matrix, atol=1e-5)


def test_torch_fk_equals_mujoco_for_random_states(model, kin):
    rng = np.random.default_rng(1)
    data = mujoco.MjData(model)
    home = model.key("home").qpos
    base = rng.uniform((-3, -3, -np.pi), (3, 3, np.pi), size=(50, 3))
    arm_ids = [model.joint(n).id for n in ARM_JOINTS]
    arm = rng.uniform(model.jnt_range[arm_ids, 0], model.jnt_range[arm_ids, 1], size=(50, 5))
    out = kin.forward(torch.tensor(base), torch.tensor(arm))
    assert out.positions.shape == (50, len(kin.frame_names), 3)
    for i in range(50):
        data.qpos[:] = home
        data.qpos[[model.jnt_qposadr[model.joint(n).id] for n in BASE_JOINTS]] = base[i]
        data.qpos[[model.jnt_qposadr[j] for j in arm_ids]] = arm[i]
        mujoco.mj_kinematics(model, data)
        for f, name in enumerate(kin.frame_names):
            position, rotation = _frame_pose(model, data, name)
            np.testing.assert_allclose(out.positions[i, f].numpy(), position, atol=1e-5, rtol=0)
            np.testing.assert_allclose(out.rotations[i, f].numpy(), rotation, atol=1e-5, rtol=0)
    for name in ("base", "torso", "Head", "RShoulder", "RElbow", "r_wrist", "r_gripper", "r_palm"):
        assert name in kin.frame_names
    np.testing.assert_allclose(
        kin.right_palm(torch.tensor(base), torch.tensor(arm)), out.position("r_palm")
    )


def test_torch_fk_of_a_full_joint_vector_equals_mujoco(model, kin):
    rng = np.random.default_rng(2)
    data = mujoco.MjData(model)
    q = rng.uniform(model.jnt_range[:, 0], model.jnt_range[:, 1], size=(20, model.nq))
    q[:, :3] = rng.uniform(-2, 2, size=(20, 3))
    assert kin.joint_names == tuple(model.joint(j).name for j in range(model.njnt))
    out = kin.forward_joints(torch.tensor(q), frames=("l_palm", "CameraTop", "r_gripper"))
    for i in range(20):
        data.qpos[:] = q[i]
        mujoco.mj_kinematics(model, data)
        for f, name in enumerate(out.names):
            np.testing.assert_allclose(
                out.positions[i, f].numpy(), data.site(name).xpos, atol=1e-12
            )


def test_torch_fk_runs_in_float32_and_agrees_with_float64(kin):
    base = torch.tensor([[0.3, -0.2, 0.7]], dtype=torch.float64)
    arm = kin.home_arm[None] + 0.2
    p64 = kin.right_palm(base, arm)
    p32 = kin.right_palm(base.float(), arm.float())
    assert p32.dtype == torch.float32
    torch.testing.assert_close(p32.double(), p64, atol=1e-5, rtol=0)


def test_fk_works_on_a_model_the_robot_was_composed_into_with_a_prefix(model, kin):
    world = mujoco.MjSpec()
    frame = world.worldbody.add_frame(pos=[1.0, 2.0, 0.0])
    world.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST  # as pepper.xml: no conflict
    frame.attach_body(mujoco.MjSpec.from_file(str(PEPPER_PATH)).body("base_link"), "pepper/", "")
    composed = world.compile()
    prefixed = PepperKinematics(composed, prefix="pepper/")
    base, arm = torch.tensor([0.1, 0.2, 0.3], dtype=torch.float64), kin.home_arm
    shift = torch.tensor([1.0, 2.0, 0.0], dtype=torch.float64)
    torch.testing.assert_close(prefixed.right_palm(base, arm), kin.right_palm(base, arm) + shift)


def test_gradients_of_the_palm_match_finite_differences(kin):
    base = torch.tensor(
        [[0.2, -0.4, 0.5], [1.0, 0.3, -2.0]], dtype=torch.float64, requires_grad=True
    )
    arm = kin.home_arm + torch.tensor([[0.1, -0.2, 0.3, 0.1, -0.4], [-0.5, -0.3, -1.0, 0.6, 1.0]])
    arm = arm.detach().requires_grad_(True)
    assert torch.autograd.gradcheck(kin.right_palm, (base, arm))


def test_facing_is_the_unit_heading(kin):
    base = torch.tensor([[0.0, 0.0, 0.0], [1.0, 2.0, np.pi / 2]], dtype=torch.float64)
    torch.testing.assert_close(
        kin.facing(base), torch.tensor([[1.0, 0.0], [0.0, 1.0]], dtype=torch.float64)
    )
    out = kin.forward(base, kin.home_arm)
    torch.testing.assert_close(kin.facing(base), out.rotation("base")[..., :2, 0])


def test_limits_are_read_from_the_model(model, kin):
    ids = [model.joint(n).id for n in ARM_JOINTS]
    np.testing.assert_array_equal(kin.arm_lower.numpy(), model.jnt_range[ids, 0])
    np.testing.assert_array_equal(kin.arm_upper.numpy(), model.jnt_range[ids, 1])
    np.testing.assert_allclose(
        kin.arm_velocity_limit.numpy(), [URDF_VELOCITY[n] for n in ARM_JOINTS]
    )
    assert float(kin.base_speed_limit) == pytest.approx(0.55)
    assert float(kin.yaw_rate_limit) == pytest.approx(1.0)
    assert torch.all(kin.arm_lower <= kin.home_arm) and torch.all(kin.home_arm <= kin.arm_upper)


def test_bad_shapes_and_names_raise_clear_errors(kin):
    good_base, good_arm = torch.zeros(3), torch.zeros(5)
    with pytest.raises(InvalidInputError, match=r"base must have shape \[\.\.\., 3\]"):
        kin.forward(torch.zeros(4), good_arm)
    with pytest.raises(InvalidInputError, match=r"arm must have shape \[\.\.\., 5\]"):
        kin.right_palm(good_base, torch.zeros(2, 7))
    with pytest.raises(InvalidInputError, match="do not broadcast"):
        kin.right_palm(torch.zeros(2, 3), torch.zeros(3, 5))
    with pytest.raises(InvalidInputError, match="floating-point"):
        kin.right_palm(torch.zeros(3, dtype=torch.long), good_arm)
    with pytest.raises(InvalidInputError, match="joints must have shape"):
        kin.forward_joints(torch.zeros(8))
    with pytest.raises(UnknownNameError, match="r_palm"):
        kin.forward(good_base, good_arm, frames=("r_hand",))
    with pytest.raises(InvalidInputError, match=r"state must have shape \[\.\.\., 8\]"):
        pepper_dynamics(torch.zeros(7), torch.zeros(7))
    with pytest.raises(InvalidInputError, match=r"control must have shape \[\.\.\., 7\]"):
        pepper_dynamics(torch.zeros(8), torch.zeros(8))
    with pytest.raises(InvalidInputError, match="dt must be"):
        pepper_dynamics(torch.zeros(8), torch.zeros(7), dt=0.0)
    with pytest.raises(InvalidInputError, match=r"\[\.\.\., T, 7\]"):
        rollout_dynamics(torch.zeros(8), torch.zeros(7))
    with pytest.raises(InvalidInputError, match="do not broadcast"):
        rollout_dynamics(torch.zeros(2, 8), torch.zeros(3, 10, 7))
    with pytest.raises(UnknownNameError, match="base_link"):
        PepperKinematics(mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>"))
    frames = kin.forward(good_base, good_arm, frames=("r_palm",))
    assert isinstance(frames, PepperFrames)
    with pytest.raises(UnknownNameError, match="not computed"):
        frames.position("torso")


# ---------------------------------------------------------------------- velocity model f^R


def _loop(state, controls, dt):
    out, s = [], state.clone()
    for t in range(controls.shape[-2]):
        c = controls[..., t, :]
        yaw = s[..., 2]
        s = s.clone()
        s[..., 0] = s[..., 0] + torch.cos(yaw) * c[..., 0] * dt
        s[..., 1] = s[..., 1] + torch.sin(yaw) * c[..., 0] * dt
        s[..., 2] = yaw + c[..., 1] * dt
        s[..., 3:] = s[..., 3:] + c[..., 2:] * dt
        out.append(s)
    return torch.stack(out, dim=-2)


def test_dynamics_is_the_thesis_velocity_model():
    state = torch.tensor([1.0, 2.0, np.pi / 2, 0.1, 0.2, 0.3, 0.4, 0.5], dtype=torch.float64)
    control = torch.tensor([0.5, -1.0, 1.0, 2.0, 3.0, 4.0, 5.0], dtype=torch.float64)
    expected = torch.tensor(
        [1.0, 2.025, np.pi / 2 - 0.05, 0.15, 0.3, 0.45, 0.6, 0.75], dtype=torch.float64
    )
    torch.testing.assert_close(pepper_dynamics(state, control, dt=0.05), expected)
    assert STATE_DIM == 8 and CONTROL_DIM == 7


def test_rollout_matches_a_hand_written_loop_and_repeated_steps():
    gen = torch.Generator().manual_seed(0)
    state0 = torch.randn(4, 8, generator=gen, dtype=torch.float64)
    controls = torch.randn(4, 40, 7, generator=gen, dtype=torch.float64)
    out = rollout_dynamics(state0, controls, dt=0.05)
    assert out.shape == (4, 40, 8)
    torch.testing.assert_close(out, _loop(state0, controls, 0.05), atol=1e-12, rtol=0)
    s = state0
    for t in range(40):
        s = pepper_dynamics(s, controls[:, t], dt=0.05)
    torch.testing.assert_close(out[:, -1], s, atol=1e-12, rtol=0)
    broadcast = rollout_dynamics(
        state0[0], controls[:2], dt=0.05
    )  # one start, two control sequences
    torch.testing.assert_close(broadcast[0], out[0])


def test_rollout_gradients_match_finite_differences():
    gen = torch.Generator().manual_seed(1)
    state0 = torch.randn(2, 8, generator=gen, dtype=torch.float64, requires_grad=True)
    controls = torch.randn(2, 6, 7, generator=gen, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(
        lambda s, u: rollout_dynamics(s, u, dt=0.05), (state0, controls)
    )


@pytest.mark.parametrize("frames", [None, ("r_palm",), ("torso", "Head", "r_wrist"), ("base",)])
def test_forward_folds_the_home_joints_exactly(kin, frames):  # type: ignore[no-untyped-def]
    """``forward`` folds the bodies whose joints stay at home into constants; it must equal the
    general ``forward_joints`` of the full joint vector, values and gradients."""
    gen = torch.Generator().manual_seed(5)
    base = torch.randn(7, 3, generator=gen, dtype=torch.float64).requires_grad_(True)
    arm = torch.randn(7, 5, generator=gen, dtype=torch.float64).requires_grad_(True)
    folded = kin.forward(base, arm, frames)
    general = kin.forward_joints(kin.full_joints(base, arm), frames)
    assert folded.names == general.names
    torch.testing.assert_close(folded.positions, general.positions, rtol=0, atol=1e-12)
    torch.testing.assert_close(folded.rotations, general.rotations, rtol=0, atol=1e-12)
    weights = torch.randn(folded.positions.shape, generator=gen, dtype=torch.float64)
    g_folded = torch.autograd.grad((folded.positions * weights).sum(), [base, arm])
    g_general = torch.autograd.grad((general.positions * weights).sum(), [base, arm])
    for a, b in zip(g_folded, g_general, strict=True):
        torch.testing.assert_close(a, b, rtol=0, atol=1e-12)
    with pytest.raises(UnknownNameError, match="unknown Pepper frame"):
        kin.forward(base, arm, ("nope",))


@pytest.mark.parametrize("steps", [1, 2, 40])
def test_numpy_dynamics_and_their_pullback_equal_rollout_dynamics_under_autograd(steps) -> None:
    rng = np.random.default_rng(steps)
    state0 = rng.standard_normal(8)
    controls = rng.standard_normal((steps, 7))  # yaw turns by up to radians: cos and sin both vary
    lin = DynamicsLinearization(state0, controls, dt=0.05)
    u = torch.tensor(controls, requires_grad=True)
    states = rollout_dynamics(torch.tensor(state0), u, dt=0.05)
    np.testing.assert_allclose(lin.states, states.detach().numpy(), rtol=0, atol=1e-14)
    cot = rng.standard_normal((5, steps, 8))
    (expected,) = torch.autograd.grad(states, u, torch.tensor(cot), is_grads_batched=True)
    np.testing.assert_allclose(lin.pullback(cot), expected.numpy(), rtol=0, atol=1e-12)


def test_numpy_dynamics_reject_bad_shapes() -> None:
    with pytest.raises(InvalidInputError, match="state0 must have shape"):
        DynamicsLinearization(np.zeros(7), np.zeros((3, 7)), 0.05)
    with pytest.raises(InvalidInputError, match="controls must have shape"):
        DynamicsLinearization(np.zeros(8), np.zeros((3, 6)), 0.05)
    with pytest.raises(InvalidInputError, match="dt must be"):
        DynamicsLinearization(np.zeros(8), np.zeros((3, 7)), 0.0)
    lin = DynamicsLinearization(np.zeros(8), np.zeros((3, 7)), 0.05)
    with pytest.raises(InvalidInputError, match="cotangent must have shape"):
        lin.pullback(np.zeros((2, 4, 8)))


@pytest.mark.parametrize(
    "names",
    [("r_palm",), ("r_palm", "base", "RElbow"), None],  # None: every frame
)
def test_numpy_frames_and_their_pullback_equal_forward_under_autograd(names) -> None:
    kin = PepperKinematics()
    names = kin.frame_names if names is None else names
    rng = np.random.default_rng(len(names))
    T = 7
    base = rng.standard_normal((T, 3)) * np.r_[1.0, 1.0, 3.0]  # yaw over several radians
    arm = kin.home_arm.numpy() + 0.6 * rng.standard_normal((T, 5))
    states = np.concatenate([base, arm], axis=1)
    lin = kin.frames_linearized(states, names)
    s = torch.tensor(states, requires_grad=True)
    expected = kin.forward(s[:, :3], s[:, 3:], names).positions
    np.testing.assert_allclose(lin.positions, expected.detach().numpy(), rtol=0, atol=1e-13)
    cot = rng.standard_normal((3, T, len(names), 3))
    (grad,) = torch.autograd.grad(expected, s, torch.tensor(cot), is_grads_batched=True)
    assert np.abs(grad.numpy()[..., 3:]).max() > 1e-2 or names == ("base",)
    np.testing.assert_allclose(lin.pullback(cot), grad.numpy(), rtol=0, atol=1e-12)


def test_numpy_frames_reject_bad_input() -> None:
    kin = PepperKinematics()
    with pytest.raises(UnknownNameError, match="unknown Pepper frame 'r_hand'"):
        kin.frames_linearized(np.zeros((2, 8)), ("r_hand",))
    with pytest.raises(InvalidInputError, match="not a single string"):
        kin.frames_linearized(np.zeros((2, 8)), "r_palm")
    with pytest.raises(InvalidInputError, match="states must have shape"):
        kin.frames_linearized(np.zeros((2, 7)), ("r_palm",))
    lin = kin.frames_linearized(np.zeros((2, 8)), ("r_palm",))
    with pytest.raises(InvalidInputError, match="cotangent must have shape"):
        lin.pullback(np.zeros((1, 2, 2, 3)))
