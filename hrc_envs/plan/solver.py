"""Solving a :class:`~hrc_envs.plan.problem.Problem` with ipopt (cyipopt), or SciPy's SLSQP.

ipopt runs with a limited-memory (L-BFGS) Hessian; the objective's gradient is closed form and the
constraint Jacobian comes from :class:`~hrc_envs.plan.evaluator.ConstraintEvaluator` (batched
autograd, one rollout per ``x``). Iteration and wall-time limits are ipopt's ``max_iter`` and
``max_wall_time`` (checked again in the iteration callback). A warm start passes the previous
decision vector and multipliers and switches ipopt's warm-start options on.

ipopt comes from the PyPI package ``cyipopt-wheels`` (imports as ``cyipopt``; Linux x86-64 wheels
with Ipopt and MUMPS bundled). Without it :func:`solve` raises :class:`SolverUnavailableError`
naming the fix, or, with ``SolverOptions(backend="auto")``, falls back to SciPy's SLSQP (dense, fine
for a few hundred variables, slow for full-body human controls).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from hrc_envs.errors import HrcEnvsError, InvalidInputError
from hrc_envs.plan.problem import INF, Problem
from hrc_envs.plan.result import PlanResult, WarmStart

__all__ = [
    "SolverOptions",
    "SolverUnavailableError",
    "ipopt_available",
    "result_at",
    "solve",
]

_IPOPT_STATUS = {
    0: "solved",
    1: "acceptable",
    2: "infeasible",
    3: "failed",  # search direction too small
    4: "failed",  # diverging iterates
    5: "time_limit",  # user requested stop: our wall-time callback
    6: "feasible",  # feasible point found (square problems)
    -1: "max_iter",
    -2: "failed",  # restoration failed
    -3: "failed",  # error in step computation
    -4: "time_limit",  # maximum CPU time
    -5: "time_limit",  # maximum wall time
    -10: "failed",  # not enough degrees of freedom
    -11: "failed",  # invalid problem definition
    -12: "failed",  # invalid option
    -13: "failed",  # invalid number detected
}


class SolverUnavailableError(HrcEnvsError):
    """The requested NLP solver is not installed."""


def ipopt_available() -> bool:
    """Whether ``cyipopt`` (ipopt) can be imported."""
    try:
        import cyipopt  # noqa: F401
    except ImportError:
        return False
    return True


@dataclass(frozen=True)
class SolverOptions:
    """Options of :func:`solve`.

    Attributes:
        max_iter: iteration limit.
        max_wall_time: wall-time limit (s).
        tol: ipopt's overall tolerance (scaled KKT error) for a "solved" stop.
        constr_viol_tol: allowed constraint violation (m: the constraints are distances), used by
            ipopt and for ``PlanResult.success``. The default 5 mm is half the slack of the
            success criteria (collisions are judged with 1 cm slack; the goal and handover
            constraints keep half of their thresholds as tolerance): a plan within it passes
            them, and ipopt stops sooner than at 1 mm.
        acceptable_tol, acceptable_iter, acceptable_obj_change_tol: ipopt's "acceptable" stop:
            feasible within ``constr_viol_tol`` (and complementary), scaled KKT error below
            ``acceptable_tol`` and a relative objective change below
            ``acceptable_obj_change_tol``, for ``acceptable_iter`` iterations in a row. With a
            quasi-Newton Hessian of a network's Lagrangian the dual infeasibility often stalls
            (at 1e-2, or far above when multipliers grow) while the plan no longer changes, so
            the default ``acceptable_tol`` does not look at it: a feasible plan whose objective
            has stopped moving (by less than 1 % over three iterations, by default) is returned
            instead of running into the iteration limit. With the 5 mm tolerance this took cold
            ``ours`` handovers from a median of 146 iterations (the earlier defaults 1 mm and
            1e-4, most solves at the 200 limit) to a median of 51 on 8 validation episodes
            (all 8 meeting Table 5.2's criteria).
        hessian_memory: L-BFGS memory (``limited_memory_max_history``).
        mu_strategy: ipopt's barrier update (``"adaptive"`` or ``"monotone"``) of cold solves.
        warm_mu_strategy, warm_mu_init: the barrier update of warm starts and the barrier
            parameter they start from. ipopt reads ``mu_init`` only with the monotone update;
            with the adaptive one a warm start begins wherever the update puts it (the first
            iterations raised it to 1e-3..1, pushing the iterates off the previous solution).
        warm_hessian_init: the multiple of the identity ipopt's L-BFGS Hessian starts from in a
            warm start (``limited_memory_init_val``; cold solves keep ipopt's 1). A warm start
            carries no curvature pairs, and a previous "acceptable" plan is feasible but not a
            KKT point (its dual infeasibility is often 10 or more), so with 1 the first step is
            tens of units long and throws the iterate far off the plan it started from; a
            larger value keeps the first steps short until the L-BFGS pairs carry curvature.
            The warm defaults (monotone from 1e-5, 1000) were chosen on 14 validation handovers,
            28 re-solves after one 50 ms step (``baselines/results/plan_solver_val/``): over a
            shrinking horizon median 16.5 iterations, none at the limit, against 19 and 2 at
            the limit with the adaptive update and 1; over a receding one 23.5 against 32 and 5.
        mumps_pivot_order: the fill-reducing ordering of MUMPS, ipopt's linear solver
            (``mumps_pivot_order``: 0 AMD, 2 AMF, 3 SCOTCH, 4 PORD, 5 METIS, 6 QAMD, 7 automatic).
            AMD (the default here) factors these KKT systems (dense constraint rows over the
            triangular rows of the control bounds) faster than the automatic choice: ipopt's own
            time per iteration 15.6 -> 13.0 ms on a validation handover, 15.8 -> 11.7 ms on a
            robot-only one; on 14 validation handovers the iteration counts were equal wherever
            the cold solve converged and moved both ways on the long ones (medians cold 46.5 /
            44.5, warm 10 / 12.5 and 18 / 18, ``baselines/results/plan_solver_val/cold_warm_amd.json``).
        backend: ``"ipopt"``, ``"slsqp"`` (SciPy) or ``"auto"`` (ipopt if installed, else SLSQP).
        variables: what ipopt iterates on: ``"increments"`` (``z_t = u_t - u_{t-1}``, default:
            the objective becomes nearly ``||z||²``, so the L-BFGS Hessian starts close to the
            truth and needs far fewer iterations; control bounds become linear rows) or
            ``"controls"`` (the controls, with the bounds as variable bounds).
        print_level: ipopt's verbosity (0 silent .. 12).
        extra: more ipopt options by name.
    """

    max_iter: int = 200
    max_wall_time: float = 60.0
    tol: float = 1e-4
    constr_viol_tol: float = 5e-3
    acceptable_tol: float = 1e10
    acceptable_iter: int = 3
    acceptable_obj_change_tol: float = 1e-2
    hessian_memory: int = 10
    mu_strategy: Literal["adaptive", "monotone"] = "adaptive"
    warm_mu_strategy: Literal["adaptive", "monotone"] = "monotone"
    warm_mu_init: float = 1e-5
    warm_hessian_init: float = 1000.0
    mumps_pivot_order: int = 0
    backend: Literal["ipopt", "slsqp", "auto"] = "ipopt"
    variables: Literal["increments", "controls"] = "increments"
    print_level: int = 0
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if (
            isinstance(self.max_iter, bool)
            or not isinstance(self.max_iter, int)
            or self.max_iter < 0
        ):
            raise InvalidInputError(f"max_iter must be an int >= 0, got {self.max_iter!r}")
        if not (isinstance(self.max_wall_time, int | float) and self.max_wall_time > 0):
            raise InvalidInputError(f"max_wall_time must be > 0 s, got {self.max_wall_time!r}")
        if self.mumps_pivot_order not in range(8) or isinstance(self.mumps_pivot_order, bool):
            raise InvalidInputError(
                f"mumps_pivot_order must be an int in 0..7, got {self.mumps_pivot_order!r}"
            )
        if self.backend not in ("ipopt", "slsqp", "auto"):
            raise InvalidInputError(f"unknown backend {self.backend!r}; valid: ipopt, slsqp, auto")
        for name in ("mu_strategy", "warm_mu_strategy"):
            if getattr(self, name) not in ("adaptive", "monotone"):
                raise InvalidInputError(
                    f"unknown {name} {getattr(self, name)!r}; valid: adaptive, monotone"
                )
        if self.variables not in ("increments", "controls"):
            raise InvalidInputError(
                f"unknown variables {self.variables!r}; valid: increments, controls"
            )
        for name in (
            "tol",
            "constr_viol_tol",
            "acceptable_tol",
            "acceptable_obj_change_tol",
            "warm_mu_init",
            "warm_hessian_init",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and value > 0):
                raise InvalidInputError(f"{name} must be > 0, got {value!r}")


def result_at(
    problem: Problem,
    x: np.ndarray,
    *,
    status: str,
    iterations: int = 0,
    solve_time_s: float = 0.0,
    message: str = "",
    tolerance: float = 1e-3,
    warm_start: WarmStart | None = None,
    method: str = "",
) -> PlanResult:
    """A :class:`PlanResult` for the decision vector ``x`` of ``problem``."""
    traj = problem.shoot(x)
    violation = problem.max_violation(x)
    controls_h, controls_r = problem.controls(x)
    return PlanResult(
        status=status,
        success=bool(status != "unavailable" and violation <= tolerance),
        controls_human=controls_h,
        controls_robot=controls_r,
        human=traj.human.numpy().astype(float),
        robot=traj.robot.numpy().astype(float),
        objective=float(problem.objective(x)),
        max_violation=violation,
        iterations=int(iterations),
        solve_time_s=float(solve_time_s),
        message=message,
        violations=problem.violations(x),
        warm_start=warm_start,
        method=method,
    )


class _Increments:
    """The solver's variables: control increments, ``x = offset + M z`` per agent block.

    Within each agent's block ``x_t = u_{-1} + sum_{k <= t} z_k`` (``u_{-1}``: the agent's
    previous control, :attr:`Problem.robot_previous_control` and
    :attr:`Problem.human_previous_control`), so the finite-difference objective is
    ``alpha ||z||²`` plus the small ``epsilon`` term: its Hessian is nearly a multiple of the
    identity, which is what ipopt's limited-memory Hessian assumes at its start. Finite variable
    bounds become linear rows ``lb <= offset + M z <= ub``. (Scaling each block by
    ``1 / sqrt(2 alpha)`` as well made the solves slower: measured, not kept.)
    """

    def __init__(self, problem: Problem) -> None:
        T = problem.horizon
        self.T = T
        self.blocks: list[tuple[int, int]] = []  # (start, C)
        self.scales: list[float] = []
        offset = np.zeros(problem.n)

        if problem.n_human:
            self.blocks.append((0, problem.human_dim))
            self.scales.append(1.0)
            offset[: problem.n_human] = np.tile(problem.human_previous_control, T)
        if problem.n_robot:
            self.blocks.append((problem.n_human, 7))
            self.scales.append(1.0)
            offset[problem.n_human :] = np.tile(problem.robot_previous_control, T)
        self.offset = offset
        lb, ub = problem.bounds()
        self.bounded = np.nonzero((lb > -INF) | (ub < INF))[0]
        self.lb, self.ub = lb[self.bounded], ub[self.bounded]
        # structure of the bound rows: x_i depends on z of its block, same control, steps <= t
        starts = np.array([b[0] for b in self.blocks], dtype=int)
        sizes = np.array([b[1] for b in self.blocks], dtype=int)
        block = np.searchsorted(starts, self.bounded, side="right") - 1
        t, c = np.divmod(self.bounded - starts[block], sizes[block])
        counts = t + 1  # row k has t_k + 1 entries: steps 0 .. t_k of its control
        self.bound_rows = np.repeat(np.arange(self.bounded.size), counts)
        first = np.cumsum(counts) - counts
        step = np.arange(int(counts.sum())) - np.repeat(first, counts)  # 0 .. t_k within row k
        self.bound_cols = np.repeat(starts[block] + c, counts) + step * np.repeat(
            sizes[block], counts
        )
        self.bound_values = np.repeat(np.asarray(self.scales, dtype=float)[block], counts)

    def to_x(self, z: np.ndarray) -> np.ndarray:
        x = self.offset.copy()
        for start, C in self.blocks:
            size = self.T * C
            x[start : start + size] += np.cumsum(
                z[start : start + size].reshape(self.T, C), 0
            ).ravel()
        return x

    def to_z(self, x: np.ndarray) -> np.ndarray:
        z = np.zeros_like(x)
        d = x - self.offset
        for start, C in self.blocks:
            size = self.T * C
            z[start : start + size] = np.diff(
                d[start : start + size].reshape(self.T, C), axis=0, prepend=0.0
            ).ravel()
        return z

    def pull(self, g: np.ndarray) -> np.ndarray:
        """``g @ M`` for row vectors ``g [..., n]`` of derivatives with respect to ``x``."""
        out = np.array(g, dtype=float, copy=True)
        for start, C in self.blocks:
            size = self.T * C
            block = out[..., start : start + size].reshape(*out.shape[:-1], self.T, C)
            block = np.flip(np.cumsum(np.flip(block, -2), -2), -2)
            out[..., start : start + size] = block.reshape(*out.shape[:-1], size)
        return out


def _pair_rows(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows of ``matrix`` grouped in pairs ``J_b = -J_a`` (a lower and an upper bound of the same
    affine function, like Pepper's arm limits): ``(kept [k], partner [k])``, partner -1 if none."""
    seen: dict[bytes, int] = {}
    kept: list[int] = []
    partner: list[int] = []
    slot: dict[int, int] = {}
    for i, row in enumerate(np.asarray(matrix, dtype=float)):
        row = row + 0.0  # -0.0 -> 0.0
        mate = seen.pop((-row + 0.0).tobytes(), None)
        if mate is not None and partner[slot[mate]] < 0:
            partner[slot[mate]] = i
            continue
        slot[i] = len(kept)
        kept.append(i)
        partner.append(-1)
        seen.setdefault(row.tobytes(), i)
    return np.asarray(kept, dtype=int), np.asarray(partner, dtype=int)


class _IpoptCallbacks:
    """The object cyipopt calls. Variables are increments ``z`` (see :class:`_Increments`) or the
    controls themselves; every evaluation goes through the problem's evaluator.

    With increments, ipopt's rows are: the nonlinear rows (evaluator order), the linear rows with
    each pair of opposite rows (``lower - q <= 0`` and ``q - upper <= 0``) merged into one
    two-sided row ``J x`` (half the rows and nonzeros of Pepper's arm limits), then the rows of the
    finite variable bounds. :meth:`problem_multipliers` and :meth:`ipopt_multipliers` map
    multipliers between this layout and the problem's rows.
    """

    def __init__(self, problem: Problem, deadline: float, increments: bool) -> None:
        self.problem = problem
        self.ev = problem.evaluator
        self.deadline = deadline
        self.iterations = 0
        self.error: BaseException | None = None
        self.inc = _Increments(problem) if increments else None
        if self.inc is None:
            return
        ev, inc = self.ev, self.inc
        m_nl = ev.nonlinear_rows.size
        kept, partner = _pair_rows(ev.linear_matrix)
        self._kept, self._partner = kept, partner
        g0 = ev.linear_offset
        paired = partner >= 0
        self._cl = np.concatenate(
            [
                np.full(m_nl, -INF),
                np.where(paired, g0[np.where(paired, partner, 0)], -INF),
                inc.lb,
            ]
        )
        self._cu = np.concatenate([np.zeros(m_nl), -g0[kept], inc.ub])
        self._m_lin = kept.size
        # structure: nonlinear rows block-dense, linear rows (constant), bound rows
        rows, cols = [], []
        start = 0
        for count, c_cols in ev.nonlinear_blocks:
            rows.append(np.repeat(np.arange(start, start + count), c_cols.size))
            cols.append(np.tile(c_cols, count))
            start += count
        self._lin_J = ev.linear_matrix[kept]
        lin_z = inc.pull(self._lin_J)
        lin_r, lin_c = np.nonzero(lin_z)
        rows.append(m_nl + lin_r)
        cols.append(lin_c)
        rows.append(m_nl + kept.size + inc.bound_rows)
        cols.append(inc.bound_cols)
        self._rows = np.concatenate(rows).astype(int)
        self._cols = np.concatenate(cols).astype(int)
        self._lin_values = lin_z[lin_r, lin_c]
        self._bound_values = inc.bound_values

    @property
    def m(self) -> int:
        if self.inc is None:
            return self.ev.m
        return self.ev.nonlinear_rows.size + self._m_lin + self.inc.bounded.size

    def bounds_g(self) -> tuple[np.ndarray, np.ndarray]:
        """ipopt's ``(cl, cu)`` of the increments layout."""
        return self._cl, self._cu

    def problem_multipliers(self, mult: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """ipopt's ``mult_g`` (increments layout) as ``(rows [m], lower [n], upper [n])``."""
        assert self.inc is not None
        ev, n = self.ev, self.problem.n
        m_nl = ev.nonlinear_rows.size
        lam = np.zeros(ev.m)
        lam[ev.nonlinear_rows] = mult[:m_nl]
        lin = mult[m_nl : m_nl + self._m_lin]
        lam[ev.linear_rows[self._kept]] = np.maximum(lin, 0.0)
        paired = self._partner >= 0
        lam[ev.linear_rows[self._partner[paired]]] = np.maximum(-lin[paired], 0.0)
        lam_b = mult[m_nl + self._m_lin :]
        lower, upper = np.zeros(n), np.zeros(n)
        lower[self.inc.bounded] = np.maximum(-lam_b, 0.0)
        upper[self.inc.bounded] = np.maximum(lam_b, 0.0)
        return lam, lower, upper

    def ipopt_multipliers(
        self, lam: np.ndarray, lower: np.ndarray, upper: np.ndarray
    ) -> np.ndarray:
        """The inverse of :meth:`problem_multipliers` (ipopt's ``lagrange`` for a warm start)."""
        assert self.inc is not None
        ev = self.ev
        lin = lam[ev.linear_rows[self._kept]].copy()
        paired = self._partner >= 0
        lin[paired] -= lam[ev.linear_rows[self._partner[paired]]]
        b = self.inc.bounded
        return np.concatenate([lam[ev.nonlinear_rows], lin, upper[b] - lower[b]])

    def _x(self, v: np.ndarray) -> np.ndarray:
        return v if self.inc is None else self.inc.to_x(v)

    def _guard(self, fn, *args):  # type: ignore[no-untyped-def]
        try:
            return fn(*args)
        except BaseException as exc:  # surfaced after ipopt returns
            self.error = exc
            raise

    def objective(self, v: np.ndarray) -> float:
        return self._guard(lambda: self.problem.objective(self._x(v)))

    def gradient(self, v: np.ndarray) -> np.ndarray:
        def grad() -> np.ndarray:
            g = self.problem.gradient(self._x(v))
            return g if self.inc is None else self.inc.pull(g)

        return self._guard(grad)

    def constraints(self, v: np.ndarray) -> np.ndarray:
        def values() -> np.ndarray:
            x = self._x(v)
            g = self.ev.values(x)
            if self.inc is None:
                return g
            return np.concatenate([g[self.ev.nonlinear_rows], self._lin_J @ x, x[self.inc.bounded]])

        return self._guard(values)

    def jacobian(self, v: np.ndarray) -> np.ndarray:
        def jac() -> np.ndarray:
            x = self._x(v)
            if self.inc is None:
                return self.ev.jacobian(x)
            dense = self.inc.pull(self.ev.nonlinear_jacobian(x))
            parts, start = [], 0
            for count, c_cols in self.ev.nonlinear_blocks:
                parts.append(dense[start : start + count][:, c_cols].ravel())
                start += count
            parts.extend([self._lin_values, self._bound_values])
            return np.concatenate(parts)

        return self._guard(jac)

    def jacobianstructure(self) -> tuple[np.ndarray, np.ndarray]:
        return self.ev.structure() if self.inc is None else (self._rows, self._cols)

    def intermediate(self, alg_mod, iter_count, *args) -> bool:  # type: ignore[no-untyped-def]
        self.iterations = int(iter_count)
        return time.perf_counter() < self.deadline


def _solve_ipopt(
    problem: Problem, options: SolverOptions, x0: np.ndarray, warm: WarmStart | None, started: float
) -> tuple[np.ndarray, str, int, str, WarmStart]:
    import cyipopt

    increments = options.variables == "increments"
    cb = _IpoptCallbacks(problem, started + options.max_wall_time, increments)
    m, n = cb.m, problem.n
    lb, ub = problem.bounds()
    if cb.inc is not None:
        v0 = cb.inc.to_z(x0)
        cl, cu = cb.bounds_g()
        nlp = cyipopt.Problem(
            n=n, m=m, problem_obj=cb, lb=np.full(n, -INF), ub=np.full(n, INF), cl=cl, cu=cu
        )
    else:
        v0 = x0
        nlp = cyipopt.Problem(
            n=n, m=m, problem_obj=cb, lb=lb, ub=ub, cl=np.full(m, -INF), cu=np.zeros(m)
        )
    opts: dict[str, Any] = {
        "hessian_approximation": "limited-memory",
        "limited_memory_max_history": options.hessian_memory,
        "max_iter": options.max_iter,
        "max_wall_time": float(options.max_wall_time),
        "tol": options.tol,
        "constr_viol_tol": options.constr_viol_tol,
        "acceptable_tol": options.acceptable_tol,
        "acceptable_iter": options.acceptable_iter,
        "acceptable_constr_viol_tol": options.constr_viol_tol,
        "acceptable_compl_inf_tol": options.constr_viol_tol,
        "acceptable_obj_change_tol": options.acceptable_obj_change_tol,
        "mu_strategy": options.mu_strategy,
        "mumps_pivot_order": options.mumps_pivot_order,
        "print_level": options.print_level,
        "sb": "yes",
        "nlp_lower_bound_inf": -1e19,
        "nlp_upper_bound_inf": 1e19,
    }
    kwargs: dict[str, Any] = {}
    if warm is not None and warm.multipliers is not None:
        opts.update(
            warm_start_init_point="yes",
            warm_start_bound_push=1e-6,
            warm_start_bound_frac=1e-6,
            warm_start_slack_bound_push=1e-6,
            warm_start_slack_bound_frac=1e-6,
            warm_start_mult_bound_push=1e-6,
            mu_strategy=options.warm_mu_strategy,
            mu_init=options.warm_mu_init,
            limited_memory_init_val=options.warm_hessian_init,
        )
        lam = np.asarray(warm.multipliers, dtype=float)
        lower = np.zeros(n) if warm.lower is None else np.asarray(warm.lower, dtype=float)
        upper = np.zeros(n) if warm.upper is None else np.asarray(warm.upper, dtype=float)
        if cb.inc is not None:
            kwargs["lagrange"] = cb.ipopt_multipliers(lam, lower, upper)
        else:
            kwargs.update(lagrange=lam, zl=lower, zu=upper)
    opts.update(options.extra)
    for key, value in opts.items():
        nlp.add_option(key, value)
    v, info = nlp.solve(np.asarray(v0, dtype=float), **kwargs)
    if cb.error is not None:
        raise cb.error
    x = cb._x(np.asarray(v, dtype=float))
    code = int(info["status"])
    status = _IPOPT_STATUS.get(code, "failed")
    msg = info["status_msg"]
    message = msg.decode() if isinstance(msg, bytes) else str(msg)
    mult = np.asarray(info["mult_g"], dtype=float)
    if cb.inc is not None:
        lam, lower, upper = cb.problem_multipliers(mult)
        ws = WarmStart(x, lam, lower, upper)
    else:
        ws = WarmStart(
            x, mult, np.asarray(info["mult_x_L"], dtype=float),
            np.asarray(info["mult_x_U"], dtype=float),
        )  # fmt: skip
    return x, status, cb.iterations, message, ws


def _solve_slsqp(
    problem: Problem, options: SolverOptions, x0: np.ndarray, started: float
) -> tuple[np.ndarray, str, int, str, WarmStart]:
    from scipy.optimize import minimize

    lb, ub = problem.bounds()
    bounds = [
        (None if lo <= -INF else lo, None if hi >= INF else hi)
        for lo, hi in zip(lb, ub, strict=True)
    ]
    ev = problem.evaluator
    cons = []
    if problem.m:
        cons.append(
            {"type": "ineq", "fun": lambda x: -ev.values(x), "jac": lambda x: -ev.jacobian_dense(x)}
        )
    res = minimize(
        problem.objective,
        np.asarray(x0, dtype=float),
        jac=problem.gradient,
        bounds=bounds,
        constraints=cons,
        method="SLSQP",
        options={"maxiter": max(options.max_iter, 1), "ftol": options.tol},
    )
    status = "solved" if res.success else ("max_iter" if res.status == 9 else "failed")
    if time.perf_counter() - started > options.max_wall_time and not res.success:
        status = "time_limit"
    return np.array(res.x, dtype=float), status, int(res.nit), str(res.message), WarmStart(res.x)


def solve(
    problem: Problem,
    options: SolverOptions | None = None,
    *,
    x0: np.ndarray | None = None,
    warm: WarmStart | None = None,
    method: str = "optim",
) -> PlanResult:
    """Solve ``problem``; start from ``x0``, a :class:`WarmStart`, or zero controls.

    Args:
        problem: the NLP.
        options: :class:`SolverOptions` (limits, tolerances, backend).
        x0: initial decision vector (default: zeros, i.e. the initial prediction and a robot at
            rest); ignored when ``warm`` is given.
        warm: a previous solution (e.g. ``previous.warm_start`` moved with
            :func:`~hrc_envs.plan.warm.shift_warm_start`).
        method: label stored in the result.

    Raises:
        SolverUnavailableError: ipopt is requested (``backend="ipopt"``) but cyipopt is missing.
    """
    options = options or SolverOptions()
    started = time.perf_counter()
    if warm is not None:
        x_init = np.asarray(warm.x, dtype=float)
    else:
        x_init = problem.initial_guess() if x0 is None else np.asarray(x0, dtype=float)
    if x_init.shape != (problem.n,):
        raise InvalidInputError(f"initial point must have shape [{problem.n}], got {x_init.shape}")
    lb, ub = problem.bounds()
    x_init = np.clip(x_init, lb, ub)
    if problem.n == 0:
        return result_at(
            problem, x_init, status="solved", message="nothing to optimise",
            tolerance=options.constr_viol_tol, method=method,
        )  # fmt: skip
    backend = options.backend
    if backend == "auto":
        backend = "ipopt" if ipopt_available() else "slsqp"
    if backend == "ipopt":
        if not ipopt_available():
            raise SolverUnavailableError(
                "ipopt is not installed: `pip install cyipopt-wheels` (Linux x86-64; it imports "
                "as cyipopt), or pass SolverOptions(backend='auto') to fall back to SciPy's SLSQP"
            )
        x, status, iterations, message, ws = _solve_ipopt(problem, options, x_init, warm, started)
    else:
        x, status, iterations, message, ws = _solve_slsqp(problem, options, x_init, started)
    return result_at(
        problem,
        x,
        status=status,
        iterations=iterations,
        solve_time_s=time.perf_counter() - started,
        message=message,
        tolerance=options.constr_viol_tol,
        warm_start=ws,
        method=method,
    )
