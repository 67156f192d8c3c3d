"""The benchmark suite: every figure a ratio against a reference measured in the same run.

::

    python benchmarks/run.py            # full run, writes benchmarks/results/run.json
    python benchmarks/run.py --quick    # a short version (fewer steps, sizes 1/4/16)

1. Env steps per second, single ``HRC-Handover-v0`` (default ``goal`` human, random actions)
   against gymnasium's ``Humanoid-v5`` with random actions, in this process, in interleaved
   blocks (fastest block of each); target: ours >= 0.5 x Humanoid-v5. This is
   ``benchmarks/envs.py``'s ``run()`` (the environments' own benchmark).
2. The native vector env (:class:`hrc_envs.envs.vector.HRCVectorEnv`, one batched predictor call
   per step: :class:`~hrc_envs.predict.recurrent.BatchInferenceStepper` over all sub-envs) at 1,
   4, 16, 64 sub-envs: env steps per second (sub-envs x vector steps / s) and the ratio to one
   single env; target: 16 sub-envs >= 5 x one env. The share of each vector step spent in the
   batched predictor call is reported, and the time per sub-env step outside it, which is what
   bounds the speed-up on one core: everything else (MuJoCo physics, safety queries,
   observations, infos) is per sub-env and costs what it costs in the single env.
3. Peak memory per sub-env: resident-set growth of building, resetting and stepping the 16-env
   vector env, divided by 16, and the Python-allocation peak (tracemalloc) per sub-env.
4. Predictor and planner figures: ``benchmarks/predictor.py --out`` and ``benchmarks/planner.py``
   are run as subprocesses and their results included.

Times are this thread's CPU time by default (``--clock wall`` for elapsed time): everything
measured runs on one thread (torch set to 1), and on a shared machine CPU time is not inflated by
other processes. The machine (CPU, cores, versions) and the load average at start and end go into
the JSON; only ratios measured in the same run are comparable across runs.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path
from typing import Any

import envs as env_benchmark
import numpy as np
from machine_info import describe, write_json

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
ENV_ID = "HRC-Handover-v0"
REFERENCE_ID = "Humanoid-v5"
SINGLE_TARGET = 0.5
VECTOR_TARGET = 5.0


def machine() -> dict[str, Any]:
    """What the numbers were measured on."""
    import torch

    return describe(torch_threads=torch.get_num_threads())


def rss_mb() -> float:
    """Resident set size of this process (MB), from /proc."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


CLOCK = time.thread_time
"""This thread's CPU time: other processes on a shared machine do not inflate it (MuJoCo and the
one-thread predictor run on this thread). ``--clock wall`` switches to elapsed time."""


def single_env(steps: int, rounds: int) -> dict[str, Any]:
    """Our single env against Humanoid-v5: ``benchmarks/envs.py``'s ``run()`` (interleaved blocks,
    fastest block of each, the clock of this run)."""
    payload = env_benchmark.run(
        (ENV_ID,),
        steps=steps,
        repeats=rounds,
        clock="wall" if CLOCK is time.perf_counter else "cpu",
    )
    ours = payload["results"][ENV_ID]
    reference_id = payload["settings"]["reference"]
    ref = payload["results"][reference_id]
    return {
        "env_id": ENV_ID,
        "steps_per_s": ours["steps_per_s"],
        "reference_id": reference_id,
        "reference_steps_per_s": ref["steps_per_s"],
        "ratio": ours["ratio"],
        "ratio_median": ours.get("ratio_median"),
        "target_ratio": SINGLE_TARGET,
        "source": "benchmarks/envs.py run()",
    }


def vector_scaling(sizes: list[int], steps: int, single_rate: float) -> list[dict[str, Any]]:
    """Env steps per second of the native vector env at each size, and the predictor's share."""
    from hrc_envs.envs.vector import HRCVectorEnv

    rows = []
    for n in sizes:
        vec = HRCVectorEnv(ENV_ID, n)
        # Every sub-env builds one MuJoCo world per chair layout and participant on first use:
        # visit each episode once before timing, as benchmarks/envs.py does for the single env
        # (whose rate is the reference), so the timed steps compare like with like.
        for env in vec.envs:
            for i in range(len(env.episodes)):
                env.reset(options={"episode": i})
        vec.reset(seed=0)
        rng = np.random.default_rng(n)
        actions = rng.uniform(-1, 1, (steps + 45, n, 8))
        for t in range(45):  # warm-up steps
            vec.step_list(actions[t])
        predictor_time, reset_time = [0.0], [0.0]
        inner, inner_reset = vec._step_humans, vec._reset_one

        def timed(stepping: list[int], inner: Any = inner, acc: list = predictor_time) -> None:
            started = CLOCK()
            inner(stepping)
            acc[0] += CLOCK() - started

        def timed_reset(*args: Any, inner: Any = inner_reset, acc: list = reset_time) -> Any:
            started = CLOCK()
            out = inner(*args)
            acc[0] += CLOCK() - started
            return out

        vec._step_humans = timed  # type: ignore[method-assign]
        vec._reset_one = timed_reset  # type: ignore[method-assign]
        start = CLOCK()
        for t in range(steps):
            vec.step_list(actions[45 + t])
        wall = CLOCK() - start
        rate = n * steps / wall
        rows.append(
            {
                "num_envs": n,
                "env_steps_per_s": rate,
                "vector_steps_per_s": steps / wall,
                "ratio_to_single_env": rate / single_rate,
                "predictor_share": predictor_time[0] / wall,
                # sub-env resets (worlds built before timing; the human's row is re-encoded at
                # the next predictor call)
                "reset_share": reset_time[0] / wall,
                "ms_per_sub_env_step_outside_predictor": (wall - predictor_time[0])
                / (n * steps)
                * 1e3,
            }
        )
        vec.close()
        del vec
        gc.collect()
    return rows


def memory_per_sub_env(n: int, steps: int) -> dict[str, Any]:
    """RSS growth and tracemalloc peak of an ``n``-env vector env, per sub-env."""
    from hrc_envs.envs.vector import HRCVectorEnv

    gc.collect()
    before = rss_mb()
    tracemalloc.start()
    vec = HRCVectorEnv(ENV_ID, n)
    vec.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(steps):
        vec.step_list(rng.uniform(-1, 1, (n, 8)))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    after = rss_mb()
    vec.close()
    return {
        "num_envs": n,
        "rss_growth_mb_per_sub_env": (after - before) / n,
        "python_peak_mb_per_sub_env": peak / 2**20 / n,
        "rss_before_mb": before,
        "rss_after_mb": after,
    }


def sub_benchmark(script: str, args: list[str], out: Path | None) -> dict[str, Any]:
    """Run ``benchmarks/<script>`` and read its JSON (``--out``) or keep its printed lines."""
    command = [sys.executable, str(ROOT / "benchmarks" / script), *args]
    if out is not None:
        command += ["--out", str(out)]
    started = time.perf_counter()
    proc = subprocess.run(command, capture_output=True, text=True, cwd=ROOT)
    shown = [*command[2:]]
    if out is not None:
        shown[-1] = f"<scratch>/{out.name}"
    entry: dict[str, Any] = {
        "command": " ".join(["python", f"benchmarks/{script}", *shown]),
        "returncode": proc.returncode,
        "wall_s": round(time.perf_counter() - started, 1),
    }
    if out is not None and out.is_file() and proc.returncode == 0:
        entry["results"] = json.loads(out.read_text())
    else:
        entry["output_tail"] = (proc.stdout + proc.stderr).strip().splitlines()[-25:]
    return entry


def _has_option(script: str, option: str) -> bool:
    text = (ROOT / "benchmarks" / script).read_text()
    return f'"{option}"' in text


def _sub_lines(result: dict[str, Any]) -> list[str]:
    """A few headline figures of the predictor and planner benchmarks (all of them in the JSON)."""
    lines = []
    for name in ("predictor", "planner"):
        entry = result.get(name)
        if entry is None:
            continue
        lines.append(f"{name}: `{entry.get('command')}` (exit status {entry.get('returncode')})")
        got = entry.get("results")
        if not got:
            continue
        try:
            if name == "predictor":
                for row in got["results"]:
                    size = f"{row['hidden']}x{row['layers']}"
                    lines.append(
                        f"{'  predictor ' + size + ': 40-step rollout, batch 1 (ms)':58s} "
                        f"{row['ms']['rollout_1']:12.2f} {row['latency_ratio']:8.2f} "
                        f"{'<= ' + str(got['targets']['latency_ratio_max']):>8s}"
                    )
                    lines.append(
                        f"{'  predictor ' + size + ': rollout, batch 100 (ms; ratio: throughput)':58s} "
                        f"{row['ms']['rollout_100']:12.2f} {row['throughput_ratio']:8.2f} "
                        f"{'>= ' + str(got['targets']['throughput_ratio_min']):>8s}"
                    )
            else:
                it = got["iteration"][0]
                lines.append(
                    f"{'  planner: constraints + Jacobians of one iteration (ms)':58s} "
                    f"{it['ms']:12.1f} {it['ratio']:8.2f} "
                    f"{'<= ' + str(got['targets']['iteration_over_forward_backward']):>8s}"
                )
                for key, target in (
                    ("cold", "cold_median_iterations"),
                    ("warm_continued_shrinking_human_recorded", "warm_median_iterations"),
                ):
                    lines.append(
                        f"{'  planner: ' + key + ' solve, median iterations / ms':58s} "
                        f"{got[key]['median_iterations']:12.0f} {got[key]['median_ms']:8.0f} "
                        f"{'<= ' + str(got['targets'][target]):>8s}"
                    )
        except (KeyError, IndexError, TypeError) as exc:  # another layout of their JSON
            lines.append(f"  (figures not summarised here: {exc!r}; see the JSON)")
    return lines


def table(result: dict[str, Any]) -> str:
    s = result["single_env"]
    lines = [
        f"{'figure':58s} {'value':>12s} {'ratio':>8s} {'target':>8s}",
        f"{ENV_ID + ' single env, env steps/s':58s} {s['steps_per_s']:12.0f} "
        f"{s['ratio']:8.2f} {'>= ' + str(SINGLE_TARGET):>8s}",
        f"{REFERENCE_ID + ' (reference), env steps/s':58s} {s['reference_steps_per_s']:12.0f} "
        f"{1.0:8.2f}",
    ]
    for row in result["vector"]:
        target = f">= {VECTOR_TARGET:g}" if row["num_envs"] == 16 else ""
        lines.append(
            f"{'vector env, ' + str(row['num_envs']) + ' sub-envs, env steps/s':58s} "
            f"{row['env_steps_per_s']:12.0f} {row['ratio_to_single_env']:8.2f} {target:>8s}"
        )
        lines.append(
            f"{'  share in the batched predictor call / ms per sub-env step else':58s} "
            f"{row['predictor_share']:12.0%} {row['ms_per_sub_env_step_outside_predictor']:8.2f}"
        )
        if "reset_share" in row:
            lines.append(
                f"{'  share in sub-env resets (worlds prebuilt)':58s} {row['reset_share']:12.0%}"
            )
    m = result["memory"]
    lines.append(
        f"{'memory per sub-env (RSS growth, ' + str(m['num_envs']) + ' sub-envs), MB':58s} "
        f"{m['rss_growth_mb_per_sub_env']:12.1f}"
    )
    lines.append(
        f"{'memory per sub-env (Python peak, tracemalloc), MB':58s} "
        f"{m['python_peak_mb_per_sub_env']:12.2f}"
    )
    lines.extend(_sub_lines(result))
    load = result["machine"]["load_average_at_start"], result["load_average_at_end"]
    lines.append(f"load average at start / end: {load[0]} / {load[1]}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--quick", action="store_true", help="a short version")
    p.add_argument("--out", type=Path, default=RESULTS / "run.json")
    p.add_argument("--skip-sub", action="store_true", help="skip the predictor/planner scripts")
    p.add_argument(
        "--sizes",
        type=int,
        nargs="+",
        default=None,
        help="vector env sizes (default 1 4 16 64; --quick: 1 4 16)",
    )
    p.add_argument("--clock", choices=("cpu", "wall"), default="cpu", help="timer (default cpu)")
    p.add_argument("--table", type=Path, default=None, help="print the table of a run.json, exit")
    args = p.parse_args(argv)
    if args.table is not None:
        result = json.loads(args.table.read_text())
        print(table(result))
        return result
    global CLOCK
    CLOCK = time.thread_time if args.clock == "cpu" else time.perf_counter
    import torch

    torch.set_num_threads(1)
    result: dict[str, Any] = {
        "command": " ".join(["python", "benchmarks/run.py", *(argv or sys.argv[1:])]),
        "machine": {**machine(), "clock": args.clock},
    }
    steps = 150 if args.quick else 400
    single = single_env(steps, 2 if args.quick else 3)
    result["single_env"] = single
    sizes = args.sizes or ([1, 4, 16] if args.quick else [1, 4, 16, 64])
    if 16 not in sizes:
        p.error("--sizes must include 16 (the target's size)")
    result["vector"] = vector_scaling(sizes, 20 if args.quick else 40, single["steps_per_s"])
    result["memory"] = memory_per_sub_env(16, 10 if args.quick else 45)
    if not args.skip_sub:
        pred_args = ["--no-profile"] + (["--repeats", "30"] if args.quick else [])
        # their JSON goes to a scratch folder (their own committed results stay as they are)
        with tempfile.TemporaryDirectory() as scratch:
            result["predictor"] = sub_benchmark(
                "predictor.py", pred_args, Path(scratch) / "predictor.json"
            )
            plan_args = ["--problems", "1", "--repeats", "3"] if args.quick else []
            plan_out = Path(scratch) / "planner.json"
            if not _has_option("planner.py", "--out"):
                plan_out = None
            result["planner"] = sub_benchmark("planner.py", plan_args, plan_out)
    result["load_average_at_end"] = list(os.getloadavg())
    result["targets"] = {
        "single_env_vs_humanoid": {
            "target": SINGLE_TARGET,
            "measured": single["ratio"],
            "met": single["ratio"] >= SINGLE_TARGET,
        },
        "vector_16_vs_single": {
            "target": VECTOR_TARGET,
            "measured": next(
                r["ratio_to_single_env"] for r in result["vector"] if r["num_envs"] == 16
            ),
        },
    }
    result["targets"]["vector_16_vs_single"]["met"] = (
        result["targets"]["vector_16_vs_single"]["measured"] >= VECTOR_TARGET
    )
    print(table(result))
    write_json(args.out, result)
    print(f"wrote {args.out}")
    return result


if __name__ == "__main__":
    main()
