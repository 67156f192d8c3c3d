"""Cooperative two-agent baseline: robot and human both learning, independent PPO learners.

    python baselines/rl/two_agent.py --task handover --steps 40000 --n-envs 8 --seed 0 \
        --out runs/two_agent_handover

The PettingZoo env (:func:`hrc_envs.parallel_env`, ``human_action="goal"``: the human agent picks
the goal of the goal-conditioned predictor, 5 numbers in its own frame) with the cooperative reward
(task reward minus each agent's own effort). Each agent has its own SB3 PPO (64x64 MLP policy and
value function, its own observation normaliser) and learns from its own observation and reward
only: independent PPO (IPPO), a small loop of ours over SB3's ``RolloutBuffer`` and
``PPO.train``. ``--n-envs`` PettingZoo envs are stepped one after the other, reset in the same step
when their episode ends; truncated episodes are bootstrapped with the value of the last observation.

Every ``--eval-every`` steps both policies act deterministically on the first ``--eval-episodes``
held-out (``test``) episodes; ``eval.csv`` has the success rate and the robot's mean return. The
robot-only counterpart is ``train.py --algo ppo`` (robot learning, the task's ``goal`` human);
compare the two at equal environment steps. The robot policy is saved in the ``SB3Controller``
format (``robot.zip`` + ``robot_obsnorm.npz``).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import hrc_envs
from hrc_envs.controllers.sb3 import ObsNormalizer
from hrc_envs.errors import InvalidInputError

AGENTS = ("robot", "human")
CLIP_OBS = 10.0
EPSILON = 1e-8


class Learner:
    """One agent's PPO (policy, rollout buffer, observation normaliser)."""

    def __init__(self, obs_space: Any, act_space: Any, n_envs: int, args: Any, seed: int) -> None:
        import stable_baselines3 as sb3
        from stable_baselines3.common.logger import configure
        from stable_baselines3.common.running_mean_std import RunningMeanStd

        self.model = sb3.PPO(
            "MlpPolicy",
            None,  # no env: this loop feeds the rollout buffer itself
            n_steps=args.n_steps,
            batch_size=args.batch_size,
            n_epochs=10,
            learning_rate=args.lr,
            gamma=0.99,
            policy_kwargs={"net_arch": [64, 64]},
            seed=seed,
            device="cpu",
            verbose=0,
            _init_setup_model=False,
        )
        self.model.observation_space, self.model.action_space = obs_space, act_space
        self.model.n_envs = n_envs
        self.model._setup_model()
        self.model.set_logger(configure(None, []))
        self.rms = RunningMeanStd(shape=obs_space.shape)
        self.low, self.high = act_space.low, act_space.high

    def normalize(self, obs: np.ndarray, update: bool) -> np.ndarray:
        if update:
            self.rms.update(obs)
        scaled = (obs - self.rms.mean) / np.sqrt(self.rms.var + EPSILON)
        return np.clip(scaled, -CLIP_OBS, CLIP_OBS).astype(np.float32)

    def act(self, obs_n: np.ndarray) -> tuple[np.ndarray, Any, Any, np.ndarray]:
        import torch

        with torch.no_grad():
            actions, values, log_probs = self.model.policy(torch.as_tensor(obs_n))
        raw = actions.numpy()
        return raw, values, log_probs, np.clip(raw, self.low, self.high)

    def value(self, obs_n: np.ndarray) -> np.ndarray:
        import torch

        with torch.no_grad():
            return self.model.policy.predict_values(torch.as_tensor(obs_n)).numpy().ravel()

    def deterministic(self, obs_n: np.ndarray) -> np.ndarray:
        action, _ = self.model.predict(obs_n, deterministic=True)
        return np.clip(action, self.low, self.high)


def evaluate(envs_eval: list[Any], learners: dict[str, Learner]) -> dict[str, float]:
    """Both policies on episodes ``0..len-1`` of the held-out list, deterministic."""
    successes, returns = [], []
    for i, env in enumerate(envs_eval):
        obs, _ = env.reset(seed=i, options={"episode": i})
        total, success = 0.0, False
        while env.agents:
            actions = {
                a: learners[a].deterministic(learners[a].normalize(obs[a][None], False))[0]
                for a in AGENTS
            }
            obs, rewards, _, _, infos = env.step(actions)
            total += rewards["robot"]
            success = bool(infos["robot"]["is_success"])
        successes.append(success)
        returns.append(total)
    return {"success_rate": float(np.mean(successes)), "mean_return": float(np.mean(returns))}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--task", default="handover", choices=("handover", "avoidance", "pick_handover"))
    p.add_argument("--steps", type=int, default=40_000)
    p.add_argument("--n-envs", type=int, default=8)
    p.add_argument("--n-steps", type=int, default=128)
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eval-every", type=int, default=10_000)
    p.add_argument("--eval-episodes", type=int, default=20)
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    for name in ("steps", "n_envs", "n_steps", "eval_every", "eval_episodes"):
        if getattr(args, name) < 1:
            raise InvalidInputError(f"--{name.replace('_', '-')} must be >= 1")

    import torch

    torch.set_num_threads(1)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    n = args.n_envs
    envs = [
        hrc_envs.parallel_env(task=args.task, human_action="goal", episodes="train")
        for _ in range(n)
    ]
    envs_eval = [
        hrc_envs.parallel_env(task=args.task, human_action="goal", episodes="test")
        for _ in range(args.eval_episodes)
    ]
    learners = {
        a: Learner(envs[0].observation_space(a), envs[0].action_space(a), n, args, args.seed + k)
        for k, a in enumerate(AGENTS)
    }
    gamma = learners["robot"].model.gamma
    obs = {a: np.zeros((n, *envs[0].observation_space(a).shape), dtype=np.float32) for a in AGENTS}
    for i, env in enumerate(envs):
        o, _ = env.reset(seed=args.seed + i)
        for a in AGENTS:
            obs[a][i] = o[a]
    starts = np.ones(n, dtype=bool)
    eval_file = (out / "eval.csv").open("w", newline="")
    writer = csv.writer(eval_file)
    writer.writerow(["timesteps", "success_rate", "mean_return", "wall_s"])
    start = time.perf_counter()
    history: list[dict[str, float]] = []

    def run_eval(t: int) -> None:
        result = {"timesteps": t, **evaluate(envs_eval, learners)}
        result["wall_s"] = time.perf_counter() - start
        history.append(result)
        writer.writerow([t, result["success_rate"], result["mean_return"], result["wall_s"]])
        eval_file.flush()
        print(
            f"[{result['wall_s']:7.0f} s] {t:8d} steps: held-out success "
            f"{result['success_rate']:.0%}, robot return {result['mean_return']:.2f}",
            flush=True,
        )

    run_eval(0)
    t, next_eval = 0, args.eval_every
    train_returns: list[float] = []
    running = np.zeros(n)
    while t < args.steps:
        for learner in learners.values():
            learner.model.rollout_buffer.reset()
        for _ in range(args.n_steps):
            step = {a: learners[a].act(learners[a].normalize(obs[a], True)) for a in AGENTS}
            normed = {a: learners[a].normalize(obs[a], False) for a in AGENTS}
            rewards = {a: np.zeros(n, dtype=np.float32) for a in AGENTS}
            dones = np.zeros(n, dtype=bool)
            for i, env in enumerate(envs):
                o, r, te, tr, _ = env.step({a: step[a][3][i] for a in AGENTS})
                running[i] += r["robot"]
                for a in AGENTS:
                    rewards[a][i] = r[a]
                if te["robot"] or tr["robot"]:
                    if tr["robot"] and not te["robot"]:  # bootstrap a cut-off episode
                        for a in AGENTS:
                            final = learners[a].normalize(o[a][None], False)
                            rewards[a][i] += gamma * learners[a].value(final)[0]
                    dones[i] = True
                    train_returns.append(running[i])
                    running[i] = 0.0
                    o, _ = env.reset()
                for a in AGENTS:
                    obs[a][i] = o[a]
            for a in AGENTS:
                raw, values, log_probs, _ = step[a]
                learners[a].model.rollout_buffer.add(
                    normed[a], raw, rewards[a], starts, values, log_probs
                )
            starts = dones
            t += n
        for a in AGENTS:
            learner = learners[a]
            last = torch.as_tensor(learner.normalize(obs[a], False))
            with torch.no_grad():
                values = learner.model.policy.predict_values(last)
            learner.model.rollout_buffer.compute_returns_and_advantage(values, starts)
            learner.model._current_progress_remaining = 1.0 - t / args.steps
            learner.model.train()
        if train_returns:
            print(
                f"  {t} steps: training return (robot) {np.mean(train_returns[-50:]):.2f}",
                flush=True,
            )
        if t >= next_eval:
            run_eval(t)
            next_eval += args.eval_every
    if history[-1]["timesteps"] != t:
        run_eval(t)
    eval_file.close()
    for a in AGENTS:
        learners[a].model.save(str(out / f"{a}.zip"))
        rms = learners[a].rms
        ObsNormalizer(rms.mean, rms.var, CLIP_OBS, EPSILON).save(out / f"{a}_obsnorm.npz")
    (out / "robot.json").write_text(json.dumps({"algo": "ppo", "task": args.task}))
    meta = {
        "task": args.task,
        "steps": t,
        "n_envs": n,
        "seed": args.seed,
        "final_eval": history[-1],
        "evals": history,
        "wall_s": round(time.perf_counter() - start, 1),
        "command": "python baselines/rl/two_agent.py "
        + " ".join(sys.argv[1:] if argv is None else argv),
    }
    (out / "two_agent.json").write_text(json.dumps(meta, indent=2))
    print(json.dumps(meta["final_eval"]))
    return meta


if __name__ == "__main__":
    main()
