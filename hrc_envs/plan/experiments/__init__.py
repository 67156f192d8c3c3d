"""The planner experiments of thesis chapters 4 and 5 (tables, CSV and plots)."""

from __future__ import annotations

from hrc_envs.plan.experiments.common import (
    ExperimentConfig,
    ExperimentResult,
    episodes_done,
    markdown_table,
    smoothness,
    summarise,
    write_results,
    write_rows,
)
from hrc_envs.plan.experiments.coordination import (
    AVOIDANCE_METHODS,
    HANDOVER_METHODS,
    run_avoidance,
    run_handover,
    run_pick_handover,
    run_sweep,
)
from hrc_envs.plan.experiments.prediction import (
    HORIZONS_S,
    prediction_errors,
    run_collision,
    run_goal,
)

EXPERIMENTS: dict[str, str] = {
    "goal": "avoidance",
    "collision": "avoidance",
    "avoidance": "avoidance",
    "handover": "handover",
    "sweep": "handover",
    "pick_handover": "pick_handover",
}
"""Experiment names and the episode list (task of :func:`hrc_envs.episodes.load_episodes`) each
uses. The chapter-4 experiments use the avoidance list: the human walks towards a pick or place."""

__all__ = [
    "AVOIDANCE_METHODS",
    "EXPERIMENTS",
    "HANDOVER_METHODS",
    "HORIZONS_S",
    "ExperimentConfig",
    "ExperimentResult",
    "episodes_done",
    "markdown_table",
    "prediction_errors",
    "run_avoidance",
    "run_collision",
    "run_goal",
    "run_handover",
    "run_pick_handover",
    "run_sweep",
    "smoothness",
    "summarise",
    "write_results",
    "write_rows",
]
