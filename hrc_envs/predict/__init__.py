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

if TYPE_CHECKING:  # the public names: read by type checkers, editors and lazy_exports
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
    from hrc_envs.predict.pretrained import (
        PRETRAINED,
        WEIGHTS_ENV,
        PretrainedSpec,
        available_pretrained,
        export_weights,
        load_pretrained,
        pretrained_path,
    )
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

__getattr__, __dir__ = lazy_exports(__name__)  # the names imported above, on first use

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
