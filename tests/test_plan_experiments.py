"""Smoke tests of the experiment runners, the results files and the ``plan`` command line."""

from __future__ import annotations

import argparse
import csv

import pytest
import torch

from hrc_envs.plan import MethodConfig, SolverOptions, TaskConfig
from hrc_envs.plan.cli import add_plan_commands, main
from hrc_envs.plan.experiments import (
    ExperimentConfig,
    run_avoidance,
    run_collision,
    run_goal,
    run_handover,
    run_pick_handover,
    run_sweep,
    write_results,
)
from hrc_envs.plan.toy import toy_episodes
from hrc_envs.predict import build_predictor

CONFIG = ExperimentConfig(
    task=TaskConfig(horizon=10),
    method=MethodConfig(solver=SolverOptions(max_iter=8), samples=6, sample_rounds=1),
)


@pytest.fixture(scope="module")
def predictor():  # type: ignore[no-untyped-def]
    torch.manual_seed(0)
    return build_predictor("pvred", hidden=8)


def test_handover_runner_gives_rows_and_a_summary_per_method(predictor, tmp_path) -> None:  # type: ignore[no-untyped-def]
    episodes = toy_episodes("handover", 2)
    result = run_handover(episodes, predictor, ("initial", "ours"), CONFIG)
    assert len(result.rows) == 4
    assert [r["method"] for r in result.summary] == ["initial", "ours"]
    assert {"success", "handover_loss", "sparc", "ldlj", "neg_msj"} <= set(result.columns)
    paths = write_results(result, tmp_path, "hrc-envs plan handover --episodes 2")
    text = paths["markdown"].read_text()
    assert "Command: `hrc-envs plan handover --episodes 2`" in text and "| ours |" in text
    with paths["csv"].open() as f:
        assert len(list(csv.DictReader(f))) == 2
    assert paths["plot"].stat().st_size > 0


def test_avoidance_runner_scores_table_5_1(predictor) -> None:  # type: ignore[no-untyped-def]
    result = run_avoidance(toy_episodes("avoidance", 1), predictor, ("initial", "ours"), CONFIG)
    row = result.rows[0]
    assert {"hand_goal_distance", "robot_goal_distance", "collision", "success"} <= set(row)


def test_sweep_runner_groups_by_alpha(predictor) -> None:  # type: ignore[no-untyped-def]
    result = run_sweep(toy_episodes("handover", 1), predictor, (1.0, 100.0), config=CONFIG)
    assert [r["alpha_robot"] for r in result.summary] == [1.0, 100.0]


def test_pick_handover_runner_covers_both_configurations(predictor) -> None:  # type: ignore[no-untyped-def]
    result = run_pick_handover(
        toy_episodes("pick_handover", 1), predictor, ("ours",), config=CONFIG
    )
    assert [r["method"] for r in result.summary] == ["ours/human", "ours/joint"]
    assert "picked_by_robot" in result.rows[0]


def test_prediction_runners_report_errors_by_horizon(predictor) -> None:  # type: ignore[no-untyped-def]
    episodes = toy_episodes("avoidance", 1)
    models = {"zerovel": build_predictor("zerovel"), "pvred": predictor}
    goal = run_goal(episodes, models, ("initial", "optim"), CONFIG)
    assert len(goal.summary) == 4 and "base@0.4" in goal.columns
    assert "Mean arm angle (rad) error" in goal.tables
    coll = run_collision(episodes, {"pvred": predictor}, ("initial", "with_coll"), CONFIG)
    assert {"collision", "min_clearance"} <= set(coll.columns)


def test_the_plan_command_writes_the_command_line_into_the_results(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    argv = [
        "plan", "goal", "--toy", "--episodes", "1", "--predictors", "zerovel",
        "--methods", "initial", "optim", "--max-iter", "5", "--out", str(tmp_path), "--quiet",
    ]  # fmt: skip
    assert main(argv) == 0
    text = (tmp_path / "goal.md").read_text()
    assert "Command: `hrc-envs plan goal --toy --episodes 1" in text
    assert "zerovel (no weights)" in text
    assert "| zerovel | optim |" in capsys.readouterr().out


def test_add_plan_commands_registers_every_experiment() -> None:
    parser = argparse.ArgumentParser()
    add_plan_commands(parser.add_subparsers(dest="command"))
    for name in ("goal", "collision", "avoidance", "handover", "sweep", "pick_handover"):
        args = parser.parse_args(["plan", name, "--toy"])
        assert args.plan_command == name and callable(args.func)


def test_an_unknown_predictor_is_a_clear_error(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    code = main(
        ["handover", "--toy", "--episodes", "1", "--predictor", "nope", "--out", str(tmp_path)]
    )
    assert code == 2
    assert "neither an architecture" in capsys.readouterr().err


def test_a_time_budget_keeps_the_first_whole_episodes_of_every_variant() -> None:
    from hrc_envs.plan.experiments import episodes_done

    episodes = toy_episodes("handover", 3)
    config = ExperimentConfig(
        method=MethodConfig(solver=SolverOptions(max_iter=2)), time_budget_s=0.0
    )
    result = run_sweep(episodes, build_predictor("zerovel"), (1.0, 100.0), config=config)
    assert episodes_done(result.rows) == 1  # the budget is spent after the first episode
    assert {r["episode"] for r in result.rows} == {episodes[0].index}
    assert sorted(r["alpha_robot"] for r in result.rows) == [1.0, 100.0]
    assert {r["method"] for r in result.rows} == {"alpha_R=1", "alpha_R=100"}
