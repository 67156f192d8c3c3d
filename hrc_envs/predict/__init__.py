"""Human motion predictors (thesis chapters 3, 4 and 6.4.1), their training and evaluation.

Models (MoGaze 66-vectors in and out, 6-D rotations inside)::

    from hrc_envs.predict import build_predictor
    model = build_predictor("pvred", hidden=128)
    future = model.rollout(history, horizon=40)            # [B, 20, 66] -> [B, 40, 66]
    state = model.encode(history)                          # step by step (environments)
    frame, state = model.step(state, controls_t, goal)

- :class:`ZeroVelocity`, :class:`BasicGRU`, :class:`ResidualGRU`, :class:`PVRED` (also goal-
  conditioned, ``arch="goal_pvred"``); every recurrent model is controllable at one of the nine
  :data:`PLACEMENTS`.
- :func:`train` / :class:`TrainConfig`: resumable training with validation and CSV logs.
- :func:`evaluate`: the thesis's Table 3.1 metrics; :func:`format_tables`,
  :func:`write_tables_csv`, :func:`plot_error_vs_horizon`.
- :func:`save_checkpoint` / :func:`load_checkpoint`: config + weights, safe to load.
- :func:`load_pretrained` / :func:`available_pretrained`: the weights shipped in the package
  (``pvred``, ``goal_pvred``); :data:`PRETRAINED` says how they are trained.
- :mod:`hrc_envs.predict.search`: the hyper-parameter grid of thesis 3.5.3 (``predict search``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hrc_envs._lazy import lazy_exports

if TYPE_CHECKING:  # the names, for type checkers and editors
    from hrc_envs.predict.augment import random_yaw_offset
    from hrc_envs.predict.base import GOAL_DIM, MotionPredictor
    from hrc_envs.predict.basic import BasicGRU
    from hrc_envs.predict.checkpoint import (
        CHECKPOINT_FORMAT,
        atomic_write,
        load_checkpoint,
        read_checkpoint,
        save_checkpoint,
    )
    from hrc_envs.predict.config import ARCHITECTURES, PredictorConfig
    from hrc_envs.predict.controls import PLACEMENTS, ControlPlacement
    from hrc_envs.predict.data import GoalWindows
    from hrc_envs.predict.evaluation import (
        DEFAULT_HORIZONS_S,
        EvaluationTable,
        base_position_error,
        evaluate,
        format_tables,
        horizon_frames,
        mean_angle_error,
        plot_error_vs_horizon,
        write_tables_csv,
    )
    from hrc_envs.predict.goal import relative_goal_features
    from hrc_envs.predict.loss import pose_loss
    from hrc_envs.predict.pvred import PVRED
    from hrc_envs.predict.recurrent import RecurrentPredictor, RecurrentState
    from hrc_envs.predict.registry import available_architectures, build_predictor
    from hrc_envs.predict.representation import (
        POSE6D_DIM,
        HeadingFrame,
        Rotation6DLayer,
        pose6d_to_state,
        state_to_pose6d,
    )
    from hrc_envs.predict.residual import ResidualGRU
    from hrc_envs.predict.train import (
        EpochMetrics,
        TrainConfig,
        TrainResult,
        iterate_batches,
        train,
    )
    from hrc_envs.predict.zerovel import ZeroVelocity, ZeroVelocityState

_EXPORTS: dict[str, tuple[str, str]] = {
    "PRETRAINED": ("hrc_envs.predict.pretrained", "PRETRAINED"),
    "WEIGHTS_ENV": ("hrc_envs.predict.pretrained", "WEIGHTS_ENV"),
    "PretrainedSpec": ("hrc_envs.predict.pretrained", "PretrainedSpec"),
    "available_pretrained": ("hrc_envs.predict.pretrained", "available_pretrained"),
    "export_weights": ("hrc_envs.predict.pretrained", "export_weights"),
    "load_pretrained": ("hrc_envs.predict.pretrained", "load_pretrained"),
    "pretrained_path": ("hrc_envs.predict.pretrained", "pretrained_path"),
    "random_yaw_offset": ("hrc_envs.predict.augment", "random_yaw_offset"),
    "GOAL_DIM": ("hrc_envs.predict.base", "GOAL_DIM"),
    "MotionPredictor": ("hrc_envs.predict.base", "MotionPredictor"),
    "BasicGRU": ("hrc_envs.predict.basic", "BasicGRU"),
    "CHECKPOINT_FORMAT": ("hrc_envs.predict.checkpoint", "CHECKPOINT_FORMAT"),
    "atomic_write": ("hrc_envs.predict.checkpoint", "atomic_write"),
    "load_checkpoint": ("hrc_envs.predict.checkpoint", "load_checkpoint"),
    "read_checkpoint": ("hrc_envs.predict.checkpoint", "read_checkpoint"),
    "save_checkpoint": ("hrc_envs.predict.checkpoint", "save_checkpoint"),
    "ARCHITECTURES": ("hrc_envs.predict.config", "ARCHITECTURES"),
    "PredictorConfig": ("hrc_envs.predict.config", "PredictorConfig"),
    "PLACEMENTS": ("hrc_envs.predict.controls", "PLACEMENTS"),
    "ControlPlacement": ("hrc_envs.predict.controls", "ControlPlacement"),
    "GoalWindows": ("hrc_envs.predict.data", "GoalWindows"),
    "DEFAULT_HORIZONS_S": ("hrc_envs.predict.config", "DEFAULT_HORIZONS_S"),
    "EvaluationTable": ("hrc_envs.predict.evaluation", "EvaluationTable"),
    "base_position_error": ("hrc_envs.predict.evaluation", "base_position_error"),
    "evaluate": ("hrc_envs.predict.evaluation", "evaluate"),
    "format_tables": ("hrc_envs.predict.evaluation", "format_tables"),
    "horizon_frames": ("hrc_envs.predict.evaluation", "horizon_frames"),
    "mean_angle_error": ("hrc_envs.predict.evaluation", "mean_angle_error"),
    "plot_error_vs_horizon": ("hrc_envs.predict.evaluation", "plot_error_vs_horizon"),
    "write_tables_csv": ("hrc_envs.predict.evaluation", "write_tables_csv"),
    "relative_goal_features": ("hrc_envs.predict.goal", "relative_goal_features"),
    "pose_loss": ("hrc_envs.predict.loss", "pose_loss"),
    "PVRED": ("hrc_envs.predict.pvred", "PVRED"),
    "RecurrentPredictor": ("hrc_envs.predict.recurrent", "RecurrentPredictor"),
    "RecurrentState": ("hrc_envs.predict.recurrent", "RecurrentState"),
    "available_architectures": ("hrc_envs.predict.registry", "available_architectures"),
    "build_predictor": ("hrc_envs.predict.registry", "build_predictor"),
    "POSE6D_DIM": ("hrc_envs.predict.representation", "POSE6D_DIM"),
    "HeadingFrame": ("hrc_envs.predict.representation", "HeadingFrame"),
    "Rotation6DLayer": ("hrc_envs.predict.representation", "Rotation6DLayer"),
    "pose6d_to_state": ("hrc_envs.predict.representation", "pose6d_to_state"),
    "state_to_pose6d": ("hrc_envs.predict.representation", "state_to_pose6d"),
    "ResidualGRU": ("hrc_envs.predict.residual", "ResidualGRU"),
    "EpochMetrics": ("hrc_envs.predict.train", "EpochMetrics"),
    "TrainConfig": ("hrc_envs.predict.train", "TrainConfig"),
    "TrainResult": ("hrc_envs.predict.train", "TrainResult"),
    "iterate_batches": ("hrc_envs.predict.train", "iterate_batches"),
    "train": ("hrc_envs.predict.train", "train"),
    "ZeroVelocity": ("hrc_envs.predict.zerovel", "ZeroVelocity"),
    "ZeroVelocityState": ("hrc_envs.predict.zerovel", "ZeroVelocityState"),
}
"""Public name -> (module, attribute): imported on first use, so that importing this package
(the CLI's parsers, ``--help``) does not import torch."""

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

__all__ = [
    "ARCHITECTURES",
    "CHECKPOINT_FORMAT",
    "DEFAULT_HORIZONS_S",
    "GOAL_DIM",
    "PLACEMENTS",
    "POSE6D_DIM",
    "PRETRAINED",
    "PVRED",
    "WEIGHTS_ENV",
    "BasicGRU",
    "ControlPlacement",
    "EpochMetrics",
    "EvaluationTable",
    "GoalWindows",
    "HeadingFrame",
    "MotionPredictor",
    "PredictorConfig",
    "PretrainedSpec",
    "RecurrentPredictor",
    "RecurrentState",
    "ResidualGRU",
    "Rotation6DLayer",
    "TrainConfig",
    "TrainResult",
    "ZeroVelocity",
    "ZeroVelocityState",
    "atomic_write",
    "available_architectures",
    "available_pretrained",
    "base_position_error",
    "build_predictor",
    "evaluate",
    "export_weights",
    "format_tables",
    "horizon_frames",
    "iterate_batches",
    "load_checkpoint",
    "load_pretrained",
    "mean_angle_error",
    "plot_error_vs_horizon",
    "pose6d_to_state",
    "pose_loss",
    "pretrained_path",
    "random_yaw_offset",
    "read_checkpoint",
    "relative_goal_features",
    "save_checkpoint",
    "state_to_pose6d",
    "train",
    "write_tables_csv",
]
