"""Tests of the predictor models (hrc_envs.predict): shapes, exactness, gradients, invariances."""

from __future__ import annotations

import math

import pytest
import torch

from hrc_envs.errors import DataFormatError, InvalidInputError, UnknownNameError
from hrc_envs.kinematics.rotations import (
    euler_xyz_to_matrix,
    rotation_6d_to_euler_xyz,
    rotation_6d_to_matrix,
)
from hrc_envs.predict import (
    ARCHITECTURES,
    PLACEMENTS,
    POSE6D_DIM,
    PVRED,
    MotionPredictor,
    PredictorConfig,
    build_predictor,
    load_checkpoint,
    pose6d_to_state,
    read_checkpoint,
    save_checkpoint,
    state_to_pose6d,
)
from hrc_envs.predict.representation import (
    from_heading_frame,
    heading_frame,
    points_to_heading_frame,
    to_heading_frame,
)

RECURRENT = ("basic", "residual", "pvred", "goal_pvred")


def _history(batch: int = 2, frames: int = 20, seed: int = 0, dtype=torch.float32) -> torch.Tensor:
    """Smooth random motion: a walking base and oscillating joints, ``[B, frames, 66]``."""
    g = torch.Generator().manual_seed(seed)
    t = torch.arange(frames, dtype=torch.float64)[None, :, None] * 0.05
    freq = 1 + 2 * torch.rand(batch, 1, 66, generator=g, dtype=torch.float64)
    phase = 2 * math.pi * torch.rand(batch, 1, 66, generator=g, dtype=torch.float64)
    q = 0.3 * torch.sin(2 * math.pi * freq * t + phase)
    q[..., 0] += 2 * torch.rand(batch, 1, generator=g, dtype=torch.float64) + 0.8 * t[..., 0]
    q[..., 1] += 2 * torch.rand(batch, 1, generator=g, dtype=torch.float64) - 1
    q[..., 2] = 0.9 + 0.02 * q[..., 2]
    q[..., 5] += 3 * torch.rand(batch, 1, generator=g, dtype=torch.float64)
    return q.to(dtype)


def _goal(batch: int = 2, seed: int = 1, dtype=torch.float32) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return (torch.rand(batch, 6, generator=g) * 2 - 1).to(dtype)


def _model(arch: str, **kw) -> MotionPredictor:
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        return build_predictor(arch, hidden=kw.pop("hidden", 16), **kw).eval()


def _goal_for(model: MotionPredictor, batch: int = 2, dtype=torch.float32) -> torch.Tensor | None:
    return _goal(batch, dtype=dtype) if model.takes_goal else None


def _placements_for(arch: str) -> list[str]:
    return [n for n, p in PLACEMENTS.items() if p.velocity is None or arch.endswith("pvred")]


# ---------------------------------------------------------------------------------------- shapes


@pytest.mark.parametrize("arch", ARCHITECTURES)
@pytest.mark.parametrize("batch", [1, 3])
def test_rollout_returns_batch_horizon_66_for_every_arch(arch: str, batch: int) -> None:
    model = _model(arch, layers=2) if arch != "zerovel" else build_predictor(arch)
    out = model.rollout(_history(batch), 7, goal=_goal_for(model, batch))
    assert out.shape == (batch, 7, 66)
    assert out.dtype == torch.float32
    assert torch.isfinite(out).all()
    frame, _ = model.step(model.encode(_history(batch)), goal=_goal_for(model, batch))
    assert frame.shape == (batch, 66)


def test_calling_the_module_is_rollout() -> None:
    model = _model("pvred")
    with torch.no_grad():
        assert torch.equal(model(_history(), 4), model.rollout(_history(), 4))


# ----------------------------------------------------------------------------------- exactness


@pytest.mark.parametrize("arch", ARCHITECTURES)
@pytest.mark.parametrize("grad", [False, True])
def test_rollout_equals_repeated_step_exactly_with_autograd_and_to_rounding_without(
    arch: str, grad: bool
) -> None:
    """With autograd, rollout and step share one code path: bit for bit. Without, rollout runs
    the inference kernel (biases summed inside the matrix products): its internal frames equal
    the stepped ones to float32 rounding (1e-6 of the largest value). The comparison is made on
    the internal 129-vectors because the Euler conversion amplifies rounding where a raw 6-D
    output is far from orthonormal. zerovel has no kernel and stays exact."""
    model = _model(arch, layers=2) if arch != "zerovel" else build_predictor(arch)
    history, goal = _history(3), _goal_for(model, 3)
    with torch.set_grad_enabled(grad):
        out = model.rollout(history, 9, goal=goal)
        out6d = model.rollout_6d(history, 9, goal=goal)
        state, frames, internal = model.encode(history), [], []
        for _ in range(9):
            frame, state = model.step(state, goal=goal)
            frames.append(frame)
            internal.append(getattr(state, "frame", None))
    stepped = torch.stack(frames, dim=1)
    if grad or arch == "zerovel":
        assert torch.equal(out, stepped)
        return
    assert not out.requires_grad
    stepped6d = torch.stack(internal, dim=1)
    if state.heading is not None:
        stepped6d = from_heading_frame(stepped6d, state.heading)
    assert (out6d - stepped6d).abs().max() <= 1e-6 * stepped6d.abs().max()
    assert torch.equal(out, pose6d_to_state(out6d))


@pytest.mark.parametrize("arch", RECURRENT)
def test_controlled_rollout_equals_repeated_step_exactly_for_every_placement(arch: str) -> None:
    """On the autograd path (weights require grad); the inference kernel with controls is
    compared with it in test_predict_fastpath.py."""
    history, goal = _history(3), _goal(3)
    for placement in _placements_for(arch):
        model = _model(arch, hidden=13, controls=placement)
        g = goal if model.takes_goal else None
        u = 0.01 * torch.randn(3, 6, model.controls_dim, generator=torch.Generator().manual_seed(2))
        out = model.rollout(history, 6, u, g)
        assert out.requires_grad
        state, frames = model.encode(history), []
        for k in range(6):
            frame, state = model.step(state, u[:, k], g)
            frames.append(frame)
        assert torch.equal(out, torch.stack(frames, dim=1)), placement


@pytest.mark.parametrize("arch", RECURRENT)
@pytest.mark.parametrize(("grad", "batch"), [(False, 1), (False, 2), (True, 2)])
def test_zero_controls_reproduce_the_uncontrolled_rollout_exactly(
    arch: str, grad: bool, batch: int
) -> None:
    """Autograd (grad), the torch inference kernel (batch 2) and the NumPy one (batch 1)."""
    history = _history(batch)
    for placement in _placements_for(arch):
        model = _model(arch, hidden=13, layers=2, controls=placement)
        g = _goal_for(model, batch)
        zeros = torch.zeros(batch, 8, model.controls_dim)
        with torch.set_grad_enabled(grad):
            plain = model.rollout(history, 8, goal=g)
            zero = model.rollout(history, 8, zeros, goal=g)
        assert torch.equal(plain, zero), placement


@pytest.mark.parametrize("arch", ["basic", "residual", "pvred"])
@pytest.mark.parametrize("layers", [1, 3])
@pytest.mark.parametrize("batch", [1, 3])
def test_inference_fast_path_matches_the_autograd_path_to_float32_rounding(
    arch: str, layers: int, batch: int
) -> None:
    """Not bit for bit since the inference kernel sums the biases inside its matrix products:
    within 1e-6 of the largest value (float32 rounding over 11 recurrent steps), compared on the
    internal 129-vectors (the Euler conversion amplifies rounding for far from orthonormal raw
    6-D outputs of a random model)."""
    model = _model(arch, hidden=13, layers=layers)
    history = _history(batch)
    with torch.inference_mode():
        fast = model.rollout_6d(history, 11)
    slow = model.rollout_6d(history, 11)  # parameters require grad: the step-by-step path
    assert slow.requires_grad
    slow = slow.detach()
    assert (fast - slow).abs().max() <= 1e-6 * slow.abs().max()


def test_zerovel_repeats_the_last_observed_frame_exactly() -> None:
    model = build_predictor("zerovel")
    history = _history(2)
    out = model.rollout(history, 5)
    assert torch.equal(out, history[:, -1:].expand(2, 5, 66))
    assert list(model.parameters()) == []


def test_controls_change_the_prediction_at_every_placement() -> None:
    history = _history(2)
    base = _model("pvred")
    with torch.no_grad():
        plain = base.rollout(history, 5)
        for placement in PLACEMENTS:
            model = base.with_controls(placement)
            u = torch.full((2, 5, model.controls_dim), 0.05)
            assert not torch.allclose(model.rollout(history, 5, u), plain), placement


def test_with_controls_shares_the_weights() -> None:
    model = _model("pvred")
    other = model.with_controls("output")
    assert other.config.controls == "output" and model.config.controls == "fd_input"
    assert other.input_weight is model.input_weight
    with torch.no_grad():
        model.input_weight.add_(1.0)
        assert torch.equal(other.input_weight, model.input_weight)


def test_fewer_controls_act_on_the_first_internal_coordinates() -> None:
    model = _model("pvred")
    small = model.with_controls("fd_input", controls_dim=3)
    u3 = 0.1 * torch.randn(2, 5, 3, generator=torch.Generator().manual_seed(0))
    padded = torch.cat((u3, torch.zeros(2, 5, POSE6D_DIM - 3)), dim=-1)
    with torch.no_grad():
        assert torch.equal(small.rollout(_history(), 5, u3), model.rollout(_history(), 5, padded))


# ------------------------------------------------------------------------------------ gradients


@pytest.mark.parametrize(
    ("arch", "placement", "dim"),
    [
        ("pvred", "fd_input", None),  # the default: all 129 coordinates
        ("pvred", "fd_input", 9),
        ("pvred", "hidden_fd", 8),
        ("pvred", "output", 9),
        ("residual", "pose_fd", 9),
        ("goal_pvred", "velocity", 9),
    ],
)
def test_rollout_gradients_wrt_controls_pass_gradcheck(
    arch: str, placement: str, dim: int | None
) -> None:
    model = _model(arch, hidden=8, layers=1, controls=placement, controls_dim=dim)
    model = model.double().eval()
    history = _history(1, frames=6, dtype=torch.float64)
    goal = _goal(1, dtype=torch.float64) if model.takes_goal else None
    g = torch.Generator().manual_seed(0)
    u = 0.01 * torch.randn(1, 3, model.controls_dim, generator=g, dtype=torch.float64)
    assert torch.autograd.gradcheck(
        lambda c: model.rollout(history, 3, c, goal),
        (u.requires_grad_(),),
        eps=1e-6,
        atol=1e-5,
        fast_mode=dim is None,  # a random projection of the full Jacobian: 387 inputs
    )


def test_gradients_reach_the_history_and_the_weights() -> None:
    model = _model("pvred").train()
    history = _history().requires_grad_()
    model.rollout(history, 4).sum().backward()
    assert history.grad is not None and history.grad.abs().sum() > 0
    assert all(p.grad is not None for p in model.parameters())


# ---------------------------------------------------------------------------- representation


def test_6d_conversion_round_trips_the_state() -> None:
    g = torch.Generator().manual_seed(0)
    state = torch.rand(50, 66, generator=g, dtype=torch.float64) * 2 - 1
    state[:, 3:] *= 2.5  # |a|, |c| < 2.5 < pi; |b| < pi/2 below
    state.view(50, 22, 3)[:, 1:, 1] *= 0.6
    back = pose6d_to_state(state_to_pose6d(state))
    assert torch.allclose(back, state, atol=1e-9)


def test_6d_to_state_matches_the_kinematics_conversion_on_raw_outputs() -> None:
    d6 = torch.randn(200, 21, 6, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    pose = torch.cat((torch.zeros(200, 3, dtype=torch.float64), d6.flatten(1)), dim=1)
    ours = pose6d_to_state(pose)[:, 3:].unflatten(-1, (21, 3))
    assert torch.allclose(euler_xyz_to_matrix(ours), rotation_6d_to_matrix(d6), atol=1e-9)
    assert torch.allclose(ours, rotation_6d_to_euler_xyz(d6), atol=1e-9)


def test_6d_to_state_of_one_frame_does_not_depend_on_the_rest_of_the_tensor() -> None:
    pose = torch.randn(7, 13, POSE6D_DIM, generator=torch.Generator().manual_seed(2))
    whole = pose6d_to_state(pose)
    assert all(torch.equal(whole[:, t], pose6d_to_state(pose[:, t])) for t in range(13))


def test_heading_frame_round_trips_poses_and_puts_the_base_at_the_origin() -> None:
    pose = state_to_pose6d(_history(4, dtype=torch.float64))
    frame = heading_frame(pose[:, -1])
    local = to_heading_frame(pose, frame)
    assert torch.allclose(local[:, -1, :2], torch.zeros(4, 2, dtype=torch.float64), atol=1e-12)
    assert torch.allclose(local[:, -1, 4], torch.zeros(4, dtype=torch.float64), atol=1e-12)  # R10
    assert torch.allclose(from_heading_frame(local, frame), pose, atol=1e-12)
    pts = torch.randn(4, 2, 3, dtype=torch.float64)
    rel = points_to_heading_frame(pts, frame)
    origin = pose[:, -1, None, :2]
    assert torch.allclose(rel[..., :2].norm(dim=-1), (pts[..., :2] - origin).norm(dim=-1))
    assert torch.equal(rel[..., 2], pts[..., 2])


def _turned(q: torch.Tensor, angle: float, shift: tuple[float, float]) -> torch.Tensor:
    """States turned by ``angle`` about the world z axis and then shifted by ``shift`` (m)."""
    from hrc_envs.data.windows import random_yaw

    out = random_yaw(q, torch.tensor(angle, dtype=q.dtype))
    out = out.clone()
    out[..., 0] += shift[0]
    out[..., 1] += shift[1]
    return out


def test_pvred_prediction_moves_with_the_human_translation_and_yaw() -> None:
    model = _model("pvred").double()
    history = _history(2, dtype=torch.float64)
    moved = _turned(history, 1.1, (3.0, -2.0))
    with torch.no_grad():
        expected = _turned(model.rollout(history, 10), 1.1, (3.0, -2.0))
        got = model.rollout(moved, 10)
    assert torch.allclose(got[..., :3], expected[..., :3], atol=1e-9)
    assert torch.allclose(
        euler_xyz_to_matrix(got[..., 3:].unflatten(-1, (21, 3))),
        euler_xyz_to_matrix(expected[..., 3:].unflatten(-1, (21, 3))),
        atol=1e-9,
    )


def test_goal_pvred_depends_on_the_goal_and_moves_it_with_the_human() -> None:
    model = _model("goal_pvred").double()
    history, goal = _history(2, dtype=torch.float64), _goal(2, dtype=torch.float64)
    with torch.no_grad():
        out = model.rollout(history, 6, goal=goal)
        assert not torch.allclose(out, model.rollout(history, 6, goal=goal + 1.0))
        moved_goal = _turned(
            torch.cat((goal.view(2, 2, 3), torch.zeros(2, 2, 63)), -1), 0.7, (1, 2)
        )
        got = model.rollout(_turned(history, 0.7, (1, 2)), 6, goal=moved_goal[..., :3].flatten(1))
    assert torch.allclose(got[..., :3], _turned(out, 0.7, (1, 2))[..., :3], atol=1e-9)


def test_a_time_varying_goal_equals_a_constant_one_when_constant() -> None:
    model = _model("goal_pvred")
    goal = _goal(2)
    with torch.no_grad():
        a = model.rollout(_history(), 5, goal=goal)
        b = model.rollout(_history(), 5, goal=goal[:, None].expand(2, 5, 6))
    assert torch.equal(a, b)


# ------------------------------------------------------------------------------------- dropout


def test_training_dropout_is_reproducible_from_the_generator() -> None:
    model = _model("pvred", layers=2).train()

    def run(seed: int) -> torch.Tensor:
        return model.rollout_6d(_history(), 5, generator=torch.Generator().manual_seed(seed))

    assert torch.equal(run(3), run(3))
    assert not torch.allclose(run(3), run(4))
    with torch.no_grad():
        model.eval()
        assert torch.equal(model.rollout_6d(_history(), 5), model.rollout_6d(_history(), 5))


def test_training_path_without_dropout_matches_evaluation_path() -> None:
    model = _model("pvred", layers=2, dropout=0.0, recurrent_dropout=0.0)
    with torch.no_grad():
        evaluated = model.eval().rollout_6d(_history(), 8)
        trained = model.train().rollout_6d(_history(), 8)
    assert torch.allclose(evaluated, trained, atol=1e-5)


# --------------------------------------------------------------------------------- bad inputs


def test_bad_histories_raise_clear_errors() -> None:
    model = _model("pvred")
    with pytest.raises(InvalidInputError, match=r"\[B, k, 66\]"):
        model.rollout(torch.zeros(2, 20, 65), 5)
    with pytest.raises(InvalidInputError, match=r"history\[None\]"):
        model.rollout(torch.zeros(20, 66), 5)
    bad = _history()
    bad[0, 3, 7] = float("nan")
    with pytest.raises(InvalidInputError, match="pelvisRotY"):
        model.rollout(bad, 5)
    with pytest.raises(InvalidInputError, match="at least 2"):
        model.rollout(_history(frames=1), 5)
    with pytest.raises(InvalidInputError, match="float64"):
        model.rollout(_history(dtype=torch.float64), 5)
    with pytest.raises(InvalidInputError, match=r"torch\.Tensor"):
        model.rollout([[0.0] * 66], 5)  # type: ignore[arg-type]


@pytest.mark.parametrize("horizon", [0, -1, 2.0, True])
def test_bad_horizons_raise(horizon: object) -> None:
    with pytest.raises(InvalidInputError, match="horizon"):
        _model("pvred").rollout(_history(), horizon)  # type: ignore[arg-type]


def test_bad_controls_and_goals_raise() -> None:
    pvred, goal_model, zerovel = _model("pvred"), _model("goal_pvred"), build_predictor("zerovel")
    with pytest.raises(InvalidInputError, match=r"\[2, 5, 129\]"):
        pvred.rollout(_history(), 5, torch.zeros(2, 4, 129))
    with pytest.raises(InvalidInputError, match="NaN"):
        pvred.rollout(_history(), 5, torch.full((2, 5, 129), float("nan")))
    with pytest.raises(InvalidInputError, match="takes no controls"):
        zerovel.rollout(_history(), 5, torch.zeros(2, 5, 129))
    with pytest.raises(InvalidInputError, match="takes no goal"):
        pvred.rollout(_history(), 5, goal=_goal())
    with pytest.raises(InvalidInputError, match="goal-conditioned"):
        goal_model.rollout(_history(), 5)
    with torch.no_grad(), pytest.raises(InvalidInputError, match="goal-conditioned"):
        goal_model.rollout(_history(), 5)
    with pytest.raises(InvalidInputError, match="goal must have shape"):
        goal_model.rollout(_history(), 5, goal=torch.zeros(2, 3))
    with pytest.raises(InvalidInputError, match="state from encode"):
        pvred.step(torch.zeros(2, 66))  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match=r"\[2, 129\]"):
        pvred.step(pvred.encode(_history()), torch.zeros(2, 5, 129))


def test_unknown_names_get_a_suggestion() -> None:
    with pytest.raises(UnknownNameError, match="Did you mean 'pvred'"):
        build_predictor("pvredd")
    with pytest.raises(UnknownNameError, match="Did you mean 'fd_input'"):
        build_predictor("pvred", controls="fd_inputs")
    with pytest.raises(InvalidInputError, match="Did you mean 'hidden'"):
        build_predictor("pvred", hiden=3)


def test_invalid_configs_raise() -> None:
    with pytest.raises(InvalidInputError, match="velocity input"):
        build_predictor("residual", controls="velocity_fd")
    with pytest.raises(InvalidInputError, match="hidden"):
        PredictorConfig(hidden=0)
    with pytest.raises(InvalidInputError, match="dropout"):
        PredictorConfig(dropout=1.0)
    with pytest.raises(InvalidInputError, match="goal=True"):
        PredictorConfig(arch="goal_pvred", goal=False)
    with pytest.raises(InvalidInputError, match="controls_dim"):
        build_predictor("pvred", controls_dim=500)
    with pytest.raises(InvalidInputError, match="valid"):
        PredictorConfig.from_dict({"arch": "pvred", "size": 3})


def test_config_defaults_resolve_per_architecture() -> None:
    assert PredictorConfig(arch="pvred").controls == "fd_input"
    assert PredictorConfig(arch="basic").controls == "pose"
    assert PredictorConfig(arch="zerovel").controls is None
    assert PredictorConfig(arch="goal_pvred").goal is True
    assert PredictorConfig(arch="pvred").goal is False
    assert PredictorConfig.from_dict(PredictorConfig(hidden=7).to_dict()) == PredictorConfig(
        hidden=7
    )
    assert isinstance(build_predictor("goal_pvred"), PVRED)


# --------------------------------------------------------------------------------- checkpoints


@pytest.mark.parametrize("arch", ARCHITECTURES)
def test_checkpoint_round_trip_loads_with_weights_only(arch: str, tmp_path) -> None:
    model = _model(arch, layers=2) if arch != "zerovel" else build_predictor(arch)
    path = save_checkpoint(model, tmp_path / "sub" / "model.pt", extra={"note": "test"})
    raw = torch.load(path, weights_only=True)
    assert raw["config"]["arch"] == arch and raw["extra"] == {"note": "test"}
    loaded = load_checkpoint(path)
    assert loaded.config == model.config and not loaded.training
    goal = _goal_for(model)
    with torch.no_grad():
        assert torch.equal(
            loaded.rollout(_history(), 4, goal=goal), model.rollout(_history(), 4, goal=goal)
        )
    assert [p.name for p in path.parent.iterdir()] == ["model.pt"]  # no temporary files left


def test_loading_something_else_raises(tmp_path) -> None:
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(DataFormatError, match=r"junk\.pt"):
        load_checkpoint(tmp_path / "junk.pt")
    torch.save({"format": "other"}, tmp_path / "other.pt")
    with pytest.raises(DataFormatError, match="format"):
        read_checkpoint(tmp_path / "other.pt")
    with pytest.raises(InvalidInputError, match="does not exist"):
        load_checkpoint(tmp_path / "missing.pt")
    path = save_checkpoint(_model("pvred"), tmp_path / "m.pt")
    data = torch.load(path, weights_only=True)
    data["config"]["hidden"] = 32
    torch.save(data, path)
    with pytest.raises(DataFormatError, match="do not match"):
        load_checkpoint(path)
