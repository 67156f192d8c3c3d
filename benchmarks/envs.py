"""Steps per second of the HRC environments against gymnasium's Humanoid-v5 (issues 6 and 17).

Target (issue 17; issue 6 asked for 0.5x): a single ``HRC-Handover-v0`` env with the default
``goal`` human steps at least 0.75x as fast as ``gymnasium.make("Humanoid-v5")`` stepped with
random actions in the same process and run.

Every env is made with default kwargs and stepped with random actions (drawn from its action space,
seeded, before the timed block), reset when an episode ends (the resets are timed too: a rollout
pays for them). Before timing, each HRC env is reset once to every episode of its list: the first
reset of a (chair layout, participant) pair compiles that world's scene, a one-off cost of a
process that is reported separately (``first_reset_ms``), not mixed into the stepping rate. Timed blocks interleave the envs (A B C H A B C H ...) so that load from other
processes hits all of them alike; each env's rate is its fastest block (the least disturbed, as
``timeit`` advises) and the median is reported next to it. The clock is the thread's CPU time by
default (``time.thread_time``: other processes on a shared machine do not inflate it; MuJoCo and the
predictor run on this thread), ``--clock wall`` for elapsed time. ``--profile`` prints the top
cProfile entries of ``env.step`` for each HRC env. ``--breakdown`` prints where a step's time goes
(this thread's CPU time in the participant's layers, the predictor, MuJoCo's ``mj_step``, the
safety report, observations and infos, measured by timing those calls, not by cProfile, whose
overhead distorts small calls) and what the ratio to the reference would be with each part free.

Run: ``python benchmarks/envs.py [--steps 200] [--repeats 7] [--out FILE] [--profile]``, or import
and call :func:`run`.

JSON written by ``--out`` (and returned by :func:`run`):

- ``command``: the command line; ``machine``: cpu, cores, versions, ``load_average_at_start`` and
  ``load_average_at_end`` (1, 5, 15 min), ``clock``;
- ``settings``: ``steps`` per timed block, ``repeats`` (blocks per env), ``seed``, ``reference``
  (the reference env id), ``target_ratio`` (0.5);
- ``results``: one entry per env id with ``steps_per_s`` (fastest block), ``steps_per_s_median``,
  ``ms_per_step`` (fastest), ``ratio`` (``steps_per_s`` / the reference's, both fastest blocks),
  ``ratio_median`` (the medians' ratio), ``resets`` (episode ends met while timing),
  ``first_reset_ms`` (mean wall ms of the warm-up's first reset to each episode of the list,
  world compiles included; NaN for the reference);
- ``profile`` (only with ``--profile``): per HRC env id, the cProfile table as text;
- ``breakdown`` (only with ``--breakdown``): per HRC env id, ``ms_per_step`` and per part
  ``ms_per_step``, ``share`` and ``ratio_if_free`` (the ratio to the reference's fastest block if
  that part cost nothing; parts nest: the participant's ``predictor_goal`` runs inside the info).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from machine_info import describe, write_json

ROOT = Path(__file__).resolve().parents[1]
ENV_IDS = ("HRC-Handover-v0", "HRC-Avoidance-v0", "HRC-PickHandover-v0")
REFERENCE = "Humanoid-v5"
TARGET = 0.75
CLOCKS: dict[str, Callable[[], float]] = {"cpu": time.thread_time, "wall": time.perf_counter}


def machine() -> dict[str, Any]:
    """What the numbers were measured on."""
    return describe()


class _Runner:
    """One env stepped with seeded random actions, resetting at episode ends."""

    def __init__(self, env_id: str, seed: int) -> None:
        import hrc_envs  # noqa: F401  (registers the HRC ids)

        self.env_id = env_id
        self.seed = seed
        self.env = gym.make(env_id)
        self.env.action_space.seed(seed)
        self.env.reset(seed=seed)
        self.resets = 0

    def visit_every_episode(self) -> float:
        """Reset once to each episode of the env's list (an HRC env builds one world per chair
        layout and participant on first use); returns the mean seconds of those first resets."""
        episodes = getattr(self.env.unwrapped, "episodes", None)
        if episodes is None:  # the reference env
            return float("nan")
        t0 = time.perf_counter()
        for i in range(len(episodes)):
            self.env.reset(options={"episode": i})
        elapsed = (time.perf_counter() - t0) / len(episodes)
        self.env.reset(seed=self.seed)
        return elapsed

    def actions(self, steps: int) -> list[np.ndarray]:
        return [self.env.action_space.sample() for _ in range(steps)]

    def block(self, actions: Sequence[np.ndarray], clock: Callable[[], float]) -> float:
        """Seconds for ``len(actions)`` steps (and the resets they need)."""
        env, resets = self.env, 0
        t0 = clock()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
                resets += 1
        elapsed = clock() - t0
        self.resets += resets
        return elapsed


def profile_env(env_id: str, steps: int, seed: int = 0, rows: int = 25) -> str:
    """cProfile of ``steps`` random-action steps of ``env_id``: the top entries by own time."""
    runner = _Runner(env_id, seed)
    actions = runner.actions(steps)
    runner.block(runner.actions(20), time.perf_counter)  # warm up
    prof = cProfile.Profile()
    prof.enable()
    runner.block(actions, time.perf_counter)
    prof.disable()
    runner.env.close()
    out = io.StringIO()
    stats = pstats.Stats(prof, stream=out)
    stats.sort_stats("tottime").print_stats(rows)
    text = out.getvalue()
    # drop pstats' preamble up to the table header
    start = text.find("   ncalls")
    return f"{env_id}, {steps} steps:\n" + (text[start:] if start >= 0 else text)


def breakdown_env(
    env_id: str, steps: int, reference_ms: float, seed: int = 0, clock: str = "cpu"
) -> dict[str, Any]:
    """Where ``steps`` random-action steps of ``env_id`` spend their time: each part's calls timed
    with ``clock`` (wrappers around them, removed afterwards); ``reference_ms`` is the
    reference's ms per step (for ``ratio_if_free``)."""
    import mujoco

    from hrc_envs.envs import base, safety
    from hrc_envs.envs.humans import GoalHuman
    from hrc_envs.envs.participant import Participant
    from hrc_envs.envs.world import World

    timer = CLOCKS[clock]
    runner = _Runner(env_id, seed)
    runner.visit_every_episode()
    runner.block(runner.actions(50), timer)
    parts = {
        "participant.shape (Python)": (Participant, "shape"),
        "participant.predictor_goal (Python; mostly in info)": (Participant, "predictor_goal"),
        "predictor step (torch)": (GoalHuman, "step"),
        "mj_step x SUBSTEPS (MuJoCo)": (mujoco, "mj_step"),
        "safety report": (safety.SafetyMonitor, "measure"),
        "world step other (sync, kinematics, object)": (World, "step"),
        "observation": (base.HRCEnv, "_observation"),
        "info (incl. predictor_goal)": (base.HRCEnv, "_info"),
    }
    spent = dict.fromkeys(parts, 0.0)
    originals = []

    def timed(label: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def call(*args: Any, **kwargs: Any) -> Any:
            t0 = timer()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[label] += timer() - t0

        return call

    for label, (owner, name) in parts.items():
        original = getattr(owner, name)
        originals.append((owner, name, original))
        setattr(owner, name, timed(label, original))
    try:
        elapsed = runner.block(runner.actions(steps), timer)
    finally:
        for owner, name, original in reversed(originals):
            setattr(owner, name, original)
        runner.env.close()
    world_total = spent["world step other (sync, kinematics, object)"]
    spent["world step other (sync, kinematics, object)"] = (
        world_total - spent["mj_step x SUBSTEPS (MuJoCo)"] - spent["safety report"]
    )
    ms = 1e3 * elapsed / steps
    rows = {}
    for label, seconds in spent.items():
        part_ms = 1e3 * seconds / steps
        rows[label] = {
            "ms_per_step": part_ms,
            "share": part_ms / ms,
            "ratio_if_free": reference_ms / max(ms - part_ms, 1e-9),
        }
    both = (
        spent["participant.shape (Python)"]
        + spent["participant.predictor_goal (Python; mostly in info)"]
    )
    return {
        "ms_per_step": ms,
        "reference_ms_per_step": reference_ms,
        "ratio": reference_ms / ms,
        "parts": rows,
        "ratio_if_participant_free": reference_ms / max(ms - 1e3 * both / steps, 1e-9),
    }


def breakdown_table(env_id: str, b: dict[str, Any]) -> str:
    lines = [
        f"{env_id}: {b['ms_per_step']:.3f} ms/step ({b['ratio']:.2f}x the reference's "
        f"{b['reference_ms_per_step']:.3f} ms); where it goes:",
        f"  {'part':<50} {'ms/step':>8} {'share':>6} {'ratio if free':>13}",
    ]
    for label, r in b["parts"].items():
        lines.append(
            f"  {label:<50} {r['ms_per_step']:>8.3f} {100 * r['share']:>5.1f}% "
            f"{r['ratio_if_free']:>12.2f}x"
        )
    lines.append(
        f"  with both participant layers free: {b['ratio_if_participant_free']:.2f}x the reference"
    )
    return "\n".join(lines)


def run(
    env_ids: Sequence[str] = ENV_IDS,
    *,
    steps: int = 200,
    repeats: int = 7,
    seed: int = 0,
    clock: str = "cpu",
    profile: bool = False,
    profile_steps: int = 400,
    breakdown: bool = False,
    command: str | None = None,
) -> dict[str, Any]:
    """Measure every env against the reference; returns the JSON payload (see module doc)."""
    import torch

    if clock not in CLOCKS:
        raise ValueError(f"clock must be one of {', '.join(CLOCKS)}, got {clock!r}")
    if steps < 1 or repeats < 1:
        raise ValueError(f"steps and repeats must be >= 1, got {steps}, {repeats}")
    info = machine()
    info["clock"] = clock
    timer = CLOCKS[clock]
    torch.set_num_threads(1)  # the human controllers use 1 thread anyway; fair to the reference
    ids = [*env_ids, REFERENCE]
    runners = {env_id: _Runner(env_id, seed) for env_id in ids}
    first_resets: dict[str, float] = {}
    for env_id, r in runners.items():  # warm up: compile every world of the list, fill caches
        first_resets[env_id] = r.visit_every_episode()
        r.block(r.actions(min(steps, 50)), timer)
        r.resets = 0
    times: dict[str, list[float]] = {env_id: [] for env_id in ids}
    for _ in range(repeats):
        for env_id, r in runners.items():
            actions = r.actions(steps)
            times[env_id].append(r.block(actions, timer))
    ref_best = steps / min(times[REFERENCE])
    ref_median = steps / statistics.median(times[REFERENCE])
    results = {}
    for env_id in ids:
        best = steps / min(times[env_id])
        median = steps / statistics.median(times[env_id])
        results[env_id] = {
            "steps_per_s": best,
            "steps_per_s_median": median,
            "ms_per_step": 1e3 / best,
            "ratio": best / ref_best,
            "ratio_median": median / ref_median,
            "resets": runners[env_id].resets,
            "first_reset_ms": 1e3 * first_resets[env_id],
        }
    for r in runners.values():
        r.env.close()
    info["load_average_at_end"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    payload: dict[str, Any] = {
        "command": command or "python benchmarks/envs.py",
        "machine": info,
        "settings": {
            "steps": steps,
            "repeats": repeats,
            "seed": seed,
            "reference": REFERENCE,
            "target_ratio": TARGET,
        },
        "results": results,
    }
    if profile:
        payload["profile"] = {
            env_id: profile_env(env_id, profile_steps, seed) for env_id in env_ids
        }
    if breakdown:
        reference_ms = 1e3 / ref_best
        payload["breakdown"] = {
            env_id: breakdown_env(env_id, profile_steps, reference_ms, seed, clock)
            for env_id in env_ids
        }
    return payload


def table(payload: dict[str, Any]) -> str:
    lines = [
        f"{'env':<22} {'steps/s':>9} {'median':>9} {'ms/step':>8} {'ratio':>7} {'median':>7}",
    ]
    for env_id, r in payload["results"].items():
        lines.append(
            f"{env_id:<22} {r['steps_per_s']:>9.0f} {r['steps_per_s_median']:>9.0f} "
            f"{r['ms_per_step']:>8.3f} {r['ratio']:>6.2f}x {r['ratio_median']:>6.2f}x"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=list(ENV_IDS), help="HRC env ids")
    parser.add_argument("--steps", type=int, default=200, help="steps per timed block")
    parser.add_argument("--repeats", type=int, default=7, help="timed blocks per env")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--clock", choices=tuple(CLOCKS), default="cpu")
    parser.add_argument("--profile", action="store_true", help="print cProfile of env.step")
    parser.add_argument("--profile-steps", type=int, default=400)
    parser.add_argument(
        "--breakdown", action="store_true", help="print where a step's time goes, part by part"
    )
    parser.add_argument("--out", type=Path, default=None, help="write the JSON here")
    args = parser.parse_args(argv)
    command = "python benchmarks/envs.py " + " ".join(sys.argv[1:] if argv is None else argv)
    payload = run(
        args.envs,
        steps=args.steps,
        repeats=args.repeats,
        seed=args.seed,
        clock=args.clock,
        profile=args.profile,
        profile_steps=args.profile_steps,
        breakdown=args.breakdown,
        command=command.strip(),
    )
    m = payload["machine"]
    print(
        f"{m['cpu']}, {m['cores']} cores, mujoco {m['mujoco']}, torch {m['torch']}; load average "
        f"{m['load_average_at_start']} -> {m['load_average_at_end']}; clock: {m['clock']}"
    )
    print(table(payload))
    print(
        f"ratio: steps/s over {REFERENCE}'s, fastest of {args.repeats} interleaved blocks of "
        f"{args.steps} steps (median: the medians' ratio); target for HRC-Handover-v0: >= "
        f"{TARGET}x"
    )
    for env_id, b in payload.get("breakdown", {}).items():
        print("\n" + breakdown_table(env_id, b))
    for text in payload.get("profile", {}).values():
        print("\n" + text)
    if args.out is not None:
        write_json(args.out, payload)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
