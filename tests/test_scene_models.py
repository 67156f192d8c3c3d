"""Model tests for the composed task scenes, in the style of Menagerie and dm_control."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hrc_envs.errors import InvalidInputError, UnknownNameError
from hrc_envs.kinematics.human import DEFAULT_OFFSETS, STATE_NAMES
from hrc_envs.scene import HUMAN_PREFIX, LAYOUTS, ROBOT_PREFIX, compose_scene


@pytest.fixture(scope="module", params=LAYOUTS)
def scene(request):
    return compose_scene(request.param)


def _names(model, objtype, count):
    return [mujoco.mj_id2name(model, objtype, i) for i in range(count)]


def test_every_layout_compiles_with_robot_human_and_home_keyframe(scene):
    model = scene.model
    assert model.key("home").id >= 0
    assert model.body(ROBOT_PREFIX + "r_wrist").id > 0
    assert model.joint(ROBOT_PREFIX + "RShoulderPitch").id >= 0
    assert model.body("table").id > 0 and model.body("cup_red").id > 0
    assert model.body(HUMAN_PREFIX + "rWrist").id > 0


def test_no_body_joint_actuator_site_or_camera_is_unnamed(scene):
    model = scene.model
    t = mujoco.mjtObj
    for objtype, count, what in [
        (t.mjOBJ_BODY, model.nbody, "body"),
        (t.mjOBJ_JOINT, model.njnt, "joint"),
        (t.mjOBJ_ACTUATOR, model.nu, "actuator"),
        (t.mjOBJ_SITE, model.nsite, "site"),
        (t.mjOBJ_CAMERA, model.ncam, "camera"),
    ]:
        names = _names(model, objtype, count)
        unnamed = [i for i, n in enumerate(names) if not n and not (what == "body" and i == 0)]
        assert not unnamed, f"unnamed {what}s: {unnamed}"
    assert {"overview", "top", "side"} <= set(_names(model, t.mjOBJ_CAMERA, model.ncam))
    assert model.ncam >= 2


def test_human_qpos_block_is_the_mogaze_state_in_file_order(scene):
    model = scene.model
    start = model.jnt_qposadr[model.joint(HUMAN_PREFIX + "baseTransX").id]
    for offset, name in enumerate(STATE_NAMES):
        joint = model.joint(HUMAN_PREFIX + name)
        assert model.jnt_qposadr[joint.id] == start + offset


def test_scene_steps_one_second_under_random_controls_without_warnings(scene):
    model = scene.model
    data = scene.home_data()
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    steps = round(1.0 / model.opt.timestep)
    for i in range(steps):
        if i % 10 == 0:
            data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    assert all(w.number == 0 for w in data.warning), [
        (mujoco.mjtWarning(i).name, w.number) for i, w in enumerate(data.warning) if w.number
    ]
    assert np.all(np.isfinite(data.qpos))


def test_home_state_has_no_interpenetration(scene):
    model = scene.model
    data = scene.home_data()
    deep = [
        (model.geom(c.geom1).name, model.geom(c.geom2).name, c.dist)
        for c in data.contact[: data.ncon]
        if c.dist < -1e-3
    ]
    assert not deep, deep
    # The avatar makes no contacts (it is kinematic): check its clearance with distance queries.
    human_geoms = [g for g in range(model.ngeom) if model.geom(g).name.startswith(HUMAN_PREFIX)]
    other = [
        g
        for g in range(model.ngeom)
        if not model.geom(g).name.startswith(HUMAN_PREFIX)
        and model.geom_type[g] != mujoco.mjtGeom.mjGEOM_PLANE
    ]
    fromto = np.zeros(6)
    closest = min(
        mujoco.mj_geomDistance(model, data, h, o, 1.0, fromto) for h in human_geoms for o in other
    )
    assert closest > 0.05


def test_pepper_start_pose_comes_from_the_arguments():
    scene = compose_scene("apart", robot_pose=(0.5, -1.2, 0.3))
    data = scene.home_data()
    model = scene.model
    for name, value in (("base_x", 0.5), ("base_y", -1.2), ("base_yaw", 0.3)):
        assert data.qpos[model.jnt_qposadr[model.joint(ROBOT_PREFIX + name).id]] == pytest.approx(
            value
        )


def test_avatar_is_built_from_the_participants_segment_lengths():
    tall = DEFAULT_OFFSETS * 1.1
    small, big = compose_scene(robot=False), compose_scene(robot=False, human_offsets=tall)

    def height(scene):
        data = scene.home_data()
        return data.site_xpos[scene.model.site(HUMAN_PREFIX + "head").id][2]

    assert height(big) > height(small) + 0.1


def test_unknown_layout_and_bad_pose_raise_clear_errors():
    with pytest.raises(UnknownNameError, match="apart"):
        compose_scene("kitchen_party")
    with pytest.raises(InvalidInputError, match="robot_pose"):
        compose_scene(robot_pose=(0.0, float("nan"), 0.0))


def test_fixed_pepper_joints_are_welded_at_the_home_pose():
    from hrc_envs.envs.world import UNTASKED_JOINTS

    full = compose_scene("apart")
    welded = compose_scene("apart", robot_fixed_joints=UNTASKED_JOINTS)
    a, b = full.home_data(), welded.home_data()
    fm, wm = full.model, welded.model
    assert wm.nv == fm.nv - len(UNTASKED_JOINTS)
    assert wm.nu < fm.nu
    for name in UNTASKED_JOINTS:
        with pytest.raises(KeyError):
            wm.joint(ROBOT_PREFIX + name)
    # every body and site where it was at home, including the welded left arm (home angles != 0)
    for i in range(fm.nbody):
        j = wm.body(fm.body(i).name).id
        np.testing.assert_allclose(b.xpos[j], a.xpos[i], atol=1e-12)
        np.testing.assert_allclose(b.xmat[j], a.xmat[i], atol=1e-12)
    for i in range(fm.nsite):
        j = wm.site(fm.site(i).name).id
        np.testing.assert_allclose(b.site_xpos[j], a.site_xpos[i], atol=1e-12)


def test_unknown_fixed_pepper_joint_names_the_valid_ones():
    with pytest.raises(UnknownNameError, match="LShoulderPitch"):
        compose_scene("apart", robot_fixed_joints=("LeftKnee",))
