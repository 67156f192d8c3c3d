"""Validation-only: how settings of the cold solve move the warm re-solve that follows it.

    python baselines/plan/cold_warm_settings_val.py --variants default,mem30,loqo --out baselines/results/plan_solver_val/cold_warm_A.json

For each of ``--episodes`` handovers of the *validation* list from ``--first`` on (test episodes are never
used to choose settings) and each variant: a cold solve (both agents free, 'ours' weights, shipped
PVRED), one 50 ms step (Pepper as planned; the human as planned or as recorded), and the warm
re-solve over the shrinking horizon from the moved plan with the human model continued
(``HumanModel.advanced``), as ``benchmarks/planner.py`` does. Solver variants change the
:class:`SolverOptions` of the cold solve (those of :data:`WARM_TOO`, the L-BFGS memory and
MUMPS's ordering, also of the warm one); aggregation
variants change the scene constraints' rows (:class:`TaskConfig.aggregation`) of both solves.
Prints and writes per variant the iteration counts, their medians and how many hit the cap.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path
from typing import Any

import torch
from validation import warm_problem, write_record

from hrc_envs.episodes import load_episodes
from hrc_envs.plan import (
    Aggregation,
    SolverOptions,
    TaskConfig,
    handover_task,
    planning_predictor,
    shift_warm_start,
    solve,
)
from hrc_envs.predict import load_pretrained

SOLVER_VARIANTS: dict[str, dict[str, Any]] = {
    "default": {},
    "mem6": {"hessian_memory": 6},
    "mem20": {"hessian_memory": 20},
    "mem30": {"hessian_memory": 30},
    "loqo": {"extra": {"mu_oracle": "loqo"}},
    "probing": {"extra": {"mu_oracle": "probing"}},
    "amd": {"extra": {"mumps_pivot_order": 0}},  # MUMPS's AMD ordering (default 7: automatic)
}
WARM_TOO = {"mem6", "mem20", "mem30", "amd"}
"""Variants whose changes apply to the warm re-solve as well (the others change the cold solve)."""
AGGREGATION_VARIANTS: dict[str, Aggregation] = {
    "perstep": Aggregation("none"),
    "temp05": Aggregation("smooth", window=10, temperature=0.05),
}


def run_variant(name: str, episodes: list[Any], predictor: Any, max_iter: int) -> dict[str, Any]:
    """Cold solves and their warm re-solves (human as planned and as recorded) for one variant."""
    changes = SOLVER_VARIANTS.get(name, {})
    cfg = (
        TaskConfig(aggregation=AGGREGATION_VARIANTS[name]) if name in AGGREGATION_VARIANTS else None
    )
    warm_changes = changes if name in WARM_TOO else {}
    cold_its: list[int] = []
    met = 0
    warm: dict[str, list[int]] = {"planned": [], "recorded": []}
    for ep in episodes:
        task = handover_task(ep, predictor, cfg)
        problem = task.problem(task.select("human", "robot", "joint"))
        cold = solve(problem, SolverOptions(max_iter=max_iter, max_wall_time=600.0, **changes))
        cold_its.append(cold.iterations)
        met += bool(cold.success)
        assert cold.warm_start is not None
        for human_as, its in warm.items():
            p2 = warm_problem(task, ep, cold, predictor, human_as, shrink=True, config=cfg)
            options = SolverOptions(max_iter=max_iter, max_wall_time=600.0, **warm_changes)
            its.append(solve(p2, options, warm=shift_warm_start(p2, cold, 1)).iterations)
    return {
        "cold_iterations": cold_its,
        "cold_median": statistics.median(cold_its),
        "cold_at_cap": sum(i >= max_iter for i in cold_its),
        "cold_met": met,
        **{f"warm_{k}_iterations": v for k, v in warm.items()},
        **{f"warm_{k}_median": statistics.median(v) for k, v in warm.items()},
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    valid = [*SOLVER_VARIANTS, *AGGREGATION_VARIANTS]
    parser.add_argument("--variants", default="default", help=f"comma list of {', '.join(valid)}")
    parser.add_argument("--first", type=int, default=0, help="first validation episode")
    parser.add_argument("--episodes", type=int, default=14)
    parser.add_argument("--max-iter", type=int, default=200)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    names = [v for v in args.variants.split(",") if v]
    unknown = [v for v in names if v not in valid]
    if unknown:
        parser.error(f"unknown variants {unknown}; valid: {', '.join(valid)}")
    torch.set_num_threads(1)
    predictor = planning_predictor(load_pretrained("pvred"))
    episodes = load_episodes("handover", args.first + args.episodes, split="val")[args.first :]
    results: dict[str, Any] = {}
    for name in names:
        results[name] = run_variant(name, episodes, predictor, args.max_iter)
        print(name, results[name], flush=True)
    if args.out is not None:
        write_record(args.out, "baselines/plan/cold_warm_settings_val.py", argv, results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
