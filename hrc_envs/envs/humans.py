"""Human controllers: what moves the avatar, chosen by name (the environments' ``human=`` argument).

Every controller starts from the episode's observed second (its ``history`` ``[20, 66]``, recorded
from the held-out participant) and returns the human's next MoGaze state once per control step:

============  ===========================================================================  =========
name          next state                                                                   reacts
============  ===========================================================================  =========
``replay``    the episode's recorded future, frame by frame (the last frame held after it)  no
``forecast``  the predictor rolled out once at reset from the history, zero controls       no
``goal``      the goal-conditioned predictor stepped once per control step
              (:meth:`MotionPredictor.step`) with the goal the task supplies every step     yes
              (handover: a point in front of Pepper's hand; avoidance: the pick target)
``optimized`` the controllable predictor stepped with controls given from outside: a        yes
              planner's ``u^H`` through ``env.unwrapped.set_human_controls(u [k, C])``
              (one row consumed per step, zeros when they run out) or the PettingZoo
              human agent's action
============  ===========================================================================  =========

The predictor is named by the environments' ``predictor=`` argument (:func:`resolve_predictor`):
``"pretrained"`` (default) loads the shipped weights of the kind the controller needs, a
:class:`~hrc_envs.predict.MotionPredictor` instance is used as it is (put in eval mode), a path
loads a checkpoint, ``"zerovel"`` is the weightless zero-velocity baseline.
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch

from hrc_envs.episodes import Episode
from hrc_envs.errors import HrcEnvsError, InvalidInputError, UnknownNameError
from hrc_envs.kinematics.human import STATE_DIM
from hrc_envs.predict.base import GOAL_DIM, MotionPredictor
from hrc_envs.predict.recurrent import InferenceStepper, RecurrentPredictor

__all__ = [
    "HUMAN_CONTROLLERS",
    "ForecastHuman",
    "GoalHuman",
    "HumanController",
    "OptimizedHuman",
    "PredictorContext",
    "ReplayHuman",
    "check_state",
    "make_human",
    "resolve_predictor",
]

PredictorSpec = str | Path | MotionPredictor
"""What the environments' ``predictor=`` argument accepts."""

_PRETRAINED = {"plain": "pvred", "goal": "goal_pvred", "controls": "pvred"}


def _load_pretrained(kind: str) -> MotionPredictor:
    name = _PRETRAINED[kind]
    try:
        from hrc_envs.predict.pretrained import load_pretrained
    except ImportError:
        raise HrcEnvsError(
            f"the pretrained {name!r} predictor is not available: this installation has no "
            "hrc_envs.predict.pretrained (the shipped weights); pass predictor=<MotionPredictor | "
            "checkpoint path | 'zerovel'> to the environment"
        ) from None
    try:
        return load_pretrained(name)
    except UnknownNameError as exc:  # no weights file: its message names the command that makes it
        raise UnknownNameError(
            f"{exc} (Or pass predictor=<MotionPredictor | checkpoint path | 'zerovel'> to the "
            "environment.)"
        ) from exc


def resolve_predictor(spec: PredictorSpec, kind: str) -> MotionPredictor:
    """The predictor for a controller that needs ``kind`` (``plain``, ``goal`` or ``controls``).

    Raises:
        InvalidInputError: the predictor cannot serve ``kind`` (no goal input, no controls), or the
            spec is not a known form.
        UnknownNameError: pretrained weights are missing (the message names the command that makes
            them).
        HrcEnvsError: this installation has no pretrained-weights module.
    """
    if isinstance(spec, MotionPredictor):
        model = spec
    elif isinstance(spec, str) and spec == "pretrained":
        model = _load_pretrained(kind)
    elif isinstance(spec, str) and spec == "zerovel":
        from hrc_envs.predict import ZeroVelocity

        model = ZeroVelocity()
    elif isinstance(spec, Path) or (
        isinstance(spec, str) and (Path(spec).suffix in (".pt", ".pth") or Path(spec).is_file())
    ):
        from hrc_envs.predict import load_checkpoint

        model = load_checkpoint(spec)
    else:
        raise InvalidInputError(
            f"predictor must be 'pretrained', 'zerovel', a checkpoint path (.pt) or a "
            f"MotionPredictor, got {spec!r}"
        )
    if kind == "goal" and not model.takes_goal:
        raise InvalidInputError(
            f"the 'goal' human needs a goal-conditioned predictor (arch 'goal_pvred'); got arch "
            f"{model.arch!r}"
        )
    if kind == "controls" and model.controls_dim is None:
        raise InvalidInputError(
            f"the 'optimized' human needs a controllable predictor (a recurrent arch); got arch "
            f"{model.arch!r}, which takes no controls"
        )
    return model.eval()


class PredictorContext:
    """Context: torch inference mode with ``threads`` intra-op threads (restored on exit).

    A predictor step in an environment is a batch-1 GRU step on tensors of a few hundred
    numbers: latency-bound, so extra intra-op threads only add synchronisation (on a busy 2-core
    machine a goal-PVRED step took ~10x longer with 2 threads than with 1). ``threads=None``
    leaves torch's setting alone. Switching costs about a microsecond.
    """

    def __init__(self, threads: int | None = 1) -> None:
        self.threads = threads
        self._stack: list[tuple[torch.inference_mode, int]] = []

    def __enter__(self) -> None:
        saved = torch.get_num_threads()
        if self.threads is not None and saved != self.threads:
            torch.set_num_threads(self.threads)
        mode = torch.inference_mode()
        mode.__enter__()
        self._stack.append((mode, saved))

    def __exit__(self, *exc: object) -> None:
        mode, saved = self._stack.pop()
        mode.__exit__(*exc)
        if torch.get_num_threads() != saved:
            torch.set_num_threads(saved)


def _dtype(model: MotionPredictor) -> torch.dtype:
    for p in model.parameters():
        return p.dtype
    return torch.float64  # no weights (zero velocity): keep the recorded states exact


class HumanController(abc.ABC):
    """Base class: moves the avatar one control step at a time.

    Attributes:
        name: the registry name. reactive: whether the motion depends on the robot (via goals or
            controls). predictor_kind: the predictor it needs (``None``: none).
    """

    name: ClassVar[str]
    reactive: ClassVar[bool]
    predictor_kind: ClassVar[str | None]

    def __init__(
        self, predictor: MotionPredictor | None = None, *, threads: int | None = 1
    ) -> None:
        self.predictor = predictor
        self.episode: Episode | None = None
        self.t = 0
        self.context = PredictorContext(threads)
        """The context every predictor call runs in (inference mode, intra-op threads)."""

    def reset(self, episode: Episode, horizon: int) -> None:
        """Start ``episode``; ``horizon`` is the number of control steps the env expects."""
        self.episode = episode
        self.horizon = int(horizon)
        self.t = 0

    @abc.abstractmethod
    def step(self, goal: np.ndarray | None) -> np.ndarray:
        """The next human state ``[66]`` (float64); ``goal [6]`` is the task's current goal."""

    @property
    def controls_dim(self) -> int | None:
        """Size C of the controls :meth:`OptimizedHuman.set_controls` takes (None: no controls)."""
        return None


class ReplayHuman(HumanController):
    """Plays the episode's recorded future; holds its last frame afterwards."""

    name = "replay"
    reactive = False
    predictor_kind = None

    def step(self, goal: np.ndarray | None) -> np.ndarray:
        assert self.episode is not None
        future = self.episode.future
        frame = future[min(self.t, len(future) - 1)]
        self.t += 1
        return frame


class _PredictorHuman(HumanController):
    def __init__(
        self, predictor: MotionPredictor | None = None, *, threads: int | None = 1
    ) -> None:
        if predictor is None:
            raise InvalidInputError(f"the {self.name!r} human needs a predictor")
        super().__init__(predictor, threads=threads)
        self._dtype = _dtype(predictor)
        self._goal = torch.zeros(1, GOAL_DIM, dtype=self._dtype)
        self._goal_np = self._goal.numpy()
        self._state: Any = None

    def _history(self, episode: Episode) -> torch.Tensor:
        return torch.as_tensor(np.asarray(episode.history), dtype=self._dtype)[None]

    def _goal_tensor(self, goal: np.ndarray | None) -> torch.Tensor | None:
        assert self.predictor is not None
        if not self.predictor.takes_goal:
            return None
        if goal is None:
            raise InvalidInputError(
                f"the {self.name!r} human's predictor needs a goal [6] every step"
            )
        self._goal_np[0] = goal
        return self._goal


class ForecastHuman(_PredictorHuman):
    """Follows the predictor's rollout from the observed second, computed once at reset."""

    name = "forecast"
    reactive = False
    predictor_kind = "plain"

    def reset(self, episode: Episode, horizon: int) -> None:
        super().reset(episode, horizon)
        assert self.predictor is not None
        goal = None
        if self.predictor.takes_goal:  # a goal-conditioned model: the recorded end of the episode
            end = episode.future[-1]
            palm = episode.human_goal if episode.human_goal is not None else end[:3]
            goal = torch.as_tensor(np.concatenate([palm, end[:3]]), dtype=self._dtype)[None]
        with self.context:
            rollout = self.predictor.rollout(self._history(episode), self.horizon, goal=goal)
        self._rollout = rollout[0].double().numpy()

    def step(self, goal: np.ndarray | None) -> np.ndarray:
        frame = self._rollout[min(self.t, len(self._rollout) - 1)]
        self.t += 1
        return frame


class GoalHuman(_PredictorHuman):
    """Steps the goal-conditioned predictor once per control step with the task's goal.

    A recurrent predictor in eval mode runs on its inference stepper
    (:meth:`~hrc_envs.predict.recurrent.RecurrentPredictor.inference_stepper`: preallocated, no
    autograd, goal features and the conversion to the MoGaze state in float64 NumPy), which
    follows :meth:`MotionPredictor.step` to float32 rounding; any other predictor is stepped
    through :meth:`MotionPredictor.step`. ``fast=False`` forces the latter.
    """

    name = "goal"
    reactive = True
    predictor_kind = "goal"

    def __init__(
        self,
        predictor: MotionPredictor | None = None,
        *,
        threads: int | None = 1,
        fast: bool = True,
    ) -> None:
        super().__init__(predictor, threads=threads)
        self.fast = bool(fast)
        self._stepper: InferenceStepper | None = None

    def reset(self, episode: Episode, horizon: int) -> None:
        super().reset(episode, horizon)
        assert self.predictor is not None
        self._stepper = self._state = None
        with self.context:
            model = self.predictor
            if self.fast and isinstance(model, RecurrentPredictor) and not model.training:
                self._stepper = model.inference_stepper(self._history(episode))
            else:
                self._state = model.encode(self._history(episode))

    def step(self, goal: np.ndarray | None) -> np.ndarray:
        assert self.predictor is not None
        if self._stepper is not None:
            if goal is None:
                self._goal_tensor(goal)  # raises the same error as the generic path
            with self.context:
                frame = self._stepper.step(goal)
            self.t += 1
            return frame.copy()
        with self.context:
            out, self._state = self.predictor.step(self._state, None, self._goal_tensor(goal))
        self.t += 1
        return out[0].double().numpy()


class OptimizedHuman(_PredictorHuman):
    """Steps the controllable predictor with controls given from outside (zeros when none)."""

    name = "optimized"
    reactive = True
    predictor_kind = "controls"

    def __init__(
        self, predictor: MotionPredictor | None = None, *, threads: int | None = 1
    ) -> None:
        super().__init__(predictor, threads=threads)
        assert self.predictor is not None
        dim = self.predictor.controls_dim
        assert dim is not None
        self._dim = int(dim)
        self._queue = np.zeros((0, self._dim))
        self._next = 0
        self._u = torch.zeros(1, self._dim, dtype=self._dtype)
        self._u_np = self._u.numpy()

    @property
    def controls_dim(self) -> int | None:
        return self._dim

    def reset(self, episode: Episode, horizon: int) -> None:
        super().reset(episode, horizon)
        assert self.predictor is not None
        self._queue = np.zeros((0, self._dim))
        self._next = 0
        with self.context:
            self._state = self.predictor.encode(self._history(episode))

    def set_controls(self, controls: Any) -> None:
        """Queue ``controls [k, C]`` for the next k steps (replaces what is left of the queue)."""
        arr = np.asarray(controls, dtype=float)
        if arr.ndim == 1:
            arr = arr[None]
        if arr.ndim != 2 or arr.shape[1] != self._dim or arr.shape[0] < 1:
            raise InvalidInputError(
                f"human controls must have shape [k, {self._dim}] (k >= 1 steps, C = "
                f"{self._dim} = the predictor's controls_dim), got {np.shape(controls)}"
            )
        if not np.all(np.isfinite(arr)):
            raise InvalidInputError("human controls have NaN/inf values")
        self._queue = arr.copy()
        self._next = 0

    def pending_controls(self) -> np.ndarray:
        """The controls still queued ``[k, C]`` (a copy)."""
        return self._queue[self._next :].copy()

    def step(self, goal: np.ndarray | None) -> np.ndarray:
        assert self.predictor is not None
        if self._next < len(self._queue):
            self._u_np[0] = self._queue[self._next]
            self._next += 1
            u: torch.Tensor | None = self._u
        else:
            u = None
        with self.context:
            frame, self._state = self.predictor.step(self._state, u, self._goal_tensor(goal))
        self.t += 1
        return frame[0].double().numpy()


HUMAN_CONTROLLERS: dict[str, type[HumanController]] = {
    cls.name: cls for cls in (ReplayHuman, ForecastHuman, GoalHuman, OptimizedHuman)
}
"""The human controllers by name."""


def make_human(
    name: str, predictor: Callable[[str], MotionPredictor], *, threads: int | None = 1
) -> HumanController:
    """A controller by ``name``; ``predictor(kind)`` is called only if it needs one; ``threads``:
    torch intra-op threads for its predictor calls (None: torch's setting).

    Raises:
        UnknownNameError: unknown name (the message lists the valid ones).
    """
    if name not in HUMAN_CONTROLLERS:
        import difflib

        close = difflib.get_close_matches(str(name), list(HUMAN_CONTROLLERS), n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise UnknownNameError(
            f"unknown human controller {name!r}; valid: {', '.join(HUMAN_CONTROLLERS)}.{hint}"
        )
    cls = HUMAN_CONTROLLERS[name]
    if cls.predictor_kind is None:
        return cls(threads=threads)
    return cls(predictor(cls.predictor_kind), threads=threads)


def check_state(frame: np.ndarray, who: str) -> np.ndarray:
    """``frame`` checked to be a finite ``[66]`` state (a diverging predictor is an error)."""
    if frame.shape != (STATE_DIM,) or not np.all(np.isfinite(frame)):
        raise HrcEnvsError(f"{who} produced an invalid human state (shape {frame.shape}, NaN/inf)")
    return frame
