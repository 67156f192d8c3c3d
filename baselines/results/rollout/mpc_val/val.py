"""Validation-only runs of the rollout MPC (``TrajOptController``) with settings changed.

    python baselines/results/rollout/mpc_val/val.py --env HRC-Handover-v0 --episodes 20 \
        --opt method='"ours"' --out OUT.json

Runs validation episodes ``first .. first+episodes-1`` (``episodes="val"``, a 30-episode list: the
test list is never used to choose settings) with
:data:`~hrc_envs.controllers.trajopt.ROLLOUT_SETTINGS` updated by each ``--opt KEY=JSON``, prints
one line per episode and a summary, and writes the summary and the per-episode results.
"""

from __future__ import annotations

import argparse
import collections
import json
import time

import gymnasium
import torch

import hrc_envs  # noqa: F401
from hrc_envs.controllers.trajopt import ROLLOUT_SETTINGS, TrajOptController
from hrc_envs.eval.rollout import results_to_json, run_episode, summarize


def _plain(value: object) -> object:
    return list(value) if isinstance(value, tuple) else value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--env", default="HRC-Handover-v0")
    parser.add_argument("--first", type=int, default=0)
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--count", type=int, default=30, help="episodes in the val list")
    parser.add_argument("--opt", action="append", default=[], help="KEY=JSON, repeatable")
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    options: dict[str, object] = {}
    for item in args.opt:
        key, text = item.split("=", 1)
        value = json.loads(text)
        options[key] = tuple(value) if isinstance(value, list) else value
    settings = {**ROLLOUT_SETTINGS, **options}
    torch.set_num_threads(1)
    env = gymnasium.make(args.env, episodes="val", episode_count=args.count)
    rows = []
    started = time.time()
    for episode in range(args.first, args.first + args.episodes):
        ctrl = TrajOptController(**settings)
        r = run_episode(env, ctrl, episode, env_id=args.env)
        statuses = dict(collections.Counter(s.status for s in ctrl.solves))
        print(
            f"ep{episode} success={r.success} failure={r.failure} steps={r.steps} "
            f"ms/step={r.controller_ms_per_step:.0f} contacts={list(r.failure_contacts)} "
            f"statuses={statuses} wall={time.time() - started:.0f}s",
            flush=True,
        )
        rows.append(r)
    summary = summarize(rows)
    keys = ("episodes", "success_rate", "failures", "controller_ms_per_step")
    print("SUMMARY", json.dumps({k: summary[k] for k in keys}), json.dumps(options))
    if args.out:
        record = {
            "settings": {k: _plain(v) for k, v in settings.items()},
            "options": {k: _plain(v) for k, v in options.items()},
            "env": args.env,
            "split": "val",
            "first": args.first,
            "summary": summary,
            "episodes": results_to_json(rows),
        }
        with open(args.out, "w") as f:
            json.dump(record, f, indent=1, default=str)


if __name__ == "__main__":
    main()
