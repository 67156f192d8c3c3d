"""Test episodes ``first .. first+n-1`` of one env with the rollout MPC (``hrc-envs rollout`` runs
only ``0 .. N-1``): the same ``run_episode`` and controller factory, the same JSON layout.

    python baselines/results/rollout/mpc_val/more_test_episodes.py ENV FIRST N OUT.json [KEY=VALUE ...]
"""

import json
import sys

import gymnasium
import torch

import hrc_envs  # noqa: F401
from hrc_envs.eval.rollout import make_controller, results_to_json, run_episode, summarize


def main() -> None:
    env_id, first, n, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    options = dict(kv.split("=", 1) for kv in sys.argv[5:])
    torch.set_num_threads(1)
    env = gymnasium.make(env_id, episodes="test")
    ctrl = make_controller("trajopt", **options)
    rows = []
    for i in range(first, first + n):
        rows.append(run_episode(env, ctrl, i, env_id=env_id))
        print(i, rows[-1].success, rows[-1].failure, rows[-1].steps, flush=True)
    record = {
        "command": "python " + " ".join(sys.argv),
        "summary": summarize(rows),
        "episodes": results_to_json(rows),
    }
    with open(out, "w") as f:
        json.dump(record, f, indent=1, default=str)


if __name__ == "__main__":
    main()
