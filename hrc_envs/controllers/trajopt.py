"""The co-optimisation planner as a model-predictive robot controller (:class:`TrajOptController`).

At reset and every ``replan_every`` steps the controller builds a planning task from the step's
``info["task"]`` (the human's observed history, Pepper's state, the task's goals and layout; never
private env fields), solves it with ipopt — warm-started from the previous plan moved forward by the
executed steps — and then executes the plan's robot controls ``u^R`` step by step, open loop until
the next re-plan. The planner's controls are in physical units (m/s, rad/s); the env's action is
the same vector divided by the env's action scale (:data:`~hrc_envs.controllers.base.ACTION_SCALE`),
clipped to [-1, 1], plus the hand, which stays closed (in a handover Pepper
receives the object with a closed hand; opening it anywhere else drops it).

Planning horizon: ``horizon=None`` (the class default) plans to ``end_margin`` steps before the
end of the episode (a shrinking horizon: the handover constraint of the task sits at the plan's
last step, so the handover is planned to happen in time), never shorter than ``min_horizon``; an
int plans a fixed receding horizon of that many steps (:data:`ROLLOUT_SETTINGS`: the thesis's 2 s,
40 steps).

The latest plan (the predicted human ``[T, 66]`` and Pepper's planned states ``[T, 8]``) is
available from :meth:`TrajOptController.plan_preview` (the rollout videos draw it as ghosts), and
every solve is recorded in :attr:`TrajOptController.solves`. In the PettingZoo env
(:func:`hrc_envs.parallel_env` with ``human_action="controls"``) :meth:`TrajOptController.human_action`
gives the human agent's action from the same plan.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from hrc_envs.controllers.base import ACTION_DIM, ACTION_SCALE
from hrc_envs.conventions import DT
from hrc_envs.episodes import Episode
from hrc_envs.errors import InvalidInputError, UnknownNameError, check_number
from hrc_envs.kinematics.human import STATE_DIM
from hrc_envs.kinematics.pepper import CONTROL_DIM
from hrc_envs.plan.methods import WEIGHTINGS
from hrc_envs.predict.base import MotionPredictor

__all__ = [
    "CO_OPTIMISATION",
    "ROLLOUT_SETTINGS",
    "PlanPreview",
    "SolveRecord",
    "TrajOptController",
    "task_from_state",
]

CO_OPTIMISATION: dict[str, tuple[float, float]] = WEIGHTINGS
"""Co-optimisation methods and their weights (alpha^H, alpha^R), :data:`hrc_envs.plan.WEIGHTINGS`:
these are warm-started. Every other method of :data:`hrc_envs.plan.METHODS` runs through
:func:`~hrc_envs.plan.run_method`, cold."""


ROLLOUT_SETTINGS: dict[str, Any] = {
    "method": "initial",
    "predictor": "goal_pvred",
    "horizon": 40,
    "replan_every": 5,
    "handover": "present",
    "env_limits": True,
    "clearance": 0.5,
    "arm_clearance": 0.02,
    "max_iter": 40,
    "first_max_iter": 80,
    "time_limit": 120.0,
}
"""The settings of ``hrc-envs rollout --controller trajopt`` (chosen on the validation lists,
``episodes="val"``, see ``baselines/results/rollout/mpc.md``): predict, then plan against the
goal-conditioned model the env's human runs (given the env's current human goal), over the
thesis's fixed receding 2 s horizon (40 steps) re-planned every 5 steps (4 Hz), warm-started.
The handover is planned as the env's participant takes part in it (``handover="present"``):
Pepper presents its right hand (palm 0.8 m high, 0.28 m ahead, facing the human within 30
degrees) from 0.5 s into the plan on and brings its palm within 0.5 m of the predicted human's
right shoulder by the plan's end, where the participant's reach ends on Pepper's palm; the
thesis's palm-to-palm constraint at the end of a 2 s plan moved Pepper's palm to the predicted,
hanging human palm and never made the participant reach (1 of 4 validation handovers). Planned
controls are bounded by the env's action scale (``env_limits``: the arm at 1.5 rad/s, not the
model's 7.3-17.4); bases kept 0.5 m apart, Pepper's arms 2 cm off the furniture and the
predicted human's body. Avoidance keeps the thesis's task (Pepper's base goal within 0.1 m at
the plan's end, bases 0.5 m apart)."""


@dataclass(frozen=True)
class SolveRecord:
    """One planner call of an episode.

    Attributes:
        step: the env step at which it was made.
        horizon: planned steps T.
        status: the solver's status (``"solved"``, ``"acceptable"``, ``"max_iter"``, ...), or
            ``"error"`` when the call raised.
        success: every constraint of the plan holds (``PlanResult.success``).
        used: whether the controller executes this plan (False: it kept the previous one).
        warm: whether it was warm-started from the previous plan.
        iterations: ipopt iterations.
        time_s: wall time of the call (s).
        max_violation: largest constraint violation of the plan (m).
        message: the solver's message or the error.
    """

    step: int
    horizon: int
    status: str
    success: bool
    used: bool
    warm: bool
    iterations: int
    time_s: float
    max_violation: float
    message: str = ""


@dataclass(frozen=True, eq=False)
class PlanPreview:
    """The plan the controller is executing, for drawing.

    Attributes:
        step: env step at which the plan was made (plan row ``i`` is the state at step
            ``step + i + 1``).
        human: ``[T, 66]`` the predicted (co-optimised) human states (m, rad).
        robot: ``[T, 8]`` Pepper's planned states (x, y, yaw, five arm joints).
        human_offsets: ``[21, 3]`` the participant's segment vectors (for FK).
        dt: step length (s).
    """

    step: int
    human: np.ndarray
    robot: np.ndarray
    human_offsets: np.ndarray
    dt: float


@functools.lru_cache(maxsize=4)
def _furniture_sdf(layout: str) -> Any:
    from hrc_envs.scene import FurnitureSDF

    return FurnitureSDF(layout)


@functools.lru_cache(maxsize=1)
def _zero_velocity() -> MotionPredictor:
    from hrc_envs.predict import build_predictor

    return build_predictor("zerovel")


def task_from_state(
    state: dict[str, Any],
    predictor: MotionPredictor,
    config: Any = None,
    *,
    goal: Any = None,
    **kwargs: Any,
) -> Any:
    """A :class:`~hrc_envs.plan.PlanningTask` for the situation ``info["task"]`` describes.

    The task kind is ``state["task"]`` (``handover``, ``avoidance``, ``pick_handover``); the human
    model starts from ``state["human_history"]``, Pepper from ``state["robot_state"]``; avoidance
    takes ``robot_goal`` and the palm target ``human_palm_target``. A pick-before-handover whose
    pick already happened (the human holds the object) is planned as a handover.

    Args:
        state: an env's ``info["task"]``.
        predictor: the planning predictor (controllable).
        config: a :class:`~hrc_envs.plan.TaskConfig` (its ``horizon`` is the planned steps).
        goal: ``[6]`` the goal of a goal-conditioned predictor (palm and base targets, m; the
            env's ``state["human_goal"]``), held fixed over the plan; None for other predictors.
        **kwargs: passed to the task builder (``configuration=`` of ``pick_handover``).
    """
    from hrc_envs.plan.tasks import TaskConfig, build_task

    if not isinstance(state, dict) or "task" not in state:
        raise InvalidInputError(
            "state must be an env's info['task'] dict (with 'task', 'human_history', "
            f"'robot_state', ...), got {type(state).__name__}"
        )
    config = config or TaskConfig()
    name = str(state["task"])
    if name not in ("handover", "avoidance", "pick_handover"):
        raise UnknownNameError(
            f"task_from_state cannot plan task {name!r}; valid: handover, avoidance, pick_handover"
        )
    if name == "pick_handover" and state.get("object_holder") == "human":
        name = "handover"
    history = np.asarray(state["human_history"], dtype=float)
    if history.ndim != 2 or history.shape[1] != STATE_DIM or len(history) < 2:
        raise InvalidInputError(
            f"state['human_history'] must be [k >= 2, {STATE_DIM}], got {history.shape}"
        )

    def optional(key: str) -> np.ndarray | None:
        value = state.get(key)
        return None if value is None else np.asarray(value, dtype=float)

    # The builders read history, offsets, layout, Pepper's start and the goals; the recorded
    # future is unknown here: the last observed frame stands in for it (only its length is read).
    episode = Episode(
        task=name,
        index=int(state.get("episode") or 0),
        recording="env",
        start=int(state.get("step") or 0),
        layout=str(state["layout"]),
        offsets=np.asarray(state["human_offsets"], dtype=float),
        history=history,
        future=np.repeat(history[-1:], config.horizon, axis=0),
        robot_start=np.asarray(state["robot_state"], dtype=float),
        robot_goal=optional("robot_goal"),
        human_goal=optional("human_palm_target"),
        human_goal_frame=None,
        object=state.get("object"),
    )
    # a goal-conditioned human model is bound below; the builder gets a goal-free stand-in
    stand_in = _zero_velocity() if predictor.takes_goal else predictor
    task = build_task(name, episode, stand_in, config, **kwargs)
    if goal is not None or predictor.takes_goal:
        from dataclasses import replace

        from hrc_envs.plan.human_model import HumanModel

        if goal is None:
            raise InvalidInputError(
                f"predictor {predictor.arch!r} is goal-conditioned: pass goal= (e.g. "
                "info['task']['human_goal'])"
            )
        human = HumanModel(
            predictor,
            history,
            config.horizon,
            controls_dim=config.human_controls_dim,
            placement=config.placement,
            basis=config.human_controls,
            goal=np.asarray(goal, dtype=float),
            dtype=config.dtype,
        )
        task = replace(task, human=human)
    return task


class TrajOptController:
    """The planner as MPC: re-plans every ``replan_every`` steps, executes the plan in between.

    The defaults are :data:`ROLLOUT_SETTINGS`, the validated settings ``hrc-envs rollout
    --controller trajopt`` runs (predict-then-plan against the goal-conditioned model, a 2 s
    receding horizon re-planned at 4 Hz, the hand presented to the participant); the thesis's
    planner is ``TrajOptController("ours", horizon=None, handover="thesis", predictor=None,
    env_limits=False, clearance=None, arm_clearance=None)``.

    Args:
        method: ``"initial"`` (default: predict, then plan Pepper alone), ``"ours"``
            (alpha^H = alpha^R = 10), ``"human_prio"``, ``"robot_prio"`` (warm-started
            co-optimisation), or any other name of :data:`hrc_envs.plan.METHODS` (solved cold
            each time).
        replan_every: steps (0.05 s each) between solves, >= 1.
        horizon: planned steps: None = to ``end_margin`` steps before the episode's end (a
            shrinking horizon), an int = a fixed receding horizon.
        min_horizon: the shortest plan (steps).
        end_margin: with ``horizon=None``, the plan ends this many steps before the episode does.
        max_iter: ipopt iterations per solve (the first, cold solve gets ``first_max_iter``).
        first_max_iter: iterations of the first solve of an episode (None: ``max_iter``).
        time_limit: wall-time limit per solve (s).
        handover_distance: palm-centre distance (m) the planner aims for at the handover (None:
            half the env's ``handover_distance``, so that the palms end well inside the env's
            transfer distance).
        clearance: keep the two bases at least this far apart (m) at every planned step (the
            joint-collision constraint of the avoidance task, added to the handover), or None.
        robot_radius: Pepper's base radius (m) in the planner's scene-collision constraint.
        arm_clearance: keep Pepper's arms (spheres on the elbows, wrists and palms) this far (m)
            from the furniture (:class:`~hrc_envs.plan.constraints.ArmSceneConstraint`) and from
            the predicted human's body, its hands excepted
            (:class:`~hrc_envs.plan.constraints.ArmHumanConstraint`), at every planned step; or
            None (the thesis's constraints only: the arms are not modelled).
        human_bound: box on the co-optimised human's controls (``TaskConfig.human_bound``:
            planar base-velocity and yaw-rate offsets, m/s and rad/s; one number or three), or
            None (free). In the PettingZoo env the human agent executes at most one unit of
            ``human_control_scale`` per step: with the default 0.05, offsets of about 1 m/s and
            1 rad/s.
        predictor: the planning predictor: None (the shipped controllable ``pvred``), a shipped
            predictor's name (``"goal_pvred"``: the goal-conditioned model the env's ``goal``
            human runs, given the env's current human goal, held over the plan) or a
            :class:`~hrc_envs.predict.MotionPredictor`.
        handover: how the plan's handover is stated: ``"thesis"`` (the thesis's handover
            constraint, :class:`~hrc_envs.plan.constraints.HandoverConstraint`: the palms meet at
            the plan's last step), or ``"present"`` (for the env's participant, who reaches for
            Pepper's palm once Pepper presents it: Pepper's palm presented —
            ``present_height`` high, ``present_ahead`` ahead of its base towards the human,
            Pepper facing the human within ``present_facing`` (cosine) — at every step from
            ``present_from`` on (:class:`~hrc_envs.plan.constraints.PresentHandConstraint`), and
            within ``reach`` of the human's right shoulder from ``reach_from`` on, or at the last
            step when None (:class:`~hrc_envs.plan.constraints.ReachConstraint`; the default). Before a
            pick-handover's pick only the presentation is planned.
            Once the human offers (its right palm, from the last observed frame, at least 0.75 m
            high, within 0.75 m of Pepper's base on the floor and within ``offer_distance`` of
            Pepper's palm), the reach is replaced by Pepper's palm within 3 cm of that observed
            palm at step ``meet_from`` and at the plan's last step (the participant holds its place while it offers,
            and its own reach ends on Pepper's palm: the two meet).
        present_from, present_height, present_ahead, present_facing, reach, reach_from,
        offer_distance, meet_from: see ``handover``.
        env_limits: bound the planned controls by the env's action scale
            (:data:`~hrc_envs.controllers.base.ACTION_SCALE`: the arm at 1.5 rad/s) instead of
            Pepper's model limits (7.3-17.4 rad/s), so that no planned control is clipped.
        yield_target: (avoidance) until the human's palm has reached its target (observed: within
            0.1 m in a frame of its history), Pepper's base keeps at least this far (m, on the
            floor) from the target at every planned step, and its base goal, where it lies
            closer, moves out to that distance (the participant keeps 0.62 m from Pepper's
            base: a Pepper parked at its goal beside the human's target would keep the human
            from it); None: no such rule.
        avoid_clearance: (avoidance) the bases' clearance (m) of the avoidance task's
            joint-collision constraint instead of ``clearance`` (None: ``clearance``).
        avoid_arm: (avoidance) plan Pepper's arm too (default); False: the arm's planned
            velocities are bounded to zero (the base alone avoids the human).
        avoid_goal: (avoidance) the goal a goal-conditioned planning predictor is given:
            ``"env"`` (default) the env's ``human_goal`` (the goal the participant steps its
            predictor with, a point just ahead on its way), ``"task"`` the human's palm target
            (``human_palm_target``) as palm goal and, on the floor, as base goal.
        goal_progress: (avoidance) with a goal further than the horizon can reach, Pepper's base
            goal at the plan's end is relaxed to "this much (m) closer to the goal than now"
            (the tolerance ``max(0.1, distance - goal_progress)``); None: the thesis's 0.1 m at
            the plan's end.
        warm_start: warm-start re-solves from the previous plan.
        seed: seed of the sampling baselines (``method="sample"``).
        threads: torch threads while planning (None: torch's setting).

    Attributes:
        solves: :class:`SolveRecord` of every solve of the current episode.
        name: ``"trajopt"``.
    """

    name = "trajopt"

    def __init__(
        self,
        method: str = ROLLOUT_SETTINGS["method"],
        *,
        replan_every: int = ROLLOUT_SETTINGS["replan_every"],
        horizon: int | None = ROLLOUT_SETTINGS["horizon"],
        min_horizon: int = 5,
        end_margin: int = 2,
        max_iter: int = ROLLOUT_SETTINGS["max_iter"],
        first_max_iter: int | None = ROLLOUT_SETTINGS["first_max_iter"],
        time_limit: float = ROLLOUT_SETTINGS["time_limit"],
        handover_distance: float | None = None,
        clearance: float | None = ROLLOUT_SETTINGS["clearance"],
        robot_radius: float = 0.3,
        arm_clearance: float | None = ROLLOUT_SETTINGS["arm_clearance"],
        human_bound: float | tuple[float, ...] | None = None,
        predictor: MotionPredictor | str | None = ROLLOUT_SETTINGS["predictor"],
        handover: str = ROLLOUT_SETTINGS["handover"],
        present_from: int = 10,
        present_height: float = 0.8,
        present_ahead: float = 0.28,
        present_facing: float = math.cos(math.pi / 6),
        reach: float = 0.5,
        reach_from: int | None = None,
        offer_distance: float = 0.4,
        meet_from: int = 20,
        env_limits: bool = ROLLOUT_SETTINGS["env_limits"],
        yield_target: float | None = None,
        avoid_clearance: float | None = None,
        avoid_arm: bool = True,
        avoid_goal: str = "env",
        goal_progress: float | None = None,
        warm_start: bool = True,
        seed: int = 0,
        threads: int | None = 1,
    ) -> None:
        from hrc_envs.plan.methods import METHODS

        if method not in METHODS:
            raise UnknownNameError("planning method", method, METHODS)
        if handover not in ("thesis", "present"):
            raise UnknownNameError(f"unknown handover {handover!r}; valid: thesis, present")
        ints = (
            ("present_from", present_from, 0),
            ("meet_from", meet_from, 0),
            ("replan_every", replan_every, 1),
            ("min_horizon", min_horizon, 1),
            ("end_margin", end_margin, 0),
            ("max_iter", max_iter, 0),
        )
        for label, value, lo in ints:
            if isinstance(value, bool) or not isinstance(value, int) or value < lo:
                raise InvalidInputError(f"{label} must be an int >= {lo}, got {value!r}")
        if reach_from is not None and (
            isinstance(reach_from, bool) or not isinstance(reach_from, int) or reach_from < 0
        ):
            raise InvalidInputError(f"reach_from must be None or an int >= 0, got {reach_from!r}")
        for label, value, what in (
            ("present_height", present_height, "a height in m"),
            ("reach", reach, "a positive distance in m"),
        ):
            check_number(value, label, what)
        check_number(present_ahead, "present_ahead", "a distance in m", at_least=True)
        check_number(
            goal_progress, "goal_progress", "None or a positive distance in m", optional=True
        )
        check_number(
            yield_target, "yield_target", "None or a positive distance in m", optional=True
        )
        check_number(offer_distance, "offer_distance", "a positive distance in m")
        check_number(
            avoid_clearance, "avoid_clearance", "None or a positive distance in m", optional=True
        )
        if not (isinstance(present_facing, int | float) and -1.0 <= present_facing <= 1.0):
            raise InvalidInputError(
                f"present_facing must be a cosine in [-1, 1], got {present_facing!r}"
            )
        for label, value in (("horizon", horizon), ("first_max_iter", first_max_iter)):
            if value is not None and (
                isinstance(value, bool) or not isinstance(value, int) or value < 1
            ):
                raise InvalidInputError(f"{label} must be None or an int >= 1, got {value!r}")
        check_number(time_limit, "time_limit", "a positive number of s")
        check_number(
            handover_distance,
            "handover_distance",
            "None or a distance >= 0 in m",
            at_least=True,
            optional=True,
        )
        check_number(robot_radius, "robot_radius", "a positive distance in m")
        check_number(clearance, "clearance", "None or a positive distance in m", optional=True)
        check_number(
            arm_clearance,
            "arm_clearance",
            "None or a distance >= 0 in m",
            at_least=True,
            optional=True,
        )
        if predictor is not None and not isinstance(predictor, MotionPredictor | str):
            raise InvalidInputError(
                f"predictor must be None (the shipped pvred), a shipped predictor's name "
                f"('pvred', 'goal_pvred') or a MotionPredictor, got {type(predictor).__name__}"
            )
        if threads is not None and (
            isinstance(threads, bool) or not isinstance(threads, int) or threads < 1
        ):
            raise InvalidInputError(f"threads must be None or an int >= 1, got {threads!r}")
        self.method = method
        self.replan_every = replan_every
        self.horizon = horizon
        self.min_horizon = min_horizon
        self.end_margin = end_margin
        self.max_iter = max_iter
        self.first_max_iter = first_max_iter
        self.time_limit = float(time_limit)
        self.handover_distance = handover_distance
        self.clearance = None if clearance is None else float(clearance)
        self.robot_radius = float(robot_radius)
        self.arm_clearance = None if arm_clearance is None else float(arm_clearance)
        self.human_bound: tuple[float, ...] | None = None
        if human_bound is not None:  # checked here: a bad value would only fail every solve
            try:
                bounds = np.atleast_1d(np.asarray(human_bound, dtype=float))
            except (TypeError, ValueError):
                bounds = np.zeros(0)
            if bounds.ndim != 1 or bounds.size not in (1, 3) or not np.all(bounds > 0):
                raise InvalidInputError(
                    f"human_bound must be None, a positive number or three positive numbers "
                    f"(m/s, m/s, rad/s), got {human_bound!r}"
                )
            self.human_bound = tuple(float(b) for b in bounds)
        self.handover = handover
        self.present_from = present_from
        self.present_height = float(present_height)
        self.present_ahead = float(present_ahead)
        self.present_facing = float(present_facing)
        self.reach = float(reach)
        self.reach_from = reach_from
        self.offer_distance = float(offer_distance)
        self.meet_from = meet_from
        self.env_limits = bool(env_limits)
        self.yield_target = None if yield_target is None else float(yield_target)
        self.avoid_clearance = None if avoid_clearance is None else float(avoid_clearance)
        self.avoid_arm = bool(avoid_arm)
        if avoid_goal not in ("env", "task"):
            raise UnknownNameError(f"unknown avoid_goal {avoid_goal!r}; valid: env, task")
        self.avoid_goal = avoid_goal
        self._reached = False
        self.goal_progress = None if goal_progress is None else float(goal_progress)
        self.warm_start = bool(warm_start)
        self.seed = int(seed)
        self.threads = threads
        self._predictor_spec = predictor
        self._predictor: MotionPredictor | None = None
        self._scale = ACTION_SCALE  # the env's meaning of an action (arm at 1.5 rad/s)
        self.solves: list[SolveRecord] = []
        self._plan: Any = None  # PlanResult being executed
        self._plan_step = 0
        self._plan_problem: Any = None
        self._preview: PlanPreview | None = None
        self._offsets: np.ndarray | None = None
        self._last_control = np.zeros(CONTROL_DIM)
        self._human_dim = 0

    # ------------------------------------------------------------------ protocol

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        """Start an episode: forget the last plan and plan from ``info["task"]``."""
        del seed
        state = self._state(info)
        self.solves = []
        self._plan, self._plan_problem, self._preview = None, None, None
        self._plan_step = int(state.get("step") or 0)
        self._offsets = np.asarray(state["human_offsets"], dtype=float)
        self._last_control = np.zeros(CONTROL_DIM)
        self._reached = False
        self._replan(state)

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        """The action ``[8]`` in [-1, 1]: the plan's robot control for this step, hand closed."""
        del observation
        state = self._state(info)
        step = int(state.get("step") or 0)
        if self._plan is None or step - self._plan_step >= self.replan_every:
            self._replan(state)
        action = np.zeros(ACTION_DIM, dtype=np.float32)
        action[7] = 1.0  # hand closed: receive (and never drop) the object
        control = self._control_at(step)
        if control is not None:
            action[:7] = np.clip(control / self._scale, -1.0, 1.0)
        self._last_control = action[:7].astype(float) * self._scale
        return action

    def human_action(self, info: dict[str, Any], scale: float = 0.05) -> np.ndarray:
        """The human agent's action (PettingZoo, ``human_action="controls"``) from the same plan.

        The plan's human controls (planar: base x, y velocity and yaw-rate offsets, per second)
        are mapped into the controllable predictor's control vector for this step (per frame, as
        the planner's human model feeds it) and divided by the env's ``human_control_scale``
        (``scale``), clipped to [-1, 1]. Zeros without a plan. Call it after :meth:`act` of the
        same step (which re-plans when due).

        Returns:
            ``[C]`` float32, ``C`` the predictor's ``controls_dim``.
        """
        state = self._state(info)
        step = int(state.get("step") or 0)
        dim = self._human_dim or self._predictor_controls_dim()
        out = np.zeros(dim, dtype=np.float32)
        plan, problem = self._plan, self._plan_problem
        if plan is None or plan.controls_human is None or problem is None:
            return out
        i = step - self._plan_step
        if not 0 <= i < len(plan.controls_human):
            return out
        model = problem.human_model
        u = torch.as_tensor(plan.controls_human[i : i + 1], dtype=model.dtype) * model.control_scale
        if model._basis is not None:
            u = u @ model._basis
        values = u[0].detach().numpy().astype(float)
        n = min(dim, values.shape[0])
        out[:n] = np.clip(values[:n] / max(scale, 1e-12), -1.0, 1.0)
        return out

    def plan_preview(self) -> PlanPreview | None:
        """The plan being executed (predicted human, planned robot), or None before any plan."""
        return self._preview

    # ------------------------------------------------------------------ internals

    @staticmethod
    def _state(info: dict[str, Any]) -> dict[str, Any]:
        if not isinstance(info, dict) or not isinstance(info.get("task"), dict):
            raise InvalidInputError(
                "TrajOptController needs info['task'] (the env's structured task state); got "
                f"info keys {sorted(info) if isinstance(info, dict) else type(info).__name__}"
            )
        return info["task"]

    def _get_predictor(self) -> MotionPredictor:
        if self._predictor is None:
            from hrc_envs.plan.human_model import planning_predictor
            from hrc_envs.predict.spec import load_predictor

            spec = self._predictor_spec
            model, _ = load_predictor("pvred" if spec is None else spec, self.seed)
            self._predictor = planning_predictor(model)
        return self._predictor

    def _predictor_controls_dim(self) -> int:
        return int(self._get_predictor().controls_dim or 0)

    def _plan_horizon(self, state: dict[str, Any]) -> int:
        if self.horizon is not None:
            return self.horizon
        left = int(state.get("horizon", 40)) - int(state.get("step") or 0) - self.end_margin
        return max(self.min_horizon, left)

    def _control_at(self, step: int) -> np.ndarray | None:
        if self._plan is None:
            return None
        i = step - self._plan_step
        controls = self._plan.controls_robot
        if not 0 <= i < len(controls):
            return None
        return np.asarray(controls[i], dtype=float)

    def _warm(self, problem: Any, step: int) -> Any:
        """The previous plan moved to ``step``, fitted to ``problem``'s horizon (or None)."""
        from hrc_envs.plan.result import WarmStart
        from hrc_envs.plan.warm import shift_warm_start

        previous, old = self._plan, self._plan_problem
        if not self.warm_start or previous is None or old is None:
            return None
        if previous.warm_start is None or self.method not in (*CO_OPTIMISATION, "initial"):
            return None
        k = step - self._plan_step
        if k < 0:
            return None
        receding = old.n == problem.n and old.m == problem.m and old.horizon == problem.horizon
        shrinking = k > 0 and old.horizon - k == problem.horizon  # drops the executed steps
        if receding or shrinking:
            return shift_warm_start(problem, previous, k)
        xh, xr = old.split(np.asarray(previous.warm_start.x, dtype=float))
        T = problem.horizon

        def fit(a: np.ndarray | None, zero_tail: bool) -> np.ndarray | None:
            if a is None:
                return None
            a = a[k:]
            if len(a) == 0:
                a = np.zeros((0, a.shape[1]))
            if len(a) < T:
                fill = np.zeros((T - len(a), a.shape[1]))
                if not zero_tail and len(a):
                    fill[:] = a[-1]
                a = np.concatenate([a, fill])
            return a[:T]

        human = fit(xh, zero_tail=False) if problem.n_human else None
        robot = fit(xr, zero_tail=True) if problem.n_robot else None
        return WarmStart(problem.join(human, robot))

    def _solve(self, state: dict[str, Any], horizon: int) -> tuple[Any, Any, bool]:
        from hrc_envs.plan.constraints import (
            ArmHumanConstraint,
            ArmSceneConstraint,
            JointCollisionConstraint,
        )
        from hrc_envs.plan.methods import MethodConfig, run_method
        from hrc_envs.plan.problem import Weights
        from hrc_envs.plan.solver import SolverOptions, solve
        from hrc_envs.plan.tasks import TaskConfig

        clearance = self.clearance
        if self.avoid_clearance is not None and state.get("task") == "avoidance":
            clearance = self.avoid_clearance
        distance = self.handover_distance
        if distance is None:
            distance = 0.5 * float(state.get("handover_distance", 0.1))
        config = TaskConfig(
            horizon=horizon,
            handover_distance=distance,
            robot_radius=self.robot_radius,
            human_bound=self.human_bound,
            **({} if clearance is None else {"clearance": clearance}),
        )
        predictor = self._get_predictor()
        goal = state.get("human_goal") if predictor.takes_goal else None
        target = state.get("human_palm_target")
        if self.avoid_goal == "task" and goal is not None and target is not None:
            if state.get("task") == "avoidance":  # the human's task goal, not its next step's
                target = np.asarray(target, dtype=float)
                goal = np.array([*target, *target[:2], float(np.asarray(goal)[5])])
        if predictor.takes_goal and goal is None:
            raise InvalidInputError(
                "the planning predictor is goal-conditioned but info['task'] has no human_goal"
            )
        task = task_from_state(state, predictor, config, goal=goal)
        task = self._mpc_task(task, state, horizon)
        added: dict[str, list[Any]] = {"robot": [], "joint": []}
        if self.clearance is not None and not any(
            isinstance(c, JointCollisionConstraint) for c in task.constraints["joint"]
        ):
            added["joint"].append(
                JointCollisionConstraint(self.clearance, aggregation=config.aggregation)
            )
        if self.arm_clearance is not None:
            added["robot"].append(
                ArmSceneConstraint(
                    _furniture_sdf(str(state["layout"])),
                    margin=self.arm_clearance,
                    aggregation=config.aggregation,
                )
            )
            added["joint"].append(
                ArmHumanConstraint(margin=self.arm_clearance, aggregation=config.aggregation)
            )
        if any(added.values()):
            from dataclasses import replace

            constraints = dict(task.constraints)
            for role, extra in added.items():
                constraints[role] = (*constraints.get(role, ()), *extra)
            task = replace(task, constraints=constraints)
        first = self._plan is None
        iterations = self.first_max_iter if first and self.first_max_iter else self.max_iter
        options = SolverOptions(max_iter=iterations, max_wall_time=self.time_limit)
        limit = self._scale if self.env_limits else None
        if not self.avoid_arm and task.name == "avoidance":  # the arm stays where it is
            from hrc_envs.kinematics.pepper import PepperKinematics

            base = np.asarray(self._scale if limit is None else limit, dtype=float).copy()
            if limit is None:
                kin = PepperKinematics()
                base = np.array([float(kin.base_speed_limit), float(kin.yaw_rate_limit), *base[2:]])
            base[2:] = 1e-9
            limit = base
        if self.method == "initial":
            # predict, then plan: the human is its uncontrolled prediction, the robot plans its
            # own and the joint constraints around it (warm-started like the co-optimisation)
            problem = task.problem(
                task.select("robot", "joint"),
                optimize_human=False,
                weights=Weights(0.0, CO_OPTIMISATION["ours"][1]),
                robot_previous_control=self._last_control,
                robot_control_limit=limit,
            )
        elif self.method in CO_OPTIMISATION:
            alpha_h, alpha_r = CO_OPTIMISATION[self.method]
            problem = task.problem(
                task.select("human", "robot", "joint"),
                weights=Weights(alpha_h, alpha_r),
                robot_previous_control=self._last_control,
                robot_control_limit=limit,
            )
        else:
            cfg = MethodConfig(solver=options, seed=self.seed)
            return run_method(self.method, task, cfg), None, False
        step = int(state.get("step") or 0)
        warm = self._warm(problem, step)
        result = solve(problem, options, warm=warm, method=self.method)
        return result, problem, warm is not None

    def _mpc_task(self, task: Any, state: dict[str, Any], horizon: int) -> Any:
        """``task`` with the MPC's handover and avoidance goals (``handover="present"``,
        ``goal_progress``); unchanged with the thesis's settings."""
        from dataclasses import replace

        from hrc_envs.plan.constraints import (
            GoalConstraint,
            HandoverConstraint,
            KeepAwayConstraint,
            PresentHandConstraint,
            ReachConstraint,
        )

        constraints = dict(task.constraints)
        last = horizon - 1
        aggregation = task.config.aggregation
        if self.handover == "present" and task.name in ("handover", "pick_handover"):
            present = PresentHandConstraint(
                height=self.present_height,
                ahead=self.present_ahead,
                facing=self.present_facing,
                time=slice(min(self.present_from, last), None),
                aggregation=aggregation,
            )
            joint = [c for c in constraints["joint"] if not isinstance(c, HandoverConstraint)]
            joint.append(present)
            robot = list(constraints["robot"])
            offer = self._offered_palm(state) if task.name == "handover" else None
            if offer is not None:  # the human offers: meet its palm (by meet_from, and stay)
                for when in sorted({min(self.meet_from, last), last}):
                    robot.append(
                        GoalConstraint(
                            "robot", "r_palm", offer, time=when, tolerance=0.03,
                            name="meet_offer",
                        )
                    )  # fmt: skip
            elif task.name == "handover":  # (a pick-handover before its pick: present only)
                when = -1 if self.reach_from is None else slice(min(self.reach_from, last), None)
                joint.append(ReachConstraint(self.reach, time=when, aggregation=aggregation))
            constraints["joint"], constraints["robot"] = tuple(joint), tuple(robot)
        if self.yield_target is not None and task.name == "avoidance":
            target = state.get("human_palm_target")
            if target is not None and not self._reached:
                target = np.asarray(target, dtype=float)
                self._reached = bool(np.linalg.norm(self._human_palm(state) - target) < 0.1)
            if target is not None and not self._reached:
                spot = np.asarray(target, dtype=float)[:2]
                robot = []
                for c in constraints["robot"]:
                    if isinstance(c, GoalConstraint) and c.agent == "robot" and c.link == "base":
                        goal = c.target.numpy()
                        gap = float(np.hypot(*(goal - spot)))
                        if gap < self.yield_target:
                            away = (goal - spot) / gap if gap > 1e-9 else np.array([1.0, 0.0])
                            c = GoalConstraint(
                                "robot", "base", spot + self.yield_target * away, time=c.time,
                                tolerance=c.tolerance, aggregation=c.aggregation, name=c.name,
                            )  # fmt: skip
                    robot.append(c)
                robot.append(KeepAwayConstraint(spot, self.yield_target, aggregation=aggregation))
                constraints["robot"] = tuple(robot)
        if self.goal_progress is not None and task.name == "avoidance":
            robot = []
            for c in constraints["robot"]:
                if isinstance(c, GoalConstraint) and c.agent == "robot" and c.link == "base":
                    start = np.asarray(state["robot_state"], dtype=float)[:2]
                    left = float(np.hypot(*(start - c.target.numpy())))
                    tolerance = max(c.tolerance, left - self.goal_progress)
                    c = GoalConstraint(
                        "robot", "base", c.target, time=c.time, tolerance=tolerance,
                        aggregation=c.aggregation, name=c.name,
                    )  # fmt: skip
                robot.append(c)
            constraints["robot"] = tuple(robot)
        if constraints == dict(task.constraints):
            return task
        return replace(task, constraints=constraints)

    def _human_palm(self, state: dict[str, Any]) -> np.ndarray:
        """The human's right palm ``[3]`` (m) in the last observed frame (FK)."""
        from hrc_envs.kinematics.human import HumanKinematics

        fk = HumanKinematics(np.asarray(state["human_offsets"], dtype=float), validate=False)
        frame = torch.as_tensor(np.asarray(state["human_history"], dtype=float)[-1])
        return fk.palm_positions(frame)[0].numpy()

    def _offered_palm(self, state: dict[str, Any]) -> np.ndarray | None:
        """The human's right palm ``[3]`` when it offers the object to Pepper, else None."""
        if state.get("object_holder") not in (None, "human"):
            return None
        palm = self._human_palm(state)
        robot = np.asarray(state["robot_state"], dtype=float)
        pepper = np.asarray(state["robot_palm"], dtype=float)
        out = float(np.hypot(*(palm[:2] - robot[:2])))
        near = float(np.linalg.norm(palm - pepper)) < self.offer_distance
        return palm if palm[2] >= 0.75 and out < 0.75 and near else None

    def _replan(self, state: dict[str, Any]) -> None:
        """Solve from ``state``; keep the previous plan when the solve fails (never raises)."""
        step = int(state.get("step") or 0)
        horizon = self._plan_horizon(state)
        started = time.perf_counter()
        if self.threads is not None:
            threads = torch.get_num_threads()
            torch.set_num_threads(self.threads)
        try:
            result, problem, warm = self._solve(state, horizon)
        except Exception as error:  # a failed solve must not end the episode
            self.solves.append(
                SolveRecord(
                    step, horizon, "error", False, False, False, 0,
                    time.perf_counter() - started, math.inf, f"{type(error).__name__}: {error}",
                )
            )  # fmt: skip
            return
        finally:
            if self.threads is not None:
                torch.set_num_threads(threads)
        usable = bool(
            np.all(np.isfinite(result.controls_robot))
            and np.all(np.isfinite(result.robot))
            and np.all(np.isfinite(result.human))
            and result.status not in ("failed", "unavailable")
        )
        self.solves.append(
            SolveRecord(
                step, horizon, result.status, bool(result.success), usable, warm,
                int(result.iterations), time.perf_counter() - started,
                float(result.max_violation), str(result.message)[:200],
            )
        )  # fmt: skip
        if not usable:
            return
        self._plan, self._plan_problem, self._plan_step = result, problem, step
        if result.controls_human is not None:
            self._human_dim = self._predictor_controls_dim()
        self._preview = PlanPreview(
            step=step,
            human=np.asarray(result.human, dtype=float).copy(),
            robot=np.asarray(result.robot, dtype=float).copy(),
            human_offsets=np.asarray(state["human_offsets"], dtype=float).copy(),
            dt=float(state.get("dt", DT)),
        )
