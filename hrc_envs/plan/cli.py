"""The ``hrc-envs plan`` commands: one verb per planner experiment (wired into :mod:`hrc_envs.cli`).

::

    hrc-envs plan handover --episodes 100 --out baselines/results/plan --predictor pvred
    hrc-envs plan avoidance --episodes 76 --out baselines/results/plan
    hrc-envs plan goal --predictors zerovel basic residual pvred --episodes 50
    hrc-envs plan sweep --alphas 1 3 10 30 100
    hrc-envs plan pick_handover --configurations human joint

Each writes ``<experiment>.md`` (the command line that made it, the table, notes), ``.csv``,
``_episodes.csv`` and ``.png`` to ``--out``. Episodes are the shared seeded lists of
:func:`hrc_envs.episodes.load_episodes` (``--data`` recordings, default the synthetic dataset);
``--toy`` uses :mod:`hrc_envs.plan.toy` instead (a smoke test, not a result).

``--predictor``: ``pvred`` (and the other architecture names) load the shipped weights
(:func:`hrc_envs.predict.load_pretrained`), ``zerovel`` needs none, a path loads a checkpoint, and
``untrained-<arch>`` builds an untrained model of the default size (smoke tests only).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any

from hrc_envs.errors import InvalidInputError, UnknownNameError

__all__ = ["add_plan_commands", "plan_command", "resolve_predictor"]

_DEFAULT_EPISODES = {
    "goal": 50,
    "collision": 50,
    "avoidance": 76,
    "handover": 100,
    "sweep": 30,
    "pick_handover": 30,
}
_DEFAULT_OUT = Path("baselines/results/plan")


def resolve_predictor(spec: str, seed: int = 0) -> tuple[Any, str]:
    """A predictor from a CLI word and a description of what was loaded.

    ``zerovel``; an architecture name (shipped weights); ``untrained-<arch>``; or a checkpoint path.
    """
    import torch

    from hrc_envs.predict import ARCHITECTURES, build_predictor, load_checkpoint

    if spec == "zerovel":
        return build_predictor("zerovel"), "zerovel (no weights)"
    if spec.startswith("untrained-"):
        arch = spec.removeprefix("untrained-")
        if arch not in ARCHITECTURES:
            raise UnknownNameError(
                f"unknown architecture {arch!r} in {spec!r}; valid: {', '.join(ARCHITECTURES)}"
            )
        torch.manual_seed(seed)
        return build_predictor(arch), f"{arch}, UNTRAINED (default size, torch seed {seed})"
    if spec in ARCHITECTURES:
        from hrc_envs.predict import load_pretrained

        return load_pretrained(spec), f"{spec} (shipped weights)"
    path = Path(spec)
    if path.is_file():
        return load_checkpoint(path), f"checkpoint {path}"
    raise InvalidInputError(
        f"--predictor {spec!r} is neither an architecture ({', '.join(ARCHITECTURES)}), "
        "'untrained-<arch>' nor an existing checkpoint file"
    )


def _episodes(args: argparse.Namespace, task: str) -> list[Any]:
    if args.toy:
        from hrc_envs.plan.toy import toy_episodes

        return toy_episodes(task, args.episodes, args.seed)
    from hrc_envs.episodes import load_episodes

    return load_episodes(task, args.episodes, args.seed, args.data)


def plan_command(args: argparse.Namespace) -> int:
    """Run the experiment of ``args.plan_command`` and write its results."""
    import torch

    from hrc_envs.plan import experiments as ex
    from hrc_envs.plan.methods import MethodConfig
    from hrc_envs.plan.solver import SolverOptions

    torch.set_num_threads(args.threads)
    name = args.plan_command
    if args.episodes is None:
        args.episodes = _DEFAULT_EPISODES[name]
    config = ex.ExperimentConfig(
        method=MethodConfig(
            solver=SolverOptions(max_iter=args.max_iter, max_wall_time=args.time_limit),
            samples=args.samples,
            seed=args.seed,
        ),
        progress=not args.quiet,
        time_budget_s=args.time_budget,
    )
    episodes = _episodes(args, ex.EXPERIMENTS[name])
    described: list[str] = []
    if name in ("goal", "collision"):
        predictors = {}
        for spec in args.predictors:
            model, what = resolve_predictor(spec, args.seed)
            predictors[spec] = model
            described.append(f"- predictor `{spec}`: {what}")
        runner = ex.run_goal if name == "goal" else ex.run_collision
        kwargs = {"methods": args.methods} if args.methods else {}
        result = runner(episodes, predictors, config=config, **kwargs)
    else:
        model, what = resolve_predictor(args.predictor, args.seed)
        described.append(f"- predictor `{args.predictor}`: {what}")
        kwargs = {"methods": args.methods} if args.methods else {}
        if name == "avoidance":
            result = ex.run_avoidance(episodes, model, config=config, **kwargs)
        elif name == "handover":
            result = ex.run_handover(episodes, model, config=config, **kwargs)
        elif name == "sweep":
            result = ex.run_sweep(
                episodes, model, args.alphas, args.alpha_human, config=config, task=args.task
            )
        else:
            result = ex.run_pick_handover(
                episodes, model, configurations=args.configurations, config=config, **kwargs
            )
    source = (
        "toy episodes (hrc_envs.plan.toy)"
        if args.toy
        else (
            f"load_episodes({ex.EXPERIMENTS[name]!r}, {args.episodes}, seed={args.seed}, "
            f"data_dir={str(args.data) if args.data else 'default synthetic dataset'})"
        )
    )
    done = ex.episodes_done(result.rows)
    count = f"{len(episodes)}"
    if done < len(episodes):
        count = (
            f"{done} of {len(episodes)} (the first {done} of the list: the time budget of "
            f"{args.time_budget:g} s was spent)"
        )
    header = [f"- episodes: {count}, {source}", *described]
    # hrc-envs's own main parses sys.argv[1:] (starting with "plan"); main() below sets argv
    words = args.argv if args.argv else sys.argv[1:]
    command = "hrc-envs " + " ".join(shlex.quote(a) for a in words)
    paths = ex.write_results(result, args.out, command, header=header)
    print(ex.markdown_table(result.summary, result.columns))
    for kind, path in paths.items():
        print(f"wrote {kind}: {path}")
    return 0


def add_plan_commands(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``plan <experiment>`` on an argparse ``subparsers`` object.

    Each sub-command sets ``func`` (call ``args.func(args)``; returns the exit status) and keeps
    the command line in ``args.argv`` for the results file (set by :func:`main`, or by the
    caller: ``args.argv = ["plan", ...]``).
    """
    from hrc_envs.plan.experiments import EXPERIMENTS

    plan = subparsers.add_parser(
        "plan",
        help="run the planner experiments (thesis chapters 4 and 5)",
        description="Planner experiments on the shared seeded episode lists; each writes a "
        "Markdown table with its command line, CSV files and a plot.",
    )
    sub = plan.add_subparsers(dest="plan_command", required=True, metavar="EXPERIMENT")
    helps = {
        "goal": "prediction with the goal constraint (Tables 4.1/4.3)",
        "collision": "prediction with the collision constraint (Table 4.2)",
        "avoidance": "joint collision avoidance (Table 5.1)",
        "handover": "handover (Table 5.2)",
        "sweep": "the alpha^R sweep (Fig. 5.3)",
        "pick_handover": "pick before handover (5.6.5)",
    }
    for name in EXPERIMENTS:
        p = sub.add_parser(name, help=helps[name], description=helps[name])
        p.add_argument(
            "--episodes", type=int, default=None,
            help=f"episodes (default {_DEFAULT_EPISODES[name]})",
        )  # fmt: skip
        p.add_argument("--seed", type=int, default=0, help="episode list and sampling seed")
        p.add_argument("--out", type=Path, default=_DEFAULT_OUT, help="output directory")
        p.add_argument("--data", type=Path, default=None, help="MoGaze-format recordings folder")
        p.add_argument("--toy", action="store_true", help="tiny toy episodes (smoke test)")
        p.add_argument("--methods", nargs="+", default=None, help="methods to compare")
        p.add_argument("--max-iter", type=int, default=200, help="ipopt iterations per solve")
        p.add_argument("--time-limit", type=float, default=30.0, help="seconds per solve")
        p.add_argument("--samples", type=int, default=100, help="predictions of 'sample'")
        p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
        p.add_argument(
            "--time-budget", type=float, default=None, metavar="SECONDS",
            help="start no further episode after this many seconds (the table then holds the "
            "first episodes of the list, and says so)",
        )  # fmt: skip
        p.add_argument("--quiet", action="store_true", help="no per-episode lines")
        if name in ("goal", "collision"):
            p.add_argument(
                "--predictors", nargs="+", default=["zerovel", "basic", "residual", "pvred"],
                help="predictors to compare (names, untrained-<arch> or checkpoint paths)",
            )  # fmt: skip
        else:
            p.add_argument(
                "--predictor", default="pvred",
                help="pvred (shipped weights), untrained-pvred, or a checkpoint path",
            )  # fmt: skip
        if name == "sweep":
            p.add_argument(
                "--alphas", type=float, nargs="+", default=[1.0, 3.0, 10.0, 30.0, 100.0],
                help="alpha^R values",
            )  # fmt: skip
            p.add_argument("--alpha-human", type=float, default=10.0, help="alpha^H")
            p.add_argument("--task", default="handover", choices=("handover", "avoidance"))
        if name == "pick_handover":
            p.add_argument(
                "--configurations", nargs="+", default=["human", "joint"],
                choices=("human", "joint"), help="who picks: the human, or either (joint goal)",
            )  # fmt: skip
        p.set_defaults(func=plan_command, argv=None)
    return plan


def main(argv: list[str] | None = None) -> int:
    """``python -m hrc_envs.plan.cli <experiment> ...`` (the same as ``hrc-envs plan ...``)."""
    from hrc_envs.errors import HrcEnvsError

    parser = argparse.ArgumentParser(prog="hrc-envs")
    add_plan_commands(parser.add_subparsers(dest="command", required=True))
    words = list(sys.argv[1:] if argv is None else argv)
    if not words or words[0] != "plan":
        words = ["plan", *words]
    args = parser.parse_args(words)
    args.argv = words
    try:
        return int(args.func(args))
    except HrcEnvsError as error:
        print(f"hrc-envs plan: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
