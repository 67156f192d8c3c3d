"""The native vector env (``gymnasium.make_vec``) against single envs with the same seeds.

The batched predictor step is the same float32 GRU maths as N batch-1 steps, but a matrix product
over 16 rows may sum in another order than over one row, so observations agree to float32
rounding (about 1e-4 after 40 steps here), not bit for bit; everything discrete (terminations,
truncations, success, failure, object holder) must agree exactly.
"""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import hrc_envs  # noqa: F401
from hrc_envs.envs.vector import HRCVectorEnv
from hrc_envs.errors import InvalidInputError, UnknownNameError

OBS_ATOL = 2e-3
REWARD_ATOL = 1e-3


def _singles(n: int, env_id: str = "HRC-Handover-v0", **kwargs):
    return [gymnasium.make(env_id, **kwargs) for _ in range(n)]


def _run_against_singles(vec, singles, steps, seed, rng, same_step=False):
    n = len(singles)
    obs, _ = vec.reset(seed=seed)
    single_obs = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    np.testing.assert_allclose(obs, np.stack(single_obs), atol=OBS_ATOL)
    autoreset = [False] * n
    ends = 0
    for _ in range(steps):
        actions = rng.uniform(-1.0, 1.0, (n, 8)).astype(np.float32)
        obs, rewards, terms, truncs, infos = vec.step_list(actions)
        for i, env in enumerate(singles):
            if autoreset[i]:
                o, info = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, info = env.step(actions[i])
            autoreset[i] = (te or tr) and not same_step
            assert (bool(terms[i]), bool(truncs[i])) == (te, tr)
            assert rewards[i] == pytest.approx(r, abs=REWARD_ATOL)
            got = infos[i]
            if same_step and (te or tr):
                ends += 1
                np.testing.assert_allclose(got["final_obs"], o, atol=OBS_ATOL)
                assert got["final_info"]["is_success"] == info["is_success"]
                assert got["final_info"]["failure"] == info["failure"]
                o, info = env.reset()
            assert got["is_success"] == info["is_success"]
            assert got["failure"] == info["failure"]
            assert got["object_holder"] == info["object_holder"]
            assert got["task"]["episode"] == info["task"]["episode"]
            np.testing.assert_allclose(obs[i], o, atol=OBS_ATOL)
            ends += int(te or tr) if not same_step else 0
    return ends


def test_make_vec_uses_the_native_vector_env():
    vec = gymnasium.make_vec("HRC-Handover-v0", num_envs=2)
    assert isinstance(vec.unwrapped, HRCVectorEnv)
    assert vec.observation_space.shape == (2, *vec.single_observation_space.shape)
    assert vec.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    vec.close()


def test_vector_env_steps_as_single_envs_with_the_same_seeds_over_resets():
    n = 2
    vec = HRCVectorEnv("HRC-Handover-v0", n)
    ends = _run_against_singles(vec, _singles(n), 48, seed=11, rng=np.random.default_rng(1))
    assert ends >= n  # every sub-env went through at least one reset


def test_same_step_autoreset_reports_final_observation_and_info():
    n = 2
    vec = HRCVectorEnv("HRC-Handover-v0", n, autoreset_mode="SameStep", episodes="test")
    ends = _run_against_singles(
        vec, _singles(n, episodes="test"), 42, seed=5, rng=np.random.default_rng(2),
        same_step=True,
    )  # fmt: skip
    assert ends >= n


def test_humans_are_stepped_in_one_batched_predictor_call_per_step(monkeypatch):
    vec = HRCVectorEnv("HRC-Handover-v0", 4)
    vec.reset(seed=0)
    calls = []
    original = vec.predictor.step

    def counting(state, controls=None, goal=None):
        calls.append(goal.shape[0])
        return original(state, controls, goal)

    monkeypatch.setattr(vec.predictor, "step", counting)
    for _ in range(3):
        vec.step(np.zeros((4, 8), dtype=np.float32))
    assert calls == [4, 4, 4]


def test_batched_info_has_masks_and_per_env_values():
    vec = HRCVectorEnv("HRC-Handover-v0", 2)
    vec.reset(seed=0)
    _, _, _, _, info = vec.step(np.zeros((2, 8), dtype=np.float32))
    assert info["is_success"].shape == (2,) and info["_is_success"].all()
    assert info["task"]["step"].tolist() == [1, 1]


def test_reset_takes_one_episode_index_per_sub_env():
    vec = HRCVectorEnv("HRC-Handover-v0", 2, episodes="test")
    _, info = vec.reset(seed=0, options={"episode": [3, 7]})
    assert info["task"]["episode"].tolist() == [3, 7]


def test_bad_actions_raise_and_leave_every_sub_env_unchanged():
    vec = HRCVectorEnv("HRC-Handover-v0", 2)
    obs, _ = vec.reset(seed=0)
    bad = np.zeros((2, 8))
    bad[1, 3] = np.nan
    with pytest.raises(InvalidInputError, match="sub-env 1"):
        vec.step(bad)
    with pytest.raises(InvalidInputError, match=r"\(2, 8\)"):
        vec.step(np.zeros((3, 8)))
    assert [env._t for env in vec.envs] == [0, 0]
    good, *_ = vec.step(np.zeros((2, 8)))
    assert good.shape == obs.shape


def test_step_before_reset_and_bad_arguments_are_errors():
    vec = HRCVectorEnv("HRC-Handover-v0", 1)
    with pytest.raises(InvalidInputError, match="reset"):
        vec.step(np.zeros((1, 8)))
    with pytest.raises(InvalidInputError, match="num_envs"):
        HRCVectorEnv("HRC-Handover-v0", 0)
    with pytest.raises(InvalidInputError, match="NextStep"):
        HRCVectorEnv("HRC-Handover-v0", 1, autoreset_mode="sometimes")
    with pytest.raises(UnknownNameError, match="HRC-Handover-v0"):
        HRCVectorEnv("HRC-Handoff-v0", 1)
