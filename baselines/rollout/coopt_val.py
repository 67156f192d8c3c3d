"""Validation-only: the co-optimisation as an MPC of both agents in the PettingZoo env.

    python baselines/rollout/coopt_val.py --variants ours_4hz,ours_10hz_it2 --episodes 20 --out OUT.json

The thesis's co-optimisation plans the human's predictor controls and Pepper's controls
together. In the Gymnasium env the human ignores the plan (it is the goal-conditioned model), so
the rollout MPC plans Pepper alone (``ROLLOUT_SETTINGS``). In the PettingZoo env with
``human_action="controls"`` the human agent's predictor is the same controllable PVRED the
planner uses, and it executes the plan's human controls (``TrajOptController.human_action``):
the setting the co-optimisation was made for. This script runs ``TrajOptController("ours")``
there on the *validation* list of the handover task, with each variant of :data:`VARIANTS`, and
reports successes, failure kinds and bodies, and the re-solves' wall times against the
re-planning period (a re-plan every ``k`` steps is a ``20/k`` Hz MPC; it would keep up in real
time if every re-solve after the first, cold one took at most ``k · 50`` ms). One thread.
"""

from __future__ import annotations

import argparse
import collections
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from hrc_envs.controllers.trajopt import TrajOptController
from hrc_envs.envs.parallel import parallel_env

BASE: dict[str, Any] = {
    "method": "ours",
    "predictor": "pvred",
    "replan_every": 5,
    "end_margin": 4,
    "clearance": 0.5,
    "arm_clearance": 0.02,
    "max_iter": 40,
    "first_max_iter": 80,
    "time_limit": 120.0,
}
"""The rollout settings (:data:`~hrc_envs.controllers.trajopt.ROLLOUT_SETTINGS`) with the
co-optimisation of both agents instead of predict-then-plan, and the planning predictor the
human agent runs."""

VARIANTS: dict[str, dict[str, Any]] = {
    "ours_4hz": {},  # re-plan every 5 steps (4 Hz), up to 40 iterations
    "ours_10hz_it4": {"replan_every": 2, "max_iter": 4},
    "ours_10hz_it2": {"replan_every": 2, "max_iter": 2},
    # the env's human_control_scale (control per unit action, default 0.05: the human agent's
    # base offsets are clipped at 1 m/s) raised, so that the human can execute the plan
    "ours_4hz_scale025": {"human_control_scale": 0.25},
    # or the plan's human controls bounded to what the env executes at the default scale
    "ours_4hz_bound": {"human_bound": (1.0, 1.0, 1.0)},
}
"""Changes to :data:`BASE`; ``human_control_scale`` goes to the env, the rest to the controller."""


def run_variant(name: str, episodes: list[int]) -> dict[str, Any]:
    """Every episode of the list with one variant: successes, failures, re-solve times."""
    settings = {**BASE, **VARIANTS[name]}
    env_kwargs = {k: settings.pop(k) for k in ("human_control_scale",) if k in settings}
    period = settings["replan_every"] * 0.05
    env = parallel_env("handover", "controls", episodes="val", **env_kwargs)
    successes, failures, resolve_s, iterations = [], collections.Counter(), [], []
    touching: collections.Counter[str] = collections.Counter()
    started = time.perf_counter()
    try:
        for episode in episodes:
            ctrl = TrajOptController(**settings)
            observations, infos = env.reset(seed=episode, options={"episode": episode})
            ctrl.reset(episode, infos["robot"])
            info = infos["robot"]
            while env.agents:
                robot = ctrl.act(observations["robot"], infos["robot"])
                human = ctrl.human_action(infos["human"], scale=env.human_control_scale)
                observations, _, _, _, infos = env.step({"robot": robot, "human": human})
                info = infos.get("robot", info)
            if info.get("is_success"):
                successes.append(episode)
            else:
                failures[str(info.get("failure"))] += 1
                touching.update(info.get("failure_contacts") or ())
            later = [s for s in ctrl.solves if s.warm]
            resolve_s.extend(s.time_s for s in later)
            iterations.extend(s.iterations for s in later)
    finally:
        env.close()
    times = np.asarray(resolve_s)
    return {
        "settings": settings,
        "env": env_kwargs,
        "period_s": period,
        "successes": successes,
        "success_rate": len(successes) / len(episodes),
        "failures": dict(failures),
        "failure_contacts": dict(touching.most_common()),
        "resolves": int(times.size),
        "resolve_ms_median": 1e3 * float(np.median(times)) if times.size else None,
        "resolve_ms_p90": 1e3 * float(np.percentile(times, 90)) if times.size else None,
        "resolve_ms_max": 1e3 * float(times.max()) if times.size else None,
        "resolves_within_period": float(np.mean(times <= period)) if times.size else None,
        "resolve_iterations_median": statistics.median(iterations) if iterations else None,
        "wall_s": time.perf_counter() - started,
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", default=",".join(VARIANTS), help="comma list")
    parser.add_argument("--first", type=int, default=0, help="first validation episode")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    names = [v for v in args.variants.split(",") if v]
    unknown = [v for v in names if v not in VARIANTS]
    if unknown:
        parser.error(f"unknown variants {unknown}; valid: {', '.join(VARIANTS)}")
    torch.set_num_threads(1)
    episodes = list(range(args.first, args.first + args.episodes))
    results = {}
    for name in names:
        results[name] = r = run_variant(name, episodes)
        print(
            f"{name}: success {len(r['successes'])}/{len(episodes)} {r['successes']}, "
            f"failures {r['failures']} {r['failure_contacts']}; {r['resolves']} re-solves, "
            f"median {r['resolve_iterations_median']} iterations, {r['resolve_ms_median']:.0f} ms "
            f"(p90 {r['resolve_ms_p90']:.0f}, max {r['resolve_ms_max']:.0f}) against a "
            f"{1e3 * r['period_s']:.0f} ms period: {100 * r['resolves_within_period']:.0f}% "
            f"within; wall {r['wall_s']:.0f} s",
            flush=True,
        )
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        command = "python baselines/rollout/coopt_val.py " + " ".join(
            sys.argv[1:] if argv is None else argv
        )
        args.out.write_text(json.dumps({"command": command, "results": results}, indent=1))


if __name__ == "__main__":
    main()
