"""Validation-only: the rollout MPC's settings, changed one variant at a time.

    python baselines/rollout/settings_val.py --variants default_4hz,arm_2cm --episodes 20 --out OUT.json

Runs ``TrajOptController`` with :data:`~hrc_envs.controllers.trajopt.ROLLOUT_SETTINGS` changed by
each variant (:data:`VARIANTS`) on the *validation* list of ``HRC-Handover-v0``
(``episodes="val"``; the test episodes are never used to choose settings), with the env's ``goal``
human. Per variant: successes, failure kinds and the bodies that touched, and the re-solves' wall
times (median, 90th percentile, max) against the re-planning period.

Two questions it was written for:

- can the MPC re-plan at 10 Hz in real time? The env waits for the controller, so a re-plan every
  ``k`` steps is a ``20/k`` Hz MPC in simulated time; it would run in real time if every re-solve
  (after the first, cold one, which a robot makes before it starts) took at most ``k · 50`` ms
  (the ``*hz*`` variants; this script was ``mpc_rate_val.py`` then);
- do the arm-clearance constraints (``arm_clearance``: Pepper's elbow, wrist and palm kept off
  the furniture and the predicted human's trunk) remove the failures where the arm touches
  (the ``arm_*`` variants)?

Timings are of this machine, one thread.
"""

from __future__ import annotations

import argparse
import collections
import json
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import torch

import hrc_envs  # noqa: F401
from hrc_envs.controllers.trajopt import ROLLOUT_SETTINGS, TrajOptController
from hrc_envs.eval.rollout import run_episode

VARIANTS: dict[str, dict[str, Any]] = {
    "default_4hz": {},  # replan every 5 steps, 40 iterations per re-solve
    "10hz_it10": {"replan_every": 2, "max_iter": 10},
    "10hz_it4": {"replan_every": 2, "max_iter": 4},
    "20hz_it2": {"replan_every": 1, "max_iter": 2},
    "arm_0cm": {"arm_clearance": 0.0},
    "arm_2cm": {"arm_clearance": 0.02},
    "arm_5cm": {"arm_clearance": 0.05},
}


class Tally:
    """What a variant's episodes add up to: successes, failure kinds and the bodies that touched,
    and the warm re-solves' wall times and iterations (the first, cold solve left out)."""

    def __init__(self) -> None:
        self.successes: list[int] = []
        self.failures: collections.Counter[str] = collections.Counter()
        self.touching: collections.Counter[str] = collections.Counter()
        self.resolve_s: list[float] = []
        self.iterations: list[int] = []
        self.started = time.perf_counter()

    def add(
        self,
        episode: int,
        success: bool,
        failure: str | None,
        contacts: Any,
        ctrl: TrajOptController,
    ) -> None:
        """One episode's outcome and the solves of its controller."""
        if success:
            self.successes.append(episode)
        else:
            self.failures[str(failure)] += 1
            self.touching.update(contacts or ())
        later = [s for s in ctrl.solves if s.warm]
        self.resolve_s.extend(s.time_s for s in later)
        self.iterations.extend(s.iterations for s in later)

    def summary(self, settings: dict[str, Any], period: float, episodes: int) -> dict[str, Any]:
        """The JSON record of the variant."""
        times = np.asarray(self.resolve_s)
        return {
            "settings": settings,
            "period_s": period,
            "successes": self.successes,
            "success_rate": len(self.successes) / episodes,
            "failures": dict(self.failures),
            "failure_contacts": dict(self.touching.most_common()),
            "resolves": int(times.size),
            "resolve_ms_median": 1e3 * float(np.median(times)) if times.size else None,
            "resolve_ms_p90": 1e3 * float(np.percentile(times, 90)) if times.size else None,
            "resolve_ms_max": 1e3 * float(times.max()) if times.size else None,
            "resolves_within_period": float(np.mean(times <= period)) if times.size else None,
            "resolve_iterations_median": (
                statistics.median(self.iterations) if self.iterations else None
            ),
            "wall_s": time.perf_counter() - self.started,
        }


def run_variant(name: str, episodes: list[int]) -> dict[str, Any]:
    """Every episode of the list with one variant: successes, failures, re-solve times."""
    settings = {**ROLLOUT_SETTINGS, **VARIANTS[name]}
    env = gymnasium.make("HRC-Handover-v0", episodes="val")
    tally = Tally()
    try:
        for episode in episodes:
            ctrl = TrajOptController(**settings)
            result = run_episode(env, ctrl, episode, env_id="HRC-Handover-v0")
            tally.add(episode, result.success, result.failure, result.failure_contacts, ctrl)
    finally:
        env.close()
    return tally.summary(settings, settings["replan_every"] * 0.05, len(episodes))


def run_cli(
    argv: list[str] | None,
    description: str,
    variants: dict[str, dict[str, Any]],
    run: Callable[[str, list[int]], dict[str, Any]],
    script: str,
) -> None:
    """The command line of a validation script: run the chosen variants on validation
    episodes, print one line each, write the JSON record with the command."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--variants", default=",".join(variants), help="comma list")
    parser.add_argument("--first", type=int, default=0, help="first validation episode")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    names = [v for v in args.variants.split(",") if v]
    unknown = [v for v in names if v not in variants]
    if unknown:
        parser.error(f"unknown variants {unknown}; valid: {', '.join(variants)}")
    torch.set_num_threads(1)
    episodes = list(range(args.first, args.first + args.episodes))
    results = {}
    for name in names:
        results[name] = r = run(name, episodes)
        print(
            f"{name}: success {len(r['successes'])}/{len(episodes)} {r['successes']}, "
            f"failures {r['failures']} {r['failure_contacts']}; {r['resolves']} re-solves, median "
            f"{r['resolve_iterations_median']} iterations, {r['resolve_ms_median']:.0f} ms "
            f"(p90 {r['resolve_ms_p90']:.0f}, max {r['resolve_ms_max']:.0f}) against a "
            f"{1e3 * r['period_s']:.0f} ms period: {100 * r['resolves_within_period']:.0f}% "
            f"within; wall {r['wall_s']:.0f} s",
            flush=True,
        )
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        command = f"python {script} " + " ".join(sys.argv[1:] if argv is None else argv)
        args.out.write_text(json.dumps({"command": command, "results": results}, indent=1))


def main(argv: list[str] | None = None) -> None:
    run_cli(
        argv, __doc__.splitlines()[0], VARIANTS, run_variant, "baselines/rollout/settings_val.py"
    )


if __name__ == "__main__":
    main()
