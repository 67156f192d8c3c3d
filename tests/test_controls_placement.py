"""The controls-placement experiment (thesis Table 4.5 counterpart) in a small version."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest
import torch

from hrc_envs.predict import PLACEMENTS, build_predictor

SCRIPT = Path(__file__).resolve().parents[1] / "baselines" / "predict" / "controls_placement.py"


@pytest.fixture(scope="module")
def cp():
    spec = importlib.util.spec_from_file_location("controls_placement", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["controls_placement"] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # tiny ops: a second thread only waits (and spins when cores are busy)
    yield module
    torch.set_num_threads(threads)
    sys.modules.pop("controls_placement", None)


def test_the_sinus_is_the_base_height_of_a_constant_state(cp) -> None:
    data = cp.SinusWindows(3, history=5, horizon=4, seed=0)
    history, future = data[0]
    assert history.shape == (5, 66) and future.shape == (4, 66)
    assert torch.count_nonzero(history[:, [0, 1, *range(3, 66)]]) == 0
    assert history[:, cp.SIGNAL].abs().max() > 0.1


@pytest.mark.parametrize("placement", list(PLACEMENTS))
def test_the_goal_solver_hits_the_goal_with_small_controls(cp, placement: str) -> None:
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        base = build_predictor("pvred", hidden=10, layers=2, output_scale=1.0).eval()
    model = cp._model_for(base, placement)
    history = cp.SinusWindows(4, history=8, horizon=6, seed=1).states[:, :8]
    # on the solver's (autograd) path: inference rollouts agree with it to rounding, not bitwise
    free = base.rollout(history, 6)[:, -1, cp.SIGNAL].detach()
    goal = free + torch.tensor([0.02, -0.02, 0.01, 0.0])
    u, pred = cp.solve_goal(model, history, goal, 6, iterations=20)
    assert u.shape == (4, 6, model.controls_dim)
    assert torch.allclose(pred[:, -1, cp.SIGNAL], goal, atol=1e-4)
    assert torch.count_nonzero(u[3]) == 0  # already on the goal: no control at all
    if model.controls_dim == 3:  # pose-space controls move z only
        assert torch.count_nonzero(u[..., :2]) == 0


def test_a_small_experiment_names_a_winner_per_model_and_writes_the_tables(cp, tmp_path) -> None:
    config = cp.ExperimentConfig(
        layers=(1,),
        seeds=(0,),
        hidden=8,
        history=10,
        horizon=8,
        train_curves=64,
        val_curves=16,
        test_curves=8,
        epochs=2,
        max_steps=4,
        workers=1,
        solver_iterations=8,
    )
    rows = cp.run(config, tmp_path / "runs")
    assert [r.placement for r in rows] == list(PLACEMENTS)
    reached = {r.placement: r.goal_met for r in rows}
    assert all(
        reached[p] == 1.0 for p in ("pose", "fd_input", "output")
    )  # pose-space controls move z itself
    assert all(0.0 <= r.goal_met <= 1.0 and r.error == r.error for r in rows)
    assert len({r.error_free for r in rows}) == 1
    wins = cp.winners(rows)
    assert list(wins) == [(1, 0)] and reached[wins[(1, 0)]] == 1.0
    csv_path, md_path = cp.write(rows, tmp_path / "out", config, "python cmd --x", 1.0)
    md = md_path.read_text()
    assert md.splitlines()[3] == "python cmd --x"
    assert f"| {wins[(1, 0)]} | 1 |" in md
    assert csv_path.read_text().splitlines()[1].startswith("layers,seed,placement")
    assert cp.steps_per_model(config) == 4
