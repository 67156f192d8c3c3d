"""Chapter-5 experiments: joint collision avoidance, handover, the alpha^R sweep, pick-before-handover.

Each runner takes an episode list (:func:`hrc_envs.episodes.load_episodes` of the matching task), a
predictor and method names, plans every episode with every method and scores the *planned*
trajectories with the success criteria of :mod:`hrc_envs.plan.success`, the human's and the robot's
base travel distance and the robot's smoothness (SPARC, LDLJ, negative mean squared jerk of the
base speed profile, :mod:`hrc_envs.eval.metrics`).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from hrc_envs.episodes import Episode
from hrc_envs.eval.metrics import travel_distance
from hrc_envs.plan.experiments.common import (
    ExperimentConfig,
    ExperimentResult,
    bar_plot,
    smoothness,
    summarise,
)
from hrc_envs.plan.human_model import planning_predictor
from hrc_envs.plan.methods import METHODS, get_method, weighted
from hrc_envs.plan.result import PlanResult
from hrc_envs.plan.success import avoidance_success, handover_success
from hrc_envs.plan.tasks import PlanningTask, avoidance_task, handover_task, pick_handover_task
from hrc_envs.plan.trajectories import Trajectories
from hrc_envs.predict.base import MotionPredictor

__all__ = [
    "AVOIDANCE_METHODS",
    "HANDOVER_METHODS",
    "run_avoidance",
    "run_handover",
    "run_pick_handover",
    "run_sweep",
]

AVOIDANCE_METHODS = (
    "initial", "sample", "human_avoids", "robot_avoids", "human_prio", "ours", "robot_prio",
)  # fmt: skip
"""Rows of Table 5.1."""
HANDOVER_METHODS = ("initial", "sample", "human_avoids", "robot_avoids", "ours")
"""Rows of Table 5.2."""

_COMMON = ["success", "human_travel", "robot_travel", "sparc", "ldlj", "neg_msj"]
_SOLVER = ["constraints_met", "iterations", "solve_time_s"]


def _row(task: PlanningTask, result: PlanResult, label: str, started: float) -> dict[str, Any]:
    assert task.episode is not None
    history_end = task.episode.history[-1, :2]
    human_xy = np.concatenate([history_end[None], result.human[:, :2]])
    return {
        "method": label,
        "episode": task.episode.index,
        "status": result.status,
        "constraints_met": result.success,
        "max_violation": result.max_violation,
        "iterations": result.iterations,
        "solve_time_s": time.perf_counter() - started,
        "human_travel": travel_distance(human_xy),
        **smoothness(result.robot, task.robot_start),
    }


def _plan(
    builder: Any,
    episodes: Sequence[Episode],
    predictor: MotionPredictor,
    methods: Sequence[tuple[str, Any]],
    config: ExperimentConfig,
    score: Any,
    name: str,
    builder_kwargs: dict[str, Any] | None = None,
    extra: dict[str, Any] | None = None,
    variants: Sequence[tuple[dict[str, Any], dict[str, Any]]] | None = None,
) -> list[dict[str, Any]]:
    """Every method on every episode; episodes outermost, so that a time budget
    (:attr:`ExperimentConfig.time_budget_s`) keeps whole episodes of every method and variant.
    Episodes of :attr:`ExperimentConfig.prior_rows` are not run again (their rows are kept).

    ``variants``: ``(builder_kwargs, extra)`` pairs run in turn on each episode (the sweep's
    weights, pick-handover's configurations); default one variant of ``builder_kwargs``/``extra``.
    """
    model = planning_predictor(predictor, config.task.dtype)
    runs = variants if variants is not None else [(builder_kwargs or {}, extra or {})]
    rows: list[dict[str, Any]] = []
    done = config.done_episodes()
    started_all = time.perf_counter()
    for episode in episodes:
        if episode.index in done:
            continue
        if rows and config.out_of_time(started_all):
            break
        for kwargs, more in runs:
            task = builder(episode, model, config.task, **kwargs)
            for label, method in methods:
                label = label.format(**more)
                method = method(**more) if isinstance(method, _PerVariant) else method
                started = time.perf_counter()
                result = method(task, config.method)
                row = _row(task, result, label, started)
                row.update(score(task, result))
                row.update(more)
                rows.append(row)
                if config.progress:
                    print(
                        f"{name} {label} episode {episode.index}: success={row['success']} "
                        f"({result.status}, {result.iterations} it, {row['solve_time_s']:.2f} s)",
                        flush=True,
                    )
        if config.on_episode is not None:
            config.on_episode(config.combined(rows, episodes))
    return config.combined(rows, episodes)


class _PerVariant:
    """A method made per variant from its ``extra`` values (the sweep's weighting)."""

    def __init__(self, make: Any) -> None:
        self.make = make

    def __call__(self, **extra: Any) -> Any:
        return self.make(**extra)


def _methods(names: Sequence[str]) -> list[tuple[str, Any]]:
    return [(n, get_method(n)) for n in names]


def _avoid_score(config: ExperimentConfig):  # type: ignore[no-untyped-def]
    def score(task: PlanningTask, result: PlanResult) -> dict[str, Any]:
        ep = task.episode
        assert ep is not None and ep.human_goal is not None and ep.robot_goal is not None
        return avoidance_success(
            result.human, result.robot, human_goal=ep.human_goal, robot_goal=ep.robot_goal,
            sdf=task.sdf, offsets=ep.offsets, criteria=config.criteria,
        )  # fmt: skip

    return score


def _handover_score(config: ExperimentConfig):  # type: ignore[no-untyped-def]
    def score(task: PlanningTask, result: PlanResult) -> dict[str, Any]:
        assert task.episode is not None
        return handover_success(
            result.human, result.robot, sdf=task.sdf, offsets=task.episode.offsets,
            criteria=config.criteria,
        )  # fmt: skip

    return score


def run_avoidance(
    episodes: Sequence[Episode],
    predictor: MotionPredictor,
    methods: Sequence[str] = AVOIDANCE_METHODS,
    config: ExperimentConfig | None = None,
) -> ExperimentResult:
    """Table 5.1: joint collision avoidance on ``avoidance`` episodes."""
    config = config or ExperimentConfig()
    rows = _plan(
        avoidance_task, episodes, predictor, _methods(methods), config, _avoid_score(config),
        "avoidance",
    )  # fmt: skip
    metrics = [
        "success", "hand_goal_distance", "robot_goal_distance", "collision",
        *_COMMON[1:], *_SOLVER,
    ]  # fmt: skip
    return ExperimentResult(
        name="avoidance",
        rows=rows,
        summary=summarise(rows, ["method"], metrics),
        columns=["method", *metrics],
        title="Joint collision avoidance (thesis Table 5.1)",
        notes=[
            "success: hand-goal < 0.1 m, robot base-goal < 0.2 m, no collision (bases >= 0.5 m "
            "apart, no base disc in an obstacle); rates in [0, 1]; travel distances in m."
        ],
        plot=bar_plot("success", "success rate"),
    )


def run_handover(
    episodes: Sequence[Episode],
    predictor: MotionPredictor,
    methods: Sequence[str] = HANDOVER_METHODS,
    config: ExperimentConfig | None = None,
) -> ExperimentResult:
    """Table 5.2: handover on ``handover`` episodes."""
    config = config or ExperimentConfig()
    rows = _plan(
        handover_task, episodes, predictor, _methods(methods), config, _handover_score(config),
        "handover",
    )  # fmt: skip
    metrics = ["success", "handover_loss", "obstacle_collision", *_COMMON[1:], *_SOLVER]
    return ExperimentResult(
        name="handover",
        rows=rows,
        summary=summarise(rows, ["method"], metrics),
        columns=["method", *metrics],
        title="Handover (thesis Table 5.2)",
        notes=["success: handover loss < 0.1 and no obstacle collision; rates in [0, 1]."],
        plot=bar_plot("success", "success rate"),
    )


def _sweep_plot(result: ExperimentResult, path: Path) -> None:
    import matplotlib.pyplot as plt

    alphas = [r["alpha_robot"] for r in result.summary]
    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    ax.plot(alphas, [r["human_travel"] for r in result.summary], marker="o", label="human")
    ax.plot(alphas, [r["robot_travel"] for r in result.summary], marker="s", label="robot")
    ax.set_xscale("log")
    ax.set_xlabel("alpha^R (alpha^H fixed)")
    ax.set_ylabel("base travel distance (m)")
    ax.set_title(result.title, fontsize=9)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_sweep(
    episodes: Sequence[Episode],
    predictor: MotionPredictor,
    alphas_robot: Sequence[float] = (1.0, 3.0, 10.0, 30.0, 100.0),
    alpha_human: float = 10.0,
    config: ExperimentConfig | None = None,
    task: str = "handover",
) -> ExperimentResult:
    """Fig. 5.3: how the robot's weight alpha^R shifts the motion between the agents."""
    config = config or ExperimentConfig()
    builder, score = (
        (handover_task, _handover_score(config))
        if task == "handover"
        else (avoidance_task, _avoid_score(config))
    )
    per_alpha = _PerVariant(lambda alpha_robot, alpha_human: weighted(alpha_human, alpha_robot))
    rows = _plan(
        builder, episodes, predictor, [("alpha_R={alpha_robot:g}", per_alpha)], config, score,
        "sweep",
        variants=[
            ({}, {"alpha_robot": float(a), "alpha_human": float(alpha_human)})
            for a in alphas_robot
        ],
    )  # fmt: skip
    metrics = ["success", "human_travel", "robot_travel", *_SOLVER]
    return ExperimentResult(
        name="sweep",
        rows=rows,
        summary=summarise(rows, ["alpha_robot"], metrics),
        columns=["alpha_robot", *metrics],
        title=f"alpha^R sweep on {task} (thesis Fig. 5.3), alpha^H = {alpha_human:g}",
        plot=_sweep_plot,
    )


def run_pick_handover(
    episodes: Sequence[Episode],
    predictor: MotionPredictor,
    methods: Sequence[str] = ("initial", "ours"),
    configurations: Sequence[str] = ("human", "joint"),
    config: ExperimentConfig | None = None,
) -> ExperimentResult:
    """5.6.5: pick before handover, the human picking or either agent (joint goal)."""
    config = config or ExperimentConfig()

    def score(task: PlanningTask, result: PlanResult) -> dict[str, Any]:
        ep = task.episode
        assert ep is not None and ep.human_goal is not None
        out = handover_success(
            result.human, result.robot, sdf=task.sdf, offsets=ep.offsets, criteria=config.criteria
        )
        traj = Trajectories(
            torch.as_tensor(result.human), torch.as_tensor(result.robot),
            task.human_kinematics, task.robot_kinematics,
        )  # fmt: skip
        window = int(config.task.pick_fraction * task.horizon)
        with torch.no_grad():
            palms_h = traj.human_palms()[:window, 0].numpy()
            palms_r = traj.robot_frame("r_palm")[:window].numpy()
        h = float(np.linalg.norm(palms_h - ep.human_goal, axis=-1).min())
        r = float(np.linalg.norm(palms_r - ep.human_goal, axis=-1).min())
        picked = min(h, r) < config.criteria.hand_goal
        out.update(
            pick_distance=float(min(h, r)),
            picked_by_robot=bool(r < h),
            success=bool(out["success"] and picked),
        )
        return out

    rows = _plan(
        pick_handover_task, episodes, predictor,
        [(f"{m}/{{configuration}}", get_method(m)) for m in methods], config, score,
        "pick_handover",
        variants=[({"configuration": c}, {"configuration": c}) for c in configurations],
    )  # fmt: skip
    metrics = [
        "success", "pick_distance", "picked_by_robot", "handover_loss", "human_travel",
        "robot_travel", *_SOLVER,
    ]  # fmt: skip
    return ExperimentResult(
        name="pick_handover",
        rows=rows,
        summary=summarise(rows, ["method"], metrics),
        columns=["method", *metrics],
        title="Pick before handover (thesis 5.6.5): human picks / either agent picks (joint goal)",
        notes=[
            "success: the object's position reached (< 0.1 m) by a palm in the first 75 % of the "
            "horizon, then handover loss < 0.1, no obstacle collision."
        ],
        plot=bar_plot("success", "success rate"),
    )


assert set(AVOIDANCE_METHODS) <= set(METHODS) and set(HANDOVER_METHODS) <= set(METHODS)
