"""The package is installable and carries its MJCF models."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import hrc_envs
from hrc_envs.kinematics import human

ROOT = Path(__file__).resolve().parents[1]


def test_state_layout_has_66_names():
    assert len(human.STATE_NAMES) == 66
    assert hrc_envs.__version__


@pytest.mark.skipif(not (ROOT / "pyproject.toml").is_file(), reason="needs the source tree")
def test_built_wheel_contains_the_mjcf_models(tmp_path):
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(tmp_path),
            str(ROOT),
        ],
        check=True,
    )
    (wheel,) = tmp_path.glob("hrc_envs-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for model in ("kitchen/kitchen.xml", "pepper/pepper.xml", "human/human.xml"):
        assert f"hrc_envs/assets/mjcf/{model}" in names
    assert "hrc_envs/py.typed" in names
    assert "hrc_envs/controllers/policies/ppo_handover.zip" in names  # the shipped RL policy
    assert "hrc_envs/controllers/policies/ppo_handover_obsnorm.npz" in names
    assert "hrc_envs/envs/shipped_lists/avoidance-train-seed0-h160.json" in names  # lists
