"""stable-baselines3 on the native vector env, and the shipped policy as a controller."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
import torch

import hrc_envs  # noqa: F401
from hrc_envs.controllers.sb3 import HRCVecEnv, ObsNormalizer, SB3Controller
from hrc_envs.errors import InvalidInputError, UnknownNameError

EPISODES = 8
"""Episodes per list: a short certified list keeps the suite fast on a clean cache."""


@pytest.fixture(scope="module")
def vec_env():
    env = HRCVecEnv("HRC-Handover-v0", 2, seed=0, episodes="test", episode_count=EPISODES)
    yield env
    env.close()


def test_sb3_vec_env_autoresets_in_the_same_step_with_the_terminal_observation(vec_env):
    single = gymnasium.make("HRC-Handover-v0", episodes="test", episode_count=EPISODES)
    single.reset(seed=0)  # as sub-env 0 (seed 0 + 0)
    zero = np.zeros(8, dtype=np.float32)
    end = 0
    while True:
        final, _, terminated, truncated, _ = single.step(zero)
        end += 1
        if terminated or truncated:
            break
    obs = vec_env.reset()
    assert obs.shape == (2, *vec_env.observation_space.shape)
    steps = 0
    while True:
        obs, _, dones, infos = vec_env.step(np.zeros((2, 8), dtype=np.float32))
        steps += 1
        if dones[0]:
            break
    assert steps == end
    info = infos[0]
    assert info["TimeLimit.truncated"] is (truncated and not terminated)
    np.testing.assert_allclose(info["terminal_observation"], final, atol=2e-3)
    assert not np.allclose(info["terminal_observation"], obs[0])  # obs[0] starts the next episode


def test_ppo_smoke_run_on_the_vector_env_updates_the_policy(vec_env):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    venv = VecNormalize(vec_env, norm_obs=True, norm_reward=False)
    model = PPO(
        "MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu",
        policy_kwargs={"net_arch": [16, 16]},
    )  # fmt: skip
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(200)
    after = list(model.policy.parameters())
    assert model.num_timesteps >= 200
    assert any(not torch.equal(b, a) for b, a in zip(before, after, strict=True))
    assert all(torch.isfinite(a).all() for a in after)
    assert np.all(np.isfinite(venv.obs_rms.mean)) and venv.obs_rms.count > 200


def test_obs_normalizer_matches_vec_normalize(vec_env):
    from stable_baselines3.common.vec_env import VecNormalize

    venv = VecNormalize(vec_env, norm_obs=True, norm_reward=False)
    venv.reset()
    for _ in range(5):
        obs, *_ = venv.step(np.full((2, 8), 0.3, dtype=np.float32))
    raw = venv.get_original_obs()
    np.testing.assert_allclose(ObsNormalizer.from_vec_normalize(venv)(raw), obs, atol=1e-5)
    with pytest.raises(InvalidInputError, match="trained on"):
        ObsNormalizer.from_vec_normalize(venv)(raw[:, :5])


def test_the_shipped_ppo_policy_loads_and_acts_deterministically():
    controller = SB3Controller.pretrained("ppo", "handover")
    env = gymnasium.make("HRC-Handover-v0", episodes="test", episode_count=EPISODES)
    obs, info = env.reset(seed=0, options={"episode": 0})
    controller.reset(0, info)
    assert controller.normalizer is not None
    action = controller.act(obs, info)
    assert action.shape == (8,) and action.dtype == np.float32
    assert np.all(np.abs(action) <= 1.0)
    np.testing.assert_array_equal(controller.act(obs, info), action)
    obs2, *_ = env.step(action)
    assert not np.array_equal(controller.act(obs2, info), action)  # it reacts to what it sees


def test_pretrained_without_a_task_picks_the_policy_of_the_env_task():
    controller = SB3Controller.pretrained("ppo")
    env = gymnasium.make("HRC-Handover-v0", episodes="test", episode_count=EPISODES)
    obs, info = env.reset(seed=0, options={"episode": 1})
    controller.reset(1, info)
    assert controller.act(obs, info).shape == (8,)


def test_unknown_algorithm_or_task_names_what_is_shipped():
    with pytest.raises(UnknownNameError, match="ppo, sac"):
        SB3Controller.pretrained("dqn")
    with pytest.raises(UnknownNameError, match=r"shipped: .*ppo_handover"):
        SB3Controller.pretrained("ppo", "juggling")
    with pytest.raises(InvalidInputError, match="no stable-baselines3 policy"):
        SB3Controller("/nonexistent/policy.zip")


def test_sb3_vec_env_with_workers_reaches_sub_envs_by_index():
    env = HRCVecEnv(
        "HRC-Handover-v0", 3, seed=0, episodes="test", episode_count=EPISODES, workers=2
    )
    obs = env.reset()
    assert obs.shape == (3, *env.observation_space.shape)
    env.set_attr("handover_distance", 0.3, indices=[0, 2])
    assert env.get_attr("handover_distance") == [0.3, 0.1, 0.3]
    assert len(env.env_method("human_heading", indices=2)) == 1
    env.step_async(np.zeros((3, 8), dtype=np.float32))
    obs, rewards, dones, infos = env.step_wait()
    assert obs.shape[0] == rewards.shape[0] == dones.shape[0] == len(infos) == 3
    env.close()


def test_a_training_run_killed_midway_resumes_from_its_last_checkpoint(tmp_path):
    """Kill the run after its second checkpoint, resume it: the steps, the evaluations and the
    training log go on from the checkpoint, nothing before it is lost or repeated."""
    import csv
    import json
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "run"
    command = [
        sys.executable,
        "baselines/rl/train.py",
        "--env",
        "HRC-Handover-v0",
        "--steps",
        "2048",
        "--n-envs",
        "2",
        "--n-steps",
        "64",
        "--batch-size",
        "64",
        "--eval-every",
        "512",
        "--eval-episodes",
        "1",
        "--checkpoint-every",
        "256",
        "--out",
        str(out),
    ]
    run = subprocess.Popen(command, cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    marker = out / "checkpoints" / "ppo_handover_512.json"
    deadline = time.monotonic() + 300
    while not marker.is_file() and run.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    run.send_signal(signal.SIGKILL)
    run.wait()
    assert marker.is_file(), run.stderr.read().decode()[-2000:]
    assert not (out / "ppo_handover.json").exists()  # it did not finish
    done = subprocess.run([*command, "--resume"], cwd=root, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "resuming ppo_handover from its checkpoint" in done.stdout
    meta = json.loads((out / "ppo_handover.json").read_text())
    assert meta["steps"] >= 2048
    evals = [int(float(r["timesteps"])) for r in csv.DictReader((out / "eval.csv").open())]
    assert evals[0] == 0 and evals == sorted(set(evals)) and evals[-1] >= 2048
    assert {512, 1024, 1536, 2048} <= set(evals)
    steps = [
        int(float(r["time/total_timesteps"])) for r in csv.DictReader((out / "progress.csv").open())
    ]
    assert steps == sorted(set(steps)) and steps[0] <= 256 and steps[-1] >= 2048


def test_the_comparison_reuses_earlier_rows_only_when_asked(tmp_path, monkeypatch):
    import json
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "baselines" / "rl"))
    try:
        import compare
    finally:
        sys.path.pop(0)
    first, second = tmp_path / "a", tmp_path / "b"
    compare.main(["--env", "HRC-Handover-v0", "--episodes", "2", "--controllers", "zero",
                  "--out", str(first)])  # fmt: skip
    made = json.loads((first / "comparison_handover.json").read_text())
    import hrc_envs.eval.rollout as rollout

    def never(*args, **kwargs):
        raise AssertionError("a reused row was run again")

    monkeypatch.setattr(compare, "evaluate", never)
    compare.main(["--env", "HRC-Handover-v0", "--episodes", "2", "--controllers", "zero",
                  "--out", str(second), "--reuse", str(first / "comparison_handover.json")])  # fmt: skip
    again = json.loads((second / "comparison_handover.json").read_text())
    assert again["summaries"] == made["summaries"]
    assert "Rows read from" in (second / "comparison.md").read_text()
    assert rollout.evaluate is not never
