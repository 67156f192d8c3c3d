"""Chapter-4 experiments: predictions improved by the goal and collision constraints.

- :func:`run_goal` (Tables 4.1 / 4.3): for each predictor and method (``initial``, ``sample``,
  ``optim``), the prediction of an episode with the human's right palm constrained to its recorded
  position at the goal frame; errors against the recorded future at 0.4, 0.8, 1.2, 1.6 and 2.0 s:
  base position (m), mean joint angle (rad, all 21 joints) and mean arm angle (rad, the eight
  shoulder, elbow and wrist joints), geodesic angles of the local rotations as in Table 3.1.
- :func:`run_collision` (Table 4.2): ``initial``, ``optim`` (goal only) and ``with_coll`` (goal and
  the human's scene collision): collision rate of the predicted base, smallest clearance, and the
  same errors.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from hrc_envs.conventions import FPS
from hrc_envs.episodes import Episode
from hrc_envs.kinematics.human import JOINT_NAMES
from hrc_envs.kinematics.rotations import euler_xyz_to_matrix, geodesic_angle
from hrc_envs.plan.experiments.common import ExperimentConfig, ExperimentResult, summarise
from hrc_envs.plan.human_model import planning_predictor
from hrc_envs.plan.methods import run_method
from hrc_envs.plan.tasks import collision_task, goal_task
from hrc_envs.predict.base import MotionPredictor

__all__ = ["HORIZONS_S", "prediction_errors", "run_collision", "run_goal"]

HORIZONS_S: tuple[float, ...] = (0.4, 0.8, 1.2, 1.6, 2.0)
"""Horizons of Tables 4.1-4.3 (s)."""

_ARM = [
    JOINT_NAMES.index(n) for n in JOINT_NAMES if "Shoulder" in n or "Elbow" in n or "Wrist" in n
]


def prediction_errors(
    prediction: np.ndarray, truth: np.ndarray, horizons_s: Sequence[float] = HORIZONS_S
) -> dict[str, float]:
    """``base@t`` (m), ``angle@t`` and ``arm@t`` (rad) errors of ``[T, 66]`` against ``[T, 66]``."""
    p = torch.as_tensor(np.asarray(prediction, dtype=np.float64))
    q = torch.as_tensor(np.asarray(truth, dtype=np.float64))
    angles = geodesic_angle(
        euler_xyz_to_matrix(p[:, 3:].unflatten(-1, (21, 3))),
        euler_xyz_to_matrix(q[:, 3:].unflatten(-1, (21, 3))),
    )  # [T, 21]
    base = (p[:, :3] - q[:, :3]).norm(dim=-1)
    out: dict[str, float] = {}
    for t in horizons_s:
        k = round(t * FPS) - 1
        if k >= p.shape[0]:
            continue
        out[f"base@{t:g}"] = float(base[k])
        out[f"angle@{t:g}"] = float(angles[k].mean())
        out[f"arm@{t:g}"] = float(angles[k, _ARM].mean())
    return out


def _metric_columns(kind: str) -> list[str]:
    return [f"{kind}@{t:g}" for t in HORIZONS_S]


def _error_plot(result: ExperimentResult, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    for row in result.summary:
        label = f"{row.get('predictor', '')} {row['method']}".strip()
        ax.plot(HORIZONS_S, [row.get(f"base@{t:g}") for t in HORIZONS_S], marker="o", label=label)
    ax.set_xlabel("horizon (s)")
    ax.set_ylabel("base position error (m)")
    ax.set_title(result.title, fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _run(
    name: str,
    builder: Any,
    episodes: Sequence[Episode],
    predictors: Mapping[str, MotionPredictor],
    methods: Sequence[str],
    config: ExperimentConfig,
) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    models = {label: planning_predictor(p, config.task.dtype) for label, p in predictors.items()}
    done = config.done_episodes()
    started_all = time.perf_counter()
    for episode in episodes:  # episodes outermost: a time budget keeps whole episodes
        if episode.index in done:  # a resumed run: kept from ExperimentConfig.prior_rows
            continue
        if rows and config.out_of_time(started_all):
            break
        for label, model in models.items():
            task = builder(episode, model, config.task)
            for method in methods:
                started = time.perf_counter()
                result = run_method(method, task, config.method)
                row: dict[str, Any] = {
                    "predictor": label,
                    "method": method,
                    "episode": episode.index,
                    "status": result.status,
                    "constraints_met": result.success,
                    "max_violation": result.max_violation,
                    "iterations": result.iterations,
                    "solve_time_s": time.perf_counter() - started,
                }
                row.update(prediction_errors(result.human, episode.future[: task.horizon]))
                if name == "collision":
                    with torch.no_grad():
                        clearance = task.sdf(torch.as_tensor(result.human[:, :2])).numpy()
                    margin = clearance - config.task.human_radius
                    row["min_clearance"] = float(margin.min())
                    row["collision"] = bool(margin.min() < -config.criteria.slack)
                rows.append(row)
                if config.progress:
                    print(
                        f"{name} {label} {method} episode {episode.index}: {result.status}, "
                        f"{result.iterations} it, {row['solve_time_s']:.2f} s",
                        flush=True,
                    )
        if config.on_episode is not None:
            config.on_episode(config.combined(rows, episodes))
    return config.combined(rows, episodes)


def run_goal(
    episodes: Sequence[Episode],
    predictors: Mapping[str, MotionPredictor],
    methods: Sequence[str] = ("initial", "sample", "optim"),
    config: ExperimentConfig | None = None,
) -> ExperimentResult:
    """Tables 4.1 / 4.3: prediction errors with the goal constraint, per predictor and method."""
    config = config or ExperimentConfig()
    rows = _run("goal", goal_task, episodes, predictors, methods, config)
    metrics = [*_metric_columns("base"), *_metric_columns("angle"), *_metric_columns("arm")]
    summary = summarise(
        rows, ["predictor", "method"], [*metrics, "constraints_met", "iterations", "solve_time_s"]
    )
    keys = ["predictor", "method"]
    tables = {
        f"{title} error": (summary, [*keys, *_metric_columns(kind)])
        for kind, title in (("angle", "Mean joint angle (rad)"), ("arm", "Mean arm angle (rad)"))
    }
    return ExperimentResult(
        name="goal",
        rows=rows,
        summary=summary,
        columns=[*keys, *_metric_columns("base"), "constraints_met", "iterations", "solve_time_s"],
        title="Goal constraint (thesis Tables 4.1/4.3): base position error (m) by horizon (s)",
        tables=tables,
        plot=_error_plot,
    )


def run_collision(
    episodes: Sequence[Episode],
    predictors: Mapping[str, MotionPredictor],
    methods: Sequence[str] = ("initial", "optim", "with_coll"),
    config: ExperimentConfig | None = None,
) -> ExperimentResult:
    """Table 4.2: collisions and errors of predictions without and with the collision constraint."""
    config = config or ExperimentConfig()
    rows = _run("collision", collision_task, episodes, predictors, methods, config)
    metrics = ["collision", "min_clearance", *_metric_columns("base")]
    summary = summarise(
        rows, ["predictor", "method"], [*metrics, "constraints_met", "iterations", "solve_time_s"]
    )
    return ExperimentResult(
        name="collision",
        rows=rows,
        summary=summary,
        columns=["predictor", "method", *metrics, "constraints_met", "iterations", "solve_time_s"],
        title="Collision constraint (thesis Table 4.2): collision rate, clearance (m), base error (m)",
        plot=_error_plot,
    )
