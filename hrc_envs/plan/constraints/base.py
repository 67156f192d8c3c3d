"""The constraint interface: ``g <= 0`` rows computed from the shot trajectories.

Sign convention, everywhere in :mod:`hrc_envs.plan`: a constraint is a vector ``g`` of rows and is
satisfied when every row is ``<= 0``; its value is in the unit of the quantity it bounds (m for
distances), so ``max(g)`` is the worst violation in that unit. A constraint reads the trajectories
(:class:`~hrc_envs.plan.trajectories.Trajectories`), never the decision vector: the problem shoots
the states once and every constraint of an iteration reuses them (see
:class:`~hrc_envs.plan.evaluator.ConstraintEvaluator`). :meth:`Problem.bind
<hrc_envs.plan.problem.Problem.bind>` gives a constraint's ``value(x)`` and ``jacobian(x)`` over a
decision vector.
"""

from __future__ import annotations

import abc
from collections.abc import Iterable
from typing import Literal

import torch
from torch import Tensor

from hrc_envs.errors import InvalidInputError
from hrc_envs.plan.aggregate import Aggregation
from hrc_envs.plan.trajectories import AGENTS, Agent, Trajectories

__all__ = ["Constraint", "StepConstraint", "TimeSpec", "check_agent", "safe_norm", "select_steps"]

TimeSpec = int | slice | Literal["any"]
"""When a constraint applies: a step index (``-1``: the last step, at ``T·dt``), a slice of steps,
or ``"any"`` (every step)."""

_NORM_EPS = 1e-6


def safe_norm(v: Tensor, dim: int = -1) -> Tensor:
    """``sqrt(||v||² + 1e-12)``: the Euclidean norm (m) with a finite gradient at zero."""
    return torch.sqrt(v.square().sum(dim) + _NORM_EPS**2)


def check_agent(agent: object) -> Agent:
    """``agent`` if it is ``"human"`` or ``"robot"``, else an error naming the valid ones."""
    if agent not in AGENTS:
        raise InvalidInputError(f"unknown agent {agent!r}; valid: {', '.join(AGENTS)}")
    return agent  # type: ignore[return-value]


def _check_time(time: object) -> TimeSpec:
    if isinstance(time, bool) or not (isinstance(time, int | slice) or time == "any"):
        raise InvalidInputError(
            f"time must be a step index (int, -1 = last), a slice or 'any', got {time!r}"
        )
    return time  # type: ignore[return-value]


def select_steps(values: Tensor, time: TimeSpec) -> Tensor:
    """``values [..., T]`` at the steps of ``time``: ``[..., 1]`` for an index, ``[..., k]`` else."""
    steps = values.shape[-1]
    if isinstance(time, int):
        if not -steps <= time < steps:
            raise InvalidInputError(f"time step {time} is outside a horizon of {steps} steps")
        return values[..., time : time + 1] if time != -1 else values[..., -1:]
    if time == "any":
        return values
    chosen = values[..., time]
    if chosen.shape[-1] == 0:
        raise InvalidInputError(f"time slice {time} selects no step of a horizon of {steps}")
    return chosen


class Constraint(abc.ABC):
    """A vector of ``g <= 0`` rows over the trajectories.

    Attributes:
        name: label used in reports and errors.
        agents: the trajectories the constraint reads (``{"human"}``, ``{"robot"}`` or both).
        linear: True when the rows are affine in the robot controls and read only the robot
            (their Jacobian is computed once); the human's shooting is never affine.
        robot_frames: the Pepper frames (:meth:`Trajectories.robot_frame`) the rows read, in the
            order they read them, when the constraint declares them; None: not declared (the
            evaluator then finds them by evaluating the constraint once). A constraint that reads
            no frame, only the base, declares ``()``.
    """

    name: str = "constraint"
    agents: frozenset[Agent] = frozenset()
    linear: bool = False
    robot_frames: tuple[str, ...] | None = None

    @abc.abstractmethod
    def rows(self, steps: int) -> int:
        """Number of rows for a horizon of ``steps``."""

    @abc.abstractmethod
    def evaluate(self, traj: Trajectories) -> Tensor:
        """Rows ``[..., rows(T)]`` (``g <= 0`` is satisfied), differentiable."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r})"


class StepConstraint(Constraint):
    """A constraint made of per-time-step values, aggregated into rows by an :class:`Aggregation`.

    Subclasses implement :meth:`per_step`; ``exists`` marks a there-exists constraint (reach the
    goal at some step) whose steps are combined with a (smooth) min instead of a max.
    """

    exists: bool = False
    time: TimeSpec = "any"
    aggregation: Aggregation = Aggregation()

    def _setup(
        self, name: str, agents: Iterable[Agent], time: object, aggregation: Aggregation
    ) -> None:
        self.name = name
        self.agents = frozenset(agents)
        self.time = _check_time(time)
        if not isinstance(aggregation, Aggregation):
            raise InvalidInputError(
                f"aggregation must be an Aggregation, got {type(aggregation).__name__}"
            )
        if self.exists and aggregation.kind == "none" and not isinstance(self.time, int):
            raise InvalidInputError(
                f"{name}: a there-exists constraint over several steps needs aggregation kind "
                "'hard' or 'smooth' ('none' would require every step)"
            )
        self.aggregation = aggregation

    def selected_steps(self, steps: int) -> int:
        """How many steps of a horizon of ``steps`` the constraint looks at."""
        return int(select_steps(torch.zeros(steps), self.time).shape[-1])

    def rows(self, steps: int) -> int:
        return self.aggregation.rows(self.selected_steps(steps))

    @abc.abstractmethod
    def per_step(self, traj: Trajectories) -> Tensor:
        """Per-step values ``[..., T]`` (``<= 0`` satisfied)."""

    def evaluate(self, traj: Trajectories) -> Tensor:
        values = select_steps(self.per_step(traj), self.time)
        return self.aggregation.apply(values, exists=self.exists)
