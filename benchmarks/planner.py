"""Planner speed: constraint values and Jacobians, ipopt iterations, cold and warm solve times.

Prints, next to the thesis's figures (section 5.6.3, an i7 laptop):

1. per constraint: the time of its value (one rollout + the constraint) and of its Jacobian
   (this package: batched autograd over all rows; thesis: goal 4.97 ms + 10.76 ms gradient,
   SDF 4.7 + 10.5, joint collision 4.2 + 9.12);
2. one forward and one forward+backward rollout of the predictor;
3. all constraint values and Jacobians of one ipopt iteration of a handover problem, as a ratio to
   one forward+backward rollout of the predictor under autograd (target <= 3) and to one
   forward+pullback of :meth:`HumanModel.linearized` (the decoder in NumPy with its hand-written
   backward, what the evaluator runs), and the same computed the thesis's way (one rollout
   per constraint, one backward pass per row, under autograd) with the speed-up;
4. cold solves (median ipopt iterations, target <= 100) and warm re-solves after one 50 ms step
   (target <= 15) on a handful of handover problems, in ms and ms per iteration (thesis: about 2 s
   per 100 iterations). The step is taken two ways: the human moves as *planned* (its next state
   is the plan's first; the re-solve sees the world the plan expected) and as *recorded* (the
   episode's next frame: the prediction error of one step enters, as in a real MPC loop). And the
   re-solve is set up three ways: the human model *continued* (:meth:`HumanModel.advanced`: the
   predictor keeps its recurrent state and continues after the executed step, the observed frame
   replacing the predicted one) over a *shrinking* horizon (one step shorter: the handover time
   stays where it was, as the env's trajopt controller plans it) or a *receding* one (the same 40
   steps: the handover moves 50 ms later), and *re-encoded* (a new model from the moved history
   window, as ``handover_task`` builds it from an episode) over a receding horizon.

Ratios are measured in the same run (each against a forward+backward timed right before it), so
they hold across machines; absolute times depend on the machine and its load (printed). Times are
the fastest of ``--repeats`` calls; solve times are single runs. Run: ``python benchmarks/planner.py``
(``--help`` for options). Uses the shipped PVRED weights when they load, else an untrained PVRED of
the default size (said in the output): timings do not depend on the weights, iteration counts do.
Writes everything it prints, with the machine and the thesis's figures, to ``--out`` (default
``benchmarks/results/planner.json``).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shlex
import statistics
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from machine_info import best_ms, describe, write_json

from hrc_envs.plan import (
    Aggregation,
    GoalConstraint,
    HandoverConstraint,
    JointCollisionConstraint,
    Problem,
    SceneCollisionConstraint,
    SolverOptions,
    TaskConfig,
    handover_task,
    planning_predictor,
    shift_warm_start,
    solve,
)

THESIS_MS = {  # value, gradient (ms), thesis 5.6.3
    "goal": (4.97, 10.76),
    "scene (SDF)": (4.7, 10.5),
    "joint collision": (4.2, 9.12),
}
THESIS_MS_PER_ITERATION = 2000.0 / 100.0


def _predictor(spec: str):  # type: ignore[no-untyped-def]
    from hrc_envs.plan.cli import resolve_predictor

    if spec != "auto":
        return resolve_predictor(spec)
    try:
        from hrc_envs.predict import load_pretrained, read_checkpoint
        from hrc_envs.predict.pretrained import pretrained_path

        model = load_pretrained("pvred")
        extra = read_checkpoint(pretrained_path("pvred")).get("extra") or {}
        record = ", ".join(
            f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
            for k, v in extra.items()
            if not isinstance(v, dict | list)
        )
        note = f"shipped weights ({record or 'no training record'})"
        return model, note
    except Exception as exc:
        torch.manual_seed(0)
        from hrc_envs.predict import build_predictor

        return build_predictor("pvred"), f"UNTRAINED PVRED of the default size ({exc})"


def _episodes(count: int, source: str):  # type: ignore[no-untyped-def]
    if source in ("auto", "dataset"):
        from hrc_envs.data.synthetic.cache import default_dataset_path

        if source == "dataset" or default_dataset_path().exists():
            from hrc_envs.episodes import load_episodes

            return load_episodes("handover", count), "load_episodes('handover') (synthetic dataset)"
    from hrc_envs.plan.toy import toy_episodes

    return toy_episodes("handover", count), "toy episodes (hrc_envs.plan.toy)"


def _fresh_x(problem: Problem, rng: np.random.Generator) -> Callable[[], np.ndarray]:
    def make() -> np.ndarray:
        return 0.01 * rng.standard_normal(problem.n)

    return make


def _values_jacobian(ev, x: np.ndarray) -> None:  # type: ignore[no-untyped-def]
    """All rows and the Jacobian at a new ``x``: what one ipopt iteration asks for."""
    ev.values(x)
    ev.nonlinear_jacobian(x)


def _step(ep, cold, human_as: str):  # type: ignore[no-untyped-def]
    """The episode one 50 ms step later: the robot moved as planned, the human as planned (its
    next state is the plan's first) or as recorded (the episode's next frame)."""
    nxt_human = cold.human[:1] if human_as == "planned" else ep.future[:1]
    return dataclasses.replace(
        ep,
        history=np.concatenate([ep.history[1:], nxt_human]),
        future=np.concatenate([ep.future[1:], ep.future[-1:]]),
        robot_start=cold.robot[0],
    )


def _key(how: str) -> str:
    """``"continued, shrinking"`` -> ``"continued_shrinking"`` (JSON keys)."""
    return how.replace(", ", "_").replace("-", "")


def _machine(threads: int) -> dict[str, Any]:
    return describe(torch_threads=threads)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--predictor", default="auto", help="auto, pvred, untrained-pvred, PATH")
    parser.add_argument("--episodes", default="auto", choices=("auto", "dataset", "toy"))
    parser.add_argument("--problems", type=int, default=5, help="handover problems to solve")
    parser.add_argument("--repeats", type=int, default=15, help="timing repeats (fastest kept)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--max-iter", type=int, default=300)
    parser.add_argument(
        "--time-limit", type=float, default=600.0,
        help="wall-time limit per solve (s): large, so that the iteration counts do not depend "
        "on the machine's load",
    )  # fmt: skip
    parser.add_argument(
        "--out", type=Path, default=Path(__file__).parent / "results" / "planner.json",
        help="JSON file for the results",
    )  # fmt: skip
    args = parser.parse_args()

    torch.set_num_threads(args.threads)
    out: dict[str, Any] = {
        "command": "python benchmarks/planner.py " + " ".join(shlex.quote(a) for a in sys.argv[1:]),
        "machine": _machine(args.threads),
        "thesis": {
            "value_gradient_ms": {k: list(v) for k, v in THESIS_MS.items()},
            "ms_per_iteration": THESIS_MS_PER_ITERATION,
            "source": "Kratzer 2022, section 5.6.3 (an i7 laptop)",
        },
        "targets": {
            "iteration_over_forward_backward": 3.0,
            "cold_median_iterations": 100,
            "warm_median_iterations": 15,
        },
    }
    model, what = _predictor(args.predictor)
    pred = planning_predictor(model)
    episodes, source = _episodes(args.problems, args.episodes)
    out.update(predictor=what, episodes=source)
    print(f"predictor: {what}")
    print(
        f"episodes: {source}; torch {torch.__version__}, {args.threads} thread(s), "
        f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}"
    )
    rng = np.random.default_rng(0)
    episode = episodes[0]
    task = handover_task(episode, pred)
    hk, sdf = task.human_kinematics, task.sdf

    # 2. rollout forward and forward+backward
    hm = task.human

    def forward() -> None:
        with torch.no_grad():
            hm.rollout(torch.zeros(hm.horizon, hm.controls_dim, dtype=hm.dtype))

    def forward_backward() -> None:
        x = torch.zeros(hm.horizon, hm.controls_dim, dtype=hm.dtype, requires_grad=True)
        out = hm.rollout(x)
        torch.autograd.grad(out[:, :3].sum(), x)

    def forward_pullback() -> None:
        """What the evaluator runs: the decoder in NumPy, one cotangent pulled back by hand."""
        states, pullback = hm.linearized(np.zeros((hm.horizon, hm.controls_dim)))
        cot = torch.zeros(1, *states.shape, dtype=states.dtype)
        cot[0, :, :3] = 1.0
        pullback(cot)

    t_fwd = best_ms(forward, args.repeats)
    t_fb = best_ms(forward_backward, args.repeats)
    t_fp = best_ms(forward_pullback, args.repeats)
    out["rollout_ms"] = {
        "horizon": hm.horizon, "controls": hm.controls_dim,
        "forward": t_fwd, "forward_backward": t_fb, "forward_pullback": t_fp,
    }  # fmt: skip
    print(
        f"\npredictor rollout (T={hm.horizon}, C_H={hm.controls_dim}): forward {t_fwd:.2f} ms, "
        f"forward+backward under autograd {t_fb:.2f} ms, forward+pullback by hand "
        f"(HumanModel.linearized, what the evaluator runs) {t_fp:.2f} ms"
    )

    # 1. per constraint
    palm = hk.palm_positions(torch.as_tensor(episode.future[-1]))[0].numpy()
    per_step = Aggregation("none")
    single = {
        "goal": GoalConstraint("human", "rPalm", palm),
        "scene (SDF)": SceneCollisionConstraint("human", sdf),
        "scene (SDF), per step": SceneCollisionConstraint("human", sdf, aggregation=per_step),
        "joint collision": JointCollisionConstraint(0.5),
        "joint collision, per step": JointCollisionConstraint(0.5, aggregation=per_step),
        "handover": HandoverConstraint(),
    }
    print("\nper constraint (both agents free; value = rollout + constraint):")
    print(
        f"  {'constraint':28s} {'rows':>4s} {'value ms':>9s} {'Jacobian ms':>12s} "
        f"{'thesis value + gradient ms':>27s}"
    )
    out["per_constraint_ms"] = []
    for label, c in single.items():
        problem = task.problem([c])
        ev = problem.evaluator
        fresh = _fresh_x(problem, rng)
        t_v = best_ms(lambda ev=ev, fresh=fresh: ev.values(fresh()), args.repeats)
        t_j = best_ms(lambda ev=ev, fresh=fresh: _values_jacobian(ev, fresh()), args.repeats)
        t_j -= t_v
        ref = THESIS_MS.get(label)
        ref_s = f"{ref[0]:.2f} + {ref[1]:.2f}" if ref else "-"
        rows = c.rows(problem.horizon)
        out["per_constraint_ms"].append(
            {"constraint": label, "rows": rows, "value": t_v, "jacobian": t_j,
             "thesis_value_gradient": list(ref) if ref else None}
        )  # fmt: skip
        print(f"  {label:28s} {rows:4d} {t_v:9.2f} {t_j:12.2f} {ref_s:>27s}")

    # 3. all constraints of one iteration
    print("\nall constraints of one iteration (handover problem: scene x2, handover, arm limits):")
    out["iteration"] = []
    for label, agg in (("default (smooth max per 0.5 s)", None), ("per step", per_step)):
        cfg = TaskConfig() if agg is None else TaskConfig(aggregation=agg)
        t = handover_task(episode, pred, cfg)
        problem = t.problem(t.select("human", "robot", "joint"))
        ev = problem.evaluator
        fresh = _fresh_x(problem, rng)
        t_fb_now = best_ms(forward_backward, args.repeats)
        t_fp_now = best_ms(forward_pullback, args.repeats)
        t_ours = best_ms(lambda ev=ev, fresh=fresh: _values_jacobian(ev, fresh()), args.repeats)
        t_thesis = best_ms(
            lambda ev=ev, fresh=fresh: ev.jacobian_one_backward_per_row(fresh()),
            max(3, args.repeats // 5),
        )
        nl = ev.nonlinear_rows.size
        out["iteration"].append(
            {"aggregation": label, "rows": problem.m, "nonlinear_rows": nl, "ms": t_ours,
             "forward_backward_ms": t_fb_now, "ratio": t_ours / t_fb_now,
             "forward_pullback_ms": t_fp_now, "ratio_to_forward_pullback": t_ours / t_fp_now,
             "thesis_way_ms": t_thesis, "speed_up": t_thesis / t_ours}
        )  # fmt: skip
        print(
            f"  {label}: {problem.m} rows ({nl} nonlinear), values + Jacobian {t_ours:.1f} ms = "
            f"{t_ours / t_fb_now:.2f} x forward+backward under autograd ({t_fb_now:.1f} ms; "
            f"target <= 3), {t_ours / t_fp_now:.2f} x forward+pullback by hand "
            f"({t_fp_now:.1f} ms); thesis's way (a rollout per constraint under autograd, a "
            f"backward per row) {t_thesis:.1f} ms: speed-up {t_thesis / t_ours:.1f} x"
        )

    # 4. cold and warm solves
    options = SolverOptions(max_iter=args.max_iter, max_wall_time=args.time_limit)
    cold_it, cold_ms, ok_cold = [], [], 0
    warm: dict[tuple[str, str], dict[str, list[float]]] = {
        (how, human_as): {"iterations": [], "ms": [], "met": []}
        for how in ("continued, shrinking", "continued, receding", "re-encoded, receding")
        for human_as in ("planned", "recorded")
    }
    out["solves"] = []
    print(f"\nsolves ({len(episodes)} handover problems, both agents, 'ours' weights):")
    for ep in episodes:
        t = handover_task(ep, pred)
        problem = t.problem(t.select("human", "robot", "joint"))
        cold = solve(problem, options)
        cold_it.append(cold.iterations)
        cold_ms.append(1e3 * cold.solve_time_s)
        ok_cold += cold.success
        record: dict[str, Any] = {
            "episode": ep.index, "cold": {"status": cold.status, "iterations": cold.iterations,
                                          "ms": cold_ms[-1], "met": cold.success},
        }  # fmt: skip
        line = f"  episode {ep.index}: cold {cold.status} {cold.iterations} it {cold_ms[-1]:.0f} ms"
        xh = problem.split(cold.warm_start.x)[0].reshape(problem.horizon, -1)  # type: ignore[union-attr]
        for (how, human_as), acc in warm.items():
            t2 = handover_task(_step(ep, cold, human_as), pred)
            if how.startswith("continued"):
                observed = None if human_as == "planned" else ep.future[0]
                human = t.human.advanced(xh[:1], observed, shrink=how.endswith("shrinking"))
                t2 = dataclasses.replace(t2, human=human)
            p2 = t2.problem(
                t2.select("human", "robot", "joint"),
                robot_previous_control=cold.controls_robot[0],
            )
            start = shift_warm_start(p2, cold, 1)
            shifted = p2.max_violation(start.x)
            w = solve(p2, options, warm=start)
            acc["iterations"].append(w.iterations)
            acc["ms"].append(1e3 * w.solve_time_s)
            acc["met"].append(w.success)
            record[f"warm_{_key(how)}_human_{human_as}"] = {
                "status": w.status, "iterations": w.iterations, "ms": 1e3 * w.solve_time_s,
                "met": w.success, "shifted_start_violation": shifted,
            }  # fmt: skip
            line += (
                f"; warm ({how}, human {human_as}, shifted start violates by {shifted:.3f}) "
                f"{w.status} "
                f"{w.iterations} it {1e3 * w.solve_time_s:.0f} ms"
            )
        out["solves"].append(record)
        print(line, flush=True)
    per_it = sum(cold_ms) / max(1, sum(cold_it))
    out["cold"] = {
        "median_iterations": statistics.median(cold_it), "median_ms": statistics.median(cold_ms),
        "ms_per_iteration": per_it, "met": ok_cold, "problems": len(episodes),
    }  # fmt: skip
    print(
        f"  cold: median {statistics.median(cold_it):g} iterations (target <= 100), median "
        f"{statistics.median(cold_ms):.0f} ms, {per_it:.1f} ms per iteration (thesis about "
        f"{THESIS_MS_PER_ITERATION:.0f}), constraints met {ok_cold}/{len(episodes)}"
    )
    for (how, human_as), acc in warm.items():
        med = statistics.median(acc["iterations"])
        out[f"warm_{_key(how)}_human_{human_as}"] = {
            "median_iterations": med, "median_ms": statistics.median(acc["ms"]),
            "met": int(sum(acc["met"])), "problems": len(episodes),
        }  # fmt: skip
        print(
            f"  warm after one 50 ms step, {how} human model, human as {human_as}: median "
            f"{med:g} iterations "
            f"(target <= 15), median {statistics.median(acc['ms']):.0f} ms, constraints met "
            f"{int(sum(acc['met']))}/{len(episodes)}"
        )
    out["machine"]["load_average_at_end"] = list(os.getloadavg())
    write_json(args.out, out)
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
