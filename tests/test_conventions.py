"""The shared conventions agree with every module that still spells them out."""

from __future__ import annotations

from hrc_envs import conventions
from hrc_envs.kinematics import human, pepper


def test_time_step_is_one_frame_at_the_frame_rate():
    assert conventions.FPS == 20.0
    assert conventions.DT == 0.05 == 1.0 / conventions.FPS


def test_state_sizes_match_the_kinematic_models():
    assert conventions.HUMAN_STATE_DIM == len(human.STATE_NAMES) == human.STATE_DIM == 66
    assert conventions.ROBOT_STATE_DIM == 3 + len(pepper.ARM_JOINTS) == pepper.STATE_DIM
    assert conventions.ROBOT_CONTROL_DIM == 2 + len(pepper.ARM_JOINTS) == pepper.CONTROL_DIM


def test_env_modules_agree_with_the_conventions():
    from hrc_envs import episodes
    from hrc_envs.controllers import ACTION_DIM
    from hrc_envs.envs import base, world

    assert base.ACTION_DIM == ACTION_DIM == conventions.ACTION_DIM == len(base.ACTION_SCALE) + 1
    assert world.CONTROL_DT == conventions.DT
    assert episodes.FPS == conventions.FPS
