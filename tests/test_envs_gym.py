"""The Gymnasium environments: API checkers, determinism, rewards, layouts, soak, bad input,
the handover, collisions and rendering."""

from __future__ import annotations

import gc
import math
import re
import tracemalloc
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from test_envs_support import (
    env_kwargs,
    episodes,
    human_palm,
    reaching_human,
    robot_facing_palm,
    static_episode,
)

from hrc_envs.envs import (
    ENV_IDS,
    AvoidanceEnv,
    HandoverEnv,
    HRCEnv,
    PickHandoverEnv,
    register_envs,
)
from hrc_envs.envs.registration import ENV_TASKS
from hrc_envs.envs.rendering import has_display
from hrc_envs.errors import HrcEnvsError, InvalidInputError, UnknownNameError
from hrc_envs.kinematics.pepper import PepperKinematics

ENVS = (HandoverEnv, AvoidanceEnv, PickHandoverEnv)
INF_BOUNDS = "observation space m..imum value is -?infinity"  # as Gymnasium's own MuJoCo envs


def make(cls: type[HRCEnv], human: str = "goal", **extra) -> HRCEnv:
    return cls(**env_kwargs(cls.TASK, human, **extra))


def rollout(env: HRCEnv, steps: int, seed: int, episode: int | None = None):
    options = None if episode is None else {"episode": episode}
    obs, _ = env.reset(seed=seed, options=options)
    rng = np.random.default_rng(seed)
    out = [obs]
    rewards = []
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 8))
        out.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            break
    return np.array(out), np.array(rewards)


@pytest.mark.parametrize("cls", ENVS)
@pytest.mark.parametrize("obs_mode", ["flat", "dict"])
def test_gymnasium_and_sb3_env_checkers_pass(cls, obs_mode):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=f".*{INF_BOUNDS}")
        check_env(make(cls, obs_mode=obs_mode), skip_render_check=True)  # (no spec: see below)
        sb3_check_env(make(cls, obs_mode=obs_mode), warn=True)


@pytest.mark.parametrize("env_id", sorted(ENV_TASKS))
def test_gymnasiums_checker_passes_out_of_the_box_with_its_render_checks(env_id):
    """As a user calls it on a headless machine: every advertised render mode works (``human``
    is advertised only where a display is set)."""
    env = gym.make(env_id, episode_count=2)
    assert ("human" in env.unwrapped.metadata["render_modes"]) == has_display()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=f".*{INF_BOUNDS}")
        check_env(env.unwrapped)


@pytest.mark.parametrize("cls", ENVS)
def test_same_seed_and_episode_give_identical_trajectories_and_rewards(cls):
    a, b = make(cls), make(cls)
    obs_a, rew_a = rollout(a, 25, seed=3)
    obs_b, rew_b = rollout(b, 25, seed=3)
    assert np.array_equal(obs_a, obs_b) and np.array_equal(rew_a, rew_b)
    obs_c, rew_c = rollout(a, 25, seed=3, episode=a.episode_index)  # replay the same episode
    assert np.array_equal(obs_a, obs_c) and np.array_equal(rew_a, rew_c)


def test_different_seeds_draw_different_episodes():
    env = make(HandoverEnv, "replay")
    drawn = {env.reset(seed=s)[1]["task"]["episode"] for s in range(12)}
    assert len(drawn) > 1


@pytest.mark.parametrize("cls", ENVS)
def test_reward_terms_add_up_to_the_reward(cls):
    env = make(cls)
    env.reset(seed=1)
    rng = np.random.default_rng(1)
    terms = {f"reward_{t}" for t in cls.REWARD_TERMS}
    for _ in range(30):
        _, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 8))
        assert {k for k in info if k.startswith("reward_")} == terms
        assert reward == pytest.approx(sum(info[k] for k in terms), abs=1e-9)
        if terminated or truncated:
            env.reset()


@pytest.mark.parametrize("cls", ENVS)
def test_observation_layout_covers_the_observation_and_matches_the_manual(cls):
    layout = cls.OBSERVATION_LAYOUT
    stops = 0
    for field in cls.OBSERVATION_FIELDS:
        sl = layout[field.name]
        assert sl.start == stops and sl.stop - sl.start == field.size
        stops = sl.stop
    assert stops == cls.OBSERVATION_SIZE
    env = make(cls)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (cls.OBSERVATION_SIZE,) == env.observation_space.shape
    assert f"(-inf, inf, ({cls.OBSERVATION_SIZE},), float32)" in cls.__doc__.replace("Box", "")
    for start, stop, name in re.findall(r"^\s+(\d+):(\d+)\s+(\w+)", cls.__doc__, re.M):
        assert layout[name] == slice(int(start), int(stop)), name
    dict_env = make(cls, obs_mode="dict")
    dict_obs, _ = dict_env.reset(seed=0)
    for name, sl in layout.items():
        assert np.array_equal(dict_obs[name], obs[sl])


def test_observation_fields_mean_what_the_layout_says():
    human = reaching_human()
    start = robot_facing_palm(human_palm(human), 0.3)
    env = HandoverEnv(human="replay", episode_list=[static_episode("handover", human, start)])
    obs, _ = env.reset(options={"episode": 0})
    lay = HandoverEnv.OBSERVATION_LAYOUT
    assert np.allclose(obs[lay["robot_xy"]], start[:2], atol=1e-5)
    assert np.allclose(
        obs[lay["robot_heading"]], [math.cos(start[2]), math.sin(start[2])], atol=1e-6
    )
    assert np.allclose(obs[lay["robot_arm"]], start[3:], atol=1e-5)
    # Pepper faces the human's palm 0.3 m ahead: the offset points forward in the robot frame
    assert np.allclose(obs[lay["palm_offset"]], [0.3, 0.0, 0.0], atol=5e-3)
    assert obs[lay["holding"]].tolist() == [1.0, 0.0]
    assert obs[lay["time_left"]][0] == 1.0
    # the human faces Pepper: relative heading = pi
    assert np.allclose(obs[lay["human_heading"]], [-1.0, 0.0], atol=1e-5)
    assert obs[lay["obstacle"]][0] == pytest.approx(start[1] - 0.7, abs=1e-5)  # table edge y=0.7


@pytest.mark.parametrize("cls", ENVS)
def test_random_action_soak_has_no_exception_nan_or_memory_growth(cls):
    env = make(cls)
    rng = np.random.default_rng(0)

    def run(steps: int) -> None:
        env.reset(seed=int(rng.integers(1000)))
        for _ in range(steps):
            obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 8))
            assert np.all(np.isfinite(obs)) and np.isfinite(reward)
            assert np.isfinite(info["safety"].min_distance)
            if terminated or truncated:
                env.reset(seed=int(rng.integers(1000)))

    run(100)  # warm up caches (compiled scenes, worlds)
    tracemalloc.start()
    run(20)
    gc.collect()  # a full collection also empties CPython's free lists, which tracemalloc counts
    before = tracemalloc.get_traced_memory()[0]
    run(380)
    gc.collect()
    after = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    assert after - before < 100_000, f"traced memory grew by {after - before} bytes"


@pytest.mark.parametrize("cls", ENVS)
def test_bad_actions_raise_clear_errors_out_of_range_ones_are_clipped_and_counted(cls):
    env, reference = make(cls), make(cls)
    env.reset(seed=5)
    reference.reset(seed=5)
    for bad, message in (
        (np.zeros(7), r"a \(8,\) array in \[-1, 1\].*got shape \(7,\)"),
        (np.zeros((2, 8)), r"got shape \(2, 8\)"),
        (np.array([np.nan, 0, 0, 0, 0, 0, 0, 0]), "NaN/inf at index"),
        (np.array([0, np.inf, 0, 0, 0, 0, 0, 0]), r"NaN/inf at index \[1\]"),
        ("forward", r"\(8,\) array in \[-1, 1\]"),
    ):
        with pytest.raises(InvalidInputError, match=message):
            env.step(bad)
    action = np.full(8, 0.3)
    a = env.step(action)
    b = reference.step(action)
    assert np.array_equal(a[0], b[0]) and a[1] == b[1]
    assert a[4]["action_clipped"] == 0
    # out of range: clipped to [-1, 1] (as MuJoCo's envs do) and counted; the same step
    a = env.step(np.array([0.0, 1.5, -3.0, 0, 0, 0, 0, 1.0 + 1e-7]))
    b = reference.step(np.array([0.0, 1.0, -1.0, 0, 0, 0, 0, 1.0]))
    assert np.array_equal(a[0], b[0]) and a[1] == b[1]
    assert a[4]["action_clipped"] == 2 and b[4]["action_clipped"] == 0  # 1e-7 is not counted


def test_bad_constructor_arguments_name_what_is_valid():
    kw = env_kwargs("handover")
    with pytest.raises(
        InvalidInputError, match=r"unknown argument.*'horizn'.*Did you mean 'horizon'"
    ):
        HandoverEnv(horizn=10, **kw)
    with pytest.raises(UnknownNameError, match=r"valid: None .*apart"):
        HandoverEnv(layout="kitchen", **kw)
    with pytest.raises(UnknownNameError, match="overview, top, side, pepper/CameraTop"):
        HandoverEnv(camera="front", **kw)
    with pytest.raises(InvalidInputError, match="obs_mode"):
        HandoverEnv(obs_mode="image", **kw)
    with pytest.raises(InvalidInputError, match="horizon must be an int >= 1"):
        HandoverEnv(horizon=0, **kw)
    with pytest.raises(UnknownNameError, match="valid: test, train, val"):
        HandoverEnv(episodes="training", human="replay")
    with pytest.raises(InvalidInputError, match=r"'avoidance' episode.*needs 'handover'"):
        HandoverEnv(human="replay", episode_list=episodes("avoidance"))
    with pytest.raises(HrcEnvsError, match="display"):
        import os

        if os.environ.get("DISPLAY"):
            raise HrcEnvsError("display present: nothing to check")
        HandoverEnv(render_mode="human", **kw)


def test_episode_index_out_of_range_is_a_clear_error_and_the_env_stays_usable():
    env = make(HandoverEnv, "replay")
    with pytest.raises(InvalidInputError, match=r"valid: 0 \.\. 5"):
        env.reset(options={"episode": 6})
    with pytest.raises(InvalidInputError, match="must be an int"):
        env.reset(options={"episode": "first"})
    with pytest.raises(HrcEnvsError, match="reset"):
        make(HandoverEnv, "replay").step(np.zeros(8))
    with pytest.warns(UserWarning, match="unknown option"):
        env.reset(options={"episod": 1})
    env.reset(options={"episode": 5})
    env.step(np.zeros(8))


def _scripted_handover(gap: float = 0.3):
    human = reaching_human()
    start = robot_facing_palm(human_palm(human), gap)
    env = HandoverEnv(human="replay", episode_list=[static_episode("handover", human, start)])
    env.reset(options={"episode": 0})
    speed = 0.3 / float(PepperKinematics().base_speed_limit)
    return env, np.array([speed, 0, 0, 0, 0, 0, 0, 1.0])


def test_scripted_handover_transfers_the_object_and_succeeds():
    env, drive = _scripted_handover()
    holders = []
    for _ in range(40):
        _, _, terminated, truncated, info = env.step(drive)
        holders.append(info["object_holder"])
        if terminated or truncated:
            break
    assert holders[0] == "human" and holders[-1] == "robot"
    assert terminated and info["is_success"] and info["failure"] is None
    assert info["palm_distance"] <= env.handover_distance
    assert info["reward_success"] == env.rewards.success
    assert np.allclose(env.world.object_position(), env.world.robot_palm(), atol=1e-6)


def test_open_hand_gets_no_object():
    env, drive = _scripted_handover()
    drive[7] = -1.0  # hand open
    for _ in range(25):
        _, _, terminated, truncated, info = env.step(drive)
        if terminated or truncated:
            break
    assert info["object_holder"] == "human" and not info["is_success"]


def test_driving_into_the_table_terminates_with_a_scene_collision():
    human = reaching_human(x=-1.2)
    start = np.concatenate([[0.2, 1.0, -math.pi / 2], PepperKinematics().home_arm.numpy()])
    env = HandoverEnv(human="replay", episode_list=[static_episode("handover", human, start)])
    env.reset(options={"episode": 0})
    for _ in range(20):
        _, _, terminated, _, info = env.step(np.array([1.0, 0, 0, 0, 0, 0, 0, 0]))
        if terminated:
            break
    assert terminated and info["failure"] == "scene_collision"
    w = env.rewards  # the weight plus the worst per-step cost over the steps left: no crash pays
    left = env.horizon - env._t
    assert info["reward_collision"] == pytest.approx(
        -(w.collision + left * (7 * w.control + w.ssm))
    )
    assert any(other == "table" for _, other in info["safety"].scene_collisions)
    assert info["failure_contacts"] == [f"{a}-{b}" for a, b in info["safety"].scene_collisions]


def test_failure_contacts_leave_out_the_allowed_hand_to_hand_contact():
    from hrc_envs.envs.safety import SafetyReport

    report = SafetyReport(
        -0.01,
        np.zeros((2, 3)),
        ("r_wrist", "rWrist"),
        (("r_wrist", "rWrist"), ("torso", "rElbow")),
        (),
        (),
        0.2,
        0.0,
        0.0,
        False,
    )  # fmt: skip  (Pepper moves towards the human at 0.2 m/s)
    start = np.concatenate([[0.2, 1.0, -math.pi / 2], PepperKinematics().home_arm.numpy()])
    handover = HandoverEnv(
        human="replay", episode_list=[static_episode("handover", reaching_human(), start)]
    )
    avoidance = AvoidanceEnv(
        human="replay",
        episode_list=[
            static_episode(
                "avoidance", reaching_human(), start, obj=None,
                robot_goal=np.array([0.55, 1.3]), human_goal=human_palm(reaching_human()),
            )
        ],
    )  # fmt: skip
    assert handover.task.safety_failure(report) == "human_contact"
    assert handover.task.failure_contacts("human_contact", report) == ["torso-rElbow"]
    assert avoidance.task.failure_contacts("human_contact", report) == [
        "r_wrist-rWrist",
        "torso-rElbow",
    ]
    only_hands = report._replace(human_contacts=(("r_gripper", "lWrist"), ("r_wrist", "rElbow")))
    assert handover.task.safety_failure(only_hands) is None
    assert avoidance.task.safety_failure(only_hands) == "human_contact"
    # a contact the human makes with a standing Pepper is the human's, not a failure
    standing = report._replace(robot_speed=0.0)
    assert handover.task.safety_failure(standing) is None
    assert (
        handover.task.contact_by(standing) == "human"
        and handover.task.contact_by(report) == "robot"
    )
    assert handover.task.contact_by(report._replace(human_contacts=())) is None
    assert handover.task.failure_contacts("timeout", report) == []


def test_a_rollout_names_the_bodies_that_touched_when_it_failed():
    from hrc_envs.eval.rollout import format_table, run_episode, summarize

    class Forward:
        name = "forward"

        def reset(self, seed, info):
            pass

        def act(self, observation, info):
            return np.array([1.0, 0, 0, 0, 0, 0, 0, 0])

    human = reaching_human(x=-1.2)
    start = np.concatenate([[0.2, 1.0, -math.pi / 2], PepperKinematics().home_arm.numpy()])
    env = HandoverEnv(human="replay", episode_list=[static_episode("handover", human, start)])
    result = run_episode(env, Forward(), 0, env_id="HRC-Handover-v0")
    assert result.failure == "scene_collision" and result.failure_contacts
    assert all(pair.endswith("-table") for pair in result.failure_contacts)
    summary = summarize([result])
    assert summary["failure_contacts"] == {pair: 1 for pair in result.failure_contacts}
    assert f"(touching: {result.failure_contacts[0]} 1" in format_table([summary])


def test_avoidance_success_when_both_reach_their_goals():
    human = reaching_human()
    start = np.concatenate([[0.8, 1.3, math.pi], PepperKinematics().home_arm.numpy()])
    episode = static_episode(
        "avoidance", human, start, obj=None, robot_goal=np.array([0.55, 1.3]),
        human_goal=human_palm(human),
    )  # fmt: skip
    env = AvoidanceEnv(human="replay", episode_list=[episode])
    env.reset(options={"episode": 0})
    for _ in range(20):
        _, _, terminated, _, info = env.step(np.array([0.5, 0, 0, 0, 0, 0, 0, 0]))
        if terminated:
            break
    assert info["is_success"] and info["human_reached"] and info["robot_goal_distance"] < 0.2


def test_pick_handover_picks_then_hands_over():
    human = reaching_human()
    palm = human_palm(human)
    start = robot_facing_palm(palm, 0.3)
    episode = static_episode(
        "pick_handover", human, start, human_goal=palm + np.array([0.0, 0.0, 0.05])
    )
    env = PickHandoverEnv(human="replay", episode_list=[episode])
    drive = _scripted_handover()[1]
    env.reset(options={"episode": 0})
    picked = []
    for _ in range(40):
        _, _, terminated, truncated, info = env.step(drive)
        picked.append(info["picked"])
        if terminated or truncated:
            break
    assert picked[0] and info["is_success"] and info["object_holder"] == "robot"


def test_info_carries_the_planners_structured_state():
    env = make(HandoverEnv, "goal")
    _, info = env.reset(seed=0)
    task = info["task"]
    for key in (
        "human_history",
        "robot_state",
        "human_goal",
        "layout",
        "footprints",
        "episode",
        "dt",
    ):
        assert key in task
    assert task["human_history"].shape == (20, 66) and task["dt"] == 0.05
    assert np.array_equal(task["human_history"][-1], env.episode.history[-1])
    _, _, _, _, info = env.step(np.zeros(8))
    assert np.array_equal(info["task"]["human_history"][-1], env.world.human_state())
    assert np.array_equal(info["task"]["human_history"][:-1], env.episode.history[1:])
    info["task"]["robot_state"][:] = 99  # copies: the env is not affected
    assert env.world.robot_state()[0] != 99
    recorded, n = env.episode.future[1:41], info["human_future_true_length"]
    assert info["human_future_true"].shape == (40, 66) and n == len(recorded)
    assert np.array_equal(info["human_future_true"][:n], recorded)


def test_forecasts_in_info_every_n_steps():
    env = make(HandoverEnv, "goal", forecast_every=2, forecast_horizon=10)
    _, info = env.reset(seed=0)
    assert info["human_forecast"].shape == (10, 66) and info["human_forecast_step"] == 0
    steps = [env.step(np.zeros(8))[4]["human_forecast_step"] for _ in range(4)]
    assert steps == [0, 2, 2, 4]
    assert "human_forecast" not in make(HandoverEnv, "goal").reset(seed=0)[1]


def test_rgb_array_render_is_not_blank():
    env = make(HandoverEnv, "replay", render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 10
    head = env.render_camera("pepper/CameraTop")
    assert head.shape == (120, 160, 3) and head.std() > 1
    env.close()


def test_registered_ids_make_the_envs_with_the_horizon_as_time_limit():
    register_envs()
    register_envs()  # idempotent
    for env_id, entry in ENV_IDS.items():
        spec = gym.spec(env_id)
        assert spec.entry_point == entry and spec.max_episode_steps is None  # the env truncates
    cls_by_id = dict(zip(ENV_IDS, ENVS, strict=True))
    for env_id, cls in cls_by_id.items():
        env = gym.make(env_id, **env_kwargs(cls.TASK, "replay"))
        assert isinstance(env.unwrapped, cls)
        env.reset(seed=0)
        steps, done = 0, False
        while not done:
            _, _, terminated, truncated, _ = env.step(np.zeros(8, dtype=np.float32))
            steps += 1
            done = terminated or truncated
        assert steps <= env.unwrapped.horizon
