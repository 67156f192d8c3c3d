"""The PettingZoo environment: API and seed tests, the AEC view, rewards, state and bad input."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test
from test_envs_support import controllable_predictor, episodes, goal_predictor

from hrc_envs.envs import aec_env, parallel_env
from hrc_envs.envs.parallel import HUMAN_OBSERVATION_LAYOUT, STATE_LAYOUT
from hrc_envs.errors import InvalidInputError, UnknownNameError

TASKS = ("handover", "avoidance", "pick_handover")


def _factory(task: str, human_action: str, **extra):
    predictor = controllable_predictor() if human_action == "controls" else goal_predictor()
    return lambda: parallel_env(
        task, human_action, episode_list=episodes(task), predictor=predictor, **extra
    )


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("human_action", ["controls", "goal"])
def test_pettingzoo_parallel_api_and_seed_tests_pass(task, human_action):
    make = _factory(task, human_action)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*ignores unknown option")  # the API test's
        parallel_api_test(make(), num_cycles=50)
    parallel_seed_test(make, num_cycles=50)


@pytest.mark.filterwarnings("ignore::UserWarning")  # the AEC test's naming and shape advice
def test_aec_view_passes_the_aec_api_test():
    env = aec_env(
        "handover",
        "controls",
        episode_list=episodes("handover"),
        predictor=controllable_predictor(),
    )
    api_test(env, num_cycles=20)


def test_metadata_spaces_and_state():
    env = _factory("avoidance", "goal")()
    assert env.metadata["name"] == "hrc_avoidance_v0"
    assert env.possible_agents == ["robot", "human"]
    assert env.action_space("human").shape == (5,)
    assert env.observation_space("human") is env.observation_space("human")
    assert _factory("handover", "controls")().action_space("human").shape == (3,)
    obs, _ = env.reset(seed=0)
    assert obs["human"].shape == (HUMAN_OBSERVATION_LAYOUT["time_left"].stop,)
    state = env.state()
    assert state.shape == env.state_space.shape == (STATE_LAYOUT["time_left"].stop,)
    assert np.allclose(state[STATE_LAYOUT["human_state"]], env.env.world.human_state(), atol=1e-6)
    with pytest.raises(UnknownNameError, match="robot, human"):
        env.action_space("dog")


def test_rewards_are_the_task_reward_minus_each_agents_effort():
    env = _factory("handover", "controls", human_effort=0.5)()
    env.reset(seed=0)
    u_h = np.array([0.5, -0.5, 0.0])
    a_r = np.full(8, 0.2)
    _, rewards, _, _, infos = env.step({"robot": a_r, "human": u_h})
    info = infos["robot"]
    task = sum(v for k, v in info.items() if k.startswith("reward_") and k != "reward_control")
    alpha_r = env.env.rewards.control
    assert rewards["robot"] == pytest.approx(task - alpha_r * float(a_r[:7] @ a_r[:7]))
    assert rewards["human"] == pytest.approx(task - 0.5 * float(u_h @ u_h))
    assert infos["human"]["reward_effort"] == pytest.approx(-0.5 * float(u_h @ u_h))


def test_the_human_agents_goal_drives_the_goal_conditioned_human():
    env = _factory("handover", "goal")()
    env.reset(seed=0)
    env.step({"robot": np.zeros(8), "human": np.array([0.5, 0.0, 0.0, 0.2, 0.0])})
    goal = env.env.next_human_goal()
    base = env.env.world.data.xpos[env.env.world.human_base_body]
    heading = env.env.human_heading()
    assert goal[2] == pytest.approx(1.0)
    assert np.linalg.norm(goal[3:5] - base[:2]) == pytest.approx(0.2, abs=0.06)
    assert float((goal[:2] - base[:2]) @ heading) > 0.3


def test_bad_inputs_are_clear_errors_and_the_env_stays_usable():
    with pytest.raises(InvalidInputError, match="human_action"):
        parallel_env("handover", "speech")
    with pytest.raises(UnknownNameError, match="handover, avoidance, pick_handover"):
        parallel_env("cooking")
    with pytest.raises(InvalidInputError, match="the human is an agent"):
        parallel_env("handover", human="replay")
    env = _factory("handover", "controls")()
    env.reset(seed=0)
    with pytest.raises(InvalidInputError, match="missing"):
        env.step({"robot": np.zeros(8)})
    with pytest.raises(InvalidInputError, match=r"shape \(3,\)"):
        env.step({"robot": np.zeros(8), "human": np.zeros(4)})
    with pytest.raises(InvalidInputError, match="NaN/inf"):
        env.step({"robot": np.zeros(8), "human": np.full(3, np.nan)})
    *_, infos = env.step({"robot": np.zeros(8), "human": np.full(3, 2.0)})  # clipped to 1
    assert infos["human"]["reward_effort"] == pytest.approx(-env.human_effort * 3.0)
    env.step({"robot": np.zeros(8), "human": np.zeros(3)})
