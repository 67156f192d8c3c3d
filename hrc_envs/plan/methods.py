"""Planning methods by name: the baselines and weightings of thesis 4.5 and 5.6.1.

Every method maps a :class:`~hrc_envs.plan.tasks.PlanningTask` to a :class:`PlanResult` whose
``violations``/``max_violation`` cover *all* the constraints the method is judged by (its final
stage's), and whose ``iterations``/``solve_time_s`` add up its stages.

===================== ==============================================================================
``initial``           the uncontrolled prediction (zero controls); with a robot, the robot is planned
                      against it with its own and the joint constraints (predict, then plan).
``sample``            Alg. 4.2 / 5.2: the best of 100 predictions from noise on the encoder state,
                      ranked by the violation of the human's own (and, with the robot at rest or on
                      its own plan, the joint) constraints, re-drawn up to 3 times while none is
                      feasible; with a robot, the robot is planned against it, falling back to the
                      next-best samples when that solve fails.
``optim``             chapter 4: the human's controls optimised for its own constraints without
                      scene collision (the goal constraint).
``with_coll``         chapter 4: the same with the scene-collision constraint (Table 4.2).
``robot_avoids``      the human's prediction optimised for its own constraints only (then fixed); the
                      robot plans its goal, scene and the joint constraints around it.
``human_avoids``      the robot plans its own constraints only, ignoring the human (then fixed); the
                      human's controls are optimised with its own and the joint constraints.
``human_prio``        co-optimisation of both agents with every constraint, alpha^H = 100,
                      alpha^R = 1 (the human's motion is costly: the robot adapts).
``ours``              the same with alpha^H = alpha^R = 10.
``robot_prio``        the same with alpha^H = 1, alpha^R = 100.
===================== ==============================================================================

:func:`weighted` makes a co-optimisation method with any weights (the alpha^R sweep of Fig. 5.3).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from hrc_envs.errors import UnknownNameError
from hrc_envs.plan.constraints import Constraint
from hrc_envs.plan.problem import Weights
from hrc_envs.plan.result import PlanResult
from hrc_envs.plan.sampling import rank_samples
from hrc_envs.plan.solver import SolverOptions, result_at, solve
from hrc_envs.plan.tasks import PlanningTask

__all__ = ["METHODS", "WEIGHTINGS", "MethodConfig", "get_method", "run_method", "weighted"]


@dataclass(frozen=True)
class MethodConfig:
    """Settings shared by the methods.

    Attributes:
        solver: ipopt options of every solve.
        samples: predictions per batch of ``sample``.
        sample_rounds: batches at most while no sample is feasible.
        sample_std: noise standard deviation on the encoder state.
        sample_fallbacks: how many of the best samples the robot tries in turn.
        seed: sampling seed.
    """

    solver: SolverOptions = field(default_factory=SolverOptions)
    samples: int = 100
    sample_rounds: int = 3
    sample_std: float = 0.2
    sample_fallbacks: int = 3
    seed: int = 0


Method = Callable[[PlanningTask, MethodConfig], PlanResult]


def _finish(
    task: PlanningTask,
    constraints: tuple[Constraint, ...],
    *,
    status: str,
    human: np.ndarray | None,
    robot_controls: np.ndarray,
    human_controls: np.ndarray | None = None,
    stages: list[PlanResult] | None = None,
    started: float,
    method: str,
    tolerance: float,
) -> PlanResult:
    """The result judged by all ``constraints`` with both agents fixed to the final plan."""
    problem = task.problem(
        constraints,
        optimize_human=False,
        optimize_robot=False,
        human=human,
        robot_controls=robot_controls,
    )
    base = result_at(problem, np.zeros(0), status=status, tolerance=tolerance, method=method)
    stages = stages or []
    last = stages[-1] if stages else None
    return replace(
        base,
        controls_human=human_controls,
        iterations=sum(s.iterations for s in stages),
        solve_time_s=time.perf_counter() - started,
        objective=last.objective if last else 0.0,
        message=last.message if last else base.message,
        warm_start=last.warm_start if last else None,
        success=bool(base.success and all(s.status != "failed" for s in stages)),
    )


def _robot_plan(
    task: PlanningTask,
    constraints: tuple[Constraint, ...],
    cfg: MethodConfig,
    human: np.ndarray | None = None,
) -> PlanResult:
    """Robot controls solving ``constraints`` with the human fixed (``human`` or the initial
    prediction)."""
    problem = task.problem(
        constraints, optimize_human=False, optimize_robot=True, human=human, weights=Weights(0, 10)
    )
    return solve(problem, cfg.solver, method="robot")


def _zero_robot(task: PlanningTask) -> np.ndarray:
    return np.zeros((task.horizon, 7))


def _initial(task: PlanningTask, cfg: MethodConfig) -> PlanResult:
    started = time.perf_counter()
    everything = task.select("human", "robot", "joint")
    stages: list[PlanResult] = []
    robot = _zero_robot(task)
    if task.robot_enabled:
        plan = _robot_plan(task, task.select("robot", "joint"), cfg)
        stages.append(plan)
        robot = plan.controls_robot
    return _finish(
        task, everything, status=stages[-1].status if stages else "initial", human=None,
        robot_controls=robot, stages=stages, started=started, method="initial",
        tolerance=cfg.solver.constr_viol_tol,
    )  # fmt: skip


def _sample(task: PlanningTask, cfg: MethodConfig) -> PlanResult:
    started = time.perf_counter()
    if task.robot_enabled:
        reference = _robot_plan(task, task.select("robot"), cfg)
        scoring = task.select("human", "joint")
        judged = task.select("human", "robot", "joint")
        robot_ref = reference.controls_robot
    else:
        scoring = judged = task.select("human", scene=False)
        robot_ref = _zero_robot(task)
    ranking = rank_samples(
        task, scoring, robot_controls=robot_ref, count=cfg.samples, rounds=cfg.sample_rounds,
        std=cfg.sample_std, keep=max(1, cfg.sample_fallbacks), seed=cfg.seed,
        tolerance=cfg.solver.constr_viol_tol,
    )  # fmt: skip
    if not task.robot_enabled:
        return _finish(
            task, judged, status="sampled", human=ranking.futures[0].numpy(),
            robot_controls=robot_ref, started=started, method="sample",
            tolerance=cfg.solver.constr_viol_tol,
        )  # fmt: skip
    stages = [reference]
    best: PlanResult | None = None
    for future in ranking.futures:
        human = future.numpy()
        plan = _robot_plan(task, task.select("robot", "joint"), cfg, human=human)
        stages.append(plan)
        result = _finish(
            task, judged, status=plan.status, human=human, robot_controls=plan.controls_robot,
            stages=stages, started=started, method="sample",
            tolerance=cfg.solver.constr_viol_tol,
        )  # fmt: skip
        if best is None or result.max_violation < best.max_violation:
            best = result
        if result.success:
            break
    assert best is not None
    return replace(
        best,
        iterations=sum(s.iterations for s in stages),
        solve_time_s=time.perf_counter() - started,
    )


def _human_only(scene: bool, name: str) -> Method:
    def method(task: PlanningTask, cfg: MethodConfig) -> PlanResult:
        started = time.perf_counter()
        constraints = task.select("human", scene=scene)
        problem = task.problem(constraints, optimize_human=True, optimize_robot=False)
        result = solve(problem, cfg.solver, method=name)
        return _finish(
            task, constraints, status=result.status, human=result.human,
            robot_controls=result.controls_robot, human_controls=result.controls_human,
            stages=[result], started=started, method=name, tolerance=cfg.solver.constr_viol_tol,
        )  # fmt: skip

    method.__doc__ = f"{name}: the human's controls optimised for its own constraints."
    return method


def _robot_avoids(task: PlanningTask, cfg: MethodConfig) -> PlanResult:
    started = time.perf_counter()
    own = task.select("human")
    human_problem = task.problem(own, optimize_human=True, optimize_robot=False)
    human = solve(human_problem, cfg.solver, method="human")
    robot = _robot_plan(task, task.select("robot", "joint"), cfg, human=human.human)
    return _finish(
        task, task.select("human", "robot", "joint"), status=robot.status, human=human.human,
        robot_controls=robot.controls_robot, human_controls=human.controls_human,
        stages=[human, robot], started=started, method="robot_avoids",
        tolerance=cfg.solver.constr_viol_tol,
    )  # fmt: skip


def _human_avoids(task: PlanningTask, cfg: MethodConfig) -> PlanResult:
    started = time.perf_counter()
    robot = _robot_plan(task, task.select("robot"), cfg)
    problem = task.problem(
        task.select("human", "joint"), optimize_human=True, optimize_robot=False,
        robot_controls=robot.controls_robot,
    )  # fmt: skip
    human = solve(problem, cfg.solver, method="human")
    return _finish(
        task, task.select("human", "robot", "joint"), status=human.status, human=human.human,
        robot_controls=robot.controls_robot, human_controls=human.controls_human,
        stages=[robot, human], started=started, method="human_avoids",
        tolerance=cfg.solver.constr_viol_tol,
    )  # fmt: skip


def weighted(alpha_human: float, alpha_robot: float, name: str | None = None) -> Method:
    """A co-optimisation method: both agents, every constraint, weights (alpha^H, alpha^R)."""
    weights = Weights(alpha_human, alpha_robot)
    label = name or f"weighted({alpha_human:g},{alpha_robot:g})"

    def method(task: PlanningTask, cfg: MethodConfig) -> PlanResult:
        started = time.perf_counter()
        constraints = task.select("human", "robot", "joint")
        problem = task.problem(
            constraints, optimize_human=True, optimize_robot=True, weights=weights
        )
        result = solve(problem, cfg.solver, method=label)
        return replace(result, solve_time_s=time.perf_counter() - started, method=label)

    method.__doc__ = f"Co-optimisation with alpha^H = {alpha_human:g}, alpha^R = {alpha_robot:g}."
    return method


WEIGHTINGS: dict[str, tuple[float, float]] = {
    "human_prio": (100.0, 1.0),
    "ours": (10.0, 10.0),
    "robot_prio": (1.0, 100.0),
}
"""The co-optimisation weightings (alpha^H, alpha^R) of thesis 5.6.1, by method name."""

METHODS: dict[str, Method] = {
    "initial": _initial,
    "sample": _sample,
    "optim": _human_only(False, "optim"),
    "with_coll": _human_only(True, "with_coll"),
    "robot_avoids": _robot_avoids,
    "human_avoids": _human_avoids,
    **{name: weighted(*alphas, name) for name, alphas in WEIGHTINGS.items()},
}
"""The methods by name (see the module docstring)."""


def get_method(name: str) -> Method:
    """The method ``name``, or an error listing the valid names."""
    if name not in METHODS:
        raise UnknownNameError("planning method", name, METHODS)
    return METHODS[name]


def run_method(name: str, task: PlanningTask, config: MethodConfig | None = None) -> PlanResult:
    """Run the method ``name`` on ``task``; the result's ``method`` is ``name``."""
    result = get_method(name)(task, config or MethodConfig())
    return replace(result, method=name)
