"""Planning tasks built from the shared episodes: which constraints belong to whom.

A :class:`PlanningTask` bundles one episode's human model (predictor + observed history), Pepper's
start and the task's constraints, split by role so that every method of :mod:`hrc_envs.plan.methods`
can pick its subset:

- ``human``: the human's own constraints (its goal, scene collision);
- ``robot``: the robot's own constraints (its base goal, scene collision; arm limits are added by
  the problem);
- ``joint``: the coordination constraints (joint collision, handover, joint goal).

Tasks (this project's reading of thesis 4.5 and 5.6; the episode lists are those of
:mod:`hrc_envs.episodes`):

=================== ===================================================================================
``goal``            chapter 4: the human's right palm at the recorded palm position of the episode's
                    goal frame (``human_goal_frame``, else the last frame); no robot.
``collision``       chapter 4: the goal constraint plus the human's scene collision (Table 4.2).
``avoidance``       Table 5.1: the human's right palm reaches ``human_goal`` at some step, Pepper's
                    base is within 0.1 m of ``robot_goal`` at the end, both clear of the scene, bases
                    0.5 m apart at every step.
``handover``        Table 5.2: the handover constraint at the end of the horizon, both clear of the
                    scene.
``pick_handover``   5.6.5: a pick at ``human_goal`` (by the human: configuration ``"human"``; by
                    either agent, a joint goal: ``"joint"``) in the first three quarters of the
                    horizon, then the handover at the end.
=================== ===================================================================================
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import torch

from hrc_envs.episodes import Episode
from hrc_envs.errors import InvalidInputError, UnknownNameError
from hrc_envs.kinematics.human import HumanKinematics
from hrc_envs.kinematics.pepper import PepperKinematics
from hrc_envs.plan.aggregate import Aggregation
from hrc_envs.plan.constraints import (
    DEFAULT_FACING_WEIGHT,
    DEFAULT_HANDOVER_DISTANCE,
    Constraint,
    GoalConstraint,
    HandoverConstraint,
    JointCollisionConstraint,
    JointGoalConstraint,
    SceneCollisionConstraint,
)
from hrc_envs.plan.human_model import HumanModel
from hrc_envs.plan.problem import Problem, Weights
from hrc_envs.predict.base import MotionPredictor
from hrc_envs.scene import SceneSDF

__all__ = [
    "TASK_BUILDERS",
    "PlanningTask",
    "TaskConfig",
    "avoidance_task",
    "build_task",
    "collision_task",
    "goal_target",
    "goal_task",
    "handover_task",
    "pick_handover_task",
]

Role = Literal["human", "robot", "joint"]


@dataclass(frozen=True)
class TaskConfig:
    """Parameters of the task constraints (defaults: this project's choices, see the docs).

    Attributes:
        horizon: planned steps (<= the episode's horizon; 40 = 2 s).
        human_radius, robot_radius: base radii (m) for scene collision.
        clearance: joint-collision distance ``d`` between the bases (m).
        hand_tolerance: human palm goal tolerance (m).
        robot_goal_tolerance: Pepper base goal tolerance (m).
        handover_tolerance: allowed handover loss.
        handover_distance: palm-centre distance at the handover (m).
        facing_weight: weight of the facing term of the handover loss.
        pick_tolerance: pick goal tolerance (m) of ``pick_handover``.
        pick_fraction: the pick happens within this fraction of the horizon.
        aggregation: rows of the per-step for-all constraints (scene, joint collision).
        human_controls: ``"planar"`` (default): three human controls per step, base velocity
            offsets along x and y and a yaw-rate offset, mapped into the predictor's pose controls
            (:class:`~hrc_envs.plan.human_model.HumanModel`); None: the first
            ``human_controls_dim`` coordinates of the predictor's controls (None: all of them, 129
            for PVRED). Full-body controls make a 5160-variable NLP on which ipopt's L-BFGS did not
            converge reliably (0 of 5 toy handovers within 150 iterations); base translation alone
            (``human_controls=None, human_controls_dim=3``) cannot turn the human, which most
            handovers with a trained PVRED need.
        human_controls_dim, placement: see ``human_controls``; the placement defaults to the
            predictor's (``fd_input`` for PVRED).
        human_bound: box on the human's controls (per-second units, see
            :class:`~hrc_envs.plan.problem.Problem`): a number, or one per control (planar:
            m/s, m/s, rad/s, *offsets* to the predicted motion); None (default) leaves them free.
            Measured on validation handovers, the box ``(1.0, 1.0, 1.5)`` (brisk walking, a
            quarter turn per second) made ipopt fail on 2 of 3 episodes it solved unbounded
            (the box's rows are dense in the increments ipopt iterates on), while the unbounded
            plans stayed within walking speed (largest offset 1.7, human base at most 2.6 m in
            2 s), so the default leaves the human free and lets ``alpha^H`` limit it. Unbounded,
            a solve that fails can leave the human's controls run away (tens of metres in 2 s;
            ``baselines/results/plan/README.md``): judge such plans by their status.
        dtype: computation dtype.
    """

    horizon: int = 40
    human_radius: float = 0.2
    robot_radius: float = 0.3
    clearance: float = 0.5
    hand_tolerance: float = 0.05
    robot_goal_tolerance: float = 0.1
    handover_tolerance: float = 0.05
    handover_distance: float = DEFAULT_HANDOVER_DISTANCE
    facing_weight: float = DEFAULT_FACING_WEIGHT
    pick_tolerance: float = 0.05
    pick_fraction: float = 0.75
    aggregation: Aggregation = field(
        default_factory=lambda: Aggregation("smooth", window=10, temperature=0.01)
    )
    human_controls: str | None = "planar"
    human_controls_dim: int | None = None
    placement: str | None = None
    human_bound: float | tuple[float, ...] | None = None
    dtype: torch.dtype = torch.float64


@dataclass(frozen=True, eq=False)
class PlanningTask:
    """One planning instance: models, start states and the constraints by role.

    Attributes:
        name: the task kind (a key of :data:`TASK_BUILDERS`).
        human: the human model (predictor bound to the observed history).
        robot_start: Pepper's state ``[8]``.
        constraints: ``{"human": ..., "robot": ..., "joint": ...}`` tuples of constraints.
        robot_enabled: whether the robot takes part (False for the chapter-4 tasks).
        human_kinematics, robot_kinematics, sdf: the models the constraints use.
        episode: the episode it came from (or None).
        config: the :class:`TaskConfig`.
    """

    name: str
    human: HumanModel
    robot_start: np.ndarray
    constraints: dict[str, tuple[Constraint, ...]]
    robot_enabled: bool
    human_kinematics: HumanKinematics
    robot_kinematics: PepperKinematics
    sdf: SceneSDF
    episode: Episode | None = None
    config: TaskConfig = field(default_factory=TaskConfig)

    @property
    def horizon(self) -> int:
        """Planned steps T."""
        return self.human.horizon

    def select(self, *roles: Role, scene: bool = True) -> tuple[Constraint, ...]:
        """Constraints of the given roles (without scene collision when ``scene`` is False)."""
        out: list[Constraint] = []
        for role in roles:
            if role not in ("human", "robot", "joint"):
                raise UnknownNameError(f"unknown role {role!r}; valid: human, robot, joint")
            out.extend(
                c
                for c in self.constraints.get(role, ())
                if scene or not isinstance(c, SceneCollisionConstraint)
            )
        return tuple(out)

    def problem(
        self,
        constraints: Sequence[Constraint],
        *,
        optimize_human: bool = True,
        optimize_robot: bool = True,
        weights: Weights | None = None,
        human: np.ndarray | torch.Tensor | None = None,
        robot_controls: np.ndarray | None = None,
        robot_previous_control: np.ndarray | None = None,
        robot_control_limit: np.ndarray | None = None,
    ) -> Problem:
        """A :class:`Problem` over this task.

        Args:
            constraints: the constraints to impose.
            optimize_human: optimise the human's controls (else ``human`` or the initial
                prediction is fixed).
            optimize_robot: optimise the robot's controls (forced off without a robot).
            weights: objective weights.
            human: a fixed human trajectory ``[T, 66]`` (only with ``optimize_human=False``).
            robot_controls: fixed robot controls ``[T, 7]`` (when the robot is not optimised).
            robot_previous_control: ``[7]`` the control Pepper is executing (MPC re-solves).
            robot_control_limit: ``[7]`` bounds on Pepper's controls replacing the model's
                velocity limits (:class:`Problem`; None: the model's).
        """
        if human is not None and optimize_human:
            raise InvalidInputError("a fixed human trajectory needs optimize_human=False")
        return Problem(
            self.human if human is None else human,
            self.robot_start,
            constraints,
            weights=weights or Weights(),
            optimize_human=optimize_human,
            optimize_robot=optimize_robot and self.robot_enabled,
            robot_controls=robot_controls,
            robot_previous_control=robot_previous_control,
            human_kinematics=self.human_kinematics,
            robot_kinematics=self.robot_kinematics,
            human_bound=self.config.human_bound if optimize_human else None,
            robot_control_limit=robot_control_limit,
        )


def _common(
    episode: Episode, predictor: MotionPredictor, config: TaskConfig
) -> tuple[HumanModel, HumanKinematics, PepperKinematics, SceneSDF]:
    if not isinstance(episode, Episode):
        raise InvalidInputError(f"episode must be an Episode, got {type(episode).__name__}")
    if config.horizon > episode.horizon:
        raise InvalidInputError(
            f"TaskConfig.horizon={config.horizon} is longer than the episode's {episode.horizon}"
        )
    human = HumanModel(
        predictor,
        episode.history,
        config.horizon,
        controls_dim=config.human_controls_dim,
        placement=config.placement,
        basis=config.human_controls,
        dtype=config.dtype,
    )
    return (
        human,
        HumanKinematics(episode.offsets, validate=False),
        _pepper(),
        SceneSDF(episode.layout),
    )


_PEPPER: list[PepperKinematics] = []


def _pepper() -> PepperKinematics:
    if not _PEPPER:
        _PEPPER.append(PepperKinematics())
    return _PEPPER[0]


def _scene(agent: str, sdf: SceneSDF, config: TaskConfig) -> SceneCollisionConstraint:
    radius = config.human_radius if agent == "human" else config.robot_radius
    return SceneCollisionConstraint(agent, sdf, radius=radius, aggregation=config.aggregation)  # type: ignore[arg-type]


def _goal_frame(episode: Episode, horizon: int) -> int:
    frame = episode.human_goal_frame
    if frame is None or frame >= horizon:
        return horizon - 1
    return int(frame)


def goal_target(episode: Episode, horizon: int) -> tuple[np.ndarray, int]:
    """The chapter-4 goal: the recorded right palm ``[3]`` (m) at the goal frame, and that frame."""
    frame = _goal_frame(episode, horizon)
    fk = HumanKinematics(episode.offsets)
    palm = fk.palm_positions(torch.as_tensor(episode.future[frame], dtype=torch.float64))
    return palm[0].numpy(), frame


def _goal_task(
    episode: Episode, predictor: MotionPredictor, config: TaskConfig, collision: bool
) -> PlanningTask:
    human, hk, rk, sdf = _common(episode, predictor, config)
    target, frame = goal_target(episode, config.horizon)
    own: list[Constraint] = [
        GoalConstraint("human", "rPalm", target, time=frame, tolerance=config.hand_tolerance)
    ]
    if collision:
        own.append(_scene("human", sdf, config))
    return PlanningTask(
        "collision" if collision else "goal", human, episode.robot_start,
        {"human": tuple(own), "robot": (), "joint": ()}, False, hk, rk, sdf, episode, config,
    )  # fmt: skip


def goal_task(
    episode: Episode, predictor: MotionPredictor, config: TaskConfig | None = None
) -> PlanningTask:
    """Chapter 4's goal-constraint task (Tables 4.1, 4.3)."""
    return _goal_task(episode, predictor, config or TaskConfig(), collision=False)


def collision_task(
    episode: Episode, predictor: MotionPredictor, config: TaskConfig | None = None
) -> PlanningTask:
    """Chapter 4's collision-constraint task (Table 4.2): goal plus the human's scene collision."""
    return _goal_task(episode, predictor, config or TaskConfig(), collision=True)


def avoidance_task(
    episode: Episode, predictor: MotionPredictor, config: TaskConfig | None = None
) -> PlanningTask:
    """Joint collision avoidance (Table 5.1)."""
    config = config or TaskConfig()
    if episode.human_goal is None or episode.robot_goal is None:
        raise InvalidInputError(
            f"episode {episode.index} of task {episode.task!r} has no human_goal/robot_goal; "
            "avoidance needs an 'avoidance' episode"
        )
    human, hk, rk, sdf = _common(episode, predictor, config)
    hand = GoalConstraint(
        "human", "rPalm", episode.human_goal, time="any", tolerance=config.hand_tolerance
    )
    base = GoalConstraint(
        "robot", "base", episode.robot_goal, time=-1, tolerance=config.robot_goal_tolerance
    )
    joint = JointCollisionConstraint(config.clearance, aggregation=config.aggregation)
    return PlanningTask(
        "avoidance", human, episode.robot_start,
        {
            "human": (hand, _scene("human", sdf, config)),
            "robot": (base, _scene("robot", sdf, config)),
            "joint": (joint,),
        },
        True, hk, rk, sdf, episode, config,
    )  # fmt: skip


def _handover(config: TaskConfig) -> HandoverConstraint:
    return HandoverConstraint(
        time=-1,
        distance=config.handover_distance,
        facing_weight=config.facing_weight,
        tolerance=config.handover_tolerance,
    )


def handover_task(
    episode: Episode, predictor: MotionPredictor, config: TaskConfig | None = None
) -> PlanningTask:
    """Handover (Table 5.2)."""
    config = config or TaskConfig()
    human, hk, rk, sdf = _common(episode, predictor, config)
    return PlanningTask(
        "handover", human, episode.robot_start,
        {
            "human": (_scene("human", sdf, config),),
            "robot": (_scene("robot", sdf, config),),
            "joint": (_handover(config),),
        },
        True, hk, rk, sdf, episode, config,
    )  # fmt: skip


def pick_handover_task(
    episode: Episode,
    predictor: MotionPredictor,
    config: TaskConfig | None = None,
    *,
    configuration: Literal["human", "joint"] = "human",
) -> PlanningTask:
    """Pick-before-handover (5.6.5): the human picks (``"human"``) or either agent picks
    (``"joint"``), then the handover at the end."""
    config = config or TaskConfig()
    if episode.human_goal is None:
        raise InvalidInputError(
            f"episode {episode.index} of task {episode.task!r} has no human_goal (the pick); "
            "use a 'pick_handover' episode"
        )
    human, hk, rk, sdf = _common(episode, predictor, config)
    window = slice(0, max(1, int(config.pick_fraction * config.horizon)))
    own_h: list[Constraint] = [_scene("human", sdf, config)]
    joint: list[Constraint] = [_handover(config)]
    if configuration == "human":
        own_h.insert(
            0,
            GoalConstraint(
                "human", "rPalm", episode.human_goal, time=window,
                tolerance=config.pick_tolerance, name="pick",
            ),
        )  # fmt: skip
    elif configuration == "joint":
        joint.insert(
            0,
            JointGoalConstraint(
                episode.human_goal, time=window, tolerance=config.pick_tolerance, name="pick"
            ),
        )
    else:
        raise UnknownNameError(f"unknown configuration {configuration!r}; valid: human, joint")
    return PlanningTask(
        "pick_handover", human, episode.robot_start,
        {"human": tuple(own_h), "robot": (_scene("robot", sdf, config),), "joint": tuple(joint)},
        True, hk, rk, sdf, episode, config,
    )  # fmt: skip


TASK_BUILDERS = {
    "goal": goal_task,
    "collision": collision_task,
    "avoidance": avoidance_task,
    "handover": handover_task,
    "pick_handover": pick_handover_task,
}
"""Task builders by name: ``builder(episode, predictor, config) -> PlanningTask``."""


def build_task(
    name: str,
    episode: Episode,
    predictor: MotionPredictor,
    config: TaskConfig | None = None,
    **kwargs: object,
) -> PlanningTask:
    """The task ``name`` (a key of :data:`TASK_BUILDERS`) for one episode."""
    if name not in TASK_BUILDERS:
        raise UnknownNameError(f"unknown task {name!r}; valid: {', '.join(TASK_BUILDERS)}")
    return TASK_BUILDERS[name](episode, predictor, config, **kwargs)  # type: ignore[operator]
