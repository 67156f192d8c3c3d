"""Train a PPO policy of your own, then evaluate it on the held-out episodes.

    python examples/train_ppo.py [--steps 200000] [--out runs/my_ppo]

It calls the project's training command (``baselines/rl/train.py``, run from a source
checkout) and then ``hrc-envs rollout --controller ppo --policy OUT/ppo_handover.zip``. A
handover policy needs about 100 000 steps to win most validation episodes
(``baselines/results/rl/ppo_handover/eval.csv``); the default here is a short run.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--steps", type=int, default=20_000)
    p.add_argument("--n-envs", type=int, default=16)
    p.add_argument("--episodes", type=int, default=10, help="held-out episodes to evaluate")
    p.add_argument("--eval-episodes", type=int, default=20, help="validation episodes")
    p.add_argument("--out", type=Path, default=ROOT / "runs" / "my_ppo")
    args = p.parse_args(argv)
    train = [
        sys.executable,
        str(ROOT / "baselines" / "rl" / "train.py"),
        "--env",
        "HRC-Handover-v0",
        "--steps",
        str(args.steps),
        "--n-envs",
        str(args.n_envs),
        "--eval-every",
        str(max(args.steps // 4, 1)),
        "--eval-episodes",
        str(args.eval_episodes),
        "--out",
        str(args.out),
    ]
    subprocess.run(train, check=True)
    policy = args.out / "ppo_handover.zip"
    rollout = [sys.executable, "-m", "hrc_envs.cli", "rollout", "--controller", "ppo"]
    rollout += ["--policy", str(policy), "--episodes", str(args.episodes)]
    subprocess.run(rollout, check=True)


if __name__ == "__main__":
    main()
