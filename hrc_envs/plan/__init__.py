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

if TYPE_CHECKING:  # the public names: read by type checkers, editors and lazy_exports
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

__getattr__, __dir__ = lazy_exports(__name__)  # the names imported above, on first use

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
