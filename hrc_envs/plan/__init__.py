"""The co-optimisation planner (thesis chapters 4 and 5): human predictor controls and robot controls
optimised together under the task constraints, solved with ipopt.

::

    from hrc_envs.plan import TaskConfig, handover_task, run_method
    task = handover_task(episode, predictor)          # an Episode of load_episodes("handover")
    result = run_method("ours", task)                 # PlanResult: controls, trajectories, status

A receding- or shrinking-horizon re-solve (MPC) after executing the plan's first step: continue the
human model (it keeps the predictor's recurrent state; ``observed`` is the human's new state) and
warm-start from the moved plan::

    problem = task.problem(task.select("human", "robot", "joint"))
    plan = solve(problem)
    xh = problem.split(plan.warm_start.x)[0].reshape(problem.horizon, -1)
    later = dataclasses.replace(
        task, human=task.human.advanced(xh[:1], observed, shrink=True), robot_start=plan.robot[0]
    )
    p2 = later.problem(later.select("human", "robot", "joint"),
                       robot_previous_control=plan.controls_robot[0])
    plan = solve(p2, warm=shift_warm_start(p2, plan, 1))

Building blocks: :class:`Problem` (decision variables, shooting, objective
``alpha^H ||u^H||²_A + alpha^R ||u^R||²_A``, bounds), the constraints of
:mod:`hrc_envs.plan.constraints` (``g <= 0`` everywhere), :class:`ConstraintEvaluator` (one rollout
and one batched Jacobian per iteration: autograd through the constraints and f^R, the predictor's
hand-written pullback through the human, :meth:`HumanModel.linearized`), :func:`solve` (ipopt,
L-BFGS), the baselines of
:data:`METHODS`, the success criteria of Tables 5.1/5.2 and the experiment runners of
:mod:`hrc_envs.plan.experiments`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hrc_envs._lazy import lazy_exports

if TYPE_CHECKING:  # the names, for type checkers and editors
    from hrc_envs.plan.aggregate import Aggregation, smooth_max, smooth_min
    from hrc_envs.plan.constraints import (
        DEFAULT_FACING_WEIGHT,
        DEFAULT_HANDOVER_DISTANCE,
        DEFAULT_RADII,
        ArmHumanConstraint,
        ArmLimitConstraint,
        ArmSceneConstraint,
        Constraint,
        GoalConstraint,
        HandoverConstraint,
        JointCollisionConstraint,
        JointGoalConstraint,
        KeepAwayConstraint,
        PresentHandConstraint,
        ReachConstraint,
        SceneCollisionConstraint,
        StepConstraint,
        base_distance,
        handover_loss,
        handover_terms,
    )
    from hrc_envs.plan.evaluator import ConstraintEvaluator, EvaluatorStats
    from hrc_envs.plan.human_model import HumanModel, planning_predictor
    from hrc_envs.plan.methods import (
        METHODS,
        WEIGHTINGS,
        MethodConfig,
        get_method,
        run_method,
        weighted,
    )
    from hrc_envs.plan.metric import (
        DEFAULT_EPSILON,
        fd_metric,
        fd_metric_gradient,
        fd_metric_matrix,
        fd_metric_torch,
    )
    from hrc_envs.plan.problem import INF, BoundConstraint, Problem, Weights
    from hrc_envs.plan.result import SUCCESS_STATUSES, PlanResult, WarmStart
    from hrc_envs.plan.sampling import SampleRanking, rank_samples
    from hrc_envs.plan.solver import (
        SolverOptions,
        SolverUnavailableError,
        ipopt_available,
        result_at,
        solve,
    )
    from hrc_envs.plan.success import (
        SuccessCriteria,
        avoidance_success,
        collision_report,
        handover_success,
    )
    from hrc_envs.plan.tasks import (
        TASK_BUILDERS,
        PlanningTask,
        TaskConfig,
        avoidance_task,
        build_task,
        collision_task,
        goal_task,
        handover_task,
        pick_handover_task,
    )
    from hrc_envs.plan.trajectories import Trajectories, human_heading, link_names
    from hrc_envs.plan.warm import shift_warm_start

_EXPORTS: dict[str, tuple[str, str]] = {
    "Aggregation": ("hrc_envs.plan.aggregate", "Aggregation"),
    "smooth_max": ("hrc_envs.plan.aggregate", "smooth_max"),
    "smooth_min": ("hrc_envs.plan.aggregate", "smooth_min"),
    "DEFAULT_FACING_WEIGHT": ("hrc_envs.plan.constraints", "DEFAULT_FACING_WEIGHT"),
    "DEFAULT_HANDOVER_DISTANCE": ("hrc_envs.plan.constraints", "DEFAULT_HANDOVER_DISTANCE"),
    "DEFAULT_RADII": ("hrc_envs.plan.constraints", "DEFAULT_RADII"),
    "ArmHumanConstraint": ("hrc_envs.plan.constraints", "ArmHumanConstraint"),
    "ArmLimitConstraint": ("hrc_envs.plan.constraints", "ArmLimitConstraint"),
    "ArmSceneConstraint": ("hrc_envs.plan.constraints", "ArmSceneConstraint"),
    "Constraint": ("hrc_envs.plan.constraints", "Constraint"),
    "GoalConstraint": ("hrc_envs.plan.constraints", "GoalConstraint"),
    "HandoverConstraint": ("hrc_envs.plan.constraints", "HandoverConstraint"),
    "JointCollisionConstraint": ("hrc_envs.plan.constraints", "JointCollisionConstraint"),
    "JointGoalConstraint": ("hrc_envs.plan.constraints", "JointGoalConstraint"),
    "KeepAwayConstraint": ("hrc_envs.plan.constraints", "KeepAwayConstraint"),
    "PresentHandConstraint": ("hrc_envs.plan.constraints", "PresentHandConstraint"),
    "ReachConstraint": ("hrc_envs.plan.constraints", "ReachConstraint"),
    "SceneCollisionConstraint": ("hrc_envs.plan.constraints", "SceneCollisionConstraint"),
    "StepConstraint": ("hrc_envs.plan.constraints", "StepConstraint"),
    "base_distance": ("hrc_envs.plan.constraints", "base_distance"),
    "handover_loss": ("hrc_envs.plan.constraints", "handover_loss"),
    "handover_terms": ("hrc_envs.plan.constraints", "handover_terms"),
    "ConstraintEvaluator": ("hrc_envs.plan.evaluator", "ConstraintEvaluator"),
    "EvaluatorStats": ("hrc_envs.plan.evaluator", "EvaluatorStats"),
    "HumanModel": ("hrc_envs.plan.human_model", "HumanModel"),
    "planning_predictor": ("hrc_envs.plan.human_model", "planning_predictor"),
    "METHODS": ("hrc_envs.plan.methods", "METHODS"),
    "WEIGHTINGS": ("hrc_envs.plan.methods", "WEIGHTINGS"),
    "MethodConfig": ("hrc_envs.plan.methods", "MethodConfig"),
    "get_method": ("hrc_envs.plan.methods", "get_method"),
    "run_method": ("hrc_envs.plan.methods", "run_method"),
    "weighted": ("hrc_envs.plan.methods", "weighted"),
    "DEFAULT_EPSILON": ("hrc_envs.plan.metric", "DEFAULT_EPSILON"),
    "fd_metric": ("hrc_envs.plan.metric", "fd_metric"),
    "fd_metric_gradient": ("hrc_envs.plan.metric", "fd_metric_gradient"),
    "fd_metric_matrix": ("hrc_envs.plan.metric", "fd_metric_matrix"),
    "fd_metric_torch": ("hrc_envs.plan.metric", "fd_metric_torch"),
    "INF": ("hrc_envs.plan.problem", "INF"),
    "BoundConstraint": ("hrc_envs.plan.problem", "BoundConstraint"),
    "Problem": ("hrc_envs.plan.problem", "Problem"),
    "Weights": ("hrc_envs.plan.problem", "Weights"),
    "SUCCESS_STATUSES": ("hrc_envs.plan.result", "SUCCESS_STATUSES"),
    "PlanResult": ("hrc_envs.plan.result", "PlanResult"),
    "WarmStart": ("hrc_envs.plan.result", "WarmStart"),
    "SampleRanking": ("hrc_envs.plan.sampling", "SampleRanking"),
    "rank_samples": ("hrc_envs.plan.sampling", "rank_samples"),
    "SolverOptions": ("hrc_envs.plan.solver", "SolverOptions"),
    "SolverUnavailableError": ("hrc_envs.plan.solver", "SolverUnavailableError"),
    "ipopt_available": ("hrc_envs.plan.solver", "ipopt_available"),
    "result_at": ("hrc_envs.plan.solver", "result_at"),
    "solve": ("hrc_envs.plan.solver", "solve"),
    "SuccessCriteria": ("hrc_envs.plan.success", "SuccessCriteria"),
    "avoidance_success": ("hrc_envs.plan.success", "avoidance_success"),
    "collision_report": ("hrc_envs.plan.success", "collision_report"),
    "handover_success": ("hrc_envs.plan.success", "handover_success"),
    "TASK_BUILDERS": ("hrc_envs.plan.tasks", "TASK_BUILDERS"),
    "PlanningTask": ("hrc_envs.plan.tasks", "PlanningTask"),
    "TaskConfig": ("hrc_envs.plan.tasks", "TaskConfig"),
    "avoidance_task": ("hrc_envs.plan.tasks", "avoidance_task"),
    "build_task": ("hrc_envs.plan.tasks", "build_task"),
    "collision_task": ("hrc_envs.plan.tasks", "collision_task"),
    "goal_task": ("hrc_envs.plan.tasks", "goal_task"),
    "handover_task": ("hrc_envs.plan.tasks", "handover_task"),
    "pick_handover_task": ("hrc_envs.plan.tasks", "pick_handover_task"),
    "Trajectories": ("hrc_envs.plan.trajectories", "Trajectories"),
    "human_heading": ("hrc_envs.plan.trajectories", "human_heading"),
    "link_names": ("hrc_envs.plan.trajectories", "link_names"),
    "shift_warm_start": ("hrc_envs.plan.warm", "shift_warm_start"),
}
"""Public name -> (module, attribute): imported on first use, so that importing this package
(the CLI's parsers, ``--help``) does not import torch."""

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

__all__ = [
    "DEFAULT_EPSILON",
    "DEFAULT_FACING_WEIGHT",
    "DEFAULT_HANDOVER_DISTANCE",
    "DEFAULT_RADII",
    "INF",
    "METHODS",
    "SUCCESS_STATUSES",
    "TASK_BUILDERS",
    "WEIGHTINGS",
    "Aggregation",
    "ArmHumanConstraint",
    "ArmLimitConstraint",
    "ArmSceneConstraint",
    "BoundConstraint",
    "Constraint",
    "ConstraintEvaluator",
    "EvaluatorStats",
    "GoalConstraint",
    "HandoverConstraint",
    "HumanModel",
    "JointCollisionConstraint",
    "JointGoalConstraint",
    "KeepAwayConstraint",
    "MethodConfig",
    "PlanResult",
    "PlanningTask",
    "PresentHandConstraint",
    "Problem",
    "ReachConstraint",
    "SampleRanking",
    "SceneCollisionConstraint",
    "SolverOptions",
    "SolverUnavailableError",
    "StepConstraint",
    "SuccessCriteria",
    "TaskConfig",
    "Trajectories",
    "WarmStart",
    "Weights",
    "avoidance_success",
    "avoidance_task",
    "base_distance",
    "build_task",
    "collision_report",
    "collision_task",
    "fd_metric",
    "fd_metric_gradient",
    "fd_metric_matrix",
    "fd_metric_torch",
    "get_method",
    "goal_task",
    "handover_loss",
    "handover_success",
    "handover_task",
    "handover_terms",
    "human_heading",
    "ipopt_available",
    "link_names",
    "pick_handover_task",
    "planning_predictor",
    "rank_samples",
    "result_at",
    "run_method",
    "shift_warm_start",
    "smooth_max",
    "smooth_min",
    "solve",
    "weighted",
]
