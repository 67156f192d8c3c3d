"""Speed of the motion predictor's rollout against the machine's limit for it (issue 4).

Two ratios, each measured in the same run on the same machine:

1. **Latency**: a 40-frame PVRED rollout of one history (``model.rollout(history [1, 20, 66], 40)``
   under ``torch.inference_mode``, 66-vectors in and out) against the bare matrix products that
   rollout needs, run back to back with the same shapes: the encoder's input projection (one GEMM
   over the observed frames), then per encoder step and layer the recurrent GEMV, and per decoder
   step the input GEMV and one fused GEMV per layer (next layer's input or the output layer,
   stacked on the recurrent weights). Each product of the reference is the fastest of several
   ways to compute it measured here (``torch.addmm`` on the transposed view or on contiguous
   transposed weights, ``torch.mm`` with the bias as an extra input row, ``torch.addmv``, NumPy's
   OpenBLAS ``dot`` with and without its ``__array_function__`` dispatch; for the encoder's GEMM
   ``F.linear``, ``torch.addmm`` and ``dot``), so the reference is the machine's best and not
   just the rollout's own calls. Target: at most 2x. ``breakdown_1`` splits the rollout into
   checks, preparation, encoder, decoder and conversion.
2. **Throughput**: 100 histories in one batch against one history at a time. Target: at least 20x.
   ``gemm_scaling`` measures what batching can give the matrix products at all on this machine
   (per-row cost of ``[B, H + 1] x [H + 1, 4H]`` for B = 1 ... 1000, and the core's GEMM peak).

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
kind; ``numpy_kernel``: the NumPy kernel's GEMV and other calls), ``breakdown_1`` and
``breakdown_1_median`` (ms of ``checks``, ``prepare``, ``encoder``, ``decoder``, ``convert``),
``profile`` (text, torch operators only); ``gemm_scaling`` (``peak_gflops``, ``rows`` with
``hidden``, ``batch``, ``us_per_row``, ``gflops``, ``speedup``, ``best``; None with
``--no-gemm-scaling``).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before NumPy loads (see run)

import argparse
import copy
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from machine_info import describe, write_json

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


_np_dot: Callable[..., Any] = getattr(np.dot, "_implementation", np.dot)
"""NumPy's dot without the ``__array_function__`` dispatch (as the single-history kernel calls it)."""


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
        "numpy.dot, no __array_function__ dispatch": lambda: _np_dot(xn, wn, outn),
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

    The products: the encoder's input GEMM over ``steps`` frames (the fastest of ``F.linear``,
    ``torch.addmm`` on contiguous transposed weights and NumPy's ``dot``), per encoder step and layer the recurrent product (the fused one below the top),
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
    w_in, b_in = w.w_ih[0].detach(), w.b_ih[0].detach()
    w_in_t = w_in.t().contiguous()
    flat = inputs.reshape(batch * steps, -1)
    enc_out = torch.empty(batch * steps, three)
    flat_n, w_in_tn, enc_out_n = flat.numpy(), w_in_t.numpy(), enc_out.numpy()
    encoder_cands: dict[str, Callable[[], Any]] = {
        "F.linear": lambda: F.linear(inputs, w_in, b_in),
        "torch.addmm(b, x, W^T contiguous)": lambda: torch.addmm(b_in, flat, w_in_t, out=enc_out),
        "numpy.dot(x, W^T) (OpenBLAS), no bias": lambda: _np_dot(flat_n, w_in_tn, enc_out_n),
    }
    fast, _ = interleaved(encoder_cands, max(20, repeats // 4), warmup=10)
    best = min(fast, key=fast.get)  # type: ignore[arg-type]
    encoder = encoder_cands[best]
    report[f"encoder {batch * steps}x{model.input_dim}x{three}"] = {
        c: 1e6 * t for c, t in fast.items()
    } | {"best": best}  # type: ignore[dict-item]
    dec_in, rec_top = chosen["dec_in"], chosen["rec_top"]
    fused = [chosen[f"fused_{i}"] for i in range(layers)]

    def run() -> None:
        encoder()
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


def kernel_calls(model: RecurrentPredictor, history: torch.Tensor) -> dict[str, int]:
    """Calls of the single-history NumPy kernel in one rollout: GEMVs and the rest (ufuncs and
    copies), encoder and decoder (deterministic; history preparation and conversion aside)."""
    with torch.inference_mode():
        model.rollout(history, HORIZON)  # builds the kernel's encoder and tape calls
    kernel = model._numpy_kernel(history.dtype)
    try:
        assert kernel._encoder is not None and kernel._tape is not None
        calls = kernel._encoder[3] + kernel._tape[2]
    finally:
        model._numpy_kernel_done(kernel)
    gemv = sum(fn is _np_dot for fn, _ in calls)
    return {"gemv": gemv, "elementwise": len(calls) - gemv}


def breakdown(
    model: RecurrentPredictor, history: torch.Tensor, repeats: int
) -> tuple[dict[str, float], dict[str, float]]:
    """Fastest and median milliseconds of the single-history rollout's parts, interleaved, each
    as the rollout runs it: checks (``_single_history``: the history's checks and its NumPy
    array), preparation (66 -> 129, heading frame, inputs: ``NumpyKernel.prepare``), encoder
    (its GEMM and GRU steps), decoder (40 steps), conversion (129 -> 66, computed in float64:
    ``NumpyKernel.to_states``)."""
    with torch.inference_mode():
        array = history.detach().numpy()[0]
        kernel = model._numpy_kernel(history.dtype)
        flags = {"heading_relative": model.heading_relative, "velocity_input": model.velocity_input}
        inputs, frame, velocity, heading = kernel.prepare(array, **flags)
        kernel.start(inputs, frame, velocity)
        frames = kernel.run(HORIZON).copy()

        def encoder() -> None:
            kernel.start(inputs, frame, velocity)

        def both() -> None:
            kernel.start(inputs, frame, velocity)
            kernel.run(HORIZON)

        try:
            fast, median = interleaved(
                {
                    "checks": lambda: model._single_history(history),
                    "prepare": lambda: kernel.prepare(array, **flags),
                    "encoder": encoder,
                    "encoder+decoder": both,
                    "convert": lambda: kernel.to_states(frames, heading, frames.dtype),
                },
                repeats,
            )
        finally:
            model._numpy_kernel_done(kernel)
    out = []
    for times in (fast, median):
        ms = {k: 1e3 * v for k, v in times.items()}
        ms["decoder"] = ms.pop("encoder+decoder") - ms["encoder"]
        out.append(ms)
    return out[0], out[1]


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
    # the NumPy kernel's calls (one history on the CPU), invisible to the torch profiler
    numpy_calls = kernel_calls(model, one)
    counts["numpy_kernel"] = numpy_calls  # type: ignore[assignment]
    counts["gemm"] += numpy_calls["gemv"]
    parts, parts_median = breakdown(model, one, repeats)
    return {
        "op_counts": counts,
        # the single-history rollout's parts (ms), and the reference's GEMVs for comparison
        "breakdown_1": parts,
        "breakdown_1_median": parts_median,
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


def gemm_scaling(
    hiddens: Sequence[int] = (128, 256, 512),
    batches: Sequence[int] = (1, 10, 100, 1000),
    peak_size: int = 1024,
) -> dict[str, Any]:
    """How much batching can speed the matrix products up on this machine, measured cleanly.

    For each hidden size H the GRU's largest product shape, ``[B, H + 1] x [H + 1, 4H]``
    (bias row included), at each batch B: the fastest of NumPy's OpenBLAS ``dot`` (without
    the ``__array_function__`` dispatch) and ``torch.mm`` / ``torch.addmm`` (MKL) into
    preallocated outputs, as microseconds per row and GFLOP/s; ``speedup`` is the batch-1 time
    per row over this batch's (what batching ``B`` histories can gain at most). ``peak_gflops``:
    a ``peak_size``-cubed float32 ``torch.mm``, the core's practical FMA peak; the best possible
    batching speedup is about ``peak_gflops`` over the batch-1 GFLOP/s.
    """
    rows: list[dict[str, Any]] = []
    g = torch.Generator().manual_seed(0)
    for h in hiddens:
        k, n = h + 1, 4 * h
        w = torch.randn(k, n, generator=g)
        w_n = w.numpy()
        b = torch.randn(n, generator=g)
        base_us: float | None = None
        for batch in batches:
            x = torch.randn(batch, k, generator=g)
            out = torch.empty(batch, n)
            x_n, out_n = x.numpy(), out.numpy()
            x_short, w_short = x[:, :-1].contiguous(), w[:-1].contiguous()
            cands: dict[str, Callable[[], Any]] = {
                "numpy.dot": lambda x_n=x_n, w_n=w_n, out_n=out_n: _np_dot(x_n, w_n, out_n),
                "torch.mm": lambda x=x, w=w, out=out: torch.mm(x, w, out=out),
                "torch.addmm": lambda x=x_short, w=w_short, b=b, out=out: torch.addmm(
                    b, x, w, out=out
                ),
            }
            work = 2.0 * batch * k * n
            repeats = int(max(5, min(200, 4e8 / work)))
            fast, _ = interleaved(cands, repeats, warmup=3)
            best = min(fast, key=fast.get)  # type: ignore[arg-type]
            us_row = 1e6 * fast[best] / batch
            base_us = us_row if base_us is None else base_us
            rows.append(
                {
                    "hidden": h,
                    "k": k,
                    "n": n,
                    "batch": batch,
                    "best": best,
                    "us_per_row": us_row,
                    "gflops": work / fast[best] / 1e9,
                    "speedup": base_us / us_row,
                    "us": {c: 1e6 * t for c, t in fast.items()},
                }
            )
    a = torch.randn(peak_size, peak_size, generator=g)
    c = torch.empty(peak_size, peak_size)
    fast, _ = interleaved({"mm": lambda: torch.mm(a, a, out=c)}, 5, warmup=2)
    peak = 2.0 * peak_size**3 / fast["mm"] / 1e9
    return {"peak_gflops": peak, "peak_size": peak_size, "rows": rows}


def gemm_table(scaling: dict[str, Any]) -> str:
    lines = [
        f"{'H':>5} {'product':>14} {'batch':>6} {'us/row':>8} {'GFLOP/s':>8} {'speedup':>8}  fastest"
    ]
    for r in scaling["rows"]:
        shape = f"[B,{r['k']}]x[{r['k']},{r['n']}]"
        lines.append(
            f"{r['hidden']:>5} {shape:>14} {r['batch']:>6} {r['us_per_row']:>8.2f} "
            f"{r['gflops']:>8.1f} {r['speedup']:>7.2f}x  {r['best']}"
        )
    lines.append(
        f"peak: {scaling['peak_size']}^3 torch.mm = {scaling['peak_gflops']:.1f} GFLOP/s (one core)"
    )
    return "\n".join(lines)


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
    gemm: bool = True,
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
        scaling = None
        if gemm:  # one thread, the thread's CPU time (as the latency numbers)
            torch.set_num_threads(1)
            _clock = CLOCKS[clock or "cpu"]
            scaling = gemm_scaling()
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
        "gemm_scaling": scaling,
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
        "--no-gemm-scaling",
        action="store_true",
        help="skip the batched-GEMM study (per-row cost against batch size, the core's peak)",
    )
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
        gemm=not args.no_gemm_scaling,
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
        c, parts = r["op_counts"], r["breakdown_1"]
        nk = c["numpy_kernel"]
        print(
            f"h{r['hidden']} l{r['layers']}: one rollout = {nk['gemv']} GEMVs + "
            f"{nk['elementwise']} other calls of the NumPy kernel, {c['compute']} aten compute "
            f"calls; parts (ms): " + ", ".join(f"{k} {v:.3f}" for k, v in parts.items())
        )
        for shape, cands in r["gemv_candidates_us"]["1"].items():
            best = cands["best"]
            others = ", ".join(f"{k} {v:.1f}" for k, v in cands.items() if k != "best")
            print(f"  GEMV {shape}: fastest {best!r} ({others} us)")
    if payload["gemm_scaling"] is not None:
        print(
            "\nbatched products (thread CPU time): per-row cost against batch size; speedup = "
            "batch-1 time per row / this batch's"
        )
        print(gemm_table(payload["gemm_scaling"]))
    if not args.no_profile:
        for r in results:
            print(
                f"\nprofile, hidden {r['hidden']}, layers {r['layers']}, {r['threads']} "
                f"thread(s):\n{r['profile']}"
            )
    write_json(args.out, payload)
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
