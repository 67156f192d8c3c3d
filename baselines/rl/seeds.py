"""Every training seed of a policy on the held-out list: one row per run, then the mean and the
spread over the seeds (the comparison's ``ppo`` row is the shipped run alone).

    python baselines/rl/seeds.py --env HRC-Handover-v0 --episodes 100 \
        --runs runs/ppo_handover_s0 runs/ppo_handover_s1 runs/ppo_handover_s2

Each ``--runs`` folder is a ``train.py --out`` folder (``<algo>_<task>.zip`` and its
normalisation statistics); its final policy plays episodes ``0..N-1`` of the held-out ``test``
list (list seed ``--episode-seed``) through :func:`hrc_envs.eval.rollout.run_episode`, as
``hrc-envs rollout`` does. Writes ``baselines/results/rl/seeds_<task>.md`` and ``.json`` and
copies each run's final policy (zip, statistics, json) to ``seeds_<task>/<run folder name>/``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import sys
from pathlib import Path

import gymnasium
import numpy as np

import hrc_envs  # noqa: F401
from hrc_envs.controllers.sb3 import SB3Controller
from hrc_envs.envs.registration import ENV_TASKS
from hrc_envs.errors import InvalidInputError
from hrc_envs.eval.rollout import format_table, results_to_json, run_episode, summarize

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "baselines" / "results" / "rl"
TASKS = ENV_TASKS


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--env", default="HRC-Handover-v0", choices=tuple(TASKS))
    p.add_argument("--runs", type=Path, nargs="+", required=True, help="train.py --out folders")
    p.add_argument("--algo", default="ppo", choices=("ppo", "sac"))
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--episode-seed", type=int, default=0, help="seed of the held-out list")
    p.add_argument("--out", type=Path, default=OUT)
    args = p.parse_args(argv)
    task = TASKS[args.env]
    policies = [run / f"{args.algo}_{task}.zip" for run in args.runs]
    missing = [str(path) for path in policies if not path.is_file()]
    if missing:
        raise InvalidInputError(f"no final policy in: {', '.join(missing)} (train.py --out)")
    env = gymnasium.make(
        args.env, episodes="test", episode_count=args.episodes, episode_seed=args.episode_seed
    )
    summaries, episodes, rates = [], {}, []
    copies = args.out / f"seeds_{task}"
    for run, path in zip(args.runs, policies, strict=True):
        controller = SB3Controller(path, task=task)
        results = [run_episode(env, controller, i, env_id=args.env) for i in range(args.episodes)]
        label = f"{args.algo} {run.name}"
        results = [dataclasses.replace(r, controller=label) for r in results]
        summary = summarize(results)
        summaries.append(summary)
        episodes[label] = results_to_json(results)
        rates.append(float(np.mean([r.success for r in results])))
        print(f"{label}: {rates[-1]:.0%}", flush=True)
        target = copies / run.name
        target.mkdir(parents=True, exist_ok=True)
        for suffix in (".zip", "_obsnorm.npz", ".json"):
            source = path.with_name(path.stem + suffix)
            if source.is_file():
                shutil.copy(source, target / source.name)
    env.close()
    mean, spread = float(np.mean(rates)), (float(np.min(rates)), float(np.max(rates)))
    std = float(np.std(rates, ddof=1)) if len(rates) > 1 else 0.0
    command = "python baselines/rl/seeds.py " + " ".join(sys.argv[1:] if argv is None else argv)
    lines = [
        f"# {args.algo.upper()} on {args.env}: every training seed "
        f"({args.episodes} held-out episodes, list seed {args.episode_seed})",
        "",
        f"Command: `{command}`",
        "",
        format_table(summaries),
        "",
        f"Success over {len(rates)} seeds: mean {mean:.1%}, standard deviation {std:.1%}, "
        f"range {spread[0]:.0%}-{spread[1]:.0%}. The runs' final policies are in "
        f"`seeds_{task}/`; their training commands in each `{args.algo}_{task}.json`.",
        "",
    ]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / f"seeds_{task}.md").write_text("\n".join(lines))
    result = {"rates": rates, "mean": mean, "std": std, "summaries": summaries}
    (args.out / f"seeds_{task}.json").write_text(
        json.dumps({**result, "episodes": episodes}, indent=1)
    )
    print("\n".join(lines))
    return result


if __name__ == "__main__":
    main()
