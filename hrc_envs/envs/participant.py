"""The human who takes part: what the default ``goal`` human wants and how its body gets there.

The goal-conditioned predictor alone is no partner a robot can be measured against: over the
several seconds of a task it overshoots its base target and walks on, its palm rarely reaches
a target (1 of 20 avoidance episodes within 0.1 m in 5 s), and it ignores Pepper (it walked into
a standing Pepper in 18 of 20 avoidance episodes). The participant keeps the predictor for what
it is good at, the body's motion, and puts three layers around it:

1. **Intent** (:class:`Intent`, made by the task every step: :func:`handover_intent`,
   :func:`reach_intent`): where the human's base should go (a target, optionally along a path),
   what its right palm should reach (or nothing), what it should face.
2. **Navigation** (:class:`Participant`): the base (x, y, heading) is walked towards the intent
   at a human walking speed: along its way by pure pursuit, on the shortest way over the free
   floor where the straight line is blocked by the furniture or by Pepper (:class:`FloorRoutes`,
   Dijkstra on a 0.1 m grid), around Pepper (a social-force term, Helbing & Molnar 1995), off
   the furniture's footprints, and never into Pepper's keep-clear disc: a hard projection keeps
   the base centre :attr:`ParticipantSettings.keep_clear` from Pepper's base centre, so a
   contact can only happen when Pepper drives into the human. On its recorded way it trusts the
   way (the recorded participant walked closer to the furniture than the grid's clearance);
   when a *moving* Pepper blocks it and the way round is more than
   :attr:`ParticipantSettings.detour` longer, it waits for Pepper to pass. On its recorded way
   a moving Pepper blocks where it will be over the next :attr:`ParticipantSettings.sweep`
   seconds too, so the human goes behind a crossing Pepper (not across its front, where it was
   herded along and left on the far side of Pepper's goal: 28 % / 25 % of the val avoidance
   candidates of list seeds 0 / 1 rejected before, 21 % / 18 % after), and it waits only for a
   Pepper that will have cleared its way.
3. **Body**: the predictor (stepped with the navigation's next waypoint as its goal) gives the
   posture (all joint angles and the pelvis height); it is re-encoded from the human's actual
   last second every :attr:`ParticipantSettings.reencode_every` steps, so it never runs far
   from the frames it is shown. When the base stands, the posture blends to an upright standing
   pose; when the intent has a palm target, damped least-squares IK on the right arm (collar,
   shoulder, elbow, wrist: MuJoCo's site Jacobian on a scratch copy of the world) finishes the
   reach, blended in over :attr:`ParticipantSettings.reach_time`.

The blind human of the thesis's protocol (the predictor with the task's goal and nothing else)
stays available as ``human="blind"``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np
import torch

from hrc_envs.data.synthetic.geometry import wrap
from hrc_envs.envs.observations import ObstacleField
from hrc_envs.episodes import HANDOVER_STANDOFF, Episode, segment_distance
from hrc_envs.kinematics.human import STATE_DIM, STATE_NAMES, standing_state
from hrc_envs.kinematics.rotations import euler_xyz_to_matrix, matrix_to_euler_xyz
from hrc_envs.scene import CAPTURE_X, CAPTURE_Y, HUMAN_PREFIX

__all__ = [
    "FloorRoutes",
    "HandoverIntent",
    "Intent",
    "Participant",
    "ParticipantSettings",
    "PickThenHandoverIntent",
    "ReachIntent",
    "floor_routes",
    "hand_presented",
    "reach_intent",
]


@dataclass(frozen=True)
class ParticipantSettings:
    """The figures of the participant's behaviour (SI units).

    Attributes:
        walk_speed: preferred walking speed (m/s). Indoor self-selected walking is about
            1.0-1.3 m/s in the open; in a kitchen, carrying things, slower.
        acceleration: base acceleration and deceleration limit (m/s^2).
        turn_rate: heading rate limit (rad/s).
        keep_clear: the human's base centre never comes closer than this (m) to Pepper's base
            centre: Pepper's base radius 0.258 m, the human's half-width with swinging arms
            (about 0.25 m) and a margin.
        avoid_radius: Pepper starts to push the human's path aside within this distance (m) of
            the keep-clear disc (the social-force range).
        furniture_clearance: the base centre keeps this (m) from the furniture's footprints.
        handover_distance: base-to-base distance (m) at which the human stops to hand over.
            Human givers hand over at about half the interpersonal distance (Hansen et al.
            2017, Percept. Mot. Skills 124(1)); Pepper's palm reaches only about 0.35 m ahead of
            its base centre and a human's comfortable reach is about 0.55 m from the shoulder,
            so 0.8 m puts the midpoint handover point within both arms' reach.
        reach: the right palm reaches at most this far (m) from the right shoulder.
        offer_timeout: the human holds its offer this long (s) before giving up (arm down).
        reach_time: time (s) to blend the arm IK in or out.
        reencode_every: control steps between re-encodings of the predictor from the actual
            last second.
        detour: when the way around a moving Pepper is this much longer (m) than the way it
            blocks, the human waits for Pepper to pass instead (people give way to a robot
            crossing their path rather than walk a long way round); around a standing Pepper
            it walks.
        sweep: (on a recorded way: avoidance, the pick of pick-handover) a moving Pepper
            blocks not only where it stands but where it will be over the next ``sweep``
            seconds at its current velocity, so the human routes behind it, not across its
            front (where it would be pushed along and end up on Pepper's far side), and waits
            for it only while it is passing: when Pepper will still be in the way at the end of
            its sweep (slowing into a stop on the way), the human walks round at once
            (0: off; only where Pepper stands).
    """

    walk_speed: float = 1.0
    acceleration: float = 1.0
    turn_rate: float = 2.5
    keep_clear: float = 0.62
    avoid_radius: float = 0.5
    furniture_clearance: float = 0.22
    handover_distance: float = HANDOVER_STANDOFF
    reach: float = 0.55
    offer_timeout: float = 5.0
    reach_time: float = 0.5
    reencode_every: int = 10
    detour: float = 1.0
    sweep: float = 1.5


class Intent(NamedTuple):
    """What the human wants this step (world frame, m).

    Attributes:
        base: the base target ``[2]`` (None: stand where it is).
        path: waypoints ``[k, 2]`` to follow to ``base`` (None: straight there).
        palm: the right palm's target ``[3]`` (None: the predictor's arm).
        face: the point ``[2]`` to face when standing (None: keep the heading).
    """

    base: np.ndarray | None = None
    path: np.ndarray | None = None
    palm: np.ndarray | None = None
    face: np.ndarray | None = None


# ---------------------------------------------------------------------- task intents


def hand_presented(world, settings: ParticipantSettings) -> bool:
    """Whether Pepper presents its right hand: the palm at least 0.7 m high and at least 0.2 m
    ahead of its base centre towards the human (its home palm is 0.55 m high, 0.09 m ahead)."""
    data = world.data
    robot = world.robot_state()
    palm = data.site_xpos[world.robot_palm_site]
    base = data.xpos[world.human_base_body]
    ux, uy = float(base[0] - robot[0]), float(base[1] - robot[1])
    norm = math.hypot(ux, uy) or 1.0
    ahead = ((palm[0] - robot[0]) * ux + (palm[1] - robot[1]) * uy) / norm
    return bool(palm[2] >= 0.7 and ahead >= 0.2)


class HandoverIntent:
    """The giver: walks to :attr:`ParticipantSettings.handover_distance` in front of Pepper,
    faces it, and, once standing there while Pepper presents its hand, reaches for Pepper's palm
    (within its reach) and holds the offer, and its place (Pepper may come closer), until Pepper
    takes the object or :attr:`ParticipantSettings.offer_timeout` passes; then it stands with
    its arm down."""

    def __init__(self, settings: ParticipantSettings) -> None:
        self.settings = settings
        self.reset()

    def reset(self) -> None:
        self.offered_steps = 0
        self.gave_up = False

    @property
    def offering(self) -> bool:
        return self.offered_steps > 0 and not self.gave_up

    def __call__(self, world, dt: float) -> Intent:
        s = self.settings
        robot = world.robot_state()[:2].astype(float)
        base = world.data.xpos[world.human_base_body][:2].astype(float)
        away = base - robot
        dist = float(np.hypot(*away))
        unit = away / dist if dist > 1e-9 else np.array([1.0, 0.0])
        if world.holder != "human" or self.gave_up:  # handed over (or gave up): stand, arm down
            return Intent(face=robot)
        target = robot + s.handover_distance * unit
        arrived = abs(dist - s.handover_distance) < 0.12
        if self.offering and dist < s.handover_distance + 0.12:
            target = base  # offering: hold its place (Pepper may come closer)
        if (arrived or self.offering) and hand_presented(world, s):
            self.offered_steps += 1
            if self.offered_steps * dt > s.offer_timeout:
                self.gave_up = True
                return Intent(face=robot)
            shoulder = world.data.xpos[world.human_shoulder_body]
            palm = world.data.site_xpos[world.robot_palm_site].astype(float)
            reach = palm - shoulder
            length = float(np.linalg.norm(reach))
            if length > s.reach:
                palm = shoulder + reach * (s.reach / length)
            return Intent(base=target, palm=palm, face=robot)
        return Intent(base=target, face=robot)


class ReachIntent:
    """A pick or place: walks along the recorded path to where the recorded participant stood
    (around Pepper), then reaches for the target with its right palm until it is within
    ``tolerance`` (and holds there for the rest of the episode; a pick ends when the object is
    in the hand)."""

    def __init__(self, path: np.ndarray, palm: np.ndarray, tolerance: float = 0.08) -> None:
        self.path = np.asarray(path, dtype=float)
        self.palm = np.asarray(palm, dtype=float)
        self.tolerance = float(tolerance)

    def reset(self) -> None:
        pass

    def __call__(self, world, dt: float) -> Intent:
        base = world.data.xpos[world.human_base_body][:2]
        goal = self.path[-1]
        near = float(np.hypot(*(base - goal))) < 0.35
        return Intent(
            base=goal,
            path=self.path,
            palm=self.palm if near else None,
            face=self.palm[:2] if near else None,
        )


def reach_intent(episode: Episode) -> ReachIntent:
    """The pick/place intent of an avoidance or pick-handover episode: the recorded base path up
    to the goal frame, then the palm target."""
    assert episode.human_goal is not None and episode.human_goal_frame is not None
    frame = min(episode.human_goal_frame, len(episode.future) - 1)
    path = np.concatenate([episode.history[-1:, :2], episode.future[: frame + 1, :2]])
    return ReachIntent(path, episode.human_goal)


class PickThenHandoverIntent:
    """Pick-before-handover: the pick of :class:`ReachIntent` until the object is in the
    human's hand, then the handover of :class:`HandoverIntent`."""

    def __init__(self, pick: ReachIntent, handover: HandoverIntent) -> None:
        self.pick, self.handover = pick, handover

    def reset(self) -> None:
        self.pick.reset()
        self.handover.reset()
        self.picked = False

    def __call__(self, world, dt: float) -> Intent:
        self.picked = self.picked or world.holder is not None
        return self.handover(world, dt) if self.picked else self.pick(world, dt)


# ---------------------------------------------------------------------- the body

_ARM_JOINTS = ("rinnerShoulder", "rShoulder", "rElbow", "rWrist")
_ARM_COLUMNS = np.array(
    [STATE_NAMES.index(f"{j}Rot{a}") for j in _ARM_JOINTS for a in "XYZ"], dtype=np.int64
)
_BASE_ROT = slice(3, 6)
_POSTURE = slice(6, STATE_DIM)  # every joint angle below the base


def _heading_of(base_rot: np.ndarray) -> float:
    """Heading angle of a base rotation (its local -y axis on the floor)."""
    m = euler_xyz_to_matrix(torch.as_tensor(base_rot, dtype=torch.float64)).numpy()
    return math.atan2(-m[1, 1], -m[0, 1])


def _turned(base_rot: np.ndarray, angle: float) -> np.ndarray:
    """The base rotation turned by ``angle`` about world z."""
    c, s = math.cos(angle), math.sin(angle)
    rz = torch.tensor([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]], dtype=torch.float64)
    m = euler_xyz_to_matrix(torch.as_tensor(base_rot, dtype=torch.float64))
    return matrix_to_euler_xyz(rz @ m).numpy()


class FloorRoutes:
    """Shortest ways over the free floor: an 8-connected grid of ``spacing`` cells over the
    capture area (and 0.3 m around it) whose centres keep ``clearance`` from the furniture's
    footprints, searched with Dijkstra's algorithm from the base's cell.

    The participant heads straight for its waypoint when the straight line is free, else along
    the grid's shortest way (so a human pushed off its recorded way by Pepper finds its way
    back around the furniture, not into a corner).
    """

    def __init__(self, obstacles: ObstacleField, clearance: float, spacing: float = 0.1) -> None:
        from scipy.sparse import coo_matrix

        self.obstacles, self.clearance, self.spacing = obstacles, float(clearance), spacing
        self.x0, self.y0 = CAPTURE_X[0] - 0.3, CAPTURE_Y[0] - 0.3
        nx = round((CAPTURE_X[1] - CAPTURE_X[0] + 0.6) / spacing) + 1
        ny = round((CAPTURE_Y[1] - CAPTURE_Y[0] + 0.6) / spacing) + 1
        self.shape = (nx, ny)
        ii, jj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        self.centres = np.stack([self.x0 + ii * spacing, self.y0 + jj * spacing], -1)
        self.free = np.array(
            [
                [obstacles(float(x), float(y))[0] >= clearance for x, y in row]
                for row in self.centres
            ]
        )
        index = np.arange(nx * ny).reshape(nx, ny)
        rows, cols, weights = [], [], []
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):  # each neighbour pair once
            a = index[: nx - di, max(0, -dj) : ny - max(0, dj)]
            b = index[di:, max(0, dj) : ny - max(0, -dj)]
            ok = self.free.ravel()[a.ravel()] & self.free.ravel()[b.ravel()]
            rows.append(a.ravel()[ok])
            cols.append(b.ravel()[ok])
            weights.append(np.full(int(ok.sum()), spacing * math.hypot(di, dj)))
        r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(weights)
        n = nx * ny
        self.graph = coo_matrix((np.r_[w, w], (np.r_[r, c], np.r_[c, r])), shape=(n, n)).tocsr()

    def _cell(self, xy: np.ndarray, free_only: bool = True) -> int:
        """The grid cell of ``xy`` (the nearest free cell with ``free_only``)."""
        i = int(np.clip(round((xy[0] - self.x0) / self.spacing), 0, self.shape[0] - 1))
        j = int(np.clip(round((xy[1] - self.y0) / self.spacing), 0, self.shape[1] - 1))
        if not free_only or self.free[i, j]:
            return i * self.shape[1] + j
        d = np.where(self.free, np.hypot(*(self.centres - xy).transpose(2, 0, 1)), np.inf)
        return int(np.argmin(d))

    def _route(
        self, base: np.ndarray, target: np.ndarray, robot: np.ndarray | None, radius: float
    ) -> list[int] | None:
        """The grid cells of the shortest way from ``base``'s cell to ``target``'s (Dijkstra;
        with ``robot`` (a point [2] or points [k, 2]), the cells within ``radius`` of it
        closed), or None without a way."""
        from scipy.sparse import diags
        from scipy.sparse.csgraph import dijkstra

        start, goal = self._cell(base), self._cell(target)
        graph = self.graph
        if robot is not None:
            points = np.asarray(robot, dtype=float).reshape(-1, 2)
            centres = self.centres.reshape(-1, 2)
            gap = np.min(np.linalg.norm(centres[:, None] - points[None], axis=-1), axis=1)
            open_cells = (gap >= radius - 0.05).astype(float)
            open_cells[start] = open_cells[goal] = 1.0
            keep = diags(open_cells)
            graph = (keep @ graph @ keep).tocsr()
            graph.eliminate_zeros()
        distance, previous = dijkstra(graph, indices=start, return_predecessors=True)
        if not np.isfinite(distance[goal]):
            return None
        cells = [goal]
        while cells[-1] != start:
            cells.append(int(previous[cells[-1]]))
        return cells[::-1]

    def clear_line(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether the straight line a-b keeps ``clearance`` from the furniture, or as much as
        its ends do where they are closer (a recorded stop by the table; 5 cm steps)."""
        n = max(2, int(float(np.hypot(*(b - a))) / 0.05) + 1)
        ends = min(self.obstacles(float(a[0]), float(a[1]))[0], self.obstacles(*map(float, b))[0])
        limit = min(self.clearance, ends) - 0.02
        return all(
            self.obstacles(float(x), float(y))[0] >= limit
            for x, y in a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        )

    def waypoint(
        self,
        base: np.ndarray,
        target: np.ndarray,
        robot: np.ndarray | None = None,
        radius: float = 0.0,
        ahead: float = 0.5,
        detour: float = math.inf,
        on_way: bool = False,
        passing: bool = True,
    ) -> np.ndarray:
        """Where to head for from ``base`` on the way to ``target``: the target itself when the
        line is free (of the furniture, and of the disc of ``radius`` around ``robot``), else
        the point ``ahead`` (m) along the grid's shortest way around them (around the furniture
        only when Pepper closes every way); ``base`` itself (wait) when the way around Pepper
        is more than ``detour`` (m, in grid steps) longer than the way Pepper blocks and
        ``passing`` (Pepper will clear the way). ``robot`` may be points ``[k, 2]`` (Pepper's
        sweep: where it is and will be), each with the disc of ``radius``. ``on_way``: ``base`` is on the recorded way and ``target`` further along it, so the
        line is free of the furniture (the recorded participant walked it, if closer to the
        furniture than the grid's clearance)."""
        points = None if robot is None else np.asarray(robot, dtype=float).reshape(-1, 2)
        blocked = points is not None and segment_distance(points, base, target) < radius
        if not blocked and (on_way or self.clear_line(base, target)):
            return target
        route = self._route(base, target, points if blocked else None, radius)
        if blocked:
            direct = self._route(base, target, None, radius)
            if route is None and points is not None and len(points) > 1:
                route = self._route(base, target, points[:1], radius)  # round where it is
            if route is None:
                route = direct
            elif (
                passing and direct is not None and len(route) > len(direct) + detour / self.spacing
            ):
                return base  # around Pepper is a long way: wait for it to pass
        if route is None:
            return target
        centres = self.centres.reshape(-1, 2)
        travelled, cell = 0.0, route[0]
        for nxt in route[1:]:
            travelled += float(np.hypot(*(centres[nxt] - centres[cell])))
            cell = nxt
            if travelled >= ahead:
                break
        return self.centres.reshape(-1, 2)[cell]


_ROUTES: dict[tuple, FloorRoutes] = {}


def floor_routes(obstacles: ObstacleField, clearance: float) -> FloorRoutes:
    """The :class:`FloorRoutes` of a layout's furniture (built once per layout and clearance)."""
    key = (obstacles.boxes, float(clearance))
    if key not in _ROUTES:
        _ROUTES[key] = FloorRoutes(obstacles, clearance)
    return _ROUTES[key]


class Participant:
    """Navigation and body layers of the ``goal`` human (see the module's description).

    The environment binds it to its world and the task's intent at every reset, asks it for the
    predictor's next goal (:meth:`predictor_goal`) and hands it the predictor's raw frame, which
    it turns into the human's frame (:meth:`shape`).
    """

    def __init__(self, settings: ParticipantSettings | None = None) -> None:
        self.settings = settings or ParticipantSettings()
        self.world = None
        self.intent: Callable[[object, float], Intent] | None = None

    def reset(self, world, intent, episode: Episode, obstacles: ObstacleField) -> None:
        self.world, self.intent = world, intent
        intent.reset()
        self.obstacles = obstacles
        self.routes = floor_routes(obstacles, self.settings.furniture_clearance)
        last = np.asarray(episode.history[-1], dtype=float)
        prev = np.asarray(episode.history[-2], dtype=float)
        self.dt = world.dt
        self.base = last[:2].copy()
        self.velocity = (last[:2] - prev[:2]) / self.dt
        self.heading = _heading_of(last[_BASE_ROT])
        self.stand = standing_state(offsets=world.offsets)
        self.stand_z = float(self.stand[2])
        self.walking = min(1.0, float(np.hypot(*self.velocity)) / self.settings.walk_speed)
        self.reach_weight = 0.0
        self.arm = last[_ARM_COLUMNS].copy()
        self.last_intent = Intent()
        self._plan: tuple[np.ndarray, float, np.ndarray] | None = None
        self._path: np.ndarray | None = None
        self._path_progress = self._stuck = 0
        if not hasattr(self, "_scratch") or self._scratch_model is not world.model:
            self._scratch_model = world.model
            self._scratch = mujoco.MjData(world.model)
            m = world.model
            first = int(m.joint(HUMAN_PREFIX + "baseTransX").id)
            self._qpos0 = int(m.jnt_qposadr[first])
            self._dof0 = int(m.jnt_dofadr[first])
            self._palm_site = int(m.site(HUMAN_PREFIX + "rPalm").id)
            self._jac = np.zeros((3, m.nv))

    # -------------------------------------------------------------- navigation

    def _carrot(self, intent: Intent) -> np.ndarray | None:
        """The point the base heads for: the target, or along a path the first waypoint not yet
        within 0.5 m (pure pursuit). Progress only goes forward, so a path that loops back past
        itself (around a table, to a shelf and back) is followed, not cut; when the base has
        stood for 0.5 s short of its waypoint (a recorded stop closer to the furniture than the
        participant may go, or Pepper in the way) the waypoint moves on."""
        if intent.base is None:
            return None
        if intent.path is None or len(intent.path) < 2:
            return np.asarray(intent.base, dtype=float)
        path = intent.path
        if self._path is not path:
            self._path, self._path_progress, self._stuck = path, 0, 0
        k, last = self._path_progress, len(path) - 1
        while k < last and float(np.hypot(*(path[k] - self.base))) < 0.5:
            k += 1
        self._stuck = self._stuck + 1 if float(np.hypot(*self.velocity)) < 0.15 else 0
        if self._stuck >= 10 and k < last:
            k, self._stuck = min(last, k + 5), 0
        self._path_progress = k
        return path[k]

    def _on_way(self, intent: Intent) -> bool:
        """Whether the base is within 0.25 m of its recorded way just behind the carrot."""
        if intent.path is None or len(intent.path) < 2:
            return False
        path, k = intent.path, max(1, self._path_progress)
        point = self.base[None]
        return any(
            segment_distance(point, path[j - 1], path[j]) < 0.25
            for j in range(max(1, k - 8), k + 1)
        )

    def _sweep(self, intent: Intent) -> np.ndarray | None:
        """Where a moving Pepper is and will be over :attr:`ParticipantSettings.sweep` s at
        its current velocity (points ``[7, 2]``, world frame), for a human on a recorded way;
        None otherwise (or with ``sweep`` 0)."""
        if intent.path is None or self.settings.sweep <= 0.0:
            return None
        assert self.world is not None
        state = self.world.robot_state()
        forward, lateral = self.world.robot_velocity()[:2]
        c, s = math.cos(float(state[2])), math.sin(float(state[2]))
        velocity = np.array([c * forward - s * lateral, s * forward + c * lateral])
        times = np.linspace(0.0, self.settings.sweep, 7)[:, None]
        return state[:2].astype(float)[None] + times * velocity[None]

    def _plan_step(self) -> tuple[np.ndarray, float, np.ndarray]:
        """(next base xy, next heading, the predictor's goal [6]) for the coming step."""
        assert self.world is not None and self.intent is not None
        s, dt, world = self.settings, self.dt, self.world
        intent = self.intent(world, dt)
        self.last_intent = intent
        robot = world.robot_state()[:2].astype(float)
        carrot = self._carrot(intent)
        desired = np.zeros(2)
        if carrot is not None:
            to_goal = np.asarray(intent.base, dtype=float) - self.base
            remaining = float(np.hypot(*to_goal))
            nearby = float(np.hypot(*(robot - self.base))) < 1.5
            passing = float(np.hypot(*world.robot_velocity()[:2])) > 0.1
            radius = s.keep_clear + 0.1
            sweep = self._sweep(intent) if passing else None
            clears = True  # Pepper will be out of the way at the end of its sweep
            if sweep is not None:
                clears = segment_distance(sweep[-1:], self.base, carrot) >= radius
            waypoint = self.routes.waypoint(
                self.base,
                carrot,
                (robot if sweep is None else sweep) if nearby else None,
                radius,
                detour=s.detour if passing else math.inf,
                on_way=self._on_way(intent),
                passing=clears,
            )
            delta = waypoint - self.base
            dist = float(np.hypot(*delta))
            if remaining > 0.03 and dist > 1e-9:
                direction = delta / dist
                # social force: Pepper pushes the path aside (and a tangential part, to one side,
                # so that head-on meetings do not stall)
                away = self.base - robot
                gap = float(np.hypot(*away)) - s.keep_clear
                if gap < s.avoid_radius:
                    unit = away / max(float(np.hypot(*away)), 1e-9)
                    ahead = float(-(unit @ direction))  # > 0: Pepper lies ahead
                    if ahead > 0.0:
                        push = (1.0 - max(gap, 0.0) / s.avoid_radius) * ahead
                        side = np.array([-unit[1], unit[0]])
                        if sweep is not None:  # behind a moving Pepper
                            if side @ (sweep[-1] - sweep[0]) > 0.0:
                                side = -side
                        elif side @ direction < 0.0:
                            side = -side
                        direction = direction + 1.5 * push * (unit + side)
                        direction /= max(float(np.hypot(*direction)), 1e-9)
                speed = min(s.walk_speed, math.sqrt(2.0 * s.acceleration * remaining))
                desired = speed * direction
        change = desired - self.velocity
        limit = s.acceleration * dt
        norm = float(np.hypot(*change))
        if norm > limit:
            change *= limit / norm
        velocity = self.velocity + change
        base = self.base + velocity * dt
        # off the furniture
        d, gx, gy = self.obstacles(float(base[0]), float(base[1]))
        if d < s.furniture_clearance:
            base = base - (s.furniture_clearance - d) * np.array([gx, gy])
        # never into Pepper's keep-clear disc
        away = base - robot
        gap = float(np.hypot(*away))
        if gap < s.keep_clear:
            unit = (
                away / gap
                if gap > 1e-9
                else -np.array([math.cos(self.heading), math.sin(self.heading)])
            )
            base = robot + s.keep_clear * unit
        speed = float(np.hypot(*(base - self.base))) / dt
        if speed > 0.25 and carrot is not None:
            want = math.atan2(base[1] - self.base[1], base[0] - self.base[0])
        elif intent.face is not None:
            f = np.asarray(intent.face, dtype=float) - base
            want = math.atan2(f[1], f[0]) if np.hypot(*f) > 1e-6 else self.heading
        else:
            want = self.heading
        turn = float(np.clip(wrap(want - self.heading), -s.turn_rate * dt, s.turn_rate * dt))
        heading = self.heading + turn
        ahead = base + 0.5 * (carrot - base) if carrot is not None else base
        palm = intent.palm if intent.palm is not None else world.human_palm()
        goal = np.array([palm[0], palm[1], palm[2], ahead[0], ahead[1], self.stand_z])
        return base, heading, goal

    def predictor_goal(self) -> np.ndarray:
        """The goal ``[6]`` the predictor gets in the coming step (planned once per step)."""
        if self._plan is None:
            self._plan = self._plan_step()
        return self._plan[2]

    # -------------------------------------------------------------- body

    def shape(self, raw: np.ndarray) -> np.ndarray:
        """The human's frame from the predictor's raw frame ``[66]``."""
        if self._plan is None:
            self._plan = self._plan_step()
        base, heading, _ = self._plan
        self._plan = None
        s, dt = self.settings, self.dt
        frame = raw.copy()
        velocity = (base - self.base) / dt
        self.base, self.velocity = base, velocity
        speed = float(np.hypot(*velocity))
        target = min(1.0, speed / (0.6 * s.walk_speed))
        step = dt / 0.4
        self.walking += float(np.clip(target - self.walking, -step, step))
        # posture: the predictor's while walking, blended to standing upright when stopped
        w = self.walking
        stand = self.stand
        frame[_POSTURE] = stand[_POSTURE] + w * wrap(raw[_POSTURE] - stand[_POSTURE])
        z = min(max(raw[2], self.stand_z - 0.12), self.stand_z + 0.02)
        frame[2] = self.stand_z + w * (z - self.stand_z)
        rot = stand[_BASE_ROT] + w * wrap(raw[_BASE_ROT] - stand[_BASE_ROT])
        frame[_BASE_ROT] = _turned(rot, heading - _heading_of(rot))
        self.heading = heading
        frame[0], frame[1] = base
        # the reach: IK on the right arm, blended in
        palm = self.last_intent.palm
        step = dt / s.reach_time
        self.reach_weight = float(
            np.clip(self.reach_weight + (step if palm is not None else -step), 0.0, 1.0)
        )
        if palm is not None:
            self.arm = self._solve_arm(frame, np.asarray(palm, dtype=float), self.arm)
        else:
            self.arm = frame[_ARM_COLUMNS].copy()
        if self.reach_weight > 0.0:
            own = frame[_ARM_COLUMNS]
            frame[_ARM_COLUMNS] = own + self.reach_weight * wrap(self.arm - own)
        return frame

    def _solve_arm(self, frame: np.ndarray, target: np.ndarray, start: np.ndarray) -> np.ndarray:
        """Right-arm joint angles ``[12]`` that put the palm at ``target``: damped least squares
        on MuJoCo's site Jacobian, from ``start``, a few iterations per control step."""
        m, d = self._scratch_model, self._scratch
        q0, v0 = self._qpos0, self._dof0
        d.qpos[q0 : q0 + STATE_DIM] = frame
        cols = _ARM_COLUMNS
        q = start.copy()
        for _ in range(4):
            d.qpos[q0 + cols] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            error = target - d.site_xpos[self._palm_site]
            if float(error @ error) < 1e-6:
                break
            mujoco.mj_jacSite(m, d, self._jac, None, self._palm_site)
            j = self._jac[:, v0 + cols]
            dq = j.T @ np.linalg.solve(j @ j.T + 0.01 * np.eye(3), error)
            q = q + np.clip(dq, -0.3, 0.3)
        return q
