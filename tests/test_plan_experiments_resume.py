"""``hrc-envs plan ... --resume``: a run cut by its time budget and resumed equals one run."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import shutil
from pathlib import Path

import pytest

from hrc_envs.errors import InvalidInputError
from hrc_envs.plan import MethodConfig, SolverOptions
from hrc_envs.plan.cli import main
from hrc_envs.plan.experiments import ExperimentConfig, run_handover, write_rows
from hrc_envs.plan.experiments.resume import (
    atomic_write_text,
    check_settings,
    merge_rows,
    read_rows,
)
from hrc_envs.plan.toy import toy_episodes
from hrc_envs.predict import build_predictor

HANDOVER = [
    "handover", "--toy", "--episodes", "3", "--predictor", "zerovel",
    "--methods", "initial", "sample", "ours", "--max-iter", "2", "--samples", "4", "--quiet",
]  # fmt: skip
GOAL = [
    "goal", "--toy", "--episodes", "3", "--predictors", "zerovel",
    "--methods", "initial", "sample", "optim", "--max-iter", "2", "--samples", "4", "--quiet",
]  # fmt: skip
WALL = "solve_time_s"  # the only column that is not deterministic


def _table(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return [{k: v for k, v in row.items() if k != WALL} for row in csv.DictReader(f)]


def _with(argv: list[str], flag: str, value: str) -> list[str]:
    """``argv`` with the value after ``flag`` replaced."""
    out = list(argv)
    out[out.index(flag) + 1] = value
    return out


def _run(argv: list[str], out: Path, *more: str) -> int:
    return main([*argv, "--out", str(out), *more])


@pytest.fixture(scope="module", params=["handover", "goal"])
def runs(request, tmp_path_factory):  # type: ignore[no-untyped-def]
    """One uninterrupted run of 3 toy episodes, and one cut after its first episode."""
    argv = HANDOVER if request.param == "handover" else GOAL
    base = tmp_path_factory.mktemp(request.param)
    whole, cut = base / "whole", base / "cut"
    assert _run(argv, whole) == 0
    assert _run(argv, cut, "--time-budget", "0") == 0  # the budget stops after one episode
    return request.param, argv, whole, cut


def _resumed(runs, tmp_path: Path) -> Path:  # type: ignore[no-untyped-def]
    _, argv, _, cut = runs
    out = tmp_path / "resumed"
    shutil.copytree(cut, out)
    assert _run(argv, out, "--resume") == 0
    return out


def test_a_run_cut_by_its_budget_then_resumed_gives_the_rows_of_one_run(runs, tmp_path) -> None:  # type: ignore[no-untyped-def]
    name, _, whole, cut = runs
    assert {r["episode"] for r in _table(cut / f"{name}_episodes.csv")} == {"0"}
    out = _resumed(runs, tmp_path)
    rows = _table(out / f"{name}_episodes.csv")
    assert rows == _table(whole / f"{name}_episodes.csv")
    assert [r["episode"] for r in rows].count("2") > 0  # the resumed part really ran
    assert _table(out / f"{name}.csv") == _table(whole / f"{name}.csv")
    record = json.loads((out / f"{name}_run.json").read_text())
    assert [c["positions"] for c in record["chunks"]] == [[0], [1, 2]]
    assert all(c["finished"] for c in record["chunks"])
    text = (out / f"{name}.md").read_text()
    assert "- episodes: 3; rows from 2 runs joined by `--resume`" in text
    assert "## Chunks" in text and "| 2 | 1-2 | 2 | `hrc-envs plan" in text


def test_a_cut_run_says_how_many_episodes_its_table_holds(runs) -> None:  # type: ignore[no-untyped-def]
    name, _, _, cut = runs
    text = (cut / f"{name}.md").read_text()
    assert "- episodes: 1 of 3 (the first 1 of the list: the time budget of 0 s was spent)" in text
    assert "## Chunks" not in text


def test_resuming_a_finished_run_runs_nothing_and_keeps_its_rows(runs, tmp_path) -> None:  # type: ignore[no-untyped-def]
    name, argv, whole, _ = runs
    out = tmp_path / "again"
    shutil.copytree(whole, out)
    before = (out / f"{name}_episodes.csv").read_text()
    assert _run(argv, out, "--resume") == 0
    assert (out / f"{name}_episodes.csv").read_text() == before  # same text, times included
    record = json.loads((out / f"{name}_run.json").read_text())
    assert [c["positions"] for c in record["chunks"]] == [[0, 1, 2], []]


def test_other_settings_are_refused_naming_the_difference(runs, tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    name, argv, _, cut = runs
    out = tmp_path / "other"
    shutil.copytree(cut, out)
    before = (out / f"{name}_episodes.csv").read_text()
    assert _run(_with(argv, "--max-iter", "3"), out, "--resume") == 2
    err = capsys.readouterr().err
    assert "other settings" in err and "max_iter: 2 there, 3 now" in err
    assert _run([*argv, "--seed", "1"], out, "--resume") == 2
    err = capsys.readouterr().err
    assert "seed: 0 there, 1 now" in err and "episodes_digest" in err
    assert (out / f"{name}_episodes.csv").read_text() == before  # nothing overwritten


def test_resume_without_a_previous_run_is_a_clear_error(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    assert _run(HANDOVER, tmp_path / "empty", "--resume") == 2
    err = capsys.readouterr().err
    assert "no " in err and "handover_episodes.csv to resume" in err


def test_hand_written_notes_survive_a_resumed_run(runs, tmp_path) -> None:  # type: ignore[no-untyped-def]
    name, argv, _, cut = runs
    out = tmp_path / "notes"
    shutil.copytree(cut, out)
    md = out / f"{name}.md"
    note = "## Notes (added after the run)\n\n- a hand-written note: 1 of 3 episodes.\n"
    md.write_text(md.read_text() + "\n" + note)
    assert _run(argv, out, "--resume") == 0
    text = md.read_text()
    assert text.endswith(note) and text.count("## Notes (added after the run)") == 1
    assert text.index("## Chunks") < text.index("## Notes")


def test_rows_from_before_run_records_resume_with_the_settings_of_their_command(
    runs, tmp_path, capsys
) -> None:  # type: ignore[no-untyped-def]
    name, argv, whole, cut = runs
    out = tmp_path / "legacy"
    shutil.copytree(cut, out)
    (out / f"{name}_run.json").unlink()  # as the tables committed before --resume existed
    assert _run(argv, out, "--resume") == 0
    assert _table(out / f"{name}_episodes.csv") == _table(whole / f"{name}_episodes.csv")
    record = json.loads((out / f"{name}_run.json").read_text())
    assert record["chunks"][0]["positions"] == [0]
    assert "settings read from the .md's command" in record["chunks"][0]["note"]
    # a legacy run of other settings (its command says --max-iter 2) is refused
    shutil.copytree(cut, tmp_path / "legacy2")
    (tmp_path / "legacy2" / f"{name}_run.json").unlink()
    assert _run(_with(argv, "--max-iter", "5"), tmp_path / "legacy2", "--resume") == 2
    assert "max_iter: 2 there, 5 now" in capsys.readouterr().err


def test_an_incomplete_episode_in_the_csv_is_run_again(runs, tmp_path) -> None:  # type: ignore[no-untyped-def]
    name, argv, whole, _ = runs
    out = tmp_path / "partial"
    shutil.copytree(whole, out)
    path = out / f"{name}_episodes.csv"
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:-1]))  # the last episode lost its last row
    assert _run(argv, out, "--resume") == 0
    assert _table(path) == _table(whole / f"{name}_episodes.csv")
    record = json.loads((out / f"{name}_run.json").read_text())
    assert record["chunks"][-1]["positions"] == [2]


def test_rows_of_an_episode_outside_the_list_are_refused(runs, tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    name, argv, _, cut = runs
    out = tmp_path / "foreign"
    shutil.copytree(cut, out)
    path = out / f"{name}_episodes.csv"
    text = path.read_text().splitlines(keepends=True)
    path.write_text(text[0] + "".join(line.replace(",0,", ",7,", 1) for line in text[1:]))
    assert _run(argv, out, "--resume") == 2
    assert "episode 7, which is not in the list of 3 episodes" in capsys.readouterr().err


def test_the_runners_checkpoint_every_episode_and_skip_prior_ones() -> None:
    episodes = toy_episodes("handover", 3)
    seen: list[int] = []
    config = ExperimentConfig(
        method=MethodConfig(solver=SolverOptions(max_iter=1)),
        on_episode=lambda rows: seen.append(len(rows)),
    )
    first = run_handover(episodes, build_predictor("zerovel"), ("initial",), config)
    assert seen == [1, 2, 3] and [r["episode"] for r in first.rows] == [0, 1, 2]
    prior = tuple(r for r in first.rows if r["episode"] != 1)
    seen.clear()
    again = run_handover(
        episodes, build_predictor("zerovel"), ("initial",),
        dataclasses.replace(config, prior_rows=prior),
    )  # fmt: skip
    assert seen == [3]  # only episode 1 ran
    assert [r["episode"] for r in again.rows] == [0, 1, 2]  # in list order


def test_csv_cells_read_back_with_their_types(tmp_path) -> None:  # type: ignore[no-untyped-def]
    rows = [
        {"method": "ours", "episode": 0, "ok": True, "x": 0.1 + 0.2, "n": 12, "v": math.nan},
        {"method": "alpha_R=1", "episode": 1, "ok": False, "x": -1e-300, "n": None, "v": 1.0},
    ]
    path = tmp_path / "rows.csv"
    write_rows(path, rows)
    back = read_rows(path)
    assert back[0]["x"] == 0.1 + 0.2 and back[0]["ok"] is True and back[0]["n"] == 12
    assert math.isnan(back[0]["v"]) and back[1]["n"] is None and back[1]["x"] == -1e-300
    assert back[1]["method"] == "alpha_R=1" and back[1]["ok"] is False
    write_rows(tmp_path / "again.csv", back)
    assert (tmp_path / "again.csv").read_text() == path.read_text()


def test_bad_files_and_rows_are_clear_errors(tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "x.csv"
    path.write_text("method,value\nours,1\n")
    with pytest.raises(InvalidInputError, match="no 'episode' column"):
        read_rows(path)
    with pytest.raises(InvalidInputError, match=r"episodes \[5\] are not in the episode list"):
        merge_rows([{"episode": 5}], [], [0, 1])
    with pytest.raises(InvalidInputError, match=r"alphas: \[1.0\] there, \[2.0\] now"):
        check_settings({"alphas": [1.0]}, {"alphas": [2.0]}, "x")
    check_settings({"seed": 0}, {"seed": 0, "new_key": 1}, "x")  # keys new since then: fine


def test_atomic_writes_leave_no_temporary_files(tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "a.md"
    atomic_write_text(path, "one")
    atomic_write_text(path, "two")
    assert path.read_text() == "two" and [p.name for p in tmp_path.iterdir()] == ["a.md"]


@pytest.mark.parametrize(
    "name", ["goal", "collision", "avoidance", "handover", "sweep", "pick_handover"]
)
def test_every_option_that_decides_the_rows_is_a_checked_setting(name) -> None:  # type: ignore[no-untyped-def]
    import argparse

    from hrc_envs.plan.cli import add_plan_commands, run_settings

    parser = argparse.ArgumentParser()
    add_plan_commands(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["plan", name, "--toy"])
    not_rows = {"command", "plan_command", "func", "argv", "out", "time_budget", "quiet", "resume"}
    assert set(vars(args)) - not_rows <= set(run_settings(args))
