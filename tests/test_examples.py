"""Every example in ``examples/`` runs (with small arguments) and prints what it promises."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = {
    "own_controller.py": (["--episodes", "1"], "face_and_approach"),
    "pettingzoo_loop.py": (["--steps", "30"], "returns:"),
    "planner_episode.py": (["--max-iter", "10"], "solves"),
    "train_ppo.py": (
        ["--steps", "512", "--n-envs", "2", "--episodes", "1", "--eval-episodes", "1"],
        "| ppo |",
    ),
}


def test_every_example_is_tested():
    assert {p.name for p in (ROOT / "examples").glob("*.py")} == set(EXAMPLES)


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_the_example_runs(name, tmp_path):
    args, expected = EXAMPLES[name]
    if name == "train_ppo.py":
        args = [*args, "--out", str(tmp_path / "ppo")]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run(
        [sys.executable, str(ROOT / "examples" / name), *args],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert expected in done.stdout, done.stdout[-2000:]


def test_an_own_controller_runs_from_the_command_line(tmp_path):
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT / "examples")}

    def rollout(controller: str) -> subprocess.CompletedProcess:
        command = [sys.executable, "-m", "hrc_envs.cli", "rollout", "--episodes", "1"]
        return subprocess.run(
            [*command, "--controller", controller],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )

    done = rollout("own_controller:FaceAndApproach")
    assert done.returncode == 0 and "face_and_approach" in done.stdout, done.stderr[-2000:]
    wrong = rollout("own_controller:Nope")
    assert wrong.returncode == 2 and "cannot import 'Nope'" in wrong.stderr
    assert len(wrong.stderr.strip().splitlines()) == 1
