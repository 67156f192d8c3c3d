"""Random-action soak of every environment (issue 6): no exception, no NaN, no memory growth.

::

    python benchmarks/soak.py                      # 10 000 steps per env, default kwargs
    python benchmarks/soak.py --steps 2000 --env HRC-Handover-v0 --out /tmp/soak.json

Each env (default kwargs: the ``goal`` human on the training episode list, as
``gymnasium.make(ID)`` gives it) is stepped with uniform random actions in [-1, 1]; it resets on
termination or truncation with a seed drawn from the run's generator, so the run is reproducible.
Every observation, reward and the safety report's minimum distance must be finite.

Memory: the warm-up resets once on every episode of the list (which fills the bounded caches of
compiled scenes and worlds) and steps 1000 times; then Python allocations are traced with
``tracemalloc`` (started before the warm-up, so cache evictions cancel out) and the process's
resident set size is read at the start, the middle and the end of the measured steps. RSS also
sees MuJoCo's and torch's C allocations; allocators keep freed pages, so the RSS check is on the
second half. Growth beyond the limits below fails the run (exit status 1). The script prints a
line per env and can write JSON.

The test suite runs a scaled-down version of the same loop
(``tests/test_envs_gym.py::test_random_action_soak_has_no_exception_nan_or_memory_growth``).
"""

from __future__ import annotations

import argparse
import gc
import os
import sys
import time
import tracemalloc

import numpy as np
from machine_info import describe, write_json

ENV_IDS = ("HRC-Handover-v0", "HRC-Avoidance-v0", "HRC-PickHandover-v0")
WARMUP_STEPS = 1000  # after one reset on every episode of the list
TRACED_GROWTH_LIMIT = 1_000_000  # bytes of Python allocations after the warm-up
RSS_GROWTH_LIMIT = 20 * 2**20  # bytes of resident memory over the second half of the run


def resident_bytes() -> int:
    """The process's resident set size (Linux ``/proc/self/statm``)."""
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE")


def soak(env_id: str, steps: int, seed: int = 0) -> dict:
    """Step ``env_id`` ``steps`` times with random actions; return what was measured."""
    import gymnasium as gym

    import hrc_envs  # noqa: F401  (registers the ids)

    env = gym.make(env_id)
    rng = np.random.default_rng(seed)
    episodes = resets = nonfinite = 0
    successes = 0

    def run(n: int) -> None:
        nonlocal episodes, resets, nonfinite, successes
        for _ in range(n):
            obs, reward, terminated, truncated, info = env.step(
                rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)
            )
            finite = (
                np.all(np.isfinite(obs))
                and np.isfinite(reward)
                and np.isfinite(info["safety"].min_distance)
            )
            nonfinite += not finite
            if terminated or truncated:
                episodes += 1
                successes += bool(info.get("is_success", False))
                env.reset(seed=int(rng.integers(2**31)))
                resets += 1

    # Warm-up: one reset on every episode fills the bounded caches (compiled scenes, worlds per
    # layout and participant), then a few steps; growth after that would be a leak.
    # tracemalloc starts first: objects the caches evict later must have been traced too, or
    # their replacements would look like growth.
    tracemalloc.start()
    for index in range(len(env.unwrapped.episodes)):
        env.reset(seed=index, options={"episode": index})
    env.reset(seed=int(rng.integers(2**31)))
    warmup = min(WARMUP_STEPS, steps)
    run(warmup)
    gc.collect()
    traced_before = tracemalloc.get_traced_memory()[0]
    rss_before = resident_bytes()
    start = time.perf_counter()
    measured = steps - warmup
    run(measured // 2)
    rss_middle = resident_bytes()
    run(measured - measured // 2)
    elapsed = time.perf_counter() - start
    gc.collect()
    traced_growth = tracemalloc.get_traced_memory()[0] - traced_before
    tracemalloc.stop()
    rss_end = resident_bytes()
    rss_growth = rss_end - rss_middle
    env.close()
    ok = nonfinite == 0 and traced_growth < TRACED_GROWTH_LIMIT and rss_growth < RSS_GROWTH_LIMIT
    return {
        "env": env_id,
        "steps": steps,
        "episodes_ended": episodes,
        "successes": successes,
        "nonfinite_steps": nonfinite,
        "traced_growth_bytes": int(traced_growth),
        "rss_growth_first_half_bytes": int(rss_middle - rss_before),
        "rss_growth_bytes": int(rss_growth),
        "rss_bytes": rss_end,
        "steps_per_s_traced": (steps - warmup) / elapsed if elapsed > 0 else float("nan"),
        "ok": bool(ok),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=10_000, help="steps per env")
    parser.add_argument("--env", nargs="+", default=list(ENV_IDS), help="env ids")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="write the results as JSON here")
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error(f"--steps must be >= 1, got {args.steps}")
    machine = describe()
    rows = []
    for env_id in args.env:
        try:
            row = soak(env_id, args.steps, args.seed)
        except Exception as error:  # report, do not hide: the soak's purpose is to find these
            row = {"env": env_id, "steps": args.steps, "ok": False, "error": repr(error)}
        rows.append(row)
        if "error" in row:
            print(f"{env_id}: FAILED with {row['error']}")
        else:
            print(
                f"{env_id}: {row['steps']} steps, {row['episodes_ended']} episodes, "
                f"{row['nonfinite_steps']} non-finite steps, traced growth "
                f"{row['traced_growth_bytes'] / 1e3:.1f} kB, RSS growth "
                f"{row['rss_growth_first_half_bytes'] / 2**20:.1f} MiB then "
                f"{row['rss_growth_bytes'] / 2**20:.1f} MiB, "
                f"{row['steps_per_s_traced']:.0f} steps/s (under tracemalloc) -> "
                f"{'ok' if row['ok'] else 'FAILED'}"
            )
    if args.out:
        record = {
            "command": " ".join(["python", "benchmarks/soak.py", *sys.argv[1:]])
            if argv is None
            else " ".join(["python", "benchmarks/soak.py", *argv]),
            "machine": {**machine, "load_average_at_end": list(os.getloadavg())},
            "limits": {
                "warmup_steps": WARMUP_STEPS,
                "traced_growth_bytes": TRACED_GROWTH_LIMIT,
                "rss_growth_bytes": RSS_GROWTH_LIMIT,
            },
            "results": rows,
        }
        write_json(args.out, record)
        print(f"wrote {args.out}")
    return 0 if all(row["ok"] for row in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
