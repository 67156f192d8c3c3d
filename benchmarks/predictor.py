"""Speed of the motion predictor's rollout against the machine's limit for it (issue 4).

Two ratios, each measured in the same run on the same machine:

1. **Latency**: a 40-frame PVRED rollout of one history (``model.rollout(history [1, 20, 66], 40)``
   under ``torch.inference_mode``, 66-vectors in and out) against the bare matrix products that
   rollout needs, run back to back with the same shapes: the encoder's input projection (one GEMM
   over the observed frames), then per encoder step and layer the recurrent GEMV, and per decoder
   step the input GEMV and one fused GEMV per layer (next layer's input or the output layer,
   stacked on the recurrent weights). Each GEMV of the reference is the fastest of several ways
   to compute it measured here (``torch.addmm`` on the transposed view or on contiguous transposed
   weights, ``torch.mm`` with the bias as an extra input row, ``torch.addmv``, NumPy's OpenBLAS
   ``dot``), so the reference is the machine's best and not just the rollout's own calls.
   Target: at most 2x.
2. **Throughput**: 100 histories in one batch against one history at a time. Target: at least 20x.

Also timed: a rollout with controls and the backward pass w.r.t. them (``ctrl+grad``), with the
weights requiring grad and frozen (the planner freezes them, so the second is the planner's cost).

Timings interleave the candidates (A B A B ...) so that load from other processes hits all of them
alike, and use the fastest of many calls (the least disturbed one, as ``timeit`` advises); medians
are in the JSON file too. With one torch thread the clock is the thread's CPU time
(``time.thread_time``), which other processes on a shared machine do not inflate; with more threads
it is wall time (``--clock`` overrides). Run ``python benchmarks/predictor.py`` (``--help`` for
options), or import this module and call :func:`run`; it prints a table, the GEMV candidates, a
per-operator profile of the single-history rollout, and writes ``--out`` (default
``benchmarks/results/predictor.json``).

JSON keys: ``command``; ``machine`` (cpu, cores, torch_threads, torch, python, platform, blas,
``load_average_at_start`` / ``_at_end``); ``horizon``, ``history``, ``batch``; ``targets``
(``latency_ratio_max``, ``throughput_ratio_min``); ``clocks`` (per thread count); ``elementwise_op_us``
(one small ``torch.add``); ``results``: one entry per size and thread count with ``threads``,
``clock``, ``hidden``, ``layers``, ``parameters``, ``ms`` and ``ms_median`` (``rollout_1``,
``rollout6d_1``, ``gemv_1``, ``rollout_100``, ``gemm_100``, ``controlled_grad_1``,
``controlled_grad_frozen_1``), ``latency_ratio`` (rollout_1 / gemv_1), ``latency_ratio_6d``,
``throughput_ratio`` (100 rollout_1 / rollout_100), ``throughput_limit`` (100 gemv_1 / gemm_100),
``gemv_gflop_per_rollout``, ``gemv_gflops``, ``gemv_candidates_us`` (per batch, per product shape:
microseconds of each candidate and the ``best``), ``op_counts`` (aten calls of one rollout by
kind), ``overhead_us_per_other_op``, ``profile`` (text).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before NumPy loads (see run)

import argparse
import copy
import json
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from machine_info import describe

from hrc_envs.predict import build_predictor
from hrc_envs.predict.recurrent import RecurrentPredictor

ROOT = Path(__file__).resolve().parents[1]
HORIZON = 40
HISTORY = 20
BATCH = 100


def machine(threads: int) -> dict[str, Any]:
    """What the numbers were measured on."""
    blas = [
        line.strip()
        for line in torch.__config__.show().splitlines()
        if "BLAS_INFO" in line or "LAPACK_INFO" in line or "CPU capability" in line
    ]
    return describe(torch_threads=threads, blas=blas)


def _gemv_candidates(batch: int, k: int, n: int) -> dict[str, Callable[[], Any]]:
    """Ways to compute ``y [batch, n] = x [batch, k] W^T + b`` on this machine, each into a
    preallocated output: the fastest is the reference for that shape."""
    g = torch.Generator().manual_seed(k * 1000 + n)
    w = torch.randn(n, k, generator=g)
    b = torch.randn(n, generator=g)
    x = torch.randn(batch, k, generator=g)
    x_aug = torch.cat((x, torch.ones(batch, 1)), 1)
    w_t = w.t().contiguous()
    w_aug = torch.cat((w_t, b[None]), 0).contiguous()
    out = torch.empty(batch, n)
    view_t = w.t()
    xn, wn, outn = x_aug.numpy(), w_aug.numpy(), out.numpy()
    cands: dict[str, Callable[[], Any]] = {
        "torch.addmm(b, x, W.t() view)": lambda: torch.addmm(b, x, view_t, out=out),
        "torch.addmm(b, x, W^T contiguous)": lambda: torch.addmm(b, x, w_t, out=out),
        "torch.mm([x, 1], [W^T; b] contiguous)": lambda: torch.mm(x_aug, w_aug, out=out),
        "numpy.dot([x, 1], [W^T; b]) (OpenBLAS)": lambda: np.dot(xn, wn, out=outn),
    }
    if batch == 1:
        xv, ov = x[0], out[0]
        cands["torch.addmv(b, W, x)"] = lambda: torch.addmv(b, w, xv, out=ov)
    return cands


def gemv_reference(
    model: RecurrentPredictor, batch: int, steps: int, repeats: int = 200
) -> tuple[Callable[[], None], dict[str, dict[str, float]]]:
    """The matrix products of ``model.rollout`` for ``batch`` histories, and nothing else, each
    by the fastest of :func:`_gemv_candidates` for its shape (measured here, interleaved).

    The products: the encoder's input GEMM over ``steps`` frames (``F.linear``, as the
    rollout), per encoder step and layer the recurrent product (the fused one below the top),
    per decoder step the input product and the fused product of every layer (next layer's input
    gates or the output layer, stacked on the recurrent weights).

    Returns:
        The reference callable, and per shape ``"BxKxN"`` the microseconds of every candidate.
    """
    cfg = model.config
    h_size, layers, three = cfg.hidden, cfg.layers, 3 * cfg.hidden
    rows = model._rows
    shapes = {("dec_in", model.input_dim, three)}
    shapes |= {(f"fused_{i}", h_size, r + three) for i, r in enumerate(rows)}
    shapes.add(("rec_top", h_size, three))
    chosen: dict[str, Callable[[], Any]] = {}
    report: dict[str, dict[str, float]] = {}
    for name, k, n in sorted(shapes):
        cands = _gemv_candidates(batch, k, n)
        fast, _ = interleaved(cands, max(20, repeats // 4), warmup=20)
        best = min(fast, key=fast.get)  # type: ignore[arg-type]
        chosen[name] = cands[best]
        report[f"{name} {batch}x{k}x{n}"] = {c: 1e6 * t for c, t in fast.items()} | {"best": best}  # type: ignore[dict-item]
    w = model._weights()
    inputs = torch.randn(batch, steps, model.input_dim)
    dec_in, rec_top = chosen["dec_in"], chosen["rec_top"]
    fused = [chosen[f"fused_{i}"] for i in range(layers)]

    def run() -> None:
        F.linear(inputs, w.w_ih[0], w.b_ih[0])
        for _ in range(steps):
            for layer in range(layers - 1):
                fused[layer]()
            rec_top()
        for _ in range(HORIZON):
            dec_in()
            for layer in range(layers):
                fused[layer]()

    return run, report


def flops(model: RecurrentPredictor, steps: int) -> float:
    """Multiply-adds x 2 of one history's rollout (the GEMV work)."""
    cfg = model.config
    h, three = cfg.hidden, 3 * cfg.hidden
    enc = steps * model.input_dim * three + steps * (
        (cfg.layers - 1) * (three + three) * h + three * h
    )
    dec = HORIZON * (model.input_dim * three + sum((r + three) * h for r in model._rows))
    return 2.0 * (enc + dec)


CLOCKS: dict[str, Callable[[], float]] = {"cpu": time.thread_time, "wall": time.perf_counter}
_clock: Callable[[], float] = time.perf_counter


def interleaved(
    candidates: dict[str, Callable[[], Any]], repeats: int, warmup: int = 5
) -> tuple[dict[str, float], dict[str, float]]:
    """Fastest and median seconds per call of each candidate, calls interleaved round-robin."""
    for fn in candidates.values():
        for _ in range(warmup):
            fn()
    times: dict[str, list[float]] = {k: [] for k in candidates}
    clock = _clock
    for _ in range(repeats):
        for name, fn in candidates.items():
            t0 = clock()
            fn()
            times[name].append(clock() - t0)
    return (
        {k: min(v) for k, v in times.items()},
        {k: statistics.median(v) for k, v in times.items()},
    )


def op_counts(model: RecurrentPredictor, history: torch.Tensor) -> dict[str, int]:
    """aten calls of one single-history rollout by kind (from torch.profiler; deterministic)."""
    from torch.profiler import ProfilerActivity, profile

    with torch.inference_mode():
        model.rollout(history, HORIZON)
        with profile(activities=[ProfilerActivity.CPU]) as prof:
            model.rollout(history, HORIZON)
    views = {
        "aten::as_strided", "aten::select", "aten::slice", "aten::expand", "aten::view",
        "aten::unbind", "aten::narrow", "aten::unsqueeze", "aten::t", "aten::transpose",
        "aten::alias", "aten::reshape", "aten::flatten", "aten::unflatten", "aten::resolve_conj",
        "aten::resolve_neg", "aten::numpy_T", "aten::_unsafe_view", "aten::split",
        "aten::chunk",
    }  # fmt: skip
    counts = {"gemm": 0, "view": 0, "compute": 0}
    top: dict[str, int] = {}
    for e in prof.key_averages():
        kind = (
            "gemm" if e.key in ("aten::addmm", "aten::mm") else "view" if e.key in views else None
        )
        if e.key in ("aten::linear", "aten::matmul"):  # wrappers around a counted mm/addmm
            continue
        if kind is None:
            kind = "compute"
            top[e.key] = e.count
        counts[kind] += e.count
    counts["top_compute"] = dict(sorted(top.items(), key=lambda kv: -kv[1])[:8])  # type: ignore[assignment]
    return counts


def elementwise_us(repeats: int = 2000) -> float:
    """Time of one small element-wise op (``torch.add(a, b, out=c)`` on 384 floats), microseconds."""
    a, b, c = torch.randn(1, 384), torch.randn(1, 384), torch.empty(1, 384)
    fast, _ = interleaved({"add": lambda: torch.add(a, b, out=c)}, repeats, warmup=50)
    return 1e6 * fast["add"]


def profile_rollout(model: RecurrentPredictor, history: torch.Tensor, rows: int = 12) -> str:
    """Per-operator self time of single-history rollouts (torch.profiler, wall clock), as a table.

    The profiler's own overhead (about 1 us per op) and, on a shared machine, other processes
    inflate these times; the op counts are exact.
    """
    from torch.profiler import ProfilerActivity, profile

    calls = 20
    with torch.inference_mode():
        for _ in range(5):
            model.rollout(history, HORIZON)
        with profile(activities=[ProfilerActivity.CPU]) as prof:
            for _ in range(calls):
                model.rollout(history, HORIZON)
    events = sorted(prof.key_averages(), key=lambda e: -e.self_cpu_time_total)
    total = sum(e.self_cpu_time_total for e in events)
    lines = [
        f"{'op':<24} {'calls/rollout':>13} {'us/call':>8} {'share':>6}",
    ]
    for e in events[:rows]:
        lines.append(
            f"{e.key:<24} {e.count / calls:>13.0f} {e.self_cpu_time_total / e.count:>8.2f} "
            f"{100 * e.self_cpu_time_total / total:>5.1f}%"
        )
    return "\n".join(lines)


def bench(hidden: int, layers: int, repeats: int, seed: int = 0) -> dict[str, Any]:
    """Every measurement for one model size."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        model = build_predictor("pvred", hidden=hidden, layers=layers).eval()
    assert isinstance(model, RecurrentPredictor)
    g = torch.Generator().manual_seed(seed)
    one = 0.1 * torch.randn(1, HISTORY, 66, generator=g)
    many = 0.1 * torch.randn(BATCH, HISTORY, 66, generator=g)
    steps = HISTORY - 2  # PVRED's encoder reads frames 1..k-2 (velocities need two frames)
    ref_one, cand_one = gemv_reference(model, 1, steps, repeats)
    ref_many, cand_many = gemv_reference(model, BATCH, steps, repeats)
    with torch.inference_mode():
        t, med = interleaved(
            {
                "rollout_1": lambda: model.rollout(one, HORIZON),
                "rollout6d_1": lambda: model.rollout_6d(one, HORIZON),
                "gemv_1": ref_one,
            },
            repeats,
        )
        fast, median = interleaved(
            {
                f"rollout_{BATCH}": lambda: model.rollout(many, HORIZON),
                f"gemm_{BATCH}": ref_many,
            },
            max(5, repeats // 5),
        )
        t.update(fast)
        med.update(median)
    # the planner's path: controls given, autograd on (forward + backward w.r.t. the controls)
    u = torch.zeros(1, HORIZON, model.controls_dim, requires_grad=True)

    def controlled() -> None:
        model.rollout(one, HORIZON, u).sum().backward()

    frozen = copy.deepcopy(model).requires_grad_(False)  # as the planner holds it

    def controlled_frozen() -> None:
        frozen.rollout(one, HORIZON, u).sum().backward()

    fast, median = interleaved(
        {"controlled_grad_1": controlled, "controlled_grad_frozen_1": controlled_frozen},
        max(5, repeats // 5),
    )
    t.update(fast)
    med.update(median)
    counts = op_counts(model, one)
    # GEMVs the kernel hands to NumPy's BLAS (one history on the CPU) are invisible to the torch
    # profiler: one per encoder step and layer, one input and one per layer per decoder step
    kernel = model._kernels.get((1, one.dtype, one.device))
    if kernel is not None and kernel.mm is np.dot:
        counts["gemm_numpy"] = steps * layers + HORIZON * (1 + layers)
        counts["gemm"] += counts["gemm_numpy"]
    others = counts["view"] + counts["compute"]
    return {
        "op_counts": counts,
        # the rollout's time beyond its GEMVs, spread over its other aten calls
        "overhead_us_per_other_op": 1e6 * (t["rollout_1"] - t["gemv_1"]) / others,
        "hidden": hidden,
        "layers": layers,
        "parameters": sum(p.numel() for p in model.parameters()),
        "gemv_gflop_per_rollout": flops(model, steps) / 1e9,
        "ms": {k: 1e3 * v for k, v in t.items()},
        "ms_median": {k: 1e3 * v for k, v in med.items()},
        "latency_ratio": t["rollout_1"] / t["gemv_1"],
        "latency_ratio_6d": t["rollout6d_1"] / t["gemv_1"],
        "throughput_ratio": BATCH * t["rollout_1"] / t[f"rollout_{BATCH}"],
        # what the matrix products alone allow: batch-100 GEMMs against batch-1 GEMVs
        "throughput_limit": BATCH * t["gemv_1"] / t[f"gemm_{BATCH}"],
        "gemv_gflops": flops(model, steps) / t["gemv_1"] / 1e9,
        "gemv_candidates_us": {"1": cand_one, str(BATCH): cand_many},
        "profile": profile_rollout(model, one),
    }


def table(results: list[dict[str, Any]]) -> str:
    head = (
        f"{'model':<16} {'rollout 1':>10} {'GEMVs 1':>8} {'ratio':>6} {'net only':>9} "
        f"{'rollout 100':>12} {'GEMMs 100':>10} {'throughput':>11} {'GEMM limit':>11} "
        f"{'ctrl+grad 1':>12} {'frozen':>8}"
    )
    lines = [
        head,
        f"{'':<16} {'ms':>10} {'ms':>8} {'<=2x':>6} {'ratio':>9} {'ms':>12} {'ms':>10} "
        f"{'>=20x':>11} {'':>11} {'ms':>12} {'ms':>8}",
    ]
    for r in results:
        ms = r["ms"]
        lines.append(
            f"{'h' + str(r['hidden']) + ' l' + str(r['layers']) + ' t' + str(r['threads']):<16} "
            f"{ms['rollout_1']:>10.3f} "
            f"{ms['gemv_1']:>8.3f} {r['latency_ratio']:>5.2f}x {r['latency_ratio_6d']:>8.2f}x "
            f"{ms[f'rollout_{BATCH}']:>12.3f} {ms[f'gemm_{BATCH}']:>10.3f} "
            f"{r['throughput_ratio']:>10.1f}x {r['throughput_limit']:>10.1f}x "
            f"{ms['controlled_grad_1']:>12.3f} {ms['controlled_grad_frozen_1']:>8.3f}"
        )
    return "\n".join(lines)


def run(
    sizes: Sequence[str] = ("128x1", "256x2"),
    *,
    threads: Sequence[int] = (1,),
    repeats: int = 200,
    clock: str | None = None,
    command: str | None = None,
) -> dict[str, Any]:
    """Every measurement for every size and thread count; returns the JSON payload (module doc).

    ``sizes``: ``"HIDDENxLAYERS"`` strings; ``clock``: ``cpu``, ``wall`` or None (cpu for one
    thread, wall otherwise). NumPy's BLAS (a GEMV candidate) runs with ``OPENBLAS_NUM_THREADS``,
    which this module sets to 1 when it is imported before NumPy (run it as a script, or import
    it first): with the CPU clock a multi-threaded candidate would be under-counted.
    """
    global _clock
    if clock is not None and clock not in CLOCKS:
        raise ValueError(f"clock must be one of {', '.join(CLOCKS)} or None, got {clock!r}")
    info = machine(threads[0])
    info["torch_threads"] = list(threads)
    results = []
    clocks: dict[int, str] = {}
    saved = torch.get_num_threads()
    try:
        for n in threads:
            torch.set_num_threads(n)
            clocks[n] = clock or ("cpu" if n == 1 else "wall")
            _clock = CLOCKS[clocks[n]]
            for size in sizes:
                hidden, layers = (int(v) for v in size.lower().split("x"))
                results.append({"threads": n, "clock": clocks[n], **bench(hidden, layers, repeats)})
    finally:
        torch.set_num_threads(saved)
    info["load_average_at_end"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    return {
        "command": command or "python benchmarks/predictor.py",
        "machine": info,
        "horizon": HORIZON,
        "history": HISTORY,
        "batch": BATCH,
        "targets": {"latency_ratio_max": 2.0, "throughput_ratio_min": 20.0},
        "clocks": {str(k): v for k, v in clocks.items()},
        "elementwise_op_us": elementwise_us(),
        "results": results,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--sizes",
        nargs="+",
        default=["128x1", "256x2"],
        help="model sizes HIDDENxLAYERS (default: the shipped 128x1 and a larger 256x2)",
    )
    parser.add_argument(
        "--threads",
        type=int,
        nargs="+",
        default=[1],
        help="torch thread counts (default: 1; add 2 on an otherwise idle machine)",
    )
    parser.add_argument("--repeats", type=int, default=200, help="timed calls per candidate")
    parser.add_argument(
        "--out", type=Path, default=ROOT / "benchmarks" / "results" / "predictor.json"
    )
    parser.add_argument("--no-profile", action="store_true", help="do not print the profiles")
    parser.add_argument(
        "--clock",
        choices=tuple(CLOCKS),
        default=None,
        help="cpu: the thread's CPU time; wall: elapsed time (default: cpu for 1 thread, else wall)",
    )
    args = parser.parse_args(argv)
    command = "python benchmarks/predictor.py " + " ".join(sys.argv[1:] if argv is None else argv)
    payload = run(
        args.sizes,
        threads=args.threads,
        repeats=args.repeats,
        clock=args.clock,
        command=command.strip(),
    )
    info, results = payload["machine"], payload["results"]
    print(
        f"{info['cpu']}, {info['cores']} cores, torch {info['torch']}; load average "
        f"{info['load_average_at_start']} -> {info['load_average_at_end']} (other processes "
        "share the cores)"
    )
    print(table(results))
    print(
        "ratio: rollout of one history (66-vectors in and out) / its GEMVs back to back, each "
        "by the fastest way measured here; net only: rollout_6d (no 66 <-> 129 conversion) / "
        "GEMVs;\nthroughput: 100 x time(1) / time(100); GEMM limit: the same for the bare "
        "products, 100 x GEMVs 1 / GEMMs 100;\nctrl+grad: rollout with controls + backward "
        "w.r.t. them, weights requiring grad / frozen (the planner's path); t: threads; clocks: "
        f"{payload['clocks']}."
    )
    print(
        "\none small element-wise op (torch.add, 384 floats, out=): "
        f"{payload['elementwise_op_us']:.2f} us"
    )
    for r in results:
        c = r["op_counts"]
        print(
            f"h{r['hidden']} l{r['layers']}: one rollout = {c['gemm']} GEMV calls + "
            f"{c['compute']} other compute calls + {c['view']} view calls; the time beyond the "
            f"GEMVs is {r['overhead_us_per_other_op']:.2f} us per non-GEMV call "
            f"(most called: {c['top_compute']})"
        )
        for shape, cands in r["gemv_candidates_us"]["1"].items():
            best = cands["best"]
            others = ", ".join(f"{k} {v:.1f}" for k, v in cands.items() if k != "best")
            print(f"  GEMV {shape}: fastest {best!r} ({others} us)")
    if not args.no_profile:
        for r in results:
            print(
                f"\nprofile, hidden {r['hidden']}, layers {r['layers']}, {r['threads']} "
                f"thread(s):\n{r['profile']}"
            )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(payload, indent=2) + "\n")
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
