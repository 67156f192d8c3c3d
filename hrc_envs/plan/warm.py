"""Warm starts for receding-horizon (MPC) re-solves: a previous solution moved forward in time."""

from __future__ import annotations

import numpy as np

from hrc_envs.errors import InvalidInputError
from hrc_envs.plan.constraints import ArmLimitConstraint, StepConstraint
from hrc_envs.plan.problem import Problem
from hrc_envs.plan.result import PlanResult, WarmStart

__all__ = ["shift_warm_start"]


def _shift(a: np.ndarray, steps: int, axis: int) -> np.ndarray:
    """``a`` moved ``steps`` forward along ``axis``, the last entry repeated."""
    k = min(steps, a.shape[axis])
    return np.concatenate(
        [np.take(a, range(k, a.shape[axis]), axis), np.repeat(np.take(a, [-1], axis), k, axis)],
        axis=axis,
    )


def shift_warm_start(
    problem: Problem, previous: PlanResult | WarmStart, steps: int = 1
) -> WarmStart:
    """The warm start for ``problem`` from a solution of the same problem ``steps`` steps earlier.

    The decision vector and the bound multipliers move ``steps`` steps forward: with the same
    horizon (receding) the last step repeats (:meth:`Problem.shift`); when ``problem``'s horizon
    is ``steps`` shorter than the previous one (shrinking, e.g. towards a fixed handover time)
    the first ``steps`` steps are dropped. Constraint multipliers of per-step rows (arm limits,
    constraints aggregated with ``"none"`` over all steps) move the same way; aggregated rows
    keep theirs when their count is unchanged, else start from zero.

    Args:
        problem: the new problem (same structure as the one ``previous`` solved).
        previous: the previous result (its ``warm_start``) or a :class:`WarmStart`.
        steps: how many steps of ``dt`` have passed.
    """
    warm = previous.warm_start if isinstance(previous, PlanResult) else previous
    if warm is None:
        raise InvalidInputError("the previous result carries no warm start (it was not solved)")
    T = problem.horizon
    per_step = problem.n // T if T else 0
    size = np.asarray(warm.x).shape
    shrinking = size == ((T + steps) * per_step,) and steps > 0
    if size != (problem.n,) and not shrinking:
        raise InvalidInputError(
            f"the warm start has {size[0]} variables; the problem has {problem.n} "
            f"({T} steps), or {(T + steps) * per_step} for a horizon {steps} steps longer"
        )
    T_old = T + steps if shrinking else T

    def move(v: np.ndarray) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        if not shrinking:
            return problem.shift(v, steps)
        human = v[: problem.n_human // T * T_old].reshape(T_old, -1)[steps:]
        robot = v[problem.n_human // T * T_old :].reshape(T_old, -1)[steps:]
        return np.concatenate([human.ravel(), robot.ravel()])

    x = move(warm.x)
    lower = None if warm.lower is None else move(warm.lower)
    upper = None if warm.upper is None else move(warm.upper)
    multipliers = None
    if warm.multipliers is not None:
        lam = np.asarray(warm.multipliers, dtype=float)
        m_old = sum(c.rows(T_old) for c in problem.constraints)
        if lam.shape != (m_old,):
            raise InvalidInputError(
                f"the warm start has {lam.shape[0]} multipliers, the problem {m_old} rows"
            )
        out, start = [], 0
        for c in problem.constraints:
            rows, new_rows = c.rows(T_old), c.rows(T)
            block = lam[start : start + rows]
            if isinstance(c, ArmLimitConstraint):
                block = block.reshape(2, T_old, rows // (2 * T_old))
                block = block[:, steps:] if shrinking else _shift(block, steps, 1)
            elif isinstance(c, StepConstraint) and c.aggregation.kind == "none" and c.time == "any":
                block = block[steps:] if shrinking else _shift(block, steps, 0)
            elif new_rows != rows:
                block = np.zeros(new_rows)
            out.append(np.asarray(block).reshape(-1))
            start += rows
        multipliers = np.concatenate(out) if out else np.zeros(0)
    return WarmStart(x, multipliers, lower, upper)
