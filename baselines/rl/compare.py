"""The comparison table: one row per robot controller, from the rollout harness, per task.

    python baselines/rl/compare.py --env HRC-Handover-v0 --episodes 20

Rows: ``zero``, ``scripted``, ``ppo``, ``sac`` (the shipped policies, when shipped for the task),
``two-agent`` (the robot policy of ``two_agent.py``, acting with the task's ``goal`` human, when
``--two-agent DIR`` has one), ``oracle`` and the others of ``--controllers``, and ``trajopt``
read from ``--trajopt-json`` (the planner is too slow to rerun here; its rows come from
``hrc-envs rollout --controller trajopt``). Every controller
runs episodes ``0..N-1`` of the held-out (``test``) list through
:func:`hrc_envs.eval.rollout.evaluate` / :func:`~hrc_envs.eval.rollout.run_episode`, so the
numbers are comparable with ``hrc-envs rollout``. Writes ``baselines/results/rl/comparison.md``
(appending a section per task) and ``comparison_<task>.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import hrc_envs  # noqa: F401
from hrc_envs.controllers.sb3 import POLICY_DIR, SB3Controller
from hrc_envs.envs.registration import ENV_TASKS
from hrc_envs.errors import UnknownNameError
from hrc_envs.eval.rollout import (
    EpisodeResult,
    evaluate,
    format_table,
    results_to_json,
    run_episode,
    summarize,
)

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "baselines" / "results" / "rl"
TASKS = ENV_TASKS


def _from_json(path: Path) -> list[EpisodeResult]:
    rows = json.loads(path.read_text())
    if isinstance(rows, dict):  # {"episodes": [...]} or similar
        rows = rows.get("episodes") or rows.get("results") or []
    return _from_json_rows(rows)


def _from_json_rows(rows: list[dict[str, Any]]) -> list[EpisodeResult]:
    fields = EpisodeResult.__dataclass_fields__
    out = []
    for row in rows:
        values = {k: (math.nan if v is None else v) for k, v in row.items() if k in fields}
        values["failure"] = row.get("failure")
        out.append(EpisodeResult(**values))
    return out


def _two_agent(env_id: str, episodes: int, directory: Path) -> list[EpisodeResult]:
    import gymnasium

    controller = SB3Controller(directory / "robot.zip", algo="ppo")
    controller.name = "two-agent"
    env = gymnasium.make(env_id, episodes="test")
    try:
        return [run_episode(env, controller, i, env_id=env_id) for i in range(episodes)]
    finally:
        env.close()


def _relabel(results: list[EpisodeResult], name: str) -> list[EpisodeResult]:
    from dataclasses import replace

    return [replace(r, controller=name) for r in results]


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--env", default="HRC-Handover-v0", choices=tuple(TASKS))
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--controllers", default="zero,scripted,ppo,sac")
    p.add_argument("--two-agent", type=Path, default=None, help="two_agent.py output folder")
    p.add_argument("--out", type=Path, default=OUT)
    p.add_argument("--episode-seed", type=int, default=0, help="seed of the held-out list")
    p.add_argument(
        "--trajopt-json",
        nargs="+",
        default=None,
        metavar="[LABEL=]PATH",
        help="trajopt rows from hrc-envs rollout --controller trajopt --out files (the planner "
        "is too slow to rerun here); LABEL names the row (default trajopt); files with the same "
        "label are one row, their episodes in the order given",
    )
    p.add_argument(
        "--reuse",
        type=Path,
        default=None,
        metavar="JSON",
        help="read the rows of --controllers found in this earlier comparison_<task>.json (same "
        "list and episodes) instead of running them again; the section says which",
    )
    args = p.parse_args(argv)
    env_kwargs = {"episode_seed": args.episode_seed, "episode_count": args.episodes}
    task = TASKS[args.env]
    summaries: list[dict[str, Any]] = []
    episodes: dict[str, Any] = {}
    commands: list[str] = []
    skipped: list[str] = []
    reused: list[str] = []
    earlier = json.loads(args.reuse.read_text())["episodes"] if args.reuse else {}
    for name in [c for c in args.controllers.split(",") if c]:
        rows = earlier.get(name)
        if rows is not None and len(rows) == args.episodes:
            results = _from_json_rows(rows)
            summaries.append(summarize(results))
            episodes[name] = rows
            reused.append(name)
            commands.append(
                f"hrc-envs rollout --env {args.env} --controller {name} --episodes {args.episodes}"
                + (f" --episode-seed {args.episode_seed}" if args.episode_seed else "")
            )
            continue
        if name in ("ppo", "sac") and not (POLICY_DIR / f"{name}_{task}.zip").is_file():
            skipped.append(f"{name}: no shipped {name}_{task} policy")
            print(f"skipping {skipped[-1]}")
            continue
        try:
            results = evaluate(
                args.env, name, args.episodes, workers=args.workers, env_kwargs=env_kwargs
            )
        except UnknownNameError as exc:
            skipped.append(f"{name}: {exc}")
            print(f"skipping {skipped[-1]}")
            continue
        summaries.append(summarize(results))
        episodes[name] = results_to_json(results)
        commands.append(
            f"hrc-envs rollout --env {args.env} --controller {name} --episodes {args.episodes}"
            + (f" --episode-seed {args.episode_seed}" if args.episode_seed else "")
        )
    if args.two_agent is not None and (args.two_agent / "robot.zip").is_file():
        results = _relabel(_two_agent(args.env, args.episodes, args.two_agent), "two-agent")
        summaries.append(summarize(results))
        episodes["two-agent"] = results_to_json(results)
    if not args.trajopt_json:
        skipped.append("trajopt: no --trajopt-json given")
    planned: dict[str, tuple[list[EpisodeResult], list[str]]] = {}
    for item in args.trajopt_json or ():  # a label given twice: its files' episodes in order
        label, _, name = item.rpartition("=")
        label, trajopt = label or "trajopt", Path(name)
        if not trajopt.is_file():
            skipped.append(f"{label}: no {trajopt} yet")
            continue
        rows, files = planned.setdefault(label, ([], []))
        rows.extend(_from_json(trajopt))
        files.append(str(trajopt))
    for label, (rows, files) in planned.items():
        results = rows[: args.episodes]
        if results:
            summaries.append(summarize(_relabel(results, label)))
            commands.append(
                f"({label} rows read from {' + '.join(files)}: {len(results)} episodes)"
            )
    table = format_table(summaries)
    print(table)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / f"comparison_{task}.json").write_text(
        json.dumps({"summaries": summaries, "episodes": episodes}, indent=1)
    )
    command = "python baselines/rl/compare.py " + " ".join(sys.argv[1:] if argv is None else argv)
    section = "\n".join(
        [
            f"## {args.env} ({args.episodes} held-out episodes, goal human)",
            "",
            f"Command: `{command}` (equivalently, per row: "
            + "; ".join(f"`{c}`" if c.startswith("hrc") else c for c in commands)
            + ")",
            "",
            table,
            "",
            *([f"Rows left out: {'; '.join(skipped)}.", ""] if skipped else []),
            *(
                [
                    f"Rows read from {args.reuse} (made by the same command on the same list, "
                    f"not run again): {', '.join(reused)}.",
                    "",
                ]
                if reused
                else []
            ),
        ]
    )
    md = args.out / "comparison.md"
    header = "# Controller comparison (rollout harness)\n\n"
    text = md.read_text() if md.is_file() else header
    marker = f"## {args.env} "
    if marker in text:  # replace this task's section
        start = text.index(marker)
        end = text.find("\n## ", start + 1)
        text = text[:start] + section + ("" if end < 0 else "\n" + text[end + 1 :])
    else:
        text = text.rstrip("\n") + "\n\n" + section
    md.write_text(text)
    print(f"wrote {md}")


if __name__ == "__main__":
    main()
