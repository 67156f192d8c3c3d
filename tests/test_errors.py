"""Tests of hrc_envs.errors and hrc_envs.files: messages that say what is valid, atomic writes."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest

from hrc_envs.errors import UnknownNameError, closest, did_you_mean
from hrc_envs.files import atomic_write, atomic_write_text


def test_unknown_name_error_builds_a_one_line_message_with_the_valid_names_and_a_hint():
    err = UnknownNameError("planning method", "our", ("ours", "initial"))
    assert str(err) == (
        "unknown planning method 'our'; valid planning methods: 'ours', 'initial'. "
        "Did you mean 'ours'?"
    )
    assert isinstance(err, KeyError) and "\n" not in str(err)
    assert str(pickle.loads(pickle.dumps(err))) == str(err)


def test_unknown_name_error_takes_a_written_message_too():
    assert str(UnknownNameError("no such thing; valid: a, b")) == "no such thing; valid: a, b"


def test_did_you_mean_names_the_closest_names_or_nothing():
    assert did_you_mean("rWirst", ("rWrist", "lWrist", "head")) == " Did you mean 'rWrist'?"
    assert did_you_mean("rWirst", ("rWrist", "lWrist"), 2) == " Did you mean: 'rWrist', 'lWrist'?"
    assert did_you_mean("zzz", ("rWrist",)) == ""
    assert closest("pvrd", ["pvred", "basic"]) == ["pvred"]


def test_atomic_write_leaves_the_target_untouched_and_no_temporary_file_on_failure(tmp_path: Path):
    target = tmp_path / "sub" / "table.csv"
    atomic_write_text(target, "a,b\r\n1,2\r\n")
    assert target.read_bytes() == b"a,b\r\n1,2\r\n"

    def fail(tmp: Path) -> None:
        assert tmp.suffix == ".csv" and tmp.parent == target.parent
        tmp.write_text("half")
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        atomic_write(target, fail)
    assert target.read_bytes() == b"a,b\r\n1,2\r\n"
    assert sorted(p.name for p in target.parent.iterdir()) == ["table.csv"]


def test_one_predictor_spec_grammar_serves_the_cli_and_the_controller():
    from hrc_envs.errors import InvalidInputError
    from hrc_envs.predict import ZeroVelocity
    from hrc_envs.predict.spec import load_predictor

    model, what = load_predictor("zerovel")
    assert isinstance(model, ZeroVelocity) and what == "zerovel (no weights)"
    assert load_predictor(model)[0] is model
    untrained, what = load_predictor("untrained-basic", seed=3)
    assert untrained.arch == "basic" and "torch seed 3" in what
    with pytest.raises(InvalidInputError, match=r"neither an architecture.*Did you mean 'pvred'"):
        load_predictor("pvrd")
    with pytest.raises(UnknownNameError, match="valid: zerovel, basic"):
        load_predictor("untrained-nope")
