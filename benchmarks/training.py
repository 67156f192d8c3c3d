"""What RL users plan with: wall time of the default PPO training command per 1M env steps.

    python benchmarks/training.py [--steps 20480] [--out benchmarks/results/training.json]

Runs ``baselines/rl/train.py --algo ppo --env ID --steps STEPS`` (every other option at its
default: 16 sub-envs, the validation curve every 20 000 steps on 20 episodes, checkpoints every
50 000) for each task in a fresh process and reports, per task:

- ``wall_s``: the command's own wall time for ``steps`` (construction and evaluations included);
- ``train_s_per_1m``: PPO's training alone per 1M steps, from the slope of SB3's
  ``time/time_elapsed`` over ``time/total_timesteps`` in ``progress.csv`` (rollouts and updates,
  no set-up);
- ``command_h_per_1m``: the whole default command extrapolated to 1M steps (training rate plus
  one 20-episode evaluation every 20 000 steps, measured in the same run).

The numbers depend on the machine and its load; the machine description is written with them.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from machine_info import describe, write_json  # noqa: E402

IDS = ("HRC-Handover-v0", "HRC-Avoidance-v0", "HRC-PickHandover-v0")


def _progress(out: Path) -> list[tuple[float, float]]:
    rows = list(csv.DictReader((out / "progress.csv").open()))
    return [
        (float(r["time/total_timesteps"]), float(r["time/time_elapsed"]))
        for r in rows
        if r.get("time/total_timesteps") and r.get("time/time_elapsed")
    ]


def _first_eval_seconds(out: Path) -> float:
    """Wall time of the evaluation at step 0 (nothing is trained before it)."""
    rows = list(csv.DictReader((out / "eval.csv").open()))
    return float(rows[0]["wall_s"])


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--steps", type=int, default=20_480)
    p.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "training.json")
    p.add_argument("--work", type=Path, default=ROOT / "runs" / "bench_training")
    args = p.parse_args(argv)
    machine = describe()
    results = []
    for env_id in IDS:
        out = args.work / env_id
        command = [
            sys.executable,
            "baselines/rl/train.py",
            "--algo",
            "ppo",
            "--env",
            env_id,
            "--steps",
            str(args.steps),
            "--out",
            str(out),
        ]
        start = time.perf_counter()
        subprocess.run(command, cwd=ROOT, check=True, env=os.environ.copy())
        wall = time.perf_counter() - start
        progress = _progress(out)
        (s0, t0), (s1, t1) = progress[0], progress[-1]
        train_rate = (t1 - t0) / (s1 - s0)  # s per env step
        first_eval = _first_eval_seconds(out)
        per_million = train_rate * 1e6 + first_eval * (1e6 / 20_000)
        row = {
            "env_id": env_id,
            "steps": int(s1),
            "wall_s": round(wall, 1),
            "train_s_per_1m": round(train_rate * 1e6, 0),
            "eval_s": round(first_eval, 1),
            "command_h_per_1m": round(per_million / 3600, 2),
            "steps_per_s": round(1 / train_rate, 1),
            "command": "python " + " ".join(command[1:]),
        }
        print(json.dumps(row), flush=True)
        results.append(row)
    report = {
        "what": "default PPO command (baselines/rl/train.py) per 1M env steps",
        "machine": machine,
        "load_average_at_end": list(os.getloadavg()),
        "command": "python benchmarks/training.py "
        + " ".join(sys.argv[1:] if argv is None else argv),
        "results": results,
    }
    write_json(args.out, report)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
