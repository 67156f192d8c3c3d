"""The multi-agent face: a PettingZoo ``ParallelEnv`` with a ``robot`` and a ``human`` agent.

The human agent acts through the predictor (thesis chapter 6): with ``human_action="controls"``
its action is the controllable predictor's controls ``u^H`` (the ``optimized`` human), with
``human_action="goal"`` a low-dimensional goal for the goal-conditioned predictor (the ``goal``
human, whose goal then comes from the agent instead of the task). The robot agent acts as in the
Gymnasium task. The reward is cooperative: the task reward (the Gymnasium reward without its
robot-effort term) minus each agent's own effort, ``alpha^R |a^R|^2`` for the robot (the task's
``control`` weight) and ``alpha^H |a^H|^2`` for the human (``human_effort``).

The PettingZoo env is a shell over the task's Gymnasium env (``HRCParallelEnv.env``), and through
it over the same task object (``env.task``, :mod:`hrc_envs.envs.tasks`) as the Gymnasium and the
vector env: it uses only their public methods (``check_action``, ``set_human_goal``,
``next_human_goal``, ``human_heading``, ``human_keypoints``, ``task.human_goal()``), so the robot's
transitions are the Gymnasium env's.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from hrc_envs.envs.avoidance import AvoidanceEnv
from hrc_envs.envs.base import HRCEnv
from hrc_envs.envs.handover import HandoverEnv
from hrc_envs.envs.humans import OptimizedHuman
from hrc_envs.envs.observations import HUMAN_KEYPOINTS, ObsField, layout_of, to_frame, turn
from hrc_envs.envs.pick_handover import PickHandoverEnv
from hrc_envs.envs.rendering import render_modes
from hrc_envs.errors import InvalidInputError, UnknownNameError, check_number
from hrc_envs.kinematics.human import STATE_DIM

__all__ = [
    "HUMAN_ACTIONS",
    "HUMAN_OBSERVATION_FIELDS",
    "HUMAN_OBSERVATION_LAYOUT",
    "STATE_FIELDS",
    "STATE_LAYOUT",
    "TASK_ENVS",
    "HRCParallelEnv",
    "aec_env",
    "parallel_env",
]

TASK_ENVS: dict[str, type[HRCEnv]] = {
    "handover": HandoverEnv,
    "avoidance": AvoidanceEnv,
    "pick_handover": PickHandoverEnv,
}
"""Task name -> Gymnasium environment class."""

HUMAN_ACTIONS: tuple[str, ...] = ("controls", "goal")
"""What the human agent's action is."""

HUMAN_OBSERVATION_FIELDS: tuple[ObsField, ...] = (
    ObsField(
        "human_keypoints",
        3 * len(HUMAN_KEYPOINTS),
        "own base, head, right/left palm, right/left elbow, human frame (m), [6, 3]",
    ),
    ObsField("human_keypoint_velocities", 3 * len(HUMAN_KEYPOINTS), "their velocities (m/s)"),
    ObsField("robot_xy", 2, "Pepper's base, human frame (m)"),
    ObsField("robot_heading", 2, "cos, sin of Pepper's yaw relative to the human's heading"),
    ObsField("robot_palm", 3, "Pepper's right palm, human frame (m)"),
    ObsField("robot_velocity", 3, "Pepper's forward, lateral speed (m/s), yaw rate (rad/s)"),
    ObsField(
        "task_goal", 6, "the task's palm target and base target for the human, human frame (m)"
    ),
    ObsField("holding", 2, "1 if the human / Pepper holds the object, else 0"),
    ObsField("time_left", 1, "fraction of the horizon left"),
)
"""The human agent's observation (human frame: origin under its base, x along its heading, y to
its left, z up)."""
HUMAN_OBSERVATION_LAYOUT = layout_of(HUMAN_OBSERVATION_FIELDS)

STATE_FIELDS: tuple[ObsField, ...] = (
    ObsField("robot_state", 8, "Pepper's base x, y (m), yaw (rad), five arm joints (rad), world"),
    ObsField("robot_velocity", 8, "forward, lateral speed (m/s), yaw rate (rad/s), arm (rad/s)"),
    ObsField("human_state", STATE_DIM, "the avatar's MoGaze state (m, rad), world"),
    ObsField("human_goal", 6, "the goal the human predictor gets: palm and base targets (m)"),
    ObsField("robot_goal", 2, "Pepper's base goal (m; zeros when the task has none)"),
    ObsField("holding", 2, "1 if the human / Pepper holds the object, else 0"),
    ObsField("time_left", 1, "fraction of the horizon left"),
)
"""The global state for centralised critics (:meth:`HRCParallelEnv.state`), world frame."""
STATE_LAYOUT = layout_of(STATE_FIELDS)


class HRCParallelEnv(ParallelEnv):
    """Robot and human as two cooperating agents of one HRC task (PettingZoo ``ParallelEnv``).

    Args:
        task: ``handover``, ``avoidance`` or ``pick_handover``.
        human_action: ``"controls"``: the human's action ``Box(-1, 1, (C,))`` times
            ``human_control_scale`` is the controllable predictor's control for this step (C = its
            ``controls_dim``; for PVRED's default ``fd_input`` placement the first coordinates are
            the base position, in m per frame). ``"goal"``: the action ``Box(-1, 1, (5,))`` is a
            goal in the human's frame: palm target (forward, left) x ``goal_reach`` m from the
            base, palm height 1.0 + 0.5 a[2] m, base target (forward, left) x ``goal_reach`` m.
        human_effort: alpha^H, the weight of the human's effort ``|a^H|^2`` (normalised action).
        human_control_scale: control per unit action (``controls`` mode).
        goal_reach: goal offset per unit action, m (``goal`` mode).
        **kwargs: the task environment's arguments (``predictor``, ``horizon``, ``episodes``,
            ``episode_list``, ``render_mode``, ...), except ``human`` (the human is an agent).

    Agents ``robot`` and ``human`` act every step; both get the same ``terminations`` and
    ``truncations`` and leave together. Rewards: ``task - alpha^R |a^R|^2`` and
    ``task - alpha^H |a^H|^2`` (``infos[agent]["reward_effort"]``). Observations: the robot's is
    the Gymnasium task's flat observation, the human's :data:`HUMAN_OBSERVATION_FIELDS`;
    :meth:`state` is :data:`STATE_FIELDS`.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "name": "hrc_v0",
        "render_modes": render_modes(),
        "render_fps": 20,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        task: str = "handover",
        human_action: str = "controls",
        *,
        human_effort: float = 0.01,
        human_control_scale: float = 0.05,
        goal_reach: float = 1.0,
        **kwargs: Any,
    ) -> None:
        if task not in TASK_ENVS:
            raise UnknownNameError(f"unknown task {task!r}; valid: {', '.join(TASK_ENVS)}")
        if human_action not in HUMAN_ACTIONS:
            raise InvalidInputError(
                f"human_action must be one of {', '.join(HUMAN_ACTIONS)}, got {human_action!r}"
            )
        if "human" in kwargs:
            raise InvalidInputError(
                "the PettingZoo env has no 'human' argument: the human is an agent; choose "
                "human_action='controls' (optimized human) or 'goal' (goal-conditioned human)"
            )
        if "obs_mode" in kwargs and kwargs["obs_mode"] != "flat":
            raise InvalidInputError("the PettingZoo env observes flat vectors (obs_mode='flat')")
        for name, value in (
            ("human_effort", human_effort),
            ("human_control_scale", human_control_scale),
            ("goal_reach", goal_reach),
        ):
            check_number(value, name, "a finite number >= 0", at_least=True)
        human = "optimized" if human_action == "controls" else "blind"
        self.env: HRCEnv = TASK_ENVS[task](human=human, **kwargs)
        self.task = task
        self.human_action = human_action
        self.human_effort = float(human_effort)
        self.human_control_scale = float(human_control_scale)
        self.goal_reach = float(goal_reach)
        self.metadata = {**type(self).metadata, "name": f"hrc_{task}_v0"}
        self.render_mode = self.env.render_mode
        self.possible_agents = ["robot", "human"]
        self.agents: list[str] = []
        if human_action == "controls":
            assert isinstance(self.env.human, OptimizedHuman)
            dim = self.env.human.controls_dim or 0
        else:
            dim = 5
        size = sum(f.size for f in HUMAN_OBSERVATION_FIELDS)
        self._observation_spaces = {
            "robot": self.env.observation_space,
            "human": spaces.Box(-np.inf, np.inf, (size,), dtype=np.float32),
        }
        self._action_spaces = {
            "robot": self.env.action_space,
            "human": spaces.Box(-1.0, 1.0, (dim,), dtype=np.float32),
        }
        self.state_space = spaces.Box(
            -np.inf, np.inf, (sum(f.size for f in STATE_FIELDS),), dtype=np.float32
        )
        self._human_obs = np.zeros(size, dtype=np.float32)
        self._state = np.zeros(self.state_space.shape, dtype=np.float32)

    # ------------------------------------------------------------------ spaces

    def observation_space(self, agent: str) -> spaces.Space:
        """The observation space of ``agent`` (the same object on every call)."""
        return self._observation_spaces[self._check_agent(agent)]

    def action_space(self, agent: str) -> spaces.Space:
        """The action space of ``agent`` (the same object on every call)."""
        return self._action_spaces[self._check_agent(agent)]

    def _check_agent(self, agent: str) -> str:
        if agent not in self._action_spaces:
            raise UnknownNameError(f"unknown agent {agent!r}; agents: robot, human")
        return agent

    # ------------------------------------------------------------------ API

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Reset both agents; ``options={"episode": i}`` replays episode ``i``."""
        obs, info = self.env.reset(seed=seed, options=options)
        self.agents = list(self.possible_agents)
        return (
            {"robot": obs, "human": self._human_observation()},  # type: ignore[dict-item]
            {"robot": info, "human": dict(info, reward_effort=0.0)},
        )

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[
        dict[str, np.ndarray],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """Step both agents with ``actions = {"robot": a^R, "human": a^H}``."""
        if not self.agents:
            raise InvalidInputError("the episode is over (no agents left); call reset()")
        missing = [a for a in self.agents if a not in actions]
        extra = [a for a in actions if a not in self.possible_agents]
        if missing or extra:
            raise InvalidInputError(
                f"actions must have one entry per live agent {self.agents}; missing {missing}, "
                f"unknown {extra}"
            )
        u = self._check_human_action(actions["human"])
        self.env.check_action(actions["robot"])  # both checked before anything changes
        if self.human_action == "controls":
            assert isinstance(self.env.human, OptimizedHuman)
            self.env.human.set_controls(u[None] * self.human_control_scale)
        else:
            self.env.set_human_goal(self._goal_from_action(u))
        obs, reward, terminated, truncated, info = self.env.step(actions["robot"])
        effort = -self.human_effort * float(u @ u)
        task_reward = reward - info["reward_control"]
        rewards = {"robot": float(reward), "human": float(task_reward + effort)}
        done = terminated or truncated
        terminations = dict.fromkeys(self.possible_agents, bool(terminated))
        truncations = dict.fromkeys(self.possible_agents, bool(truncated))
        infos = {"robot": info, "human": dict(info, reward_effort=effort)}
        observations = {"robot": obs, "human": self._human_observation()}
        if done:
            self.agents = []
        return observations, rewards, terminations, truncations, infos  # type: ignore[return-value]

    def state(self) -> np.ndarray:
        """The global state ``[93]`` (:data:`STATE_FIELDS`, world frame)."""
        env, world = self.env, self.env.world
        if world is None:
            raise InvalidInputError("call reset() before state()")
        out, lay = self._state, STATE_LAYOUT
        out[lay["robot_state"]] = world.robot_state()
        out[lay["robot_velocity"]] = world.robot_velocity()
        out[lay["human_state"]] = world.human_state()
        out[lay["human_goal"]] = env.next_human_goal()
        goal = env.episode.robot_goal if env.episode is not None else None
        out[lay["robot_goal"]] = (0.0, 0.0) if goal is None else goal
        out[lay["holding"]] = (world.holder == "human", world.holder == "robot")
        out[lay["time_left"]] = env.time_left
        return out.copy()

    def render(self) -> np.ndarray | None:
        """As the task environment's :meth:`~hrc_envs.envs.base.HRCEnv.render`."""
        return self.env.render()

    def close(self) -> None:
        """Release renderer and viewer."""
        self.env.close()

    # ------------------------------------------------------------------ internals

    def _check_human_action(self, action: Any) -> np.ndarray:
        space = self._action_spaces["human"]
        try:
            u = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidInputError(f"the human's action must be a {space.shape} array") from None
        if u.shape != space.shape:
            raise InvalidInputError(
                f"the human's action must have shape {space.shape} (in [-1, 1]), got {u.shape}"
            )
        if not np.all(np.isfinite(u)):
            raise InvalidInputError("the human's action has NaN/inf values")
        return np.clip(u, -1.0, 1.0)  # out of range: clipped, as the robot's action

    def _human_frame(self) -> tuple[np.ndarray, float, float, np.ndarray]:
        world = self.env.world
        assert world is not None
        base = world.data.xpos[world.human_base_body]
        heading = self.env.human_heading()
        return base[:2].copy(), float(heading[0]), float(heading[1]), base

    def _goal_from_action(self, u: np.ndarray) -> np.ndarray:
        origin, c, s, base = self._human_frame()
        forward, left = np.array([c, s]), np.array([-s, c])
        goal = np.empty(6)
        goal[0:2] = origin + self.goal_reach * (u[0] * forward + u[1] * left)
        goal[2] = 1.0 + 0.5 * u[2]
        goal[3:5] = origin + self.goal_reach * (u[3] * forward + u[4] * left)
        goal[5] = base[2]
        return goal

    def _human_observation(self) -> np.ndarray:
        env, world = self.env, self.env.world
        assert world is not None
        origin, c, s, _ = self._human_frame()
        out, lay = self._human_obs, HUMAN_OBSERVATION_LAYOUT
        out[lay["human_keypoints"]] = to_frame(env.human_keypoints, origin, c, s).ravel()
        out[lay["human_keypoint_velocities"]] = turn(env.human_keypoint_velocities, c, s).ravel()
        robot = world.robot_state()
        local = to_frame(np.array([robot[0], robot[1], 0.0]), origin, c, s)
        out[lay["robot_xy"]] = local[:2]
        rc, rs = math.cos(robot[2]), math.sin(robot[2])
        out[lay["robot_heading"]] = (c * rc + s * rs, c * rs - s * rc)
        out[lay["robot_palm"]] = to_frame(world.robot_palm(), origin, c, s)
        out[lay["robot_velocity"]] = world.robot_velocity()[:3]
        goal = env.task.human_goal().reshape(2, 3)
        out[lay["task_goal"]] = to_frame(goal, origin, c, s).ravel()
        out[lay["holding"]] = (world.holder == "human", world.holder == "robot")
        out[lay["time_left"]] = env.time_left
        return out.copy()


def parallel_env(
    task: str = "handover", human_action: str = "controls", **kwargs: Any
) -> HRCParallelEnv:
    """A :class:`HRCParallelEnv` for ``task`` (``hrc_envs.parallel_env``)."""
    return HRCParallelEnv(task, human_action, **kwargs)


def aec_env(task: str = "handover", human_action: str = "controls", **kwargs: Any) -> AECEnv:
    """The AEC view of :func:`parallel_env`, through PettingZoo's ``parallel_to_aec``."""
    return parallel_to_aec(parallel_env(task, human_action, **kwargs))
