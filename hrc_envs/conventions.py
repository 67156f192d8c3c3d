"""The project's shared conventions: frame rate, time step and vector sizes.

Every module that needs one of these numbers imports it from here (the numbers are the same
ones the thesis uses: MoGaze downsampled to 20 fps, Pepper driven at 20 Hz).
"""

from __future__ import annotations

__all__ = [
    "ACTION_DIM",
    "DT",
    "FPS",
    "HUMAN_STATE_DIM",
    "ROBOT_CONTROL_DIM",
    "ROBOT_STATE_DIM",
]

FPS = 20.0
"""Frame rate (Hz) of the predictors, the planner, the episodes and the environments."""

DT = 1.0 / FPS
"""Time step (s) between frames: 0.05 s."""

HUMAN_STATE_DIM = 66
"""Length of a MoGaze human state: base translation (3) + 21 joints x XYZ Euler angles."""

ROBOT_STATE_DIM = 8
"""Length of Pepper's planning state: base x, y, yaw and the five right-arm joints."""

ROBOT_CONTROL_DIM = 7
"""Length of Pepper's planning control: forward speed, yaw rate, five arm joint velocities."""

ACTION_DIM = 8
"""Length of an environment action: forward speed, yaw rate, five arm joint velocities, hand."""
