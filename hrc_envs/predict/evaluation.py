"""Evaluating predictors as thesis Table 3.1: base-position and mean-angle errors per horizon.

Protocol (thesis 3.5): windows of 1 s observed + 5 s predicted at 20 fps, a new window every 10
frames, on the held-out participant; errors at 0.5, 1, 1.5, 2, 3 and 5 s after the last observed
frame (that is, at predicted frame ``round(t * fps)``, 1-based).

Metrics:

- **base position** (m): Euclidean distance between the predicted and the true base translation
  ``(baseTransX, baseTransY, baseTransZ)``, all three coordinates (the thesis's "base position");
  mean over windows.
- **mean angle** (rad): for each of the 21 joints the geodesic angle between the predicted and the
  true *local* joint rotation (the joint's own intrinsic XYZ Euler angles, relative to its parent;
  for the base, relative to the world), :func:`hrc_envs.kinematics.rotations.geodesic_angle`
  (``2 arccos |<q1, q2>|``); mean over the 21 joints, then over windows.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from torch import Tensor

from hrc_envs.conventions import FPS
from hrc_envs.errors import InvalidInputError
from hrc_envs.kinematics.human import JOINT_NAMES, STATE_DIM
from hrc_envs.kinematics.rotations import euler_xyz_to_matrix, geodesic_angle
from hrc_envs.predict.base import GOAL_DIM, MotionPredictor
from hrc_envs.predict.checkpoint import atomic_write
from hrc_envs.predict.config import DEFAULT_HORIZONS_S
from hrc_envs.predict.train import iterate_batches

__all__ = [
    "DEFAULT_HORIZONS_S",
    "EvaluationTable",
    "base_position_error",
    "evaluate",
    "format_tables",
    "horizon_frames",
    "mean_angle_error",
    "plot_error_vs_horizon",
    "write_tables_csv",
]


def base_position_error(prediction: Tensor, truth: Tensor) -> Tensor:
    """Euclidean base-position error (m): ``[..., 66]`` x 2 -> ``[...]``."""
    return (prediction[..., :3] - truth[..., :3]).norm(dim=-1)


def mean_angle_error(prediction: Tensor, truth: Tensor) -> Tensor:
    """Mean over the 21 joints of the geodesic angle between local joint rotations (rad).

    ``[..., 66]`` x 2 -> ``[...]``.
    """
    joints = len(JOINT_NAMES)
    r_pred = euler_xyz_to_matrix(prediction[..., 3:].unflatten(-1, (joints, 3)))
    r_true = euler_xyz_to_matrix(truth[..., 3:].unflatten(-1, (joints, 3)))
    return geodesic_angle(r_pred, r_true).mean(dim=-1)


def horizon_frames(horizons_s: Sequence[float], fps: float) -> tuple[int, ...]:
    """Predicted-frame counts of horizons: ``t * fps``, which must be whole numbers >= 1."""
    frames = []
    for t in horizons_s:
        f = float(t) * fps
        if not (math.isfinite(f) and f >= 1 - 1e-9 and abs(f - round(f)) < 1e-6):
            raise InvalidInputError(
                f"horizon {t} s is not a whole number >= 1 of frames at {fps:g} fps "
                f"(valid: multiples of {1 / fps:g} s)"
            )
        frames.append(round(f))
    return tuple(frames)


@dataclass(frozen=True)
class EvaluationTable:
    """Errors of one model at each horizon.

    Attributes:
        horizons_s: the horizons (s).
        base_position_m: mean base-position error per horizon (m).
        mean_angle_rad: mean joint-angle error per horizon (rad).
        windows: number of windows averaged.
    """

    horizons_s: tuple[float, ...]
    base_position_m: tuple[float, ...]
    mean_angle_rad: tuple[float, ...]
    windows: int

    def rows(self) -> list[dict[str, float]]:
        """One dictionary per horizon: ``horizon_s``, ``base_position_m``, ``mean_angle_rad``."""
        return [
            {"horizon_s": t, "base_position_m": b, "mean_angle_rad": a}
            for t, b, a in zip(
                self.horizons_s, self.base_position_m, self.mean_angle_rad, strict=True
            )
        ]


def _batches(windows: Any, batch_size: int) -> tuple[int, Any]:
    if isinstance(windows, tuple | list) and windows and isinstance(windows[0], Tensor):
        tensors = tuple(windows)
        n = tensors[0].shape[0]
        if any(t.shape[0] != n for t in tensors):
            raise InvalidInputError(
                f"windows tensors disagree on the number of windows: {[t.shape[0] for t in tensors]}"
            )
        return n, (tuple(t[i : i + batch_size] for t in tensors) for i in range(0, n, batch_size))
    try:
        n = len(windows)
    except TypeError:
        raise InvalidInputError(
            "windows must be a dataset of (history, future[, goal]) items or a tuple of tensors "
            "(history [N, k, 66], future [N, F, 66][, goal [N, 6]])"
        ) from None
    return n, iterate_batches(windows, batch_size)


@torch.no_grad()
def evaluate(
    model: MotionPredictor,
    windows: Any,
    horizons_s: Sequence[float] = DEFAULT_HORIZONS_S,
    fps: float = FPS,
    *,
    batch_size: int = 256,
    device: str | torch.device | None = None,
) -> EvaluationTable:
    """Table 3.1 errors of ``model`` on ``windows``.

    Args:
        model: any :class:`MotionPredictor` (evaluated in eval mode, its mode restored after).
        windows: a dataset of ``(history, future[, goal])`` items (e.g.
            ``MotionWindows(test, input_frames=20, output_frames=100, stride=10)``) or a tuple of
            tensors ``(history [N, k, 66], future [N, F, 66][, goal [N, 6]])``; ``F`` must cover
            the longest horizon. Goal-conditioned models need the goal.
        horizons_s: horizons (s); each ``t * fps`` a whole number of frames.
        fps: frame rate of the windows (Hz).
        batch_size: windows per forward pass.
        device: where to run (default: the model's device).

    Returns:
        :class:`EvaluationTable`.
    """
    if not isinstance(model, MotionPredictor):
        raise InvalidInputError(f"model must be a MotionPredictor, got {type(model).__name__}")
    horizons_s = tuple(float(t) for t in horizons_s)
    if not horizons_s:
        raise InvalidInputError("horizons_s is empty")
    frames = horizon_frames(horizons_s, fps)
    index = torch.tensor([f - 1 for f in frames])
    need = max(frames)
    params = list(model.parameters())
    dtype = params[0].dtype if params else torch.float32
    dev = (
        torch.device(device)
        if device is not None
        else (params[0].device if params else torch.device("cpu"))
    )
    n, batches = _batches(windows, batch_size)
    if n == 0:
        raise InvalidInputError("no windows to evaluate (the data are shorter than one window)")
    was_training = model.training
    model.eval()
    base = torch.zeros(len(frames), dtype=torch.float64)
    angle = torch.zeros(len(frames), dtype=torch.float64)
    try:
        for batch in batches:
            history, future = (t.to(device=dev, dtype=dtype) for t in batch[:2])
            if future.shape[-1] != STATE_DIM or future.shape[1] < need:
                raise InvalidInputError(
                    f"windows' future must be [N, >= {need}, {STATE_DIM}] for horizons up to "
                    f"{max(horizons_s)} s at {fps:g} fps, got {list(future.shape)}"
                )
            goal = None
            if model.takes_goal:
                if len(batch) < 3 or batch[2].shape[-1] != GOAL_DIM:
                    raise InvalidInputError(
                        f"{model.arch!r} is goal-conditioned: windows need a goal [N, {GOAL_DIM}]"
                    )
                goal = batch[2].to(device=dev, dtype=dtype)
            pred = model.rollout(history, need, goal=goal)[:, index]
            truth = future[:, index]
            base += base_position_error(pred, truth).double().sum(0).cpu()
            angle += mean_angle_error(pred, truth).double().sum(0).cpu()
    finally:
        model.train(was_training)
    return EvaluationTable(
        horizons_s,
        tuple((base / n).tolist()),
        tuple((angle / n).tolist()),
        int(n),
    )


def _check_tables(tables: Mapping[str, EvaluationTable]) -> tuple[float, ...]:
    if not tables:
        raise InvalidInputError("no evaluation tables given")
    horizons = next(iter(tables.values())).horizons_s
    for name, table in tables.items():
        if table.horizons_s != horizons:
            raise InvalidInputError(
                f"table {name!r} has horizons {table.horizons_s}, the first has {horizons}"
            )
    return horizons


def format_tables(tables: Mapping[str, EvaluationTable]) -> str:
    """Thesis Table 3.1 as text: one block per metric, one row per model, one column per horizon."""
    horizons = _check_tables(tables)
    width = max(12, *(len(name) + 2 for name in tables))
    head = "".ljust(width) + "".join(f"{t:g} s".rjust(9) for t in horizons)
    lines = []
    for title, attr in (
        ("base position error (m)", "base_position_m"),
        ("mean angle error (rad)", "mean_angle_rad"),
    ):
        lines += [title, head]
        for name, table in tables.items():
            lines.append(name.ljust(width) + "".join(f"{v:9.3f}" for v in getattr(table, attr)))
        lines.append("")
    n = {t.windows for t in tables.values()}
    lines.append(f"windows: {', '.join(map(str, sorted(n)))}")
    return "\n".join(lines)


def write_tables_csv(tables: Mapping[str, EvaluationTable], path: str | Path) -> Path:
    """CSV with columns ``model, horizon_s, base_position_m, mean_angle_rad, windows`` (atomic)."""
    _check_tables(tables)
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(["model", "horizon_s", "base_position_m", "mean_angle_rad", "windows"])
    for name, table in tables.items():
        for row in table.rows():
            writer.writerow(
                [
                    name,
                    row["horizon_s"],
                    row["base_position_m"],
                    row["mean_angle_rad"],
                    table.windows,
                ]
            )
    text = buf.getvalue()
    return atomic_write(path, lambda tmp: tmp.write_text(text))


def plot_error_vs_horizon(tables: Mapping[str, EvaluationTable], path: str | Path) -> Path:
    """Two panels (base position, mean angle) of error against horizon, one line per model.

    Rendered with matplotlib's Agg canvas (no display, no global backend change); the format
    follows the file suffix (``.png``, ``.pdf``, ``.svg``).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    horizons = _check_tables(tables)
    fig = Figure(figsize=(9, 3.6), layout="constrained")
    FigureCanvasAgg(fig)
    ax_b, ax_a = fig.subplots(1, 2)
    for name, table in tables.items():
        ax_b.plot(horizons, table.base_position_m, marker="o", label=name)
        ax_a.plot(horizons, table.mean_angle_rad, marker="o", label=name)
    ax_b.set(xlabel="horizon (s)", ylabel="base position error (m)", title="base position")
    ax_a.set(xlabel="horizon (s)", ylabel="mean angle error (rad)", title="mean angle")
    for ax in (ax_b, ax_a):
        ax.grid(alpha=0.3)
    ax_a.legend(fontsize="small")
    path = Path(path)
    suffix = path.suffix.lstrip(".") or "png"
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format=suffix, dpi=120))
