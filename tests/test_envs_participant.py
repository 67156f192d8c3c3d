"""The participant's way past a moving Pepper: it routes behind Pepper's sweep (where Pepper
will be over the next ``sweep`` seconds), waits only while Pepper is passing, and, in the
traced episode where it used to be herded ahead of a crossing Pepper onto the far side of
Pepper's goal, now reaches its target."""

from __future__ import annotations

import numpy as np

from hrc_envs.envs.observations import ObstacleField
from hrc_envs.envs.participant import FloorRoutes, ParticipantSettings
from hrc_envs.scene.kitchen import Footprint


def _open_floor() -> FloorRoutes:
    return FloorRoutes(ObstacleField([]), clearance=0.22)


def test_a_crossing_peppers_sweep_sends_the_human_behind_it():
    routes = _open_floor()
    base, target = np.array([0.0, -1.0]), np.array([0.0, 1.0])
    robot = np.array([-0.3, 0.0])  # just left of the human's line, driving right across it
    sweep = robot + np.linspace(0.0, 1.5, 7)[:, None] * np.array([0.5, 0.0])
    radius = ParticipantSettings().keep_clear + 0.1
    now = routes.waypoint(base, target, robot, radius)
    ahead = routes.waypoint(base, target, sweep, radius)
    # where Pepper stands alone, the shorter way round is across its front (to the right) ...
    assert now[0] > 0.0
    # ... with its sweep closed, the way round is behind it (the side it comes from)
    assert ahead[0] < robot[0]
    # a point, or a one-point sweep, is the old behaviour
    assert np.allclose(routes.waypoint(base, target, robot[None], radius), now)


def test_the_human_waits_for_a_passing_pepper_but_not_for_one_stopping_in_its_way():
    # a corridor (two walls 2 m apart) that a Pepper in its middle closes: the way round the
    # walls is 3.4 m longer
    walls = [Footprint(n, (x, 0.0), (0.1, 1.2), 0.0) for n, x in (("l", -1.0), ("r", 1.0))]
    routes = FloorRoutes(ObstacleField(walls), clearance=0.22)
    base, target, robot = np.array([0.0, -0.9]), np.array([0.0, 0.9]), np.array([0.0, 0.0])
    radius = ParticipantSettings().keep_clear + 0.1
    wait = routes.waypoint(base, target, robot, radius, detour=1.0, passing=True)
    assert np.allclose(wait, base)  # Pepper will pass: wait for it
    walk = routes.waypoint(base, target, robot, radius, detour=1.0, passing=False)
    assert float(np.hypot(*(walk - base))) > 0.2  # it will still be there: walk round now
