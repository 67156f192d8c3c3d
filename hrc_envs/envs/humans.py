"""Human controllers: what moves the avatar, chosen by name (the environments' ``human=`` argument).

Every controller starts from the episode's observed second (its ``history`` ``[20, 66]``, recorded
from the held-out participant) and returns the human's next MoGaze state once per control step:

============  ===========================================================================  =========
name          next state                                                                   reacts
============  ===========================================================================  =========
``replay``    the episode's recorded future, frame by frame (the last frame held after it)  no
``forecast``  the predictor rolled out once at reset from the history, zero controls       no
``goal``      the participant (:mod:`hrc_envs.envs.participant`): the goal-conditioned       yes
              predictor inside a navigation and body layer that walks to the task's intent
              around Pepper, never into it, reaches with arm IK and offers/holds handovers
``blind``     the goal-conditioned predictor alone, stepped once per control step with the  yes
              goal the task supplies (handover: a point in front of Pepper's hand;
              avoidance: the pick target); the thesis's protocol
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
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch

from hrc_envs.episodes import Episode
from hrc_envs.errors import HrcEnvsError, InvalidInputError, UnknownNameError, did_you_mean
from hrc_envs.kinematics.human import STATE_DIM
from hrc_envs.predict.base import GOAL_DIM, MotionPredictor
from hrc_envs.predict.recurrent import (
    BatchInferenceStepper,
    InferenceStepper,
    RecurrentPredictor,
)

__all__ = [
    "HUMAN_CONTROLLERS",
    "ForecastHuman",
    "GoalHuman",
    "GoalHumanBatch",
    "HumanController",
    "OptimizedHuman",
    "ParticipantHuman",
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
    if isinstance(spec, str) and spec == "pretrained":
        model = _load_pretrained(kind)  # the shipped model of the kind the human needs
    else:  # the predictor grammar of the whole package (hrc_envs.predict.spec)
        from hrc_envs.predict.spec import load_predictor

        try:
            model, _ = load_predictor(spec)
        except InvalidInputError as exc:
            raise InvalidInputError(
                f"predictor must be 'pretrained', 'zerovel', a checkpoint path (.pt), a shipped "
                f"predictor's name or a MotionPredictor ({exc})"
            ) from None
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

    def bind(self, world: Any, make_intent: Any, episode: Episode, obstacles: Any) -> None:
        """Called by the environment after :meth:`reset` with its world, the task's intent
        maker (``make_intent(episode, settings)``, :mod:`hrc_envs.envs.participant`) and the
        furniture; a human that takes part uses them, the others ignore them."""
        del world, make_intent, episode, obstacles

    def next_goal(self, task_goal: np.ndarray) -> np.ndarray:
        """The goal ``[6]`` the human is stepped with next: the task's, unless the human plans
        its own."""
        return task_goal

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
    """``blind``: steps the goal-conditioned predictor once per control step with the task's goal.

    A recurrent predictor in eval mode runs on its inference stepper
    (:meth:`~hrc_envs.predict.recurrent.RecurrentPredictor.inference_stepper`: preallocated, no
    autograd, goal features and the conversion to the MoGaze state in float64 NumPy), which
    follows :meth:`MotionPredictor.step` to float32 rounding; any other predictor is stepped
    through :meth:`MotionPredictor.step`. ``fast=False`` forces the latter.

    A human that joined a :class:`GoalHumanBatch` (the native vector env's humans) computes
    nothing itself: :meth:`reset` hands its history to the batch, :meth:`step` returns the frame
    the batch's last :meth:`GoalHumanBatch.step` made for its row.
    """

    name = "blind"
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
        self._batch: GoalHumanBatch | None = None
        self._row = -1

    def reencode(self, history: np.ndarray) -> None:
        """Restart the predictor from ``history [k, 66]`` (the human's actual last frames); a
        batched human's row is re-encoded at the batch's next step."""
        assert self.predictor is not None
        h = torch.as_tensor(np.asarray(history), dtype=self._dtype)[None]
        if self._batch is not None:
            self._batch._queue_reset(self._row, h[0])
            return
        with self.context:
            if self._stepper is not None:
                assert isinstance(self.predictor, RecurrentPredictor)
                self._stepper = self.predictor.inference_stepper(h)
            else:
                self._state = self.predictor.encode(h)

    @property
    def batch(self) -> GoalHumanBatch | None:
        """The :class:`GoalHumanBatch` this human belongs to (None: it steps on its own)."""
        return self._batch

    def reset(self, episode: Episode, horizon: int) -> None:
        super().reset(episode, horizon)
        assert self.predictor is not None
        self._stepper = self._state = None
        if self._batch is not None:
            self._batch._queue_reset(self._row, self._history(episode)[0])
            return
        with self.context:
            model = self.predictor
            if self.fast and isinstance(model, RecurrentPredictor) and not model.training:
                self._stepper = model.inference_stepper(self._history(episode))
            else:
                self._state = model.encode(self._history(episode))

    def step(self, goal: np.ndarray | None) -> np.ndarray:
        assert self.predictor is not None
        if self._batch is not None:
            frame = self._batch._take(self._row, goal)
            self.t += 1
            return frame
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


# ---------------------------------------------------------------------- predictor-state batching
# The general path of GoalHumanBatch: a predictor's state is opaque, but every predictor of this
# package keeps it as (named) tuples of batch-first tensors (and None). These helpers stack and
# overwrite such trees row-wise.


def _tree_map(fn: Callable[..., Any], *trees: Any) -> Any:
    first = trees[0]
    if first is None:
        return None
    if isinstance(first, torch.Tensor):
        return fn(*trees)
    if isinstance(first, tuple):
        items = [_tree_map(fn, *parts) for parts in zip(*trees, strict=True)]
        return type(first)(*items) if hasattr(first, "_fields") else tuple(items)
    if isinstance(first, list):
        return [_tree_map(fn, *parts) for parts in zip(*trees, strict=True)]
    raise InvalidInputError(
        f"cannot batch a predictor state containing a {type(first).__name__}; batched humans "
        "need states made of (named) tuples of batch-first tensors"
    )


def _replace_rows(batched: Any, index: torch.Tensor, fresh: Any) -> Any:
    """A copy of ``batched`` whose rows ``index`` are the rows of the batched state ``fresh``."""

    def put(old: torch.Tensor, new: torch.Tensor) -> torch.Tensor:
        out = old.clone()
        out[index] = new
        return out

    return _tree_map(put, batched, fresh)


class GoalHumanBatch:
    """Several :class:`GoalHuman` controllers (one per env, one shared predictor) stepped
    together: one batched predictor call per control step for all of them.

    The seam between the native vector env and its single envs: each env keeps its own
    ``GoalHuman`` and calls it as usual; this object owns the predictor state of all of them
    (row ``i`` = ``humans[i]``). Per control step, :meth:`step` is called once with every row's
    goal (the env's ``info["task"]["human_goal"]``, the goal its next step passes to its human),
    then each env's own ``step()`` takes its row's frame. A human's ``reset`` queues its new
    history; queued rows are re-encoded together at the next :meth:`step`.

    With a recurrent predictor in eval mode (and ``fast`` humans) the rows run on one
    :class:`~hrc_envs.predict.recurrent.BatchInferenceStepper` (a batch of one on the single
    env's :class:`~hrc_envs.predict.recurrent.InferenceStepper`); otherwise the predictor's
    :meth:`~hrc_envs.predict.MotionPredictor.encode` / ``step`` on the stacked state.

    Args:
        humans: the controllers (same predictor; ``fast`` and ``threads`` of the first apply).

    Raises:
        InvalidInputError: no humans, not all :class:`GoalHuman`, different predictors, or a
            human that already belongs to a batch.
    """

    def __init__(self, humans: Sequence[HumanController]) -> None:
        if not humans:
            raise InvalidInputError("GoalHumanBatch needs at least one GoalHuman")
        bad = [type(h).__name__ for h in humans if not isinstance(h, GoalHuman)]
        if bad:
            raise InvalidInputError(
                f"GoalHumanBatch batches 'goal' humans (GoalHuman) only, got {', '.join(bad)}"
            )
        goal_humans = [h for h in humans if isinstance(h, GoalHuman)]
        model = goal_humans[0].predictor
        if any(h.predictor is not model for h in goal_humans):
            raise InvalidInputError("the humans of a GoalHumanBatch must share one predictor")
        if any(h.batch is not None for h in goal_humans):
            raise InvalidInputError("a GoalHuman can belong to one GoalHumanBatch only")
        assert model is not None
        self.predictor = model
        self.humans = tuple(goal_humans)
        self.size = len(goal_humans)
        self.fast = (
            goal_humans[0].fast and isinstance(model, RecurrentPredictor) and not model.training
        )
        self.context = PredictorContext(goal_humans[0].context.threads)
        self._dtype = _dtype(model)
        self._pending: dict[int, torch.Tensor] = {}
        self._stepper: BatchInferenceStepper | InferenceStepper | None = None
        self._state: Any = None
        self._goals = np.zeros((self.size, GOAL_DIM))
        self._frames = np.zeros((self.size, STATE_DIM))
        self._ready = np.zeros(self.size, dtype=bool)
        for row, human in enumerate(goal_humans):
            human._batch, human._row = self, row
            human._stepper = human._state = None

    def step(self, goals: np.ndarray, rows: Sequence[int] | None = None) -> np.ndarray:
        """One predictor step of every row; ``goals [size, 6]`` (m, world frame); ``rows``: the
        rows whose envs step next (default all; the others are advanced too, with their goal,
        but their frame is not handed out: an env about to be reset). Returns the frames
        ``[size, 66]`` (a buffer overwritten by the next call).

        Raises:
            HrcEnvsError: a row's human was never reset.
            InvalidInputError: goals of the wrong shape or not finite.
        """
        g = np.asarray(goals, dtype=np.float64)
        if g.shape != (self.size, GOAL_DIM) or not np.isfinite(g).all():
            raise InvalidInputError(
                f"goals must be a finite [{self.size}, {GOAL_DIM}] array (one per human), got "
                f"shape {g.shape}"
            )
        with self.context:
            if self._pending:
                self._encode_pending()
            if isinstance(self._stepper, InferenceStepper):  # one row
                self._frames[0] = self._stepper.step(g[0])
            elif self.fast:
                assert self._stepper is not None
                self._frames[:] = self._stepper.step(g)
            else:
                goal_t = torch.as_tensor(g, dtype=self._dtype)
                out, self._state = self.predictor.step(self._state, None, goal_t)
                self._frames[:] = out.double().numpy()
        self._goals[:] = g
        self._ready[:] = False
        self._ready[slice(None) if rows is None else list(rows)] = True
        return self._frames

    def _queue_reset(self, row: int, history: torch.Tensor) -> None:
        self._pending[row] = history
        self._ready[row] = False

    def _take(self, row: int, goal: np.ndarray | None) -> np.ndarray:
        """Row ``row``'s frame of the last :meth:`step` (once), checked against ``goal``."""
        if not self._ready[row]:
            raise HrcEnvsError(
                f"this 'goal' human is row {row} of a GoalHumanBatch: call the batch's step(goals) "
                "before each step of its env"
            )
        if goal is None or not np.array_equal(goal, self._goals[row]):
            raise HrcEnvsError(
                f"GoalHumanBatch row {row} was stepped with goal {self._goals[row].tolist()} but "
                f"its env's step passes {None if goal is None else np.asarray(goal).tolist()}; "
                "give the batch each env's info['task']['human_goal'] of its last reset/step"
            )
        self._ready[row] = False
        return self._frames[row].copy()

    def _encode_pending(self) -> None:
        """Encode the queued histories (one call per history length) into their rows."""
        first = self._stepper is None and self._state is None
        if first and len(self._pending) < self.size:
            missing = sorted(set(range(self.size)) - set(self._pending))
            raise HrcEnvsError(
                f"GoalHumanBatch: the human(s) of row(s) {missing} were never reset; reset every "
                "env before the first step"
            )
        pending, self._pending = self._pending, {}
        groups: dict[int, list[int]] = {}
        for row in sorted(pending):
            groups.setdefault(int(pending[row].shape[0]), []).append(row)
        for rows in groups.values():
            histories = torch.stack([pending[r] for r in rows])
            if self.fast and self.size == 1:  # one row: the single env's own stepper
                assert isinstance(self.predictor, RecurrentPredictor)
                self._stepper = self.predictor.inference_stepper(histories)
                continue
            if first:  # every row starts from the first group's first history
                base = histories[:1].expand(self.size, *histories.shape[1:])
                base = base.clone()
                base[rows] = histories
                if self.fast:
                    assert isinstance(self.predictor, RecurrentPredictor)
                    self._stepper = self.predictor.batch_inference_stepper(base)
                else:
                    self._state = self.predictor.encode(base)
                first = False
                continue
            mask = np.zeros(self.size, dtype=bool)
            mask[rows] = True
            if self.fast:
                assert self._stepper is not None
                self._stepper.reset_rows(mask, histories)
            else:
                index = torch.as_tensor(rows, dtype=torch.long)
                fresh = self.predictor.encode(histories)
                self._state = _replace_rows(self._state, index, fresh)


class ParticipantHuman(GoalHuman):
    """``goal``: the human who takes part (:class:`~hrc_envs.envs.participant.Participant`).

    The predictor is stepped like the ``blind`` human's (also inside a :class:`GoalHumanBatch`)
    with the goal the participant plans (:meth:`next_goal`); the raw frame is then shaped by the
    participant's navigation and body layers, and every ``reencode_every`` steps the predictor is
    restarted from the human's actual last second. The environment binds the participant to its
    world and the task's intent at every reset (:meth:`bind`).
    """

    name = "goal"

    def __init__(self, predictor: MotionPredictor | None = None, **kwargs: Any) -> None:
        super().__init__(predictor, **kwargs)
        from hrc_envs.envs.participant import Participant

        self.participant = Participant()
        self._frames: np.ndarray | None = None

    def reset(self, episode: Episode, horizon: int) -> None:
        super().reset(episode, horizon)
        self._frames = np.array(episode.history, dtype=float)

    def bind(self, world: Any, make_intent: Any, episode: Episode, obstacles: Any) -> None:
        """Start the participant in ``world`` with the task's intent (after :meth:`reset`)."""
        intent = make_intent(episode, self.participant.settings)
        self.participant.reset(world, intent, episode, obstacles)

    def next_goal(self, task_goal: np.ndarray) -> np.ndarray:
        """The goal ``[6]`` the participant plans for the coming step (not the task's)."""
        del task_goal
        return self.participant.predictor_goal()

    def step(self, goal: np.ndarray | None) -> np.ndarray:
        raw = super().step(goal)
        frame = self.participant.shape(raw)
        assert self._frames is not None
        self._frames = np.concatenate([self._frames[1:], frame[None]])
        if self.t % self.participant.settings.reencode_every == 0:
            self.reencode(self._frames)
        return frame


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
    cls.name: cls
    for cls in (ReplayHuman, ForecastHuman, ParticipantHuman, GoalHuman, OptimizedHuman)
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
        hint = did_you_mean(name, HUMAN_CONTROLLERS)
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
