"""Validation-only comparison of warm-start settings for the MPC re-solve (issue 5's warm target).

    python baselines/plan/warm_settings_val.py --first 0 --episodes 7 --out baselines/results/plan_solver_val/warm_handover_0.json
    python baselines/plan/warm_settings_val.py --first 7 --episodes 7 --out baselines/results/plan_solver_val/warm_handover_7.json

For each handover episode ``first .. first + episodes - 1`` of the *validation* list (the test
episodes are never used to choose settings): a cold solve with the defaults (both agents free,
'ours' weights, shipped PVRED), then one 50 ms step (Pepper as planned; the human as planned or as
recorded), then the re-solve warm-started from the moved plan, once per setting and horizon. The
re-solve's human model is the cold one advanced by the executed step (``HumanModel.advanced``:
the predictor keeps its recurrent state), with the same 40-step horizon (receding) or one step
shorter (shrinking: the handover time stays fixed). Prints and writes, per setting and horizon,
the iteration counts, their median and how many hit the iteration limit.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import torch
from validation import summary, warm_problem, write_record

from hrc_envs.episodes import load_episodes
from hrc_envs.plan import (
    SolverOptions,
    handover_task,
    planning_predictor,
    shift_warm_start,
    solve,
)
from hrc_envs.predict import load_pretrained

SETTINGS: dict[str, dict[str, Any]] = {
    "adaptive mu (ignores mu_init), L-BFGS init 1": {
        "warm_mu_strategy": "adaptive",
        "warm_hessian_init": 1.0,
    },
    "monotone mu from 1e-5, L-BFGS init 1": {"warm_hessian_init": 1.0},
    "monotone mu from 1e-5, L-BFGS init 100": {"warm_hessian_init": 100.0},
    "monotone mu from 1e-5, L-BFGS init 1000": {"warm_hessian_init": 1000.0},
}
HORIZONS = ("receding", "shrinking")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--first", type=int, default=0, help="first validation episode")
    parser.add_argument("--episodes", type=int, default=7)
    parser.add_argument("--max-iter", type=int, default=200)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    predictor = planning_predictor(load_pretrained("pvred"))
    episodes = load_episodes("handover", args.first + args.episodes, split="val")[args.first :]
    runs: dict[str, dict[str, list[Any]]] = {
        f"{name}, {horizon}": {"iterations": [], "met": []}
        for horizon in HORIZONS
        for name in SETTINGS
    }
    cold_iterations = []
    for ep in episodes:
        task = handover_task(ep, predictor)
        problem = task.problem(task.select("human", "robot", "joint"))
        cold = solve(problem, SolverOptions(max_iter=args.max_iter, max_wall_time=600.0))
        cold_iterations.append(cold.iterations)
        if cold.warm_start is None:
            continue
        line = f"episode {ep.index}: cold {cold.status} {cold.iterations}"
        for human_as in ("planned", "recorded"):
            for horizon in HORIZONS:
                p2 = warm_problem(
                    task, ep, cold, predictor, human_as, shrink=horizon == "shrinking"
                )
                for name, changes in SETTINGS.items():
                    options = SolverOptions(max_iter=args.max_iter, max_wall_time=600.0, **changes)
                    warm = solve(p2, options, warm=shift_warm_start(p2, cold, 1))
                    key = f"{name}, {horizon}"
                    runs[key]["iterations"].append(warm.iterations)
                    runs[key]["met"].append(bool(warm.success))
                    line += f"; {human_as}, {key}: {warm.status} {warm.iterations}"
        print(line, flush=True)
    results: dict[str, Any] = {"cold_iterations": cold_iterations}
    for name, run in runs.items():
        its = run["iterations"]
        results[name] = {**summary(its, sum(run["met"]), args.max_iter), "solves": len(its)}
        print(name, {k: v for k, v in results[name].items() if k != "iterations"}, flush=True)
    if args.out is not None:
        write_record(args.out, "baselines/plan/warm_settings_val.py", argv, results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
