"""Validation-only comparison of ipopt settings for the cold handover solve (issue 5's iteration target).

    python baselines/plan/solver_settings_val.py --episodes 10 --out baselines/results/plan_solver_val/cold_handover.json

The problem is the one of ``benchmarks/planner.py``'s cold solves (both agents free, 'ours'
weights, shipped PVRED), on the first ``--episodes`` of the *validation* list
(``load_episodes("handover", N, split="val")``): the test episodes are never used to choose
settings. Prints and writes, per setting, the iteration counts, their median, how many solves meet
the handover constraints, and the wall time.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch
from validation import summary, write_record

from hrc_envs.episodes import load_episodes
from hrc_envs.plan import SolverOptions, handover_task, planning_predictor, solve
from hrc_envs.predict import load_pretrained

SETTINGS = {
    "default": {},
    "hessian_memory=30": {"hessian_memory": 30},
    "mu_strategy=monotone": {"mu_strategy": "monotone"},
    "variables=controls": {"variables": "controls"},
    "limited_memory_initialization=scalar2": {
        "extra": {"limited_memory_initialization": "scalar2"}
    },
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--max-iter", type=int, default=200)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    predictor = planning_predictor(load_pretrained("pvred"))
    episodes = load_episodes("handover", args.episodes, split="val")
    results = {}
    for name, changes in SETTINGS.items():
        options = SolverOptions(max_iter=args.max_iter, **changes)
        iterations, met, started = [], 0, time.perf_counter()
        for ep in episodes:
            task = handover_task(ep, predictor)
            result = solve(task.problem(task.select("human", "robot", "joint")), options)
            iterations.append(result.iterations)
            met += bool(result.success)
        results[name] = {
            **summary(iterations, met, args.max_iter),
            "seconds": time.perf_counter() - started,
        }
        print(name, results[name], flush=True)
    if args.out is not None:
        write_record(args.out, "baselines/plan/solver_settings_val.py", argv, results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
