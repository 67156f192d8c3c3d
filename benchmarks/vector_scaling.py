"""How the native vector env scales with sub-envs and cores (issue 17, item 3).

For each size ``n`` (default 1, 2, 4, 8, 16, 64) the native vector env
(:class:`hrc_envs.envs.vector.HRCVectorEnv`) is built with ``workers = min(n, cores)`` shards
(shard 0 in this process, the others in worker processes; ``--workers`` overrides) and stepped
with seeded random actions, interleaved block by block with one single env
(``gymnasium.make(env_id)``, random actions, reset at episode ends: what ``benchmarks/envs.py``
times) in the same process, so load from other processes hits both alike. The clock is wall time
(the shards run in other processes: CPU time of this thread would not see them). On a shared
machine wall time is only meaningful while nobody else computes, so each block also records the
CPU time the rest of the machine used meanwhile (``/proc/stat`` busy time minus that of this
process and its workers, as a share of the block's wall time x cores): a rate is the fastest of
the ``--repeats`` blocks whose other load stayed under ``--max-other-load`` (default 5 %), or of
all blocks, flagged, if none did; the median is reported next to it.

Printed and written (``--out``):

- per size: ``env_steps_per_s`` (sub-envs x vector steps / s), ``ratio`` (over the single env's
  rate measured alternately with it), ``efficiency_per_core`` (ratio / cores the shards can use,
  ``min(workers, cores)``), medians;
- per size also ``cpu_bound_ratio``: n x the single env's CPU seconds per step over the CPU
  seconds per vector step of the busiest process (this one or a worker, from ``/proc``): what the
  shards would give at most on free cores (blind to time spent waiting), a cross-check of the
  wall-time ratio, and the only figure left when the machine was never calm;
- ``in_process_16``: the same 16 sub-envs with ``workers=1`` (everything on one core, the
  vector env before shards), for comparison;
- ``profile``: where one in-process vector step of 16 sub-envs spends its wall time, split into
  the calls that release the GIL (MuJoCo's ``mj_step``, the batched predictor's torch kernels)
  and the Python that holds it: the ceiling of a thread pool (Amdahl) is printed with it.

Before timing every sub-env is reset once to every episode of its list (each first reset of a
chair layout x participant builds that world, a one-off cost), as ``benchmarks/envs.py`` does.

Run: ``OMP_NUM_THREADS=1 python -u benchmarks/vector_scaling.py [--sizes 1 2 4 8 16 64]
[--repeats 5] [--out benchmarks/results/vector_scaling.json]``.
"""

from __future__ import annotations

import argparse
import collections
import math
import os
import statistics
import sys
import time
from typing import Any

import gymnasium as gym
import numpy as np
from machine_info import describe, write_json

ENV_ID = "HRC-Handover-v0"
TARGET_16 = 1.7


_TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _busy_ticks() -> int:
    """CPU ticks the whole machine has been busy (``/proc/stat``: all but idle and iowait)."""
    with open("/proc/stat") as f:
        fields = [int(x) for x in f.readline().split()[1:]]
    return sum(fields) - fields[3] - fields[4]


def _own_ticks(pids: list[int]) -> int:
    """CPU ticks (user + system) of the given processes."""
    total = 0
    for pid in pids:
        try:
            with open(f"/proc/{pid}/stat") as f:
                parts = f.read().rsplit(")", 1)[1].split()
            total += int(parts[11]) + int(parts[12])
        except (OSError, IndexError, ValueError):
            pass
    return total


class _Load:
    """The share of the machine other processes used during a block."""

    def __init__(self, pids: list[int]) -> None:
        self.pids = pids
        self.other = 0.0

    def __enter__(self) -> _Load:
        self.t0, self.busy0, self.own0 = time.perf_counter(), _busy_ticks(), _own_ticks(self.pids)
        return self

    def __exit__(self, *exc: object) -> None:
        wall = time.perf_counter() - self.t0
        other = (_busy_ticks() - self.busy0) - (_own_ticks(self.pids) - self.own0)
        self.other = max(0.0, other / _TICK / (wall * cores()))


def _pids(vec: Any = None) -> list[int]:
    pids = [os.getpid()]
    for shard in getattr(vec, "_shards", [])[1:]:
        pids.append(shard._process.pid)
    return pids


def _rate(per_step: list[float], others: list[float], limit: float) -> tuple[float, float, int]:
    """(fastest, median) steps/s over the blocks whose other load stayed under ``limit`` (all
    blocks if none did) and how many blocks that was (0: none was undisturbed)."""
    calm = [t for t, o in zip(per_step, others, strict=True) if o <= limit]
    pool = calm or per_step
    return 1 / min(pool), 1 / statistics.median(pool), len(calm)


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


class _Single:
    def __init__(self, env_id: str, seed: int) -> None:
        self.env = gym.make(env_id)
        self.env.action_space.seed(seed)
        episodes = self.env.unwrapped.episodes
        for i in range(len(episodes)):
            self.env.reset(options={"episode": i})
        self.env.reset(seed=seed)
        self.rng = np.random.default_rng(seed)

    def block(self, steps: int) -> float:
        actions = self.rng.uniform(-1, 1, (steps, 8)).astype(np.float32)
        env = self.env
        t0 = time.perf_counter()
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        return time.perf_counter() - t0


def _vector(env_id: str, n: int, workers: int, seed: int) -> Any:
    from hrc_envs.envs.vector import HRCVectorEnv

    vec = HRCVectorEnv(env_id, n, workers=workers)
    count = len(vec.get_attr("episodes")[0])
    for i in range(count):
        vec.call("reset", options={"episode": i})
    vec.reset(seed=seed)
    return vec


def _vector_block(vec: Any, steps: int, rng: np.random.Generator) -> float:
    actions = rng.uniform(-1, 1, (steps, vec.num_envs, 8)).astype(np.float32)
    t0 = time.perf_counter()
    for a in actions:
        vec.step(a)
    return time.perf_counter() - t0


def measure(
    single: _Single, vec: Any, repeats: int, env_steps: int, seed: int, max_other: float
) -> dict[str, Any]:
    """Alternate single-env and vector blocks; rates of the fastest (and median) undisturbed
    blocks."""
    n = vec.num_envs
    vector_steps = max(10, math.ceil(env_steps / n))
    rng = np.random.default_rng(seed + n)
    _vector_block(vec, 5, rng)  # warm-up
    single.block(50)
    single_t, vector_t, single_o, vector_o = [], [], [], []
    single_cpu = 0.0
    process_cpu = np.zeros(len(_pids(vec)))  # this process, then each worker (s)
    for _ in range(repeats):
        c0 = _own_ticks(_pids())
        with _Load(_pids()) as load:
            single_t.append(single.block(env_steps) / env_steps)
        single_o.append(load.other)
        single_cpu += (_own_ticks(_pids()) - c0) / _TICK
        c0s = [_own_ticks([pid]) for pid in _pids(vec)]
        with _Load(_pids(vec)) as load:
            vector_t.append(_vector_block(vec, vector_steps, rng) / (vector_steps * n))
        vector_o.append(load.other)
        process_cpu += [
            (_own_ticks([pid]) - c) / _TICK for pid, c in zip(_pids(vec), c0s, strict=True)
        ]
    # CPU seconds per env step of the single env, and per vector step of each process: on free
    # cores a vector step takes at least its busiest process's CPU time (an upper bound on the
    # speed-up, blind to waiting; a cross-check when the machine was never calm)
    single_cpu_step = single_cpu / (repeats * env_steps)
    busiest = float(process_cpu.max()) / (repeats * vector_steps)
    single_best, single_median, single_calm = _rate(single_t, single_o, max_other)
    best, median, calm = _rate(vector_t, vector_o, max_other)
    usable = min(vec.workers, cores())
    return {
        "num_envs": n,
        "workers": vec.workers,
        "env_steps_per_s": best,
        "env_steps_per_s_median": median,
        "single_env_steps_per_s": single_best,
        "ratio": best / single_best,
        "ratio_median": median / single_median,
        "efficiency_per_core": best / single_best / usable,
        "vector_steps_per_block": vector_steps,
        "undisturbed_blocks": [single_calm, calm],
        "cpu_ms_per_single_env_step": 1e3 * single_cpu_step,
        "cpu_ms_per_vector_step_by_process": (
            1e3 * process_cpu / (repeats * vector_steps)
        ).tolist(),
        "cpu_bound_ratio": n * single_cpu_step / busiest if busiest > 0 else float("nan"),
        "other_load_single": single_o,
        "other_load_vector": vector_o,
    }


def profile_in_process(env_id: str, n: int, steps: int, seed: int) -> dict[str, Any]:
    """Wall-time shares of one in-process vector step (``workers=1``) of ``n`` sub-envs."""
    import mujoco

    from hrc_envs.envs import base, safety
    from hrc_envs.envs.humans import GoalHumanBatch
    from hrc_envs.envs.participant import Participant

    vec = _vector(env_id, n, 1, seed)
    rng = np.random.default_rng(seed)
    _vector_block(vec, 5, rng)
    spent: collections.Counter[str] = collections.Counter()
    patched: list[tuple[Any, str, Any]] = []

    def wrap(owner: Any, name: str, label: str) -> None:
        original = getattr(owner, name)

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                spent[label] += time.perf_counter() - t0

        patched.append((owner, name, original))
        setattr(owner, name, timed)

    wrap(mujoco, "mj_step", "mj_step (releases the GIL)")
    wrap(GoalHumanBatch, "step", "batched predictor (torch, mostly releases the GIL)")
    wrap(Participant, "shape", "participant: shape (Python)")
    wrap(Participant, "predictor_goal", "participant: predictor_goal (Python)")
    wrap(safety.SafetyMonitor, "measure", "safety report (Python + mj_geomDistance)")
    wrap(base.HRCEnv, "_observation", "observation (Python)")
    wrap(base.HRCEnv, "_info", "info, incl. predictor_goal (Python)")
    try:
        elapsed = _vector_block(vec, steps, rng)
    finally:
        for owner, name, original in reversed(patched):
            setattr(owner, name, original)
        vec.close()
    per_step = elapsed / (steps * n)
    shares = {k: v / elapsed for k, v in spent.items()}
    free = shares.get("mj_step (releases the GIL)", 0.0) + shares.get(
        "batched predictor (torch, mostly releases the GIL)", 0.0
    )
    c = cores()
    return {
        "num_envs": n,
        "ms_per_sub_env_step": 1e3 * per_step,
        "shares": shares,
        "gil_free_share": free,
        "thread_pool_ceiling": 1.0 / ((1.0 - free) + free / c),
        "note": (
            "shares of a vector step's wall time (nested: the participant's predictor_goal runs "
            "inside info); the thread-pool ceiling is Amdahl's bound if everything that releases "
            f"the GIL ran on {c} cores and the rest stayed serial"
        ),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default=ENV_ID)
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 2, 4, 8, 16, 64])
    parser.add_argument("--workers", type=int, default=None, help="default: min(n, cores)")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--env-steps", type=int, default=480, help="env steps per timed block")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-in-process", action="store_true", help="skip the workers=1 row")
    parser.add_argument(
        "--max-other-load",
        type=float,
        default=0.05,
        help="blocks during which other processes used more of the machine are not counted",
    )
    parser.add_argument("--no-profile", action="store_true")
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    import torch

    import hrc_envs  # noqa: F401

    torch.set_num_threads(1)
    command = "python benchmarks/vector_scaling.py " + " ".join(
        sys.argv[1:] if argv is None else argv
    )
    info = describe()
    info["clock"] = "wall"
    info["usable_cores"] = cores()
    print(
        f"{info['cpu']}, {info['cores']} cores ({cores()} usable), mujoco {info['mujoco']}, torch "
        f"{info['torch']}; load average at start {info['load_average_at_start']}; clock: wall",
        flush=True,
    )
    single = _Single(args.env, args.seed)
    rows = []
    header = (
        f"{'sub-envs':>8} {'workers':>7} {'steps/s':>9} {'median':>9} {'single':>8} "
        f"{'ratio':>7} {'median':>7} {'eff/core':>8} {'calm':>5} {'cpu bound':>9}"
    )
    print(header, flush=True)

    def show(row: dict[str, Any]) -> None:
        print(
            f"{row['num_envs']:>8} {row['workers']:>7} {row['env_steps_per_s']:>9.0f} "
            f"{row['env_steps_per_s_median']:>9.0f} {row['single_env_steps_per_s']:>8.0f} "
            f"{row['ratio']:>6.2f}x {row['ratio_median']:>6.2f}x "
            f"{row['efficiency_per_core']:>8.2f} "
            f"{min(row['undisturbed_blocks'])}/{len(row['other_load_vector'])} "
            f"{row['cpu_bound_ratio']:>8.2f}x",
            flush=True,
        )

    for n in args.sizes:
        workers = min(n, cores()) if args.workers is None else min(n, args.workers)
        vec = _vector(args.env, n, workers, args.seed)
        try:
            row = measure(single, vec, args.repeats, args.env_steps, args.seed, args.max_other_load)
        finally:
            vec.close()
        rows.append(row)
        show(row)
    in_process = None
    if not args.no_in_process:
        vec = _vector(args.env, 16, 1, args.seed)
        try:
            in_process = measure(
                single, vec, args.repeats, args.env_steps, args.seed, args.max_other_load
            )
        finally:
            vec.close()
        print("in-process (workers=1), for comparison:")
        show(in_process)
    print(
        f"ratio: vector env steps/s over one single env's, fastest of {args.repeats} "
        f"alternating blocks (median: the medians' ratio) among those during which other "
        f"processes used <= {100 * args.max_other_load:.0f} % of the machine (calm: how many "
        f"blocks, fewer of single or vector; 0 = none calm, all counted); eff/core = ratio / "
        f"min(workers, cores); cpu bound: n x the single env's CPU time per step over the busiest "
        f"process's CPU time per vector step (what free cores would allow at most); target: "
        f"16 sub-envs >= {TARGET_16}x"
    )
    profile = None
    if not args.no_profile:
        profile = profile_in_process(args.env, 16, 20, args.seed)
        print(
            f"\nprofile, in-process vector step of 16 sub-envs "
            f"({profile['ms_per_sub_env_step']:.3f} ms per sub-env step):"
        )
        for label, share in sorted(profile["shares"].items(), key=lambda kv: -kv[1]):
            print(f"  {100 * share:5.1f} %  {label}")
        print(
            f"  GIL-free share {100 * profile['gil_free_share']:.0f} %: a thread pool could give "
            f"at most {profile['thread_pool_ceiling']:.2f}x on {cores()} cores (Amdahl); the "
            "shards run the Python in parallel too"
        )
    single.env.close()
    info["load_average_at_end"] = list(os.getloadavg())
    payload = {
        "command": command.strip(),
        "machine": info,
        "settings": {
            "env_id": args.env,
            "repeats": args.repeats,
            "env_steps_per_block": args.env_steps,
            "seed": args.seed,
            "target_ratio_16": TARGET_16,
            "max_other_load": args.max_other_load,
        },
        "results": rows,
        "in_process_16": in_process,
        "profile": profile,
    }
    if args.out:
        write_json(args.out, payload)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
