"""The interface shared by every motion predictor, and the checks of its inputs.

A predictor maps an observed history of MoGaze states to a predicted future::

    future = model.rollout(history [B, k, 66], horizon, controls=None, goal=None)  # [B, horizon, 66]

and, for step-by-step use in an environment::

    state = model.encode(history)                     # opaque per-batch state
    frame, state = model.step(state, controls_t, goal)  # frame: [B, 66], the next predicted frame

``rollout`` equals ``encode`` followed by ``horizon`` calls of ``step``: bit for bit on the autograd
path; the no-grad inference kernel of the recurrent models agrees to float32 rounding.
"""

from __future__ import annotations

import abc
import math
from typing import Any, NoReturn

import numpy as np
import torch
from torch import Tensor, nn

from hrc_envs.errors import InvalidInputError
from hrc_envs.kinematics.human import STATE_DIM, STATE_NAMES
from hrc_envs.predict.config import PredictorConfig

__all__ = ["GOAL_DIM", "MotionPredictor"]

GOAL_DIM = 6
"""Size of a goal: right-palm target (x, y, z) then base target (x, y, z), world frame, m."""


def _finite_array(a: np.ndarray) -> bool:
    """Whether every value of a float array is finite: its largest and smallest value are (NaN
    propagates through both; two reductions, no overflow, no warning)."""
    return math.isfinite(_max_reduce(a, None)) and math.isfinite(_min_reduce(a, None))


_max_reduce, _min_reduce = np.maximum.reduce, np.minimum.reduce


def _all_finite(t: Tensor, dtype: torch.dtype | None = None) -> bool:
    """Whether every value of ``t`` (of ``dtype``, read from ``t`` when not given) is finite;
    CPU float32/64 in NumPy (:func:`_finite_array`), several times cheaper than torch's
    reduction on the small tensors of one rollout."""
    if dtype is None:
        dtype = t.dtype
    if (dtype is torch.float32 or dtype is torch.float64) and t.is_cpu:
        return _finite_array(t.detach().numpy())
    return bool(torch.isfinite(t).all())


class MotionPredictor(nn.Module, abc.ABC):
    """Base class of the human motion predictors (MoGaze 66-vectors in and out).

    Subclasses implement :meth:`encode`, :meth:`step` and :meth:`rollout_6d` (and may override
    :meth:`rollout`). Calling the module is :meth:`rollout`.

    Attributes:
        config: the :class:`PredictorConfig` that built the model.
        min_history: fewest history frames the model accepts.
    """

    min_history: int = 1

    def __init__(self, config: PredictorConfig) -> None:
        super().__init__()
        if not isinstance(config, PredictorConfig):
            raise InvalidInputError(
                f"config must be a PredictorConfig, got {type(config).__name__}"
            )
        self.config = config

    # ------------------------------------------------------------------ public interface

    @property
    def arch(self) -> str:
        """The architecture name (``config.arch``)."""
        return self.config.arch

    @property
    def controls_dim(self) -> int | None:
        """Size C of one control vector, or None if the model takes no controls."""
        return None

    @property
    def takes_goal(self) -> bool:
        """Whether :meth:`rollout` and :meth:`step` need a goal."""
        return bool(self.config.goal)

    def forward(
        self,
        history: Tensor,
        horizon: int,
        controls: Tensor | None = None,
        goal: Tensor | None = None,
    ) -> Tensor:
        """Same as :meth:`rollout`."""
        return self.rollout(history, horizon, controls, goal)

    @abc.abstractmethod
    def rollout(
        self,
        history: Tensor,
        horizon: int,
        controls: Tensor | None = None,
        goal: Tensor | None = None,
    ) -> Tensor:
        """Predict ``horizon`` frames after ``history``.

        Args:
            history: ``[B, k, 66]`` observed MoGaze states (m, rad), oldest first, at the model's
                frame rate (20 fps); ``k >= min_history``.
            horizon: number of frames to predict (>= 1).
            controls: ``[B, horizon, C]`` controls (see :mod:`hrc_envs.predict.controls`), or None
                for none (identical to zeros). Differentiable.
            goal: ``[B, 6]`` (or ``[B, horizon, 6]``) right-palm and base targets in the world frame
                (m), for goal-conditioned models only.

        Returns:
            ``[B, horizon, 66]`` predicted states.

        Raises:
            InvalidInputError: wrong shapes or dtype, NaN/inf, ``horizon < 1``, controls or goal
                given to a model that takes none (or a goal missing).
        """

    @abc.abstractmethod
    def rollout_6d(
        self,
        history: Tensor,
        horizon: int,
        controls: Tensor | None = None,
        goal: Tensor | None = None,
        *,
        generator: torch.Generator | None = None,
    ) -> Tensor:
        """:meth:`rollout` in the internal representation: ``[B, horizon, 129]``, world frame.

        The 6-D rotations are the raw network outputs (not re-orthonormalised); this is what the
        training loss compares. ``generator`` drives the dropout masks in training mode.
        """

    @abc.abstractmethod
    def encode(self, history: Tensor, *, generator: torch.Generator | None = None) -> Any:
        """Read ``history [B, k, 66]`` and return the state for :meth:`step` (opaque)."""

    @abc.abstractmethod
    def step(
        self, state: Any, controls_t: Tensor | None = None, goal: Tensor | None = None
    ) -> tuple[Tensor, Any]:
        """Predict one frame.

        Args:
            state: from :meth:`encode` or the previous :meth:`step`.
            controls_t: ``[B, C]`` controls of this step, or None (zeros).
            goal: ``[B, 6]`` world-frame targets (goal-conditioned models), may change per step.

        Returns:
            ``(frame [B, 66], next state)``.
        """

    # ------------------------------------------------------------------ input checks

    def _param_dtype(self) -> torch.dtype | None:
        for p in self.parameters():
            return p.dtype
        return None

    def _check_history(self, history: Any) -> Tensor:
        """``history`` validated. Shape and dtype are read once: this runs on every rollout,
        where each torch attribute read costs about a microsecond."""
        if not isinstance(history, Tensor):
            raise InvalidInputError(
                f"{type(self).__name__}: history must be a torch.Tensor [B, k, {STATE_DIM}], "
                f"got {type(history).__name__}"
            )
        shape = history.shape
        if len(shape) != 3 or shape[2] != STATE_DIM:
            hint = " (add a batch dimension: history[None])" if len(shape) == 2 else ""
            raise InvalidInputError(
                f"{type(self).__name__}: history must have shape [B, k, {STATE_DIM}] (MoGaze "
                f"states), got {list(shape)}{hint}"
            )
        if shape[0] < 1:
            raise InvalidInputError(
                f"{type(self).__name__}: history has an empty batch (shape {list(shape)})"
            )
        if shape[1] < self.min_history:
            raise InvalidInputError(
                f"{type(self).__name__}: history has {shape[1]} frame(s); this model needs at "
                f"least {self.min_history}"
            )
        dtype = history.dtype
        if not dtype.is_floating_point:
            raise InvalidInputError(
                f"{type(self).__name__}: history must be floating point, got {dtype}"
            )
        weights = self._param_dtype()
        if weights is not None and dtype != weights:
            raise InvalidInputError(
                f"{type(self).__name__}: history is {dtype} but the model's weights are "
                f"{weights}; convert one of them (history.to({weights}) or "
                f"model.to({dtype}))"
            )
        if not _all_finite(history, dtype):
            self._nonfinite_history(history)
        return history

    def _nonfinite_history(self, history: Tensor) -> NoReturn:
        """Raise the error for a history with NaN/inf values, naming their columns."""
        bad = (~torch.isfinite(history)).reshape(-1, STATE_DIM).any(0).nonzero().flatten()
        names = [STATE_NAMES[int(i)] for i in bad[:5]]
        raise InvalidInputError(
            f"{type(self).__name__}: history has NaN/inf values in columns {names}"
        )

    @staticmethod
    def _check_horizon(horizon: Any) -> int:
        if isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 1:
            raise InvalidInputError(f"horizon must be an int >= 1 (frames), got {horizon!r}")
        return int(horizon)

    def _check_controls(self, controls: Any, batch: int, horizon: int | None) -> Tensor | None:
        """``controls`` validated: ``[B, horizon, C]`` (or ``[B, C]`` when horizon is None)."""
        if controls is None:
            return None
        name = type(self).__name__
        dim = self.controls_dim
        if dim is None:
            raise InvalidInputError(f"{name} ({self.arch}) takes no controls; pass controls=None")
        shape = [batch, dim] if horizon is None else [batch, horizon, dim]
        if not isinstance(controls, Tensor) or list(controls.shape) != shape:
            got = list(controls.shape) if isinstance(controls, Tensor) else type(controls).__name__
            what = "[B, C]" if horizon is None else "[B, horizon, C]"
            raise InvalidInputError(f"{name}: controls must be {what} = {shape}, got {got}")
        dtype = self._param_dtype()
        if dtype is not None and controls.dtype != dtype:
            raise InvalidInputError(
                f"{name}: controls are {controls.dtype} but the model's weights are {dtype}"
            )
        if not _all_finite(controls):
            raise InvalidInputError(f"{name}: controls have NaN/inf values")
        return controls

    def _check_goal(self, goal: Any, batch: int, horizon: int | None) -> Tensor | None:
        """``goal`` validated: ``[B, 6]``, or ``[B, horizon, 6]`` when ``horizon`` is given."""
        name = type(self).__name__
        if not self.takes_goal:
            if goal is not None:
                raise InvalidInputError(
                    f"{name} ({self.arch}) takes no goal; pass goal=None (goal-conditioned: "
                    "arch 'goal_pvred')"
                )
            return None
        if goal is None:
            raise InvalidInputError(
                f"{name} ({self.arch}) is goal-conditioned: pass goal [B, {GOAL_DIM}] (right-palm "
                "target xyz, base target xyz, world frame, m)"
            )
        ok_shapes = [[batch, GOAL_DIM]]
        if horizon is not None:
            ok_shapes.append([batch, horizon, GOAL_DIM])
        if not isinstance(goal, Tensor) or list(goal.shape) not in ok_shapes:
            got = list(goal.shape) if isinstance(goal, Tensor) else type(goal).__name__
            raise InvalidInputError(
                f"{name}: goal must have shape {' or '.join(map(str, ok_shapes))}, got {got}"
            )
        dtype = self._param_dtype()
        if dtype is not None and goal.dtype != dtype:
            raise InvalidInputError(f"{name}: goal is {goal.dtype} but the weights are {dtype}")
        if not _all_finite(goal):
            raise InvalidInputError(f"{name}: goal has NaN/inf values")
        return goal

    def extra_repr(self) -> str:
        c = self.config
        if c.arch == "zerovel":
            return "arch=zerovel"
        return (
            f"arch={c.arch}, hidden={c.hidden}, layers={c.layers}, controls={c.controls!r}, "
            f"goal={c.goal}"
        )
