"""The predictor's configuration: one frozen dataclass that fully describes a model.

A checkpoint stores this configuration next to the weights, so a model is rebuilt from the file alone
(:func:`hrc_envs.predict.load_checkpoint`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

from hrc_envs.conventions import FPS
from hrc_envs.errors import InvalidInputError, UnknownNameError, did_you_mean

DEFAULT_HORIZONS_S: tuple[float, ...] = (0.5, 1.0, 1.5, 2.0, 3.0, 5.0)
"""Horizons of thesis Table 3.1 (s): the evaluation's default."""

__all__ = ["ARCHITECTURES", "DEFAULT_HORIZONS_S", "PredictorConfig"]

ARCHITECTURES: tuple[str, ...] = ("zerovel", "basic", "residual", "pvred", "goal_pvred")
"""Names accepted by :func:`hrc_envs.predict.build_predictor` (thesis 3.4 and 6.4.1):

- ``zerovel``: repeats the last observed frame (zero-velocity baseline);
- ``basic``: stacked GRU encoder-decoder with a linear output that predicts the pose (3.4.1);
- ``residual``: the same with a residual output, next = input frame + output (3.4.2);
- ``pvred``: position and velocity inputs, residual output, base position not fed (3.4.3);
- ``goal_pvred``: PVRED with a goal input (right-palm and base targets, 6.4.1).

Every recurrent model is controllable (thesis chapter 4): controls are added at the placement
``PredictorConfig.controls`` (see :data:`hrc_envs.predict.PLACEMENTS`)."""


def _check_int(value: Any, name: str, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise InvalidInputError(
            f"PredictorConfig.{name} must be an int >= {minimum}, got {value!r}"
        )


def _check_fraction(value: Any, name: str) -> None:
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not (0.0 <= float(value) < 1.0)
    ):
        raise InvalidInputError(f"PredictorConfig.{name} must be in [0, 1), got {value!r}")


@dataclass(frozen=True)
class PredictorConfig:
    """Everything that defines a motion predictor (architecture, sizes, regularisation, I/O).

    Attributes:
        arch: one of :data:`ARCHITECTURES`.
        hidden: GRU hidden size per layer.
        layers: number of stacked GRU layers.
        dropout: dropout probability on the input of every GRU layer (a variational mask, fixed over
            one sequence, as Keras' ``GRU(dropout=...)``); 0.2 in the thesis.
        recurrent_dropout: dropout probability on the hidden state fed to the recurrent weights
            (Keras' ``recurrent_dropout``, one mask per sequence); 0.2 in the thesis.
        controls: placement of the controls u (a name of :data:`hrc_envs.predict.PLACEMENTS`);
            None takes the architecture's default: ``"fd_input"`` (u on the pose input, its finite
            difference on the velocity input, the thesis's default) for PVRED, ``"pose"`` for basic
            and residual GRU (they have no velocity input), and None for zerovel (no controls).
            Zero controls (or none) give the uncontrolled prediction exactly.
        controls_dim: dimension C of one control vector; None for the placement's natural size (the
            internal pose size 129 for input/velocity/output placements, ``hidden`` for the hidden
            placements). C smaller than that acts on the first C coordinates.
        goal: feed a goal ``[6]`` (right-palm target xyz, base target xyz, world frame, m) to the
            decoder; None takes the architecture's default (True only for ``goal_pvred``).
        history_frames: observed frames used in training and by the environments (20 = 1 s).
        horizon: predicted frames in training (40 = 2 s at 20 fps).
        fps: frame rate the model is trained for (Hz).
        output_scale: initial scale of the residual output layer's weights relative to the GRU's
            (a small value starts residual models close to zero velocity).
    """

    arch: str = "pvred"
    hidden: int = 128
    layers: int = 1
    dropout: float = 0.2
    recurrent_dropout: float = 0.2
    controls: str | None = None
    controls_dim: int | None = None
    goal: bool | None = None
    history_frames: int = 20
    horizon: int = 40
    fps: float = FPS
    output_scale: float = 0.1

    def __post_init__(self) -> None:
        from hrc_envs.predict.controls import PLACEMENTS  # import here: controls imports config

        if self.arch not in ARCHITECTURES:
            raise UnknownNameError("predictor architecture", self.arch, ARCHITECTURES)
        _check_int(self.hidden, "hidden", 1)
        _check_int(self.layers, "layers", 1)
        _check_fraction(self.dropout, "dropout")
        _check_fraction(self.recurrent_dropout, "recurrent_dropout")
        if self.controls is None:
            default = {"zerovel": None, "basic": "pose", "residual": "pose"}
            object.__setattr__(self, "controls", default.get(self.arch, "fd_input"))
        elif self.arch == "zerovel":
            raise InvalidInputError("arch 'zerovel' takes no controls (controls must be None)")
        if self.controls is not None and self.controls not in PLACEMENTS:
            raise UnknownNameError("control placement", self.controls, PLACEMENTS)
        if self.controls_dim is not None:
            _check_int(self.controls_dim, "controls_dim", 1)
        goal = self.goal
        if goal is None:
            object.__setattr__(self, "goal", self.arch == "goal_pvred")
        elif not isinstance(goal, bool):
            raise InvalidInputError(f"PredictorConfig.goal must be a bool or None, got {goal!r}")
        elif self.arch == "goal_pvred" and not goal:
            raise InvalidInputError("arch 'goal_pvred' needs goal=True (or goal=None)")
        elif self.arch == "zerovel" and goal:
            raise InvalidInputError("arch 'zerovel' takes no goal (goal must be False or None)")
        _check_int(self.history_frames, "history_frames", 2 if self.arch.endswith("pvred") else 1)
        _check_int(self.horizon, "horizon", 1)
        if not (isinstance(self.fps, int | float) and math.isfinite(self.fps) and self.fps > 0):
            raise InvalidInputError(
                f"PredictorConfig.fps must be a positive number, got {self.fps!r}"
            )
        if not (isinstance(self.output_scale, int | float) and self.output_scale >= 0):
            raise InvalidInputError(
                f"PredictorConfig.output_scale must be >= 0, got {self.output_scale!r}"
            )

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python dictionary (for checkpoints and logs)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PredictorConfig:
        """Inverse of :meth:`to_dict`; unknown keys are an error listing the valid ones."""
        if not isinstance(data, dict):
            raise InvalidInputError(f"predictor config must be a dict, got {type(data).__name__}")
        names = tuple(f.name for f in fields(cls))
        unknown = [k for k in data if k not in names]
        if unknown:
            raise InvalidInputError(
                f"unknown predictor config field(s) {unknown}; valid: {', '.join(names)}."
                + did_you_mean(unknown[0], names)
            )
        return cls(**data)
