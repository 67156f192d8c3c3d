"""Train a stable-baselines3 PPO or SAC robot policy on an HRC task (one command per run).

    python baselines/rl/train.py --algo ppo --env HRC-Handover-v0 --steps 200000 --n-envs 16 \
        --seed 0 --out runs/ppo_handover [--ship]

- Training on the ``train`` episode split, in :class:`hrc_envs.controllers.sb3.HRCVecEnv` (the
  native vector env: one batched predictor call for all humans per step), observations
  normalised by SB3's ``VecNormalize`` (rewards left raw, so returns are the env's).
- Every ``--eval-every`` steps: the deterministic policy on the first ``--eval-episodes``
  episodes of the certified ``--eval-split`` list (default ``val``, the validation participant:
  the learning curve and every setting are read on it; the held-out ``test`` list is for the
  comparison only), success rate and mean return to ``eval.csv``.
- Checkpoints every ``--checkpoint-every`` steps (policy, normalisation statistics and SB3's
  whole ``VecNormalize`` state, SAC's replay buffer, the wall time); a run that was stopped
  continues with the same command plus ``--resume`` from its last checkpoint (evaluations and
  the training log up to it are kept; its training episodes are drawn from ``seed + steps``).
- SB3's logger to CSV (``progress.csv``; TensorBoard as well when ``tensorboard`` is
  installed), the learning curve as ``curve.png``, the final policy as ``<algo>_<task>.zip`` +
  ``<algo>_<task>_obsnorm.npz`` + ``.json`` in ``--out`` (evaluate it with
  ``hrc-envs rollout --controller ppo --policy OUT/ppo_<task>.zip``); ``--ship`` (maintainers,
  in a source checkout) copies those into ``hrc_envs/controllers/policies/`` (what
  ``SB3Controller.pretrained`` loads).
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import hrc_envs  # noqa: F401
from hrc_envs.controllers.sb3 import POLICY_DIR, HRCVecEnv, ObsNormalizer, _algo_class
from hrc_envs.envs.registration import ENV_IDS, ENV_TASKS
from hrc_envs.envs.vector import HRCVectorEnv
from hrc_envs.episodes import SPLITS
from hrc_envs.errors import InvalidInputError, UnknownNameError

TASKS = ENV_TASKS


def evaluate_policy(
    model: Any, normalizer: ObsNormalizer | None, env: HRCVectorEnv
) -> dict[str, float]:
    """Deterministic episodes ``0..num_envs-1`` of ``env``'s list, one per sub-env."""
    n = env.num_envs
    obs, _ = env.reset(seed=0, options={"episode": list(range(n))})
    done = np.zeros(n, dtype=bool)
    returns = np.zeros(n)
    success = np.zeros(n, dtype=bool)
    while not done.all():
        x = normalizer(obs) if normalizer is not None else obs
        actions, _ = model.predict(x, deterministic=True)
        obs, rewards, terms, truncs, infos = env.step_list(np.clip(actions, -1, 1))
        returns += np.where(done, 0.0, rewards)
        for i, info in enumerate(infos):
            if not done[i] and (terms[i] or truncs[i]):
                success[i] = bool(info["is_success"])
        done |= terms | truncs
    return {"success_rate": float(success.mean()), "mean_return": float(returns.mean())}


def build_model(algo: str, env: Any, seed: int, net: list[int], out: Path, args: Any) -> Any:
    import stable_baselines3 as sb3

    policy: dict[str, Any] = {"net_arch": net}
    if args.log_std_init is not None:
        policy["log_std_init"] = args.log_std_init
    kwargs: dict[str, Any] = {"policy_kwargs": policy, "seed": seed, "device": "cpu"}
    if algo == "ppo":
        return sb3.PPO(
            "MlpPolicy",
            env,
            n_steps=args.n_steps,
            batch_size=args.batch_size,
            n_epochs=10,
            gamma=0.99,
            gae_lambda=0.95,
            learning_rate=args.lr,
            ent_coef=0.0,
            verbose=0,
            **kwargs,
        )
    return sb3.SAC(
        "MlpPolicy",
        env,
        buffer_size=200_000,
        learning_starts=2_000,
        batch_size=256,
        learning_rate=args.lr,
        gamma=0.99,
        train_freq=1,
        gradient_steps=args.gradient_steps,
        verbose=0,
        **kwargs,
    )


def plot_curve(out: Path, title: str, split: str = "val") -> None:
    """``curve.png``: success rate and return on the ``split`` list against environment steps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = list(csv.DictReader((out / "eval.csv").open()))
    if not rows:
        return
    steps = [int(r["timesteps"]) for r in rows]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.2))
    a.plot(steps, [float(r["success_rate"]) for r in rows], marker="o")
    a.set(xlabel="environment steps", ylabel=f"success rate ({split} list)", ylim=(-0.05, 1.05))
    b.plot(steps, [float(r["mean_return"]) for r in rows], marker="o", label=f"{split} eval")
    progress = out / "progress.csv"
    if progress.is_file():
        train = [r for r in csv.DictReader(progress.open()) if r.get("rollout/ep_rew_mean")]
        if train:
            b.plot(
                [int(float(r["time/total_timesteps"])) for r in train],
                [float(r["rollout/ep_rew_mean"]) for r in train],
                alpha=0.6,
                label="training episodes",
            )
    b.set(xlabel="environment steps", ylabel="mean episode return")
    b.legend()
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out / "curve.png", dpi=110)
    plt.close(fig)


def latest_checkpoint(out: Path, name: str) -> tuple[int, Path, float] | None:
    """(steps, path prefix, wall seconds) of the last complete checkpoint in ``out``."""
    found = []
    for marker in (out / "checkpoints").glob(f"{name}_*.json"):
        info = json.loads(marker.read_text())
        prefix = marker.with_suffix("")
        if (
            Path(str(prefix) + ".zip").is_file()
            and Path(str(prefix) + "_vecnormalize.pkl").is_file()
        ):
            found.append((int(info["timesteps"]), prefix, float(info["wall_s"])))
    return max(found, key=lambda c: c[0]) if found else None


def keep_progress_until(out: Path, steps: int | None) -> None:
    """Keep SB3's training log across resumes (its CSV logger starts ``progress.csv`` anew).

    ``steps`` given (a resume starts): the rows of ``progress.csv`` up to ``steps`` join
    ``progress_earlier.csv``. ``steps=None`` (the resumed run ended): ``progress.csv`` becomes
    the earlier rows followed by this run's."""
    earlier_file, current_file = out / "progress_earlier.csv", out / "progress.csv"

    def rows(path: Path) -> list[dict[str, str]]:
        return list(csv.DictReader(path.open())) if path.is_file() else []

    def step(row: dict[str, str]) -> float:
        return float(row.get("time/total_timesteps") or "nan")

    earlier, current = rows(earlier_file), rows(current_file)
    last = max((step(r) for r in earlier), default=-1.0)
    if steps is not None:
        merged = earlier + [r for r in current if last < step(r) <= steps]
        target = earlier_file
    else:
        merged = earlier + [r for r in current if step(r) > last]
        target = current_file
    if not merged:
        return
    fields = list(dict.fromkeys(k for r in merged for k in r))
    with target.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(merged)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--algo", choices=("ppo", "sac"), default="ppo")
    p.add_argument("--env", default="HRC-Handover-v0")
    p.add_argument("--steps", type=int, default=200_000)
    p.add_argument("--n-envs", type=int, default=16)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--net", default="64,64", help="hidden layer sizes, comma-separated")
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--n-steps", type=int, default=128, help="PPO rollout length per sub-env")
    p.add_argument("--batch-size", type=int, default=256, help="PPO minibatch")
    p.add_argument(
        "--log-std-init",
        type=float,
        default=None,
        help="initial log standard deviation of the Gaussian policy (default: SB3's, 0.0)",
    )
    p.add_argument("--gradient-steps", type=int, default=1, help="SAC gradient steps per step")
    p.add_argument("--eval-every", type=int, default=20_000)
    p.add_argument("--eval-episodes", type=int, default=20)
    p.add_argument(
        "--eval-split",
        choices=SPLITS,
        default="val",
        help="the list the learning curve is measured on (default val; test is held out)",
    )
    p.add_argument("--checkpoint-every", type=int, default=50_000)
    p.add_argument("--ship", action="store_true", help="copy the final policy into the package")
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in --out from its last checkpoint (same arguments otherwise)",
    )
    args = p.parse_args(argv)
    if args.env not in ENV_IDS:
        raise UnknownNameError(f"unknown env {args.env!r}; valid: {', '.join(ENV_IDS)}")
    for name in ("steps", "n_envs", "eval_every", "eval_episodes", "checkpoint_every"):
        if getattr(args, name) < 1:
            raise InvalidInputError(f"--{name.replace('_', '-')} must be >= 1")
    net = [int(x) for x in args.net.split(",") if x]

    import torch
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    torch.set_num_threads(1)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    task = TASKS[args.env]
    name = f"{args.algo}_{task}"

    checkpoint = latest_checkpoint(out, name) if args.resume else None
    if args.resume and checkpoint is None:
        raise InvalidInputError(f"--resume: no checkpoint of {name} in {out / 'checkpoints'}")
    resumed_at = 0 if checkpoint is None else checkpoint[0]
    # a resumed run draws its training episodes from a seed moved on by the steps done
    train_env = HRCVecEnv(args.env, args.n_envs, seed=args.seed + resumed_at, episodes="train")
    eval_env = HRCVectorEnv(
        args.env, args.eval_episodes, episodes=args.eval_split, episode_count=args.eval_episodes
    )
    if checkpoint is None:
        venv = VecNormalize(VecMonitor(train_env), norm_obs=True, norm_reward=False, gamma=0.99)
        model = build_model(args.algo, venv, args.seed, net, out, args)
    else:
        prefix = checkpoint[1]
        venv = VecNormalize.load(str(prefix) + "_vecnormalize.pkl", VecMonitor(train_env))
        model = _algo_class(args.algo).load(str(prefix) + ".zip", env=venv, device="cpu")
        if args.algo == "sac":
            model.load_replay_buffer(str(prefix) + "_replay.pkl")
        keep_progress_until(out, resumed_at)
        print(f"resuming {name} from its checkpoint at {resumed_at} steps", flush=True)
    formats = ["csv"]
    try:
        import tensorboard  # noqa: F401

        formats.append("tensorboard")
    except ImportError:
        pass
    model.set_logger(configure(str(out), formats))

    history: list[dict[str, float]] = []
    if checkpoint is not None:  # the evaluations up to the checkpoint, as they were
        history = [
            {k: float(v) for k, v in row.items()}
            for row in csv.DictReader((out / "eval.csv").open())
            if int(float(row["timesteps"])) <= resumed_at
        ]
        for row in history:
            row["timesteps"] = int(row["timesteps"])
    eval_file = (out / "eval.csv").open("w", newline="")
    writer = csv.writer(eval_file)
    writer.writerow(["timesteps", "success_rate", "mean_return", "wall_s"])
    for row in history:
        writer.writerow([row["timesteps"], row["success_rate"], row["mean_return"], row["wall_s"]])
    eval_file.flush()
    # wall time goes on from the checkpoint's
    start = time.perf_counter() - (0.0 if checkpoint is None else checkpoint[2])

    def run_eval(steps: int) -> None:
        result = evaluate_policy(model, ObsNormalizer.from_vec_normalize(venv), eval_env)
        result = {"timesteps": steps, **result, "wall_s": time.perf_counter() - start}
        history.append(result)
        writer.writerow([steps, result["success_rate"], result["mean_return"], result["wall_s"]])
        eval_file.flush()
        print(
            f"[{result['wall_s']:7.0f} s] {steps:8d} steps: {args.eval_split} success "
            f"{result['success_rate']:.0%}, return {result['mean_return']:.2f}",
            flush=True,
        )

    def save(prefix: Path) -> None:
        model.save(str(prefix) + ".zip")
        ObsNormalizer.from_vec_normalize(venv).save(str(prefix) + "_obsnorm.npz")

    def save_checkpoint(t: int) -> None:
        """The policy, the full normalisation state (SAC: the replay buffer too) and the wall
        time, then a marker written last: a checkpoint without its marker is not used."""
        prefix = out / "checkpoints" / f"{name}_{t}"
        prefix.parent.mkdir(exist_ok=True)
        save(prefix)
        venv.save(str(prefix) + "_vecnormalize.pkl")
        if args.algo == "sac":
            model.save_replay_buffer(str(prefix) + "_replay.pkl")
        marker = {"timesteps": t, "wall_s": time.perf_counter() - start}
        Path(str(prefix) + ".json").write_text(json.dumps(marker) + "\n")

    class Periodic(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next_eval = (resumed_at // args.eval_every + 1) * args.eval_every
            self.next_ckpt = (resumed_at // args.checkpoint_every + 1) * args.checkpoint_every

        def _on_step(self) -> bool:
            t = self.num_timesteps
            if t >= self.next_eval:
                run_eval(t)
                self.next_eval += args.eval_every
            if t >= self.next_ckpt:
                save_checkpoint(t)
                self.next_ckpt += args.checkpoint_every
            return True

    if checkpoint is None:
        run_eval(0)
    model.learn(
        total_timesteps=max(args.steps - model.num_timesteps, 0),
        callback=Periodic(),
        progress_bar=False,
        reset_num_timesteps=checkpoint is None,
    )
    if checkpoint is not None:
        keep_progress_until(out, None)  # the earlier part of the training log, then this one
    if not history or history[-1]["timesteps"] != model.num_timesteps:
        run_eval(model.num_timesteps)
    eval_file.close()
    wall = time.perf_counter() - start
    save(out / name)
    meta = {
        "algo": args.algo,
        "task": task,
        "env_id": args.env,
        "steps": int(model.num_timesteps),
        "n_envs": args.n_envs,
        "seed": args.seed,
        "net": net,
        "wall_s": round(wall, 1),
        "final_eval": history[-1],
        "best_eval": max(history, key=lambda r: (r["success_rate"], r["mean_return"])),
        "command": "python baselines/rl/train.py "
        + " ".join(sys.argv[1:] if argv is None else argv),
    }
    (out / f"{name}.json").write_text(json.dumps(meta, indent=2))
    plot_curve(
        out,
        f"{args.algo.upper()} on {args.env} ({args.n_envs} envs, seed {args.seed})",
        args.eval_split,
    )
    if args.ship:
        POLICY_DIR.mkdir(parents=True, exist_ok=True)
        for suffix in (".zip", "_obsnorm.npz", ".json"):
            shutil.copy(out / f"{name}{suffix}", POLICY_DIR / f"{name}{suffix}")
        print(f"shipped {name} to {POLICY_DIR}")
    train_env.close()
    eval_env.close()
    print(json.dumps(meta["final_eval"]))
    return meta


if __name__ == "__main__":
    main()
