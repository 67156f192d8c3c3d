"""The thin base shared by the three task environments (:class:`HRCEnv`).

It owns the episode list, the :class:`~hrc_envs.envs.world.World` per chair layout and participant,
the human controller, the action checks and scaling, the common observation fields, rendering and
the ``info`` dictionary, and composes one task object (:class:`~hrc_envs.envs.tasks.Task`,
``env.task``) that decides the rest: the episode's object, the task's observation fields, the
human's goal and intent, the reward terms, success and failure. A Gymnasium class
(:class:`~hrc_envs.envs.handover.HandoverEnv`, ...) binds the env to its task (see
:mod:`hrc_envs.envs.handover` for the manual of the shared parts). The vector env and the
PettingZoo env drive an :class:`HRCEnv` through its public methods only (:meth:`HRCEnv.check_action`,
:meth:`HRCEnv.next_human_goal`, :meth:`HRCEnv.set_human_goal`, :meth:`HRCEnv.human_heading`,
:attr:`HRCEnv.human_keypoints`, ...).
"""

from __future__ import annotations

import functools
import math
import os
import warnings
from collections import OrderedDict
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces

from hrc_envs.conventions import ACTION_DIM
from hrc_envs.envs.episode_lists import Certificate, certified_episodes
from hrc_envs.envs.humans import (
    HUMAN_CONTROLLERS,
    HumanController,
    OptimizedHuman,
    PredictorSpec,
    check_state,
    make_human,
    resolve_predictor,
)
from hrc_envs.envs.observations import (
    COMMON_FIELDS,
    HUMAN_KEYPOINTS,
    TIME_FIELDS,
    ObsField,
    ObstacleField,
    layout_of,
)
from hrc_envs.envs.rendering import WorldRenderer, has_display, render_modes
from hrc_envs.envs.safety import SafetyReport, SSMParameters
from hrc_envs.envs.tasks.base import CONTACT_SPEED, Task, human_heading
from hrc_envs.envs.world import CONTROL_DT, World, _offsets_key, compiled_scene
from hrc_envs.episodes import SPLITS, Episode
from hrc_envs.errors import (
    HrcEnvsError,
    InvalidInputError,
    UnknownNameError,
    check_number,
    did_you_mean,
)
from hrc_envs.kinematics.human import STATE_DIM
from hrc_envs.kinematics.pepper import ARM_JOINTS
from hrc_envs.predict.base import MotionPredictor
from hrc_envs.scene import HUMAN_PREFIX, LAYOUTS, footprints

__all__ = [
    "ACTION_DIM",
    "ACTION_SCALE",
    "CONTACT_SPEED",
    "DEFAULT_HORIZON",
    "HISTORY_FRAMES",
    "HRCEnv",
]

DEFAULT_HORIZON = 160
"""Default episode length in control steps (8 s: time for Pepper at 0.55 m/s to cross the
kitchen's distances and for the human to walk, reach and hand over; the planner keeps the
thesis's 2 s horizon and re-plans)."""
HISTORY_FRAMES = 20
"""Observed human frames before the first step (1 s)."""
ARM_ACTION_SCALE = 1.5
"""Arm joint velocity (rad/s) per unit of the arm actions: Pepper's actuators allow 7.3-17.4
rad/s, which made a unit of action (and an RL policy's initial exploration noise) thrash the
arm; 1.5 rad/s moves the palm across its 0.35 m reach in about half a second."""
ACTION_SCALE = np.array([0.55, 1.0, *([ARM_ACTION_SCALE] * 5)])
"""What an action of 1 means, per entry ``[7]``: forward speed 0.55 m/s (Pepper's limit), yaw
rate 1 rad/s (its limit), the five arm joint velocities :data:`ARM_ACTION_SCALE` rad/s; the
eighth entry (the hand) is a switch. Every controller converts with this."""
ACTION_TOLERANCE = 1e-6
"""Entries within this of [-1, 1] are clipped silently; entries further out are clipped too
(as MuJoCo's own environments do) and counted in ``info["action_clipped"]``."""
_MAX_WORLDS = 24
"""Worlds (one per chair layout x participant) an env keeps. The default training list has 18
combinations; a world is about 3.8 MiB resident (measured), so 24 keeps every reset of that list
from rebuilding a world (which cost ~15 % of a vector env's step time with 8) for ~70 MiB per env."""


@functools.lru_cache(maxsize=8)
def _footprints(layout: str) -> tuple:
    return footprints(layout)


@functools.lru_cache(maxsize=1)
def _camera_names() -> tuple[str, ...]:
    model = compiled_scene("apart").model
    return tuple(model.camera(i).name for i in range(model.ncam))


def task_setting(name: str, doc: str) -> property:
    """An env property that reads and writes the task's float setting ``name`` (``env.<name>``
    is ``env.task.<name>``)."""

    def get(self: HRCEnv) -> float:
        return getattr(self.task, name)

    def set_(self: HRCEnv, value: float) -> None:
        setattr(self.task, name, float(value))

    return property(get, set_, doc=doc)


class HRCEnv(gym.Env[np.ndarray | dict[str, np.ndarray], np.ndarray]):
    """Base of the HRC task environments (not registered itself; see the task classes' manuals).

    A subclass binds it to a task class: it sets :attr:`TASK_CLASS` (the class attributes
    :attr:`TASK`, :attr:`TASK_FIELDS`, :attr:`REWARD_TERMS`, :attr:`ALLOW_HAND_CONTACT` and the
    observation layout follow from it) and passes an instance, built from its own arguments, as
    the first argument of ``HRCEnv.__init__``.

    Attributes:
        task: the task object (:class:`~hrc_envs.envs.tasks.Task`) this env drives.
        world, episode, episode_index: the current world, episode and its index (None before
            the first reset).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": render_modes(), "render_fps": 20}
    TASK_CLASS: ClassVar[type[Task]]
    """The task this env class drives (:mod:`hrc_envs.envs.tasks`)."""
    TASK: ClassVar[str]
    """The task's name (``TASK_CLASS.NAME``)."""
    TASK_FIELDS: ClassVar[tuple[ObsField, ...]] = ()
    REWARD_TERMS: ClassVar[tuple[str, ...]] = ()
    ALLOW_HAND_CONTACT: ClassVar[bool] = False
    """Whether Pepper's hand touching the human's hands and forearms is allowed (handover
    tasks: the hands meet, and a grasp may brush the giver's forearm)."""
    EPISODE_COUNT: ClassVar[int] = 100
    """Episodes in the default list (``episode_count=None``)."""
    OBS_MODES: ClassVar[tuple[str, ...]] = ("flat", "dict")

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        task = cls.__dict__.get("TASK_CLASS")
        if task is not None:
            cls.TASK = task.NAME
            cls.TASK_FIELDS = task.FIELDS
            cls.REWARD_TERMS = task.REWARD_TERMS
            cls.ALLOW_HAND_CONTACT = task.ALLOW_HAND_CONTACT
        cls.OBSERVATION_FIELDS = (*COMMON_FIELDS, *cls.TASK_FIELDS, *TIME_FIELDS)
        cls.OBSERVATION_LAYOUT = layout_of(cls.OBSERVATION_FIELDS)
        cls.OBSERVATION_SIZE = sum(f.size for f in cls.OBSERVATION_FIELDS)

    OBSERVATION_FIELDS: ClassVar[tuple[ObsField, ...]]
    OBSERVATION_LAYOUT: ClassVar[dict[str, slice]]
    OBSERVATION_SIZE: ClassVar[int]

    def __init__(
        self,
        task: Task,
        /,
        *,
        human: str = "goal",
        layout: str | None = None,
        horizon: int = DEFAULT_HORIZON,
        obs_mode: str = "flat",
        render_mode: str | None = None,
        camera: str = "overview",
        width: int = 640,
        height: int = 480,
        episodes: str = "train",
        episode_count: int | None = None,
        episode_seed: int = 0,
        data_dir: str | os.PathLike[str] | None = None,
        episode_list: Sequence[Episode] | None = None,
        predictor: PredictorSpec = "pretrained",
        forecast_every: int = 0,
        forecast_horizon: int = 40,
        predictor_threads: int | None = 1,
        handover_distance: float = 0.1,
        ssm: SSMParameters | None = None,
        **unknown: Any,
    ) -> None:
        if unknown:
            valid = sorted(self._valid_kwargs())
            names = ", ".join(repr(k) for k in unknown)
            raise InvalidInputError(
                f"{type(self).__name__}: unknown argument(s) {names}; valid: {', '.join(valid)}."
                + did_you_mean(next(iter(unknown)), valid)
            )
        if human not in HUMAN_CONTROLLERS:
            raise UnknownNameError(
                f"unknown human controller {human!r}; valid: {', '.join(HUMAN_CONTROLLERS)}."
                + did_you_mean(human, list(HUMAN_CONTROLLERS))
            )
        if layout is not None and layout not in LAYOUTS:
            raise UnknownNameError(
                f"unknown layout {layout!r}; valid: None (the episode's), {', '.join(LAYOUTS)}."
                + did_you_mean(layout, LAYOUTS)
            )
        if episode_count is None:
            episode_count = self.EPISODE_COUNT
        for name, value, lo in (
            ("horizon", horizon, 1),
            ("episode_count", episode_count, 1),
            ("forecast_every", forecast_every, 0),
            ("forecast_horizon", forecast_horizon, 1),
            ("width", width, 1),
            ("height", height, 1),
        ):
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < lo:
                raise InvalidInputError(f"{name} must be an int >= {lo}, got {value!r}")
        if obs_mode not in self.OBS_MODES:
            raise InvalidInputError(
                f"obs_mode must be one of {', '.join(self.OBS_MODES)}, got {obs_mode!r}"
            )
        if render_mode == "human" and not has_display():
            raise HrcEnvsError(
                "render_mode='human' opens MuJoCo's viewer, which needs a display, and none is set "
                "(DISPLAY / WAYLAND_DISPLAY); use render_mode='rgb_array' to render headless"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InvalidInputError(
                f"render_mode must be None or one of {', '.join(self.metadata['render_modes'])}, "
                f"got {render_mode!r}"
            )
        if camera not in _camera_names():
            raise UnknownNameError(
                f"unknown camera {camera!r}; valid: {', '.join(_camera_names())}."
                + did_you_mean(camera, _camera_names())
            )
        if episode_list is None and episodes not in SPLITS:
            raise UnknownNameError(
                f"unknown episodes split {episodes!r}; valid: {', '.join(SPLITS)}."
                + did_you_mean(episodes, SPLITS)
            )
        if predictor_threads is not None and (
            isinstance(predictor_threads, bool)
            or not isinstance(predictor_threads, int)
            or predictor_threads < 1
        ):
            raise InvalidInputError(
                f"predictor_threads must be None (torch's setting) or an int >= 1, got "
                f"{predictor_threads!r}"
            )
        check_number(handover_distance, "handover_distance", "a positive distance in m")
        if not isinstance(ssm, SSMParameters | None):
            raise InvalidInputError(
                f"ssm must be an SSMParameters or None, got {type(ssm).__name__}"
            )
        task_class = getattr(type(self), "TASK_CLASS", None)
        if task_class is None:
            raise HrcEnvsError(
                "HRCEnv is the shared base; make HandoverEnv, AvoidanceEnv, PickHandoverEnv or a "
                "subclass that sets TASK_CLASS"
            )
        if not isinstance(task, task_class):
            raise InvalidInputError(
                f"{type(self).__name__} drives a {task_class.__name__}, got {type(task).__name__}"
            )
        self.task: Task = task
        self.human_name = human
        self.layout = layout
        self.horizon = int(horizon)
        self.obs_mode = obs_mode
        self.render_mode = render_mode
        self.camera = camera
        self.width, self.height = int(width), int(height)
        self.forecast_every = int(forecast_every)
        self.forecast_horizon = int(forecast_horizon)
        self.handover_distance = float(handover_distance)
        self.ssm = ssm or SSMParameters()
        self.dt = CONTROL_DT
        self._predictor_spec = predictor
        self._predictor: MotionPredictor | None = None

        self.certificate: Certificate | None = None
        """How the episode list was certified (None for an ``episode_list``)."""
        if episode_list is not None:
            self._episodes = self._check_episode_list(episode_list)
            self.episode_source = "episode_list"
        else:
            directory = None if data_dir is None else str(Path(data_dir).resolve())
            try:
                self._episodes, self.certificate = certified_episodes(
                    self.TASK,
                    int(episode_count),
                    int(episode_seed),
                    directory,
                    episodes,
                    max(self.horizon, DEFAULT_HORIZON),  # certified at 8 s at least
                )
            except InvalidInputError as exc:
                raise InvalidInputError(
                    f"{type(self).__name__}: the {episodes!r} episode list could not be made: {exc} "
                    "(arguments episode_count=, episodes=, data_dir= or episode_list=)"
                ) from exc
            self.episode_source = episodes
        self._human: HumanController = make_human(
            human, self._get_predictor, threads=predictor_threads
        )
        if self.forecast_every:
            self._get_predictor(self._human.predictor_kind or "plain")

        self._scale = ACTION_SCALE
        self.action_space = spaces.Box(-1.0, 1.0, (ACTION_DIM,), dtype=np.float32)
        if obs_mode == "flat":
            self.observation_space = spaces.Box(
                -np.inf, np.inf, (self.OBSERVATION_SIZE,), dtype=np.float32
            )
        else:
            self.observation_space = spaces.Dict(
                {
                    f.name: spaces.Box(-np.inf, np.inf, (f.size,), dtype=np.float32)
                    for f in self.OBSERVATION_FIELDS
                }
            )
        self._obs = np.zeros(self.OBSERVATION_SIZE)  # float64 work buffer, returned as float32
        self._views = {name: self._obs[sl] for name, sl in self.OBSERVATION_LAYOUT.items()}
        k = len(HUMAN_KEYPOINTS)
        # the avatar's keypoints (rows :k) and their velocities (rows k:), world frame, and their
        # robot-frame copy inside the observation (the two fields are adjacent)
        self._human_points = np.zeros((2 * k, 3))
        self._keypoints = self._human_points[:k]
        self._keypoint_velocity = self._human_points[k:]
        start = self.OBSERVATION_LAYOUT["human_keypoints"].start
        assert self.OBSERVATION_LAYOUT["human_keypoint_velocities"].start == start + 3 * k
        self._human_points_view = self._obs[start : start + 6 * k].reshape(2 * k, 3)
        self._prefix = self.OBSERVATION_LAYOUT["obstacle"].stop  # robot_xy ... obstacle
        assert self.OBSERVATION_LAYOUT["robot_xy"].start == 0 and self._prefix == 23
        self._rotation = np.eye(3)  # row vectors times this: world -> robot axes
        self._goal_step = -1
        self._goal = np.zeros(6)
        self._worlds: OrderedDict[tuple, World] = OrderedDict()
        self.world: World | None = None
        self.episode: Episode | None = None
        self.episode_index: int | None = None
        self._t = 0
        self._action_clipped = 0
        """Entries of the last action that lay beyond [-1, 1] (``info["action_clipped"]``)."""
        self._renderer = WorldRenderer(self.width, self.height)
        self._goal_override: np.ndarray | None = None
        self._forecast: np.ndarray | None = None
        self._forecast_step = -1

    # ------------------------------------------------------------------ construction helpers

    @classmethod
    def _valid_kwargs(cls) -> list[str]:
        import inspect

        names: set[str] = set()
        for klass in cls.__mro__:
            init = klass.__dict__.get("__init__")
            if init is None:
                continue
            for p in inspect.signature(init).parameters.values():
                if p.kind is p.KEYWORD_ONLY:
                    names.add(p.name)
        return sorted(names)

    def _check_episode_list(self, episode_list: Sequence[Episode]) -> tuple[Episode, ...]:
        episodes = tuple(episode_list)
        if not episodes:
            raise InvalidInputError("episode_list is empty; give at least one Episode")
        for i, ep in enumerate(episodes):
            if not isinstance(ep, Episode):
                raise InvalidInputError(
                    f"episode_list[{i}] is a {type(ep).__name__}, not an hrc_envs.episodes.Episode"
                )
            if ep.task != self.TASK:
                raise InvalidInputError(
                    f"episode_list[{i}] is a {ep.task!r} episode; {type(self).__name__} needs "
                    f"{self.TASK!r} episodes (load_episodes({self.TASK!r}, ...))"
                )
            if ep.history.shape[0] < 2 or ep.history.shape[1] != STATE_DIM:
                raise InvalidInputError(
                    f"episode_list[{i}].history must be [k >= 2, {STATE_DIM}], got {ep.history.shape}"
                )
        for i, ep in enumerate(episodes):
            self.task.check_episode(i, ep)
        return episodes

    def _get_predictor(self, kind: str) -> MotionPredictor:
        if self._predictor is None:
            self._predictor = resolve_predictor(self._predictor_spec, kind)
        return self._predictor

    # ------------------------------------------------------------------ public helpers

    @property
    def episodes(self) -> tuple[Episode, ...]:
        """The episode list this env draws from (``reset(options={"episode": i})`` indexes it)."""
        return self._episodes

    @property
    def human(self) -> HumanController:
        """The human controller (read-only use; see :meth:`set_human_controls`)."""
        return self._human

    @property
    def predictor(self) -> MotionPredictor | None:
        """The human predictor in use (None for a replay human without forecasts)."""
        return self._predictor

    @property
    def rewards(self) -> Any:
        """The task's reward weights (``env.task.rewards``, e.g. a :class:`HandoverRewards`)."""
        return self.task.rewards

    @rewards.setter
    def rewards(self, value: Any) -> None:
        self.task.rewards = value

    @property
    def human_keypoints(self) -> np.ndarray:
        """The avatar's keypoints :data:`~hrc_envs.envs.observations.HUMAN_KEYPOINTS` now,
        ``[6, 3]`` world frame (m; a copy)."""
        return self._keypoints.copy()

    @property
    def human_keypoint_velocities(self) -> np.ndarray:
        """Their velocities ``[6, 3]`` (m/s, finite differences over the last step; a copy)."""
        return self._keypoint_velocity.copy()

    def human_heading(self) -> tuple[float, float]:
        """The avatar's unit heading (x, y) on the floor (its base's local -y axis)."""
        if self.world is None:
            raise HrcEnvsError("call reset() before human_heading()")
        return human_heading(self.world)

    def next_human_goal(self) -> np.ndarray:
        """The goal ``[6]`` (palm target, base target, world, m) the human predictor gets in the
        next step: the one :meth:`set_human_goal` gave, else the human controller's from the
        task's goal (:meth:`~hrc_envs.envs.tasks.Task.human_goal`); computed once per step."""
        if self.world is None:
            raise HrcEnvsError("call reset() before next_human_goal()")
        if self._goal_override is not None:
            return self._goal_override
        if self._goal_step != self._t:
            self._goal = self._human.next_goal(self.task.human_goal())
            self._goal_step = self._t
        return self._goal

    def set_human_goal(self, goal: Any) -> None:
        """Replace the task's human goal ``[6]`` until the next reset (the PettingZoo human
        agent's goal action); None gives it back to the task."""
        self._goal_override = None if goal is None else np.asarray(goal, dtype=float)

    def check_action(self, action: Any) -> np.ndarray:
        """``action`` as a float64 ``[8]`` array clipped to [-1, 1] (see the manual's Action
        Space); the env is not changed.

        Raises:
            InvalidInputError: wrong shape or NaN/inf (an out-of-range finite value is clipped).
        """
        return self._checked_action(action)[0]

    def _checked_action(self, action: Any) -> tuple[np.ndarray, int]:
        """The clipped action and how many of its entries lay beyond [-1, 1] (by more than
        :data:`ACTION_TOLERANCE`)."""
        valid = (
            f"a ({ACTION_DIM},) array in [-1, 1]: forward speed, yaw rate, the five right-arm joint "
            f"velocities ({', '.join(ARM_JOINTS)}), hand (>= 0 closed/hold, < 0 open)"
        )
        try:
            a = np.array(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidInputError(f"action must be {valid}; got {action!r}") from None
        if a.shape != (ACTION_DIM,):
            raise InvalidInputError(f"action must be {valid}; got shape {a.shape}")
        largest = float(np.abs(a).max())
        clipped = 0
        if not largest <= 1.0:  # NaN compares False
            if not math.isfinite(largest):
                bad = np.flatnonzero(~np.isfinite(a)).tolist()
                raise InvalidInputError(f"action has NaN/inf at index {bad}; it must be {valid}")
            clipped = int(np.count_nonzero(np.abs(a) > 1.0 + ACTION_TOLERANCE))
            np.clip(a, -1.0, 1.0, out=a)
        return a, clipped

    def set_human_controls(self, controls: Any) -> None:
        """Give the ``optimized`` human its controls ``u [k, C]`` for the next k steps.

        The planner's hook (see ``info["task"]["human_controls_dim"]``): each step consumes one
        row; zeros when they run out; a new call replaces the rest of the queue.

        Raises:
            InvalidInputError: the human is not ``optimized``, or bad shape / NaN.
        """
        if not isinstance(self._human, OptimizedHuman):
            raise InvalidInputError(
                f"set_human_controls needs human='optimized'; this env's human is "
                f"{self.human_name!r}"
            )
        self._human.set_controls(controls)

    def human_forecast(self, horizon: int | None = None) -> np.ndarray:
        """The predictor's forecast ``[horizon, 66]`` of the human from the observed history now.

        Uses the env's predictor (goal-conditioned: with the current task goal; ``optimized``:
        with the queued controls). Costs one rollout (a few ms).
        """
        if self.episode is None:
            raise HrcEnvsError("call reset() before human_forecast()")
        horizon = self.forecast_horizon if horizon is None else int(horizon)
        model = self._get_predictor(self._human.predictor_kind or "plain")
        dtype = next(iter(model.parameters()), torch.zeros((), dtype=torch.float64)).dtype
        history = torch.as_tensor(self._history_window(), dtype=dtype)[None]
        goal = None
        if model.takes_goal:
            goal = torch.as_tensor(self.next_human_goal(), dtype=dtype)[None]
        controls = None
        if isinstance(self._human, OptimizedHuman):
            pending = self._human.pending_controls()[:horizon]
            if len(pending):
                full = np.zeros((horizon, self._human.controls_dim or 0))
                full[: len(pending)] = pending
                controls = torch.as_tensor(full, dtype=dtype)[None]
        with self._human.context:
            out = model.rollout(history, horizon, controls=controls, goal=goal)
        return out[0].double().numpy()

    # ------------------------------------------------------------------ gym API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray | dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode: ``options={"episode": i}`` replays episode ``i`` of :attr:`episodes`;
        otherwise one is drawn from ``self.np_random``."""
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = [k for k in options if k != "episode"]
        if unknown:
            warnings.warn(
                f"{type(self).__name__}.reset ignores unknown option(s) {unknown}; valid: 'episode'",
                stacklevel=2,
            )
        if options.get("episode") is not None:
            index = options["episode"]
            if isinstance(index, bool) or not isinstance(index, int | np.integer):
                raise InvalidInputError(f"options['episode'] must be an int, got {index!r}")
            if not 0 <= int(index) < len(self._episodes):
                raise InvalidInputError(
                    f"options['episode'] = {index} is out of range; valid: 0 .. "
                    f"{len(self._episodes) - 1} ({len(self._episodes)} {self.TASK} episodes)"
                )
            index = int(index)
        else:
            index = int(self.np_random.integers(len(self._episodes)))
        episode = self._episodes[index]
        self.episode, self.episode_index = episode, index
        world = self._world_for(episode)
        self.world = world
        self._t = 0
        self._action_clipped = 0
        self._goal_step = -1
        self._goal_override = None
        obj, holder, position, picks = self.task.object_setup(episode)
        history = np.asarray(episode.history, dtype=float)
        capacity = len(history) + max(self.horizon, 1) + 1
        self._history = np.empty((capacity, STATE_DIM))
        self._history[: len(history)] = history
        self._history_len = len(history)
        world.reset(
            episode.robot_start,
            history[-1],
            obj=obj,
            holder=holder,
            object_position=position,
            human_picks=picks,
            anchored=picks,
            human_velocity=(history[-1] - history[-2]) / self.dt,
        )
        self._keypoints[:] = world.data.site_xpos[self._keypoint_sites]
        previous = world.site_positions_for(history[-2], self._keypoint_sites)
        self._keypoint_velocity[:] = (self._keypoints - previous) / self.dt
        self._human.reset(episode, self.horizon)
        self.task.reset(world, episode)
        self._human.bind(world, self.task.human_intent, episode, self._obstacles)
        self._forecast, self._forecast_step = None, -1
        if self.render_mode == "human":
            self._renderer.show(world.model, world.data)
        obs = self._observation()
        info = self._info({}, False, None, world.safety)
        return obs, info

    def step(
        self, action: Any
    ) -> tuple[np.ndarray | dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """One 0.05 s control step; see the task's manual for the action, rewards and ends."""
        if self.world is None or self.episode is None:
            raise HrcEnvsError(f"{type(self).__name__}: call reset() before step()")
        a, self._action_clipped = self._checked_action(action)
        world = self.world
        goal = self.next_human_goal()
        frame = check_state(self._human.step(goal), f"the {self.human_name!r} human")
        world.set_human(frame)
        report = world.step(a[:7] * self._scale, hand_closed=bool(a[7] >= 0.0))
        self._t += 1
        self._push_history(frame)
        np.subtract(
            world.data.site_xpos[self._keypoint_sites], self._keypoints, out=self._keypoint_velocity
        )
        self._keypoint_velocity /= self.dt
        self._keypoints[:] = world.data.site_xpos[self._keypoint_sites]
        terms, success, failure = self.task.evaluate(report, a, self.horizon - self._t)
        reward = float(sum(terms.values()))
        terminated = bool(success or failure is not None)
        truncated = bool(not terminated and self._t >= self.horizon)
        if truncated and not success:
            failure = "timeout"
        obs = self._observation()
        info = self._info(terms, success, failure, report)
        if self.render_mode == "human":
            self._renderer.show(world.model, world.data)
        return obs, reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """``rgb_array``: an RGB frame ``[height, width, 3]`` uint8 from :attr:`camera`;
        ``human``: refreshes MuJoCo's viewer; None without a render mode."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode (pass render_mode='rgb_array')")
            return None
        if self.world is None:
            raise HrcEnvsError("call reset() before render()")
        if self.render_mode == "human":
            self._renderer.show(self.world.model, self.world.data)
            return None
        return self.render_camera(self.camera)

    def render_camera(self, camera: str, ghosts: Any = None) -> np.ndarray:
        """An RGB frame ``[height, width, 3]`` uint8 from any named camera of the scene, with
        optional translucent :class:`~hrc_envs.envs.rendering.Ghosts` (e.g. a controller's plan)."""
        if self.world is None:
            raise HrcEnvsError("call reset() before render_camera()")
        if camera not in _camera_names():
            raise UnknownNameError(
                f"unknown camera {camera!r}; valid: {', '.join(_camera_names())}."
                + did_you_mean(camera, _camera_names())
            )
        return self._renderer.rgb(self.world.model, self.world.data, camera, ghosts=ghosts)

    def close(self) -> None:
        """Release the renderer and the viewer."""
        self._renderer.close()

    # ------------------------------------------------------------------ internals

    def _world_for(self, episode: Episode) -> World:
        layout = self.layout or episode.layout
        key = (layout, _offsets_key(episode.offsets))
        world = self._worlds.get(key)
        if world is None:
            world = World(
                layout, episode.offsets, ssm=self.ssm, handover_distance=self.handover_distance
            )
            self._worlds[key] = world
            while len(self._worlds) > _MAX_WORLDS:
                self._worlds.popitem(last=False)
        else:
            self._worlds.move_to_end(key)
        self._keypoint_sites = np.array(
            [world.model.site(HUMAN_PREFIX + n).id for n in HUMAN_KEYPOINTS], dtype=np.int64
        )
        self._obstacles = ObstacleField(_footprints(layout))
        return world

    def _push_history(self, frame: np.ndarray) -> None:
        if self._history_len == len(self._history):
            self._history = np.concatenate([self._history, np.empty_like(self._history)])
        self._history[self._history_len] = frame
        self._history_len += 1

    def _history_window(self) -> np.ndarray:
        """The last :data:`HISTORY_FRAMES` human states ``[20, 66]`` (a copy)."""
        n = self._history_len
        return self._history[max(0, n - HISTORY_FRAMES) : n].copy()

    @property
    def time_left(self) -> float:
        """Fraction of the horizon left (1 at reset, 0 at the horizon and after)."""
        return max(0.0, 1.0 - self._t / self.horizon)

    def _observation(self) -> np.ndarray | dict[str, np.ndarray]:
        assert self.world is not None
        world, views = self.world, self._views
        # plain floats and one write per block: these vectors are too short for numpy to pay
        state = world.robot_state().tolist()
        x, y, yaw = state[0], state[1], state[2]
        c, s = math.cos(yaw), math.sin(yaw)
        px, py, pz = world.data.site_xpos[world.robot_palm_site].tolist()
        px, py = px - x, py - y
        dist, dx, dy = self._obstacles(x, y)
        self._obs[: self._prefix] = [
            x, y, c, s, *state[3:],  # robot_xy, robot_heading, robot_arm
            *world.robot_velocity().tolist(),  # robot_velocity, robot_arm_velocity
            c * px + s * py, -s * px + c * py, pz,  # robot_palm
            dist, c * dx + s * dy, -s * dx + c * dy,  # obstacle
        ]  # fmt: skip
        rotation = self._rotation
        rotation[0, 0] = rotation[1, 1] = c
        rotation[0, 1], rotation[1, 0] = -s, s
        points = self._human_points_view  # keypoints and velocities turned into robot axes,
        np.matmul(self._human_points, rotation, out=points)
        points[: len(HUMAN_KEYPOINTS), :2] -= (c * x + s * y, -s * x + c * y)  # then moved
        hx, hy = human_heading(world)
        views["human_heading"][:] = (c * hx + s * hy, -s * hx + c * hy)
        self.task.observe(views, x, y, c, s)
        views["time_left"][0] = self.time_left
        if self.obs_mode == "dict":
            return {name: view.astype(np.float32) for name, view in views.items()}
        return self._obs.astype(np.float32)

    def _info(
        self,
        terms: dict[str, float],
        success: bool,
        failure: str | None,
        report: SafetyReport | None,
    ) -> dict[str, Any]:
        assert self.world is not None and self.episode is not None
        info: dict[str, Any] = {
            f"reward_{name}": float(terms.get(name, 0.0)) for name in self.REWARD_TERMS
        }
        info["is_success"] = bool(success)
        info["action_clipped"] = self._action_clipped
        info["failure"] = failure
        info["failure_contacts"] = self.task.failure_contacts(failure, report)
        info["contact_by"] = None if report is None else self.task.contact_by(report)
        info["safety"] = report
        info["object_holder"] = self.world.holder
        info.update(self.task.metrics())
        info["task"] = self._task_state()
        t = self._t
        # fixed shape [forecast_horizon, 66] (vector envs stack infos): past the recording's
        # end the last recorded frame repeats; the recorded rows are the first ``_length``
        future = self.episode.future[t : t + self.forecast_horizon]
        info["human_future_true_length"] = int(future.shape[0])
        padded = np.empty((self.forecast_horizon, future.shape[1]), dtype=future.dtype)
        padded[: len(future)] = future
        padded[len(future) :] = self.episode.future[-1]
        info["human_future_true"] = padded
        if self.forecast_every and (
            self._forecast is None or t - self._forecast_step >= self.forecast_every
        ):
            self._forecast, self._forecast_step = self.human_forecast(), t
        if self._forecast is not None:
            info["human_forecast"] = self._forecast.copy()
            info["human_forecast_step"] = self._forecast_step
        return info

    def _task_state(self) -> dict[str, Any]:
        """The structured state a planner needs (copies, no env internals)."""
        assert self.world is not None and self.episode is not None
        world, ep = self.world, self.episode
        return {
            "task": self.TASK,
            "episode": self.episode_index,
            "step": self._t,
            "dt": self.dt,
            "horizon": self.horizon,
            "time_left": self.time_left,
            "layout": world.layout,
            "footprints": _footprints(world.layout),
            "human_history": self._history_window(),
            "human_offsets": np.array(world.offsets),
            "human_controller": self.human_name,
            "human_controls_dim": self._human.controls_dim,
            "human_goal": np.array(self.next_human_goal()),
            "robot_state": world.robot_state(),
            "robot_velocity": world.robot_velocity(),
            "robot_palm": world.robot_palm(),
            "robot_goal": None if ep.robot_goal is None else np.array(ep.robot_goal),
            "human_palm_target": None if ep.human_goal is None else np.array(ep.human_goal),
            "handover_distance": self.handover_distance,
            "object": world.object,
            "object_holder": world.holder,
            **self.task.planner_state(),
        }
