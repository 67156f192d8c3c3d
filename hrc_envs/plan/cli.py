"""The ``hrc-envs plan`` commands: one verb per planner experiment (wired into :mod:`hrc_envs.cli`).

::

    hrc-envs plan handover --episodes 100 --out baselines/results/plan --predictor pvred
    hrc-envs plan avoidance --episodes 76 --out baselines/results/plan
    hrc-envs plan goal --predictors zerovel pvred --episodes 50
    hrc-envs plan sweep --alphas 1 3 10 30 100
    hrc-envs plan pick_handover --configurations human joint

Each writes ``<experiment>.md`` (the command line that made it, the table, notes), ``.csv``,
``_episodes.csv``, ``.png`` and ``_run.json`` (the settings and the runs that made the rows) to
``--out``; the episodes CSV and the run record are rewritten after every episode (atomically), and
``--resume`` continues a run cut by ``--time-budget`` or a kill: it keeps the rows of the finished
episodes, runs the others and refuses a run made with other settings. A resumed ``<experiment>.md``
lists its chunks and keeps its hand-written ``## Notes (added after the run)``. Episodes are the shared seeded lists of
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

from hrc_envs.errors import InvalidInputError

__all__ = ["add_plan_commands", "plan_command", "resolve_predictor", "run_settings"]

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
    """A predictor from a CLI word and a description of what was loaded
    (:func:`hrc_envs.predict.spec.load_predictor`'s grammar)."""
    from hrc_envs.predict.spec import load_predictor

    return load_predictor(spec, seed)


def _episodes(args: argparse.Namespace, task: str) -> list[Any]:
    if args.toy:
        from hrc_envs.plan.toy import toy_episodes

        return toy_episodes(task, args.episodes, args.seed)
    from hrc_envs.episodes import load_episodes

    return load_episodes(task, args.episodes, args.seed, args.data)


def _runner(name: str) -> Any:
    from hrc_envs.plan import experiments as ex

    return {
        "goal": ex.run_goal, "collision": ex.run_collision, "avoidance": ex.run_avoidance,
        "handover": ex.run_handover, "sweep": ex.run_sweep, "pick_handover": ex.run_pick_handover,
    }[name]  # fmt: skip


def run_settings(args: argparse.Namespace) -> dict[str, Any]:
    """The settings of a parsed ``plan`` command that decide its rows (what ``--resume`` checks).

    Not included: ``--out``, ``--time-budget``, ``--quiet``, ``--resume``.
    """
    import inspect

    name = args.plan_command
    params = inspect.signature(_runner(name)).parameters
    if "methods" in params:
        methods: list[str] | None = list(args.methods or params["methods"].default)
    else:
        methods = None  # the sweep has one method per alpha^R
    settings: dict[str, Any] = {
        "experiment": name,
        "episodes": _DEFAULT_EPISODES[name] if args.episodes is None else args.episodes,
        "seed": args.seed,
        "data": str(Path(args.data).resolve()) if args.data else None,
        "toy": bool(args.toy),
        "methods": methods,
        "max_iter": args.max_iter,
        "time_limit": float(args.time_limit),
        "samples": args.samples,
        "threads": args.threads,
    }
    if name in ("goal", "collision"):
        settings["predictors"] = list(args.predictors)
    else:
        settings["predictor"] = args.predictor
    if name == "sweep":
        settings.update(
            alphas=[float(a) for a in args.alphas],
            alpha_human=float(args.alpha_human),
            task=args.task,
        )
    if name == "pick_handover":
        settings["configurations"] = list(args.configurations)
    return settings


def _rows_per_episode(settings: dict[str, Any]) -> int:
    name = settings["experiment"]
    if name in ("goal", "collision"):
        return len(settings["predictors"]) * len(settings["methods"])
    if name == "sweep":
        return len(settings["alphas"])
    if name == "pick_handover":
        return len(settings["methods"]) * len(settings["configurations"])
    return len(settings["methods"])


def _ranges(positions: list[int]) -> str:
    """``[0, 1, 2, 5]`` -> ``"0-2, 5"``."""
    out: list[str] = []
    for p in sorted(positions):
        if out and int(out[-1].split("-")[-1]) == p - 1:
            out[-1] = f"{out[-1].split('-')[0]}-{p}"
        else:
            out.append(str(p))
    return ", ".join(out) if out else "none"


def _legacy_settings(markdown: Path) -> tuple[dict[str, Any], str]:
    """Settings and command of a run from before run records, read from its ``<name>.md``."""
    text = markdown.read_text() if markdown.is_file() else ""
    found = next((line for line in text.splitlines() if line.startswith("Command: `")), None)
    if found is None:
        raise InvalidInputError(
            f"--resume: no run record and no 'Command: `...`' line in {markdown} to tell the "
            "settings of the rows there"
        )
    command = found.removeprefix("Command: `").rstrip().removesuffix("`")
    words = shlex.split(command)[1:]  # drop "hrc-envs"
    parser = argparse.ArgumentParser(prog="hrc-envs")
    add_plan_commands(parser.add_subparsers(dest="command", required=True))
    try:
        return run_settings(parser.parse_args(words)), command
    except SystemExit as error:
        raise InvalidInputError(f"--resume: cannot parse the command in {markdown}") from error


def _resume(
    out: Path, name: str, settings: dict[str, Any], episodes: list[Any]
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Rows of the finished episodes and the chunks of an earlier run in ``out`` (checked)."""
    from hrc_envs.plan.experiments import resume as rs

    csv_path = out / f"{name}_episodes.csv"
    record_path = out / f"{name}_run.json"
    if not csv_path.is_file():
        raise InvalidInputError(
            f"--resume: there is no {csv_path} to resume; run without --resume first, or give "
            "the --out folder that holds it"
        )
    rows = rs.read_rows(csv_path)
    if record_path.is_file():
        record = rs.load_run(record_path)
        old, chunks, where = record["settings"], list(record["chunks"]), str(record_path)
    else:  # rows from before run records: the settings are those of the .md's command
        old, command = _legacy_settings(out / f"{name}.md")
        where = f"{out / f'{name}.md'} (its command; no {record_path.name})"
        chunks = [
            {
                "positions": [],
                "command": command,
                "commit": None,
                "committed_in": rs.committed_in(csv_path),
                "started": None,
                "finished": None,
                "note": "run before run records existed; settings read from the .md's command",
            }
        ]
    rs.check_settings(old, settings, where)
    position = {ep.index: i for i, ep in enumerate(episodes)}
    counts: dict[int, int] = {}
    for row in rows:
        if row["episode"] not in position:
            raise InvalidInputError(
                f"--resume: {csv_path} has rows of episode {row['episode']}, which is not in the "
                f"list of {len(episodes)} episodes"
            )
        counts[row["episode"]] = counts.get(row["episode"], 0) + 1
    expected = _rows_per_episode(settings)
    if any(c > expected for c in counts.values()):
        raise InvalidInputError(
            f"--resume: {csv_path} has more than {expected} rows for one episode (the settings "
            f"give {expected} per episode)"
        )
    whole = {e for e, c in counts.items() if c == expected}
    if len(whole) < len(counts):
        print(f"--resume: re-running {len(counts) - len(whole)} incomplete episode(s)")
    kept = [row for row in rows if row["episode"] in whole]
    covered = {p for chunk in chunks for p in chunk["positions"]}
    missing = sorted(position[e] for e in whole if position[e] not in covered)
    if chunks and missing:  # checkpointed rows whose record entry was not written (a kill)
        chunks[-1]["positions"] = sorted([*chunks[-1]["positions"], *missing])
    return kept, chunks


def _chunks_section(chunks: list[dict[str, Any]]) -> list[str]:
    lines = [
        "## Chunks",
        "",
        "The rows come from several runs of the same settings, joined by `--resume` (positions "
        "in the episode list; the code commit each ran at, `+changes` where tracked files of "
        "`hrc_envs` differed from it).",
        "",
        "| chunk | list positions | episodes | command | code | started (UTC) | wall |",
        "|---|---|---|---|---|---|---|",
    ]
    for i, chunk in enumerate(chunks):
        if chunk.get("commit"):
            code = chunk["commit"][:10] + (" +changes" if chunk.get("changed") else "")
        elif chunk.get("committed_in"):
            code = f"rows committed in {chunk['committed_in'][:10]}"
        else:
            code = "unknown"
        wall = f"{chunk['wall_s'] / 60:.1f} min" if chunk.get("wall_s") is not None else "–"
        if chunk.get("started") and not chunk.get("finished"):
            wall = "interrupted"
        lines.append(
            f"| {i + 1} | {_ranges(chunk['positions'])} | {len(chunk['positions'])} | "
            f"`{chunk['command']}` | {code} | {chunk.get('started') or '–'} | {wall} |"
        )
    return lines


def plan_command(args: argparse.Namespace) -> int:
    """Run the experiment of ``args.plan_command`` and write its results.

    With ``args.resume``, continue the run in ``args.out`` (see :func:`_resume`).
    """
    import dataclasses
    import time

    import torch

    from hrc_envs.plan import experiments as ex
    from hrc_envs.plan.experiments import resume as rs
    from hrc_envs.plan.methods import MethodConfig
    from hrc_envs.plan.solver import SolverOptions

    torch.set_num_threads(args.threads)
    name = args.plan_command
    if args.episodes is None:
        args.episodes = _DEFAULT_EPISODES[name]
    settings = run_settings(args)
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
    settings["episodes_digest"] = rs.digest_episodes(episodes)
    described: list[str] = []
    predictors: dict[str, Any] = {}
    for spec in args.predictors if name in ("goal", "collision") else [args.predictor]:
        model, what = resolve_predictor(spec, args.seed)
        predictors[spec] = model
        described.append(f"- predictor `{spec}`: {what}")
    settings["predictor_digest"] = {k: rs.digest_model(m) for k, m in predictors.items()}
    # hrc-envs's own main parses sys.argv[1:] (starting with "plan"); main() below sets argv
    words = args.argv if args.argv else sys.argv[1:]
    command = "hrc-envs " + " ".join(shlex.quote(a) for a in words)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    record_path = out / f"{name}_run.json"
    prior: list[dict[str, Any]] = []
    chunks: list[dict[str, Any]] = []
    notes = None
    if args.resume:
        prior, chunks = _resume(out, name, settings, episodes)
        notes = rs.kept_notes(out / f"{name}.md")
        print(f"--resume: {ex.episodes_done(prior)} of {len(episodes)} episodes done in {out}")
    chunk: dict[str, Any] = {
        "positions": [],
        "command": command,
        **rs.code_state(),
        "started": rs.now(),
        "finished": None,
        "wall_s": None,
    }
    chunks.append(chunk)
    done_before = {row["episode"] for row in prior}
    position = {ep.index: i for i, ep in enumerate(episodes)}
    started = time.perf_counter()

    def checkpoint(rows: list[dict[str, Any]], finished: bool = False) -> None:
        new = {row["episode"] for row in rows} - done_before
        chunk["positions"] = sorted(position[e] for e in new)
        chunk["wall_s"] = round(time.perf_counter() - started, 1)
        if finished:
            chunk["finished"] = rs.now()
        ex.write_rows(out / f"{name}_episodes.csv", rows)
        rs.save_run(record_path, {"experiment": name, "settings": settings, "chunks": chunks})

    config = dataclasses.replace(config, prior_rows=tuple(prior), on_episode=checkpoint)
    kwargs = {"methods": args.methods} if args.methods else {}
    if name in ("goal", "collision"):
        runner = ex.run_goal if name == "goal" else ex.run_collision
        result = runner(episodes, predictors, config=config, **kwargs)
    else:
        model = predictors[args.predictor]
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
    checkpoint(result.rows, finished=True)
    source = (
        "toy episodes (hrc_envs.plan.toy)"
        if args.toy
        else (
            f"load_episodes({ex.EXPERIMENTS[name]!r}, {args.episodes}, seed={args.seed}, "
            f"data_dir={str(args.data) if args.data else 'default synthetic dataset'})"
        )
    )
    positions = sorted(position[row["episode"]] for row in result.rows)
    done = ex.episodes_done(result.rows)
    count = f"{len(episodes)}"
    if done < len(episodes):
        which = (
            f"the first {done} of the list"
            if positions[-1] == done - 1
            else f"list positions {_ranges(sorted(set(positions)))}"
        )
        budget = (
            f"the time budget of {args.time_budget:g} s was spent"
            if args.time_budget is not None
            else "the run was cut short"
        )
        count = f"{done} of {len(episodes)} ({which}: {budget})"
    if len(chunks) > 1:
        count += f"; rows from {len(chunks)} runs joined by `--resume` (see Chunks below)"
    header = [f"- episodes: {count}, {source}", *described]
    paths = ex.write_results(
        result, out, command, header=header,
        sections=_chunks_section(chunks) if len(chunks) > 1 else (), kept_notes=notes,
    )  # fmt: skip
    paths["run"] = record_path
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
    plan = subparsers.add_parser(
        "plan",
        help="run the planner experiments (thesis chapters 4 and 5)",
        description="Planner experiments on the shared seeded episode lists; each writes a "
        "Markdown table with its command line, CSV files and a plot.",
    )
    sub = plan.add_subparsers(dest="plan_command", required=True, metavar="EXPERIMENT")
    helps = {  # one per hrc_envs.plan.experiments.EXPERIMENTS (a test checks; importing that
        # module here would import torch for every ``--help``)
        "goal": "prediction with the goal constraint (Tables 4.1/4.3)",
        "collision": "prediction with the collision constraint (Table 4.2)",
        "avoidance": "joint collision avoidance (Table 5.1)",
        "handover": "handover (Table 5.2)",
        "sweep": "the alpha^R sweep (Fig. 5.3)",
        "pick_handover": "pick before handover (5.6.5)",
    }
    for name, text in helps.items():
        p = sub.add_parser(name, help=text, description=text)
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
        p.add_argument(
            "--resume", action="store_true",
            help="continue the run in --out: keep the rows of its finished episodes, run the "
            "others (refused if it was made with other settings)",
        )  # fmt: skip
        if name in ("goal", "collision"):
            p.add_argument(
                "--predictors", nargs="+", default=["zerovel", "pvred"],
                help="predictors to compare: zerovel, an architecture with shipped weights "
                "(pvred; basic and residual once trained with hrc-envs predict train), "
                "untrained-<arch>, or checkpoint paths (default: zerovel pvred)",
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
