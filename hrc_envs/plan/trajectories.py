"""The shot trajectories of both agents and the features the constraints read from them.

:class:`Trajectories` holds the human states ``[..., T, 66]`` and the robot states ``[..., T, 8]``
(step ``t`` is the state at time ``(t + 1)·dt``: the initial states are not repeated) and computes,
on first use and once, what the constraints need: the human's joint positions and palms (FK), its
heading, the robot's frames (Pepper FK) and heading. :meth:`Trajectories.with_robot` pairs the
same human, and its computed features, with another robot trajectory. Leading batch dimensions are
allowed, so the sampling baseline scores 100 candidate futures with the same constraint code.
"""

from __future__ import annotations

from typing import Literal

from torch import Tensor

from hrc_envs.conventions import DT, HUMAN_STATE_DIM, ROBOT_STATE_DIM
from hrc_envs.errors import InvalidInputError, UnknownNameError
from hrc_envs.kinematics.human import JOINT_NAMES, PALM_NAMES, HumanKinematics
from hrc_envs.kinematics.pepper import PepperKinematics
from hrc_envs.kinematics.rotations import euler_xyz_to_matrix

__all__ = ["AGENTS", "Agent", "Trajectories", "human_heading", "link_names"]

Agent = Literal["human", "robot"]
AGENTS: tuple[Agent, Agent] = ("human", "robot")


def human_heading(states: Tensor) -> Tensor:
    """Unit heading ``[..., 2]`` of the human base on the floor (its local -y axis), from ``[..., 66]``."""
    rot = euler_xyz_to_matrix(states[..., 3:6])
    forward = -rot[..., :2, 1]
    return forward / forward.norm(dim=-1, keepdim=True).clamp_min(1e-9)


def link_names(agent: Agent, robot_kinematics: PepperKinematics | None = None) -> tuple[str, ...]:
    """Names :meth:`Trajectories.link` accepts for ``agent``."""
    if agent == "human":
        return ("base", *JOINT_NAMES[1:], *PALM_NAMES)
    if agent == "robot":
        kin = robot_kinematics or PepperKinematics()
        return ("base", *(n for n in kin.frame_names if n != "base"))
    raise UnknownNameError(f"unknown agent {agent!r}; valid: human, robot")


class Trajectories:
    """Human and robot trajectories with lazily computed, cached features.

    Args:
        human: ``[..., T, 66]`` MoGaze states (m, rad).
        robot: ``[..., T, 8]`` Pepper states (x m, y m, yaw rad, 5 arm joints rad).
        human_kinematics: FK of this participant (segment offsets).
        robot_kinematics: Pepper FK.
        dt: step length (s).
    """

    def __init__(
        self,
        human: Tensor,
        robot: Tensor,
        human_kinematics: HumanKinematics,
        robot_kinematics: PepperKinematics,
        dt: float = DT,
    ) -> None:
        if (
            human.shape[-1] != HUMAN_STATE_DIM
            or robot.shape[-1] != ROBOT_STATE_DIM
            or human.shape[-2] != robot.shape[-2]
        ):
            raise InvalidInputError(
                f"expected human [..., T, 66] and robot [..., T, 8] with the same T, got "
                f"{tuple(human.shape)} and {tuple(robot.shape)}"
            )
        self.human = human
        self.robot = robot
        self.human_kinematics = human_kinematics
        self.robot_kinematics = robot_kinematics
        self.dt = dt
        self._human_cache: dict[object, Tensor] = {}  # features of the human states
        self._robot_cache: dict[object, Tensor] = {}  # features of the robot states

    @property
    def steps(self) -> int:
        """Number of time steps T."""
        return int(self.human.shape[-2])

    def with_robot(self, robot: Tensor) -> Trajectories:
        """The same human, sharing the features already (and later) computed from it, with
        another robot trajectory: for a solve that keeps the human fixed, the human's FK runs
        once, not once per iterate."""
        out = Trajectories(self.human, robot, self.human_kinematics, self.robot_kinematics, self.dt)
        out._human_cache = self._human_cache
        return out

    def robot_frames_computed(self) -> tuple[str, ...]:
        """The Pepper frames computed (or provided) so far, in the order first asked for."""
        return tuple(k[1] for k in self._robot_cache if isinstance(k, tuple) and k[0] == "frame")

    def provide_robot_frames(self, names: tuple[str, ...], positions: Tensor) -> None:
        """Use ``positions [..., T, F, 3]`` as the world positions of the Pepper frames ``names``
        (computed elsewhere, e.g. by :meth:`PepperKinematics.frames_linearized` for a leaf the
        evaluator pulls back by hand) instead of running the FK here."""
        if positions.shape[-2:] != (len(names), 3) or positions.shape[-3] != self.steps:
            raise InvalidInputError(
                f"positions must have shape [..., {self.steps}, {len(names)}, 3] for {names}, "
                f"got {tuple(positions.shape)}"
            )
        for i, name in enumerate(names):
            self._robot_cache["frame", name] = positions[..., i, :]

    @staticmethod
    def _cached(cache: dict[object, Tensor], key: object, make) -> Tensor:  # type: ignore[no-untyped-def]
        if key not in cache:
            cache[key] = make()
        return cache[key]

    # ------------------------------------------------------------------ human

    def human_positions(self) -> Tensor:
        """``[..., T, 21, 3]`` human joint positions (m)."""
        return self._fk()[0]

    def _fk(self) -> tuple[Tensor, Tensor]:
        cache = self._human_cache
        if "fk" not in cache:
            fk = self.human_kinematics.forward(self.human)
            cache["fk"] = fk.positions
            cache["fk_rot"] = fk.rotations
        return cache["fk"], cache["fk_rot"]

    def human_palms(self) -> Tensor:
        """``[..., T, 2, 3]`` human palm positions (m), right then left."""
        return self._cached(
            self._human_cache, "palms", lambda: self.human_kinematics.palms(*self._fk())
        )

    def human_heading(self) -> Tensor:
        """``[..., T, 2]`` unit heading of the human base on the floor."""
        return self._cached(self._human_cache, "heading", lambda: human_heading(self.human))

    def human_base_xy(self) -> Tensor:
        """``[..., T, 2]`` human base position on the floor (m)."""
        return self.human[..., :2]

    # ------------------------------------------------------------------ robot

    def robot_base_xy(self) -> Tensor:
        """``[..., T, 2]`` Pepper base position (m)."""
        return self.robot[..., :2]

    def robot_heading(self) -> Tensor:
        """``[..., T, 2]`` unit heading (cos yaw, sin yaw) of Pepper's base."""
        return self._cached(
            self._robot_cache, "heading", lambda: PepperKinematics.facing(self.robot[..., :3])
        )

    def robot_frame(self, name: str) -> Tensor:
        """``[..., T, 3]`` world position (m) of a Pepper frame (FK, cached per name)."""
        return self._cached(
            self._robot_cache,
            ("frame", name),
            lambda: self.robot_kinematics.forward(
                self.robot[..., :3], self.robot[..., 3:], (name,)
            ).positions[..., 0, :],
        )

    # ------------------------------------------------------------------ generic

    def base_xy(self, agent: Agent) -> Tensor:
        """``[..., T, 2]`` base position of ``agent`` on the floor (m)."""
        if agent == "human":
            return self.human_base_xy()
        if agent == "robot":
            return self.robot_base_xy()
        raise UnknownNameError(f"unknown agent {agent!r}; valid: human, robot")

    def heading(self, agent: Agent) -> Tensor:
        """``[..., T, 2]`` unit heading of ``agent`` on the floor."""
        return self.human_heading() if agent == "human" else self.robot_heading()

    def link(self, agent: Agent, name: str) -> Tensor:
        """Position of a link: ``[..., T, 2]`` for ``"base"`` (floor plane), else ``[..., T, 3]``.

        Human links: ``"base"``, the joints of :data:`~hrc_envs.kinematics.human.JOINT_NAMES` and
        ``"rPalm"``/``"lPalm"``; robot links: ``"base"`` and Pepper's frames (``"r_palm"``, ...).
        """
        if name == "base":
            return self.base_xy(agent)
        if agent == "human":
            if name in PALM_NAMES:
                return self.human_palms()[..., PALM_NAMES.index(name), :]
            if name in JOINT_NAMES:
                return self.human_positions()[..., JOINT_NAMES.index(name), :]
            raise UnknownNameError(
                f"unknown human link {name!r}; valid: {', '.join(link_names('human'))}"
            )
        if agent == "robot":
            if name not in self.robot_kinematics.frame_names:
                raise UnknownNameError(
                    f"unknown robot link {name!r}; valid: "
                    f"{', '.join(link_names('robot', self.robot_kinematics))}"
                )
            return self.robot_frame(name)
        raise UnknownNameError(f"unknown agent {agent!r}; valid: human, robot")
