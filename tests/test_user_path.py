"""The user's path: your own policy file and your own controller object evaluated like the
shipped ones, the video made of the evaluated episodes, and one-line errors before long work."""

from __future__ import annotations

import numpy as np
import pytest

from hrc_envs.cli import main
from hrc_envs.controllers.sb3 import POLICY_DIR
from hrc_envs.errors import InvalidInputError, UnknownNameError
from hrc_envs.eval.rollout import evaluate

ENV = "HRC-Handover-v0"


class Standing:
    """A controller of one's own: Pepper stands with its arm down."""

    name = "standing"

    def __init__(self) -> None:
        self.resets = 0

    def reset(self, seed, info) -> None:
        self.resets += 1

    def act(self, observation, info) -> np.ndarray:
        return np.zeros(8, dtype=np.float32)


def test_a_controller_object_is_evaluated_like_a_named_one():
    mine = Standing()
    results = evaluate(ENV, mine, 2, progress=False)
    named = evaluate(ENV, "zero", 2, progress=False)
    assert mine.resets == 2 and [r.controller for r in results] == ["standing"] * 2
    for a, b in zip(results, named, strict=True):  # zero actions both: the same episodes
        assert (a.steps, a.success, a.failure) == (b.steps, b.success, b.failure)
        assert a.min_human_robot_distance == pytest.approx(b.min_human_robot_distance)
    with pytest.raises(InvalidInputError, match="runs in this process"):
        evaluate(ENV, Standing(), 2, workers=2)
    with pytest.raises(InvalidInputError, match="reset"):
        evaluate(ENV, object(), 1)


def test_a_policy_file_of_ones_own_is_evaluated_with_its_normalisation():
    """The shipped handover policy, given as a file, acts as the shipped controller does."""
    path = POLICY_DIR / "ppo_handover.zip"
    mine = evaluate(ENV, "ppo", 2, controller_kwargs={"policy": str(path)}, progress=False)
    shipped = evaluate(ENV, "ppo", 2, progress=False)
    for a, b in zip(mine, shipped, strict=True):
        assert (a.steps, a.success, a.episode_return) == (b.steps, b.success, b.episode_return)


def test_the_cli_takes_a_policy_file_and_refuses_a_wrong_one(tmp_path, capsys):
    path = POLICY_DIR / "ppo_handover.zip"
    assert main(["rollout", "--controller", "ppo", "--policy", str(path), "--episodes", "1"]) == 0
    assert "ppo" in capsys.readouterr().out
    assert main(["rollout", "--controller", "scripted", "--policy", str(path)]) == 2
    assert "--controller ppo or sac" in capsys.readouterr().err
    missing = tmp_path / "nope.zip"
    assert main(["rollout", "--controller", "ppo", "--policy", str(missing)]) == 2
    assert "no file" in capsys.readouterr().err


def test_the_video_is_of_the_evaluated_episodes(tmp_path, capsys, monkeypatch):
    import hrc_envs.eval.rollout as rollout

    played = []
    run = rollout.run_episode

    def counting(env, controller, episode, **kwargs):
        played.append((episode, bool(kwargs.get("record"))))
        return run(env, controller, episode, **kwargs)

    monkeypatch.setattr(rollout, "run_episode", counting)
    video = tmp_path / "v.mp4"
    argv = ["rollout", "--episodes", "2", "--video", str(video), "--video-episodes", "1"]
    assert main(argv) == 0
    assert sorted(played) == [(0, True), (1, False)]  # each episode once; the first recorded
    assert video.is_file() and video.stat().st_size > 0
    assert "episodes 0..0" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--env", "HRC-Nope-v0"], "unknown env id 'HRC-Nope-v0'"),
        (["--video", "x.mp4", "--camera", "nope", "--episodes", "1"], "unknown camera 'nope'"),
        (["--video", "x.mp4", "--video-episodes", "0"], "--video-episodes must be >= 1"),
        (["--controller", "nope"], "unknown controller 'nope'"),
    ],
)
def test_bad_rollout_arguments_are_one_line_errors_before_any_episode(
    argv, message, capsys, monkeypatch, tmp_path
):
    import hrc_envs.eval.rollout as rollout

    monkeypatch.chdir(tmp_path)

    def never(*args, **kwargs):
        raise AssertionError("an episode ran before the bad argument was refused")

    monkeypatch.setattr(rollout, "run_episode", never)
    assert main(["rollout", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not (tmp_path / "x.mp4").exists()


def test_evaluate_refuses_a_bad_record_count_and_env_id():
    with pytest.raises(InvalidInputError, match="record must be"):
        evaluate(ENV, "zero", 2, record=3)
    with pytest.raises(UnknownNameError, match="valid: HRC-Handover-v0"):
        evaluate("HRC-Nope-v0", "zero", 1)


def test_the_version_is_printed(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0 and capsys.readouterr().out.startswith("hrc-envs ")


def test_the_cli_parser_is_built_without_torch():
    """``hrc-envs --help`` stays fast: the packages export lazily (torch loads on first use)."""
    import subprocess
    import sys

    code = (
        "import sys; from hrc_envs.cli import build_parser; build_parser(); "
        "print(sorted(m for m in ('torch', 'scipy', 'mujoco') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_every_planner_experiment_has_its_cli_verb():
    from hrc_envs.cli import build_parser
    from hrc_envs.plan.experiments import EXPERIMENTS

    parser = build_parser()
    for name in EXPERIMENTS:
        args = parser.parse_args(["plan", name, "--toy"])
        assert args.plan_command == name


def test_lazy_package_exports_resolve_and_list():
    import hrc_envs.data as data
    import hrc_envs.plan as plan
    import hrc_envs.predict as predict

    for package in (data, plan, predict):
        assert set(package.__all__) == set(package._lazy_exports)  # one list of public names
        for name in package.__all__:
            assert getattr(package, name) is not None, (package.__name__, name)
            assert name in dir(package)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        predict.nope  # noqa: B018


def test_a_public_name_that_is_also_a_submodule_stays_the_function():
    import importlib

    importlib.import_module("hrc_envs.predict.train")  # the submodule is imported...
    from hrc_envs.predict import train  # ...and the package's `train` is still the function

    assert callable(train) and train.__module__ == "hrc_envs.predict.train"


class _FakeRay:
    """Just enough of Ray's API to run ``evaluate``'s Ray path in this process."""

    def __init__(self, fail: Exception | None = None) -> None:
        self.fail, self.tasks = fail, 0

    def init(self, address=None, ignore_reinit_error=False):
        if self.fail is not None:
            raise self.fail

    def remote(self, fn):
        fake = self

        class Remote:
            @staticmethod
            def remote(job):
                fake.tasks += 1
                return fn(job)

        return Remote

    def wait(self, pending, num_returns=1):
        return pending[:num_returns], pending[num_returns:]

    def get(self, ref):
        return ref


def test_on_ray_every_episode_is_its_own_task(monkeypatch):
    import sys

    fake = _FakeRay()
    monkeypatch.setitem(sys.modules, "ray", fake)
    on_ray = evaluate(ENV, "zero", 3, ray_address="auto", progress=False)
    here = evaluate(ENV, "zero", 3, progress=False)
    assert fake.tasks == 3  # one per episode (not one per worker chunk)
    assert [(r.episode, r.steps, r.failure) for r in on_ray] == [
        (r.episode, r.steps, r.failure) for r in here
    ]


def test_a_ray_cluster_that_cannot_be_reached_is_a_one_line_error(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "ray", _FakeRay(ConnectionError("no cluster\nat all")))
    with pytest.raises(InvalidInputError, match="could not connect to Ray at 'auto'") as error:
        evaluate(ENV, "zero", 1, ray_address="auto")
    assert "\n" not in str(error.value)
    monkeypatch.setitem(sys.modules, "ray", None)  # not installed
    with pytest.raises(InvalidInputError, match=r"pip install 'hrc_envs\[ray\]'"):
        evaluate(ENV, "zero", 1, ray_address="auto")


@pytest.mark.skipif(
    not __import__("os").environ.get("HRC_ENVS_TEST_RAY")
    or __import__("importlib").util.find_spec("ray") is None,
    reason="starts a local Ray instance (a minute or two): needs ray and HRC_ENVS_TEST_RAY=1",
)
def test_a_local_ray_instance_runs_the_episodes_as_in_this_process():
    on_ray = evaluate(ENV, "zero", 2, ray_address="local", progress=False)
    here = evaluate(ENV, "zero", 2, progress=False)
    assert [(r.steps, r.failure) for r in on_ray] == [(r.steps, r.failure) for r in here]
