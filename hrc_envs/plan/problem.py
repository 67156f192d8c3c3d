"""The co-optimisation NLP (thesis eqs. 5.8-5.10): controls of both agents, shot states, constraints.

Decision vector ``x = [x^H (T·C_H), x^R (T·7)]`` (either part absent when that agent is fixed):

- ``x^H [T, C_H]``: the human predictor's controls in per-second units
  (:class:`~hrc_envs.plan.human_model.HumanModel`);
- ``x^R [T, 7]``: Pepper's controls, forward speed (m/s), yaw rate (rad/s), five arm joint
  velocities (rad/s), bounded by the model's limits.

States by shooting: the human through the predictor, the robot through f^R
(:func:`~hrc_envs.kinematics.pepper.rollout_dynamics`). Objective
``alpha^H ||x^H||²_A + alpha^R ||x^R||²_A`` with the finite-difference metric of
:mod:`hrc_envs.plan.metric` (the robot's ``u_{-1}`` is the control it is executing, zero at rest).
Constraints ``g(x) <= 0`` (:mod:`hrc_envs.plan.constraints`); Pepper's arm joint limits are always
added as :class:`~hrc_envs.plan.constraints.ArmLimitConstraint` when the robot is optimised.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import torch
from torch import Tensor

from hrc_envs.conventions import DT
from hrc_envs.errors import InvalidInputError
from hrc_envs.kinematics.human import STATE_DIM as HUMAN_DIM
from hrc_envs.kinematics.human import HumanKinematics
from hrc_envs.kinematics.pepper import (
    CONTROL_DIM,
    STATE_DIM,
    DynamicsLinearization,
    PepperKinematics,
    rollout_dynamics,
)
from hrc_envs.plan.constraints import ArmLimitConstraint, Constraint
from hrc_envs.plan.human_model import HumanModel
from hrc_envs.plan.metric import DEFAULT_EPSILON, fd_metric, fd_metric_gradient
from hrc_envs.plan.trajectories import Trajectories

if TYPE_CHECKING:
    from hrc_envs.plan.evaluator import ConstraintEvaluator

__all__ = ["INF", "BoundConstraint", "Problem", "Weights"]

INF = 2.0e19
"""What ipopt reads as an infinite bound."""


@dataclass(frozen=True)
class Weights:
    """Objective weights: ``alpha^H`` on the human's controls, ``alpha^R`` on the robot's.

    ``ours`` is (10, 10), ``human_prio`` (100, 1) (the human's motion is expensive: the robot
    adapts), ``robot_prio`` (1, 100) (thesis 5.6.1).
    """

    human: float = 10.0
    robot: float = 10.0

    def __post_init__(self) -> None:
        for name in ("human", "robot"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value >= 0):
                raise InvalidInputError(
                    f"Weights.{name} must be a finite number >= 0, got {value!r}"
                )


class Problem:
    """One planning problem over the horizon ``T``.

    Args:
        human: a :class:`HumanModel` (its controls are optimised when ``optimize_human``), or a
            fixed human trajectory ``[T, 66]``.
        robot_start: Pepper's state ``[8]`` at the start.
        constraints: the constraints (``g <= 0``).
        weights: objective weights (default :class:`Weights`: 10, 10).
        optimize_human: optimise the human's controls (needs a :class:`HumanModel`).
        optimize_robot: optimise the robot's controls; otherwise the robot follows
            ``robot_controls``.
        robot_controls: ``[T, 7]`` fixed robot controls (when not optimised; default zeros).
        robot_previous_control: ``[7]`` the control before the plan (``u_{-1}`` of the metric and
            the reference of a warm start), default zeros.
        human_kinematics: FK of the participant (default offsets if None).
        robot_kinematics: Pepper FK and limits (default: the shipped model).
        dt: step (s).
        epsilon: the metric's ``||u||²`` weight.
        human_bound: bound on ``|x^H|`` (per-second units): one number for every control, or
            one per control (``[C_H]``, e.g. ``(1.0, 1.0, 1.5)`` for the planar controls: m/s,
            m/s, rad/s), None for free.
        arm_limits: add Pepper's arm joint limits (when the robot is optimised).
        robot_control_limit: ``[7]`` bounds ``|u^R| <= limit`` on Pepper's controls (m/s, rad/s)
            that replace the model's velocity limits (None, the default: the model's, as in the
            thesis protocol); the env MPC passes the env's action scale, so that it never plans
            a control the env clips (the env's arm moves at most 1.5 rad/s per unit of action,
            the model's actuators allow 7.3-17.4).
    """

    def __init__(
        self,
        human: HumanModel | Tensor | np.ndarray,
        robot_start: Sequence[float] | np.ndarray | Tensor,
        constraints: Sequence[Constraint] = (),
        *,
        weights: Weights | None = None,
        optimize_human: bool = True,
        optimize_robot: bool = True,
        robot_controls: np.ndarray | Tensor | None = None,
        robot_previous_control: Sequence[float] | np.ndarray | None = None,
        human_kinematics: HumanKinematics | None = None,
        robot_kinematics: PepperKinematics | None = None,
        dt: float = DT,
        epsilon: float = DEFAULT_EPSILON,
        human_bound: float | Sequence[float] | None = None,
        arm_limits: bool = True,
        robot_control_limit: Sequence[float] | np.ndarray | None = None,
    ) -> None:
        weights = Weights() if weights is None else weights
        if not isinstance(weights, Weights):
            raise InvalidInputError(f"weights must be a Weights, got {type(weights).__name__}")
        if isinstance(human, HumanModel):
            self.human_model: HumanModel | None = human
            self.horizon = human.horizon
            self.dtype = human.dtype
            self._fixed_human: Tensor | None = None
        else:
            fixed = torch.as_tensor(np.asarray(human, dtype=np.float64))
            if fixed.ndim != 2 or fixed.shape[-1] != HUMAN_DIM:
                raise InvalidInputError(
                    f"a fixed human trajectory must have shape [T, {HUMAN_DIM}], got "
                    f"{tuple(fixed.shape)}"
                )
            if optimize_human:
                raise InvalidInputError(
                    "optimize_human=True needs a HumanModel; a fixed trajectory cannot be optimised"
                )
            self.human_model = None
            self.horizon = int(fixed.shape[0])
            self.dtype = torch.float64
            self._fixed_human = fixed
        self.dt = float(dt)
        self.weights = weights
        self.epsilon = float(epsilon)
        self.optimize_human = bool(optimize_human)
        self.optimize_robot = bool(optimize_robot)
        self.human_kinematics = human_kinematics or HumanKinematics(validate=False)
        self.robot_kinematics = robot_kinematics or PepperKinematics()
        start = torch.as_tensor(np.asarray(robot_start, dtype=np.float64))
        if start.shape != (STATE_DIM,) or not bool(torch.isfinite(start).all()):
            raise InvalidInputError(
                f"robot_start must be {STATE_DIM} finite numbers (x, y, yaw, 5 arm joints), got "
                f"shape {tuple(start.shape)}"
            )
        self.robot_start = start.to(self.dtype)
        T = self.horizon
        if robot_controls is None:
            fixed_r = torch.zeros(T, CONTROL_DIM, dtype=self.dtype)
        else:
            fixed_r = torch.as_tensor(np.asarray(robot_controls, dtype=np.float64)).to(self.dtype)
            if fixed_r.shape != (T, CONTROL_DIM):
                raise InvalidInputError(
                    f"robot_controls must have shape [{T}, {CONTROL_DIM}], got {tuple(fixed_r.shape)}"
                )
        self.robot_controls_fixed = fixed_r
        prev = np.zeros(CONTROL_DIM) if robot_previous_control is None else robot_previous_control
        self.robot_previous_control = np.asarray(prev, dtype=np.float64).reshape(CONTROL_DIM)
        # the human's u_{-1}: the control a continued human model last executed, else zeros
        human_prev = (
            human.previous_control if self.n_human and isinstance(human, HumanModel) else None
        )
        self.human_previous_control = (
            np.zeros(self.human_dim)
            if human_prev is None
            else np.asarray(human_prev, dtype=np.float64).reshape(self.human_dim)
        )
        if human_bound is not None:
            hb = np.asarray(human_bound, dtype=np.float64).reshape(-1)
            if hb.size not in (1, max(1, self.human_dim)) or not bool(np.all(hb > 0)):
                raise InvalidInputError(
                    f"human_bound must be a positive number or {self.human_dim} positive numbers "
                    f"(one per human control), got {human_bound!r}"
                )
            human_bound = hb if hb.size > 1 else float(hb[0])
        self.human_bound = human_bound
        cons = list(constraints)
        for c in cons:
            if not isinstance(c, Constraint):
                raise InvalidInputError(f"constraints must be Constraint objects, got {c!r}")
        if (
            arm_limits
            and self.optimize_robot
            and not any(isinstance(c, ArmLimitConstraint) for c in cons)
        ):
            cons.append(ArmLimitConstraint(self.robot_kinematics))
        self.constraints: tuple[Constraint, ...] = tuple(cons)
        if robot_control_limit is not None:
            limit = np.asarray(robot_control_limit, dtype=np.float64).reshape(-1)
            if limit.shape != (CONTROL_DIM,) or not bool(np.all(limit > 0)):
                raise InvalidInputError(
                    f"robot_control_limit must be {CONTROL_DIM} positive numbers (m/s, rad/s), "
                    f"got {robot_control_limit!r}"
                )
            robot_control_limit = limit
        self.robot_control_limit: np.ndarray | None = robot_control_limit
        self._evaluator: ConstraintEvaluator | None = None

    # ------------------------------------------------------------------ sizes and layout

    @property
    def human_dim(self) -> int:
        """Human control size ``C_H`` (0 when the human is fixed)."""
        return self.human_model.controls_dim if self.optimize_human and self.human_model else 0

    @property
    def n_human(self) -> int:
        """Number of human decision variables."""
        return self.horizon * self.human_dim

    @property
    def n_robot(self) -> int:
        """Number of robot decision variables."""
        return self.horizon * CONTROL_DIM if self.optimize_robot else 0

    @property
    def n(self) -> int:
        """Length of the decision vector."""
        return self.n_human + self.n_robot

    @property
    def m(self) -> int:
        """Number of constraint rows."""
        return sum(c.rows(self.horizon) for c in self.constraints)

    def split(self, x: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
        """``(x^H [T, C_H] or None, x^R [T, 7] or None)`` views of a decision vector."""
        x = self._check_x(x)
        xh = x[: self.n_human].reshape(self.horizon, self.human_dim) if self.n_human else None
        xr = x[self.n_human :].reshape(self.horizon, CONTROL_DIM) if self.n_robot else None
        return xh, xr

    def join(self, human: np.ndarray | None, robot: np.ndarray | None) -> np.ndarray:
        """The decision vector of human controls ``[T, C_H]`` and robot controls ``[T, 7]``."""
        parts = []
        if self.n_human:
            if human is None:
                raise InvalidInputError("the human is optimised: join needs its controls")
            parts.append(np.asarray(human, dtype=float).reshape(-1))
        if self.n_robot:
            if robot is None:
                raise InvalidInputError("the robot is optimised: join needs its controls")
            parts.append(np.asarray(robot, dtype=float).reshape(-1))
        x = np.concatenate(parts) if parts else np.zeros(0)
        return self._check_x(x)

    def _check_x(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n,):
            raise InvalidInputError(f"decision vector must have shape [{self.n}], got {x.shape}")
        return x

    def initial_guess(self) -> np.ndarray:
        """Zero controls: the initial prediction and a robot at rest."""
        return np.zeros(self.n)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Variable bounds ``(lower [n], upper [n])``: Pepper's velocity limits (or
        ``robot_control_limit``); the human's
        ``human_bound`` (free when None)."""
        if self.human_bound is None or not self.n_human:
            lo_h = np.full(self.n_human, -INF)
        else:
            per_control = np.broadcast_to(np.asarray(self.human_bound, float), (self.human_dim,))
            lo_h = -np.tile(per_control, self.horizon)
        kin = self.robot_kinematics
        limit = self.robot_control_limit
        if limit is None:
            limit = np.concatenate(
                [
                    [float(kin.base_speed_limit), float(kin.yaw_rate_limit)],
                    kin.arm_velocity_limit.numpy(),
                ]
            )
        lo_r = np.tile(-limit, self.horizon if self.n_robot else 0)
        return np.concatenate([lo_h, lo_r]), np.concatenate([-lo_h, -lo_r])

    # ------------------------------------------------------------------ objective

    def objective(self, x: np.ndarray) -> float:
        """``alpha^H ||x^H||²_A + alpha^R ||x^R||²_A``."""
        xh, xr = self.split(x)
        value = 0.0
        if xh is not None:
            value += self.weights.human * fd_metric(xh, self.human_previous_control, self.epsilon)
        if xr is not None:
            value += self.weights.robot * fd_metric(xr, self.robot_previous_control, self.epsilon)
        return value

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """Gradient ``[n]`` of :meth:`objective` (closed form)."""
        xh, xr = self.split(x)
        parts = []
        if xh is not None:
            parts.append(
                self.weights.human
                * fd_metric_gradient(xh, self.human_previous_control, self.epsilon).ravel()
            )
        if xr is not None:
            parts.append(
                self.weights.robot
                * fd_metric_gradient(xr, self.robot_previous_control, self.epsilon).ravel()
            )
        return np.concatenate(parts) if parts else np.zeros(0)

    # ------------------------------------------------------------------ shooting

    def shoot_tensors(self, xh: Tensor | None, xr: Tensor | None) -> tuple[Tensor, Tensor]:
        """Human ``[T, 66]`` and robot ``[T, 8]`` states for torch controls (differentiable)."""
        return self.shoot_human(xh), self.shoot_robot(xr)

    def shoot_human(self, xh: Tensor | None) -> Tensor:
        """Human states ``[T, 66]``: the optimised human's for controls ``xh``, else the fixed
        prediction or trajectory (``xh`` ignored)."""
        if self.optimize_human:
            assert self.human_model is not None and xh is not None
            return self.human_model.rollout(xh)
        if self.human_model is not None:
            return self.human_model.initial()
        assert self._fixed_human is not None
        return self._fixed_human.to(self.dtype)

    def shoot_robot(self, xr: Tensor | None) -> Tensor:
        """Robot states ``[T, 8]`` for controls ``xr`` (the fixed controls when not optimised)."""
        ur = xr if self.optimize_robot else self.robot_controls_fixed
        assert ur is not None
        return rollout_dynamics(self.robot_start, ur.to(self.dtype), self.dt)

    def robot_linearized(self, xr: np.ndarray) -> DynamicsLinearization:
        """The optimised robot's states for controls ``xr [T, 7]`` in NumPy, with their
        vector-Jacobian product (what the constraint evaluator pulls the robot rows back with)."""
        assert self.optimize_robot
        return DynamicsLinearization(self.robot_start.double().numpy(), xr, self.dt)

    def trajectories(self, human: Tensor, robot: Tensor) -> Trajectories:
        """:class:`Trajectories` of given states (with this problem's kinematics)."""
        return Trajectories(human, robot, self.human_kinematics, self.robot_kinematics, self.dt)

    def shoot(self, x: np.ndarray) -> Trajectories:
        """The trajectories of a decision vector (no gradient)."""
        xh, xr = self.split(x)
        with torch.no_grad():
            human, robot = self.shoot_tensors(
                None if xh is None else torch.as_tensor(xh, dtype=self.dtype),
                None if xr is None else torch.as_tensor(xr, dtype=self.dtype),
            )
        return self.trajectories(human, robot)

    def controls(self, x: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
        """``(human controls [T, C_H] in per-second units or None, robot controls [T, 7])``."""
        xh, xr = self.split(x)
        robot = xr if xr is not None else self.robot_controls_fixed.numpy()
        return (None if xh is None else xh.copy()), np.array(robot, dtype=float)

    # ------------------------------------------------------------------ constraints

    @property
    def evaluator(self) -> ConstraintEvaluator:
        """The problem's :class:`~hrc_envs.plan.evaluator.ConstraintEvaluator` (created once)."""
        if self._evaluator is None:
            from hrc_envs.plan.evaluator import ConstraintEvaluator

            self._evaluator = ConstraintEvaluator(self)
        return self._evaluator

    def constraint_values(self, x: np.ndarray) -> np.ndarray:
        """All constraint rows ``[m]`` (``<= 0`` satisfied)."""
        return self.evaluator.values(x)

    def constraint_jacobian(self, x: np.ndarray) -> np.ndarray:
        """Dense Jacobian ``[m, n]`` of :meth:`constraint_values`."""
        return self.evaluator.jacobian_dense(x)

    def max_violation(self, x: np.ndarray) -> float:
        """``max(0, max_i g_i(x))`` (0 when there are no constraints)."""
        g = self.constraint_values(x)
        return float(max(0.0, g.max())) if g.size else 0.0

    def violations(self, x: np.ndarray) -> dict[str, float]:
        """Largest row of every constraint, by name (``<= 0`` satisfied)."""
        g = self.constraint_values(x)
        out: dict[str, float] = {}
        start = 0
        for c in self.constraints:
            rows = c.rows(self.horizon)
            if rows:
                out[c.name] = max(out.get(c.name, -np.inf), float(g[start : start + rows].max()))
            start += rows
        return out

    def bind(self, constraint: Constraint) -> BoundConstraint:
        """``constraint`` as a function of this problem's decision vector."""
        return BoundConstraint(self, constraint)

    # ------------------------------------------------------------------ warm starts

    def shift(self, x: np.ndarray, steps: int = 1, *, fill: str = "mpc") -> np.ndarray:
        """A previous plan's decision vector moved ``steps`` forward in time (MPC warm start).

        Step ``t`` of the result is step ``t + steps`` of ``x``. The last ``steps`` steps are
        filled with ``fill="mpc"`` (default): the human's last control repeated (its velocity
        offset goes on), the robot at rest (zero velocities: a plan ends standing, and repeating
        an arm velocity would drive a joint that ended at its limit beyond it); ``"repeat"``:
        both agents repeat their last control.
        """
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise InvalidInputError(f"steps must be an int >= 0, got {steps!r}")
        if fill not in ("mpc", "repeat"):
            raise InvalidInputError(f"fill must be 'mpc' or 'repeat', got {fill!r}")
        xh, xr = self.split(x)

        def move(a: np.ndarray | None, zero: bool) -> np.ndarray | None:
            if a is None or steps == 0:
                return a
            k = min(steps, a.shape[0])
            tail = np.zeros_like(a[-k:]) if zero else np.repeat(a[-1:], k, axis=0)
            return np.concatenate([a[k:], tail], axis=0)

        return self.join(move(xh, False), move(xr, fill == "mpc"))


class BoundConstraint:
    """One constraint of a :class:`Problem` as ``value(x) -> [m]`` and ``jacobian(x) -> [m, n]``."""

    def __init__(self, problem: Problem, constraint: Constraint) -> None:
        self.problem = problem
        self.constraint = constraint

    def _traj(self, x: np.ndarray | Tensor, grad: bool) -> tuple[Trajectories, list[Tensor]]:
        p = self.problem
        xt = torch.as_tensor(np.asarray(x, dtype=np.float64)).to(p.dtype)
        if grad:
            xt = xt.clone().requires_grad_(True)
        xh = xt[: p.n_human].reshape(p.horizon, p.human_dim) if p.n_human else None
        xr = xt[p.n_human :].reshape(p.horizon, CONTROL_DIM) if p.n_robot else None
        with torch.set_grad_enabled(grad):
            human, robot = p.shoot_tensors(xh, xr)
        return p.trajectories(human, robot), [xt]

    def value(self, x: np.ndarray) -> np.ndarray:
        """Rows ``[m]`` of the constraint at the decision vector ``x``."""
        traj, _ = self._traj(x, grad=False)
        with torch.no_grad():
            return self.constraint.evaluate(traj).numpy().astype(float)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Dense Jacobian ``[m, n]`` by autograd (one backward pass per row; for tests)."""
        traj, (xt,) = self._traj(x, grad=True)
        g = self.constraint.evaluate(traj)
        rows = []
        for i in range(g.shape[0]):
            (grad,) = torch.autograd.grad(g[i], xt, retain_graph=True, allow_unused=True)
            rows.append(torch.zeros_like(xt) if grad is None else grad)
        return torch.stack(rows).numpy() if rows else np.zeros((0, self.problem.n))
