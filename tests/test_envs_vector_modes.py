"""Every way RL libraries vectorise an env works through episode ends: Gymnasium's ``sync`` and
``async`` modes, the native vector env, and SB3's ``SubprocVecEnv``; every ``info`` entry keeps
its shape over a whole episode (the batched infos of a vector env need that)."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
import pytest

import hrc_envs  # noqa: F401  (registers the ids)
from hrc_envs.envs.registration import ENV_TASKS

IDS = sorted(ENV_TASKS)
SHORT = {"episode_count": 3, "max_episode_steps": 12}  # episode ends every 12 steps


def _signature(value: Any) -> Any:
    """What a batched info needs to stay the same: arrays' shape and dtype, scalars' type;
    None, strings and other objects are batched as objects."""
    if isinstance(value, dict):
        return {key: _signature(item) for key, item in value.items()}
    if isinstance(value, np.ndarray):
        return ("array", value.shape, value.dtype.str)
    if type(value) in (bool, int, float) or isinstance(value, np.number):
        return ("scalar", type(value).__name__)
    return "object"


def _mismatches(first: Any, other: Any, where: str = "info") -> list[str]:
    if isinstance(first, dict) and isinstance(other, dict):
        out = []
        for key in first.keys() & other.keys():
            out += _mismatches(first[key], other[key], f"{where}[{key!r}]")
        return out
    return [] if first == other else [f"{where}: {first} then {other}"]


@pytest.mark.parametrize("env_id", IDS)
def test_every_info_entry_keeps_its_shape_over_a_whole_episode(env_id):
    """Pepper stands still, so the episode runs to its time limit: ``human_future_true`` reaches
    past the end of the recording (it used to shrink there and break ``make_vec``)."""
    env = gymnasium.make(env_id, episode_count=1)
    _, info = env.reset(seed=0)
    first = _signature(info)
    action = np.zeros(env.action_space.shape, np.float32)
    steps, infos = 0, []
    while True:
        _, _, terminated, truncated, info = env.step(action)
        steps += 1
        infos.append(info)
        assert not _mismatches(first, _signature(info)), (env_id, steps)
        if terminated or truncated:
            break
    horizon = env.unwrapped.horizon
    assert steps == horizon and info["failure"] == "timeout"
    recorded = env.unwrapped.episode.future
    assert len(recorded) == horizon
    near_end = infos[horizon - 11]  # after step horizon - 10: 10 recorded frames are left
    assert near_end["human_future_true_length"] == 10
    assert np.array_equal(near_end["human_future_true"][:10], recorded[-10:])
    assert np.array_equal(near_end["human_future_true"][10:], np.repeat(recorded[-1:], 30, 0))
    assert info["human_future_true_length"] == 0
    env.close()


def _run(vec, steps: int) -> int:
    """Step with random actions; the number of episode ends seen."""
    vec.reset(seed=0)
    vec.action_space.seed(0)
    ends = 0
    for _ in range(steps):
        out = vec.step(vec.action_space.sample())
        terminated, truncated = out[2], out[3]
        ends += int(np.sum(np.logical_or(terminated, truncated)))
    return ends


@pytest.mark.parametrize("mode", ["sync", "async", "native"])
@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_vector_modes_step_through_episode_ends(env_id, mode):
    kwargs: dict[str, Any] = {"num_envs": 2, **SHORT}
    if mode != "native":
        kwargs["vectorization_mode"] = mode
    vec = gymnasium.make_vec(env_id, **kwargs)
    try:
        assert _run(vec, 30) >= 4  # each sub-env ended at least twice
    finally:
        vec.close()


def test_sync_mode_steps_through_the_recordings_end_without_a_shape_error():
    """The crash of the issue: with a standing Pepper an episode runs to its full horizon."""
    vec = gymnasium.make_vec(
        "HRC-Handover-v0", num_envs=2, vectorization_mode="sync", episode_count=2
    )
    try:
        vec.reset(seed=0)
        zeros = np.zeros(vec.action_space.shape, np.float32)
        ends = 0
        for _ in range(vec.unwrapped.envs[0].unwrapped.horizon + 1):
            _, _, terminated, truncated, info = vec.step(zeros)
            ends += int(np.sum(terminated | truncated))
        assert ends == 2
        assert info["human_future_true"].shape == (2, 40, 66)
    finally:
        vec.close()


@pytest.mark.parametrize("start_method", ["fork", "spawn"])
def test_sb3_subproc_vec_env_steps_through_episode_ends(start_method):
    from stable_baselines3.common.vec_env import SubprocVecEnv

    # "module:id" imports hrc_envs in a spawned worker, which does not inherit the registry
    make = [lambda: gymnasium.make("hrc_envs:HRC-Handover-v0", **SHORT)] * 2
    vec = SubprocVecEnv(make, start_method=start_method)
    try:
        vec.seed(0)
        vec.reset()
        ends = 0
        for _ in range(30):
            actions = np.stack([vec.action_space.sample() for _ in range(2)])
            _, _, dones, infos = vec.step(actions)
            ends += int(dones.sum())
            assert all("is_success" in info for info in infos)
        assert ends >= 4
    finally:
        vec.close()


def test_an_error_in_an_async_worker_is_raised_not_a_hang():
    vec = gymnasium.make_vec("HRC-Handover-v0", num_envs=2, vectorization_mode="async", **SHORT)
    try:
        vec.reset(seed=0)
        bad = np.full(vec.action_space.shape, np.nan, np.float32)
        with pytest.raises(Exception, match="NaN/inf"):
            vec.step(bad)
    finally:
        vec.close(terminate=True)


_ASYNC_AFTER_TORCH_THREADS = """
import gymnasium, numpy, torch
import hrc_envs
torch.set_num_threads(2)
env = gymnasium.make("HRC-Handover-v0", episode_count=2)  # torch's thread pool starts here
env.reset(seed=0)
torch.ones(200_000).add_(1)
vec = gymnasium.make_vec("HRC-Handover-v0", num_envs=2, vectorization_mode="async",
                         episode_count=2)
vec.reset(seed=0)
vec.step(numpy.zeros(vec.action_space.shape, numpy.float32))
vec.close()
print("ok")
"""


def test_async_workers_forked_after_torch_started_its_threads_do_not_hang():
    """The hang of the issue: forked workers deadlocked in their first parallel torch call.
    Run in a fresh process with two torch threads, so that the test fails (times out) instead
    of hanging the suite."""
    import os
    import signal
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    child = subprocess.Popen(
        [sys.executable, "-c", _ASYNC_AFTER_TORCH_THREADS],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its workers too are stopped if it hangs
    )
    try:
        stdout, stderr = child.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        os.killpg(child.pid, signal.SIGKILL)
        child.communicate()
        raise AssertionError("make_vec(async) hung: the forked workers deadlocked") from None
    assert child.returncode == 0 and stdout.strip().endswith("ok"), stderr[-2000:]
