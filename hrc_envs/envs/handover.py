"""``HRC-Handover-v0``: the human hands an object to Pepper (the Gymnasium binding of
:class:`~hrc_envs.envs.tasks.HandoverTask`)."""

from __future__ import annotations

import math
from typing import Any

from hrc_envs.envs.base import HRCEnv, task_setting
from hrc_envs.envs.tasks.handover import HandoverRewards, HandoverTask

__all__ = ["HandoverEnv", "HandoverRewards"]


class HandoverEnv(HRCEnv):
    """Human-to-robot handover in the MoGaze kitchen (Gymnasium ``HRC-Handover-v0``).

    ## Description

    A human (the data-driven avatar) carries an object and hands it to Pepper. Pepper starts
    1.2-2.0 m away, facing the human; the first second of the human's motion is recorded (the
    held-out participant's data), after which the human controller takes over. By default
    (``human="goal"``) the human takes part (:mod:`hrc_envs.envs.participant`): it walks to a
    comfortable handover distance in front of Pepper (0.8 m base to base), around Pepper and
    the furniture (its base never comes within 0.62 m of Pepper's), faces Pepper and, once
    Pepper presents its right hand (palm at least 0.7 m high and 0.2 m ahead of its base),
    reaches for Pepper's palm (arm IK) and holds the offer until the object is taken or 5 s
    pass; while Pepper does not present its hand it waits. ``human="blind"`` is the thesis's
    protocol: the goal-conditioned predictor steered to a point in front of Pepper's hand, and
    nothing else. The object really changes hands: it follows the holder's palm and passes to
    Pepper when the palms stay within ``handover_distance`` for 3 control steps (0.15 s) while
    Pepper's hand is closed; opened elsewhere, the object falls.

    Pepper is simulated with MuJoCo physics (velocity actuators, 10 physics steps of 5 ms per
    control step); the human is kinematic. Every step reports safety figures
    (:class:`~hrc_envs.envs.safety.SafetyReport`): human-robot minimum distance, contacts,
    scene collisions and the ISO/TS 15066 speed-and-separation check.

    The task itself (its observation fields, rewards, success and the human's goal) is the
    public :class:`~hrc_envs.envs.tasks.HandoverTask` object ``env.task``
    (:mod:`hrc_envs.envs.tasks`), the same object the vector env's sub-envs and the PettingZoo
    env drive; ``env.rewards`` and ``env.facing_angle`` are the task's.

    ## Action Space

    ``Box(-1, 1, (8,), float32)``, scaled by :data:`~hrc_envs.envs.base.ACTION_SCALE`:

    | idx | action | scale (value at 1) |
    |---|---|---|
    | 0 | base forward speed | 0.55 m/s |
    | 1 | base yaw rate | 1.0 rad/s |
    | 2-6 | right-arm joint velocities (RShoulderPitch, RShoulderRoll, RElbowYaw, RElbowRoll, RWristYaw) | 1.5 rad/s each (Pepper's actuators allow 7.3-17.4) |
    | 7 | hand: >= 0 closed (hold), < 0 open | - |

    Values outside [-1, 1] are clipped to it, as in MuJoCo's own environments, and counted in
    ``info["action_clipped"]`` (entries beyond it by more than 1e-6). A wrong shape or NaN/inf
    raises :class:`~hrc_envs.errors.InvalidInputError`; the environment's state is not changed.

    ## Observation Space

    A flat ``Box(-inf, inf, (70,), float32)`` (``obs_mode="dict"``: the same fields as a
    ``Dict``). Layout (``HandoverEnv.OBSERVATION_LAYOUT`` maps names to slices; the robot frame
    has x along Pepper's heading, y to its left, z up, origin under its base)::

        0:2    robot_xy                   Pepper's base position in the world (m)
        2:4    robot_heading              cos, sin of Pepper's yaw
        4:9    robot_arm                  right-arm joints (rad)
        9:12   robot_velocity             forward, lateral speed (m/s), yaw rate (rad/s)
        12:17  robot_arm_velocity         right-arm joint velocities (rad/s)
        17:20  robot_palm                 Pepper's right palm, robot frame (m)
        20:23  obstacle                   distance to the nearest obstacle footprint (m) and the
                                          unit direction to it, robot frame
        23:41  human_keypoints            base, head, right/left palm, right/left elbow [6, 3] (m)
        41:59  human_keypoint_velocities  their velocities (m/s)
        59:61  human_heading              cos, sin of the human's heading relative to Pepper's
        61:64  palm_offset                human right palm - Pepper's right palm (m)
        64:67  palm_velocity              its rate of change (m/s)
        67:69  holding                    human holds, Pepper holds (0/1)
        69:70  time_left                  fraction of the horizon left

    ## Rewards

    The reward is the sum of the terms below (weights: :class:`HandoverRewards`, ``rewards=``),
    each reported as ``info["reward_<term>"]``: ``progress`` (2 x the decrease of the
    palm-to-palm distance in the step), ``facing`` (0.5 x the increase of the facing cosine),
    ``success`` (+10 once), ``control`` (-0.01 |a[:7]|^2), ``collision`` (on a scene collision or
    a Pepper-caused contact: -(10 + 0.17 x the steps left), 0.17 being the most control and ssm
    can cost per step, so a crash never pays), ``ssm`` (-0.1 per step of separation-distance
    violation), ``drop`` (as ``collision``, when the object is dropped). The shaping terms are
    potential differences: they sum to the change of palm distance and facing over the episode
    and do not charge for time, so standing still costs nothing and only the handover pays.

    ``info["is_success"]`` (thesis Table 5.2): Pepper holds the object (the palms came within
    ``handover_distance`` with the hand closed) while both face each other (each heading within
    ``facing_angle`` of the line between the bases), without an obstacle collision.

    ## Starting State

    Episode ``i`` of the seeded, certified list (``episodes=`` split, ``episode_count``,
    ``episode_seed``; or ``episode_list=``). The lists are placed for the participant and
    certified winnable: every episode of a list was won by the privileged ``oracle`` controller
    when the list was made, the episodes it lost were rejected
    (:mod:`hrc_envs.envs.episode_lists`; ``env.certificate`` says how many). At reset: Pepper at the episode's ``robot_start``, arm at home, hand closed; the
    human at the last observed frame, holding the episode's object in the right palm (when it is
    a kitchen item; otherwise the handover is tracked without a body). ``reset(seed=s)`` draws the
    episode from ``self.np_random``; ``reset(options={"episode": i})`` replays episode ``i``
    exactly (physics and predictors are deterministic).

    ## Episode End

    Terminates on success, on a scene collision (Pepper touches the table, a shelf or a chair),
    on a human contact caused by Pepper (Pepper's geoms overlap the avatar's while Pepper's
    closest geom moves towards the human faster than 0.05 m/s; Pepper's hand touching the
    human's hands and forearms is allowed in a handover; a contact the human makes with a
    standing Pepper is reported as ``info["contact_by"] == "human"`` and does not end the
    episode) and when the object is dropped. Truncates at ``horizon``
    steps (default 160 = 8 s; the env truncates itself, the registered ids have no
    ``max_episode_steps``). ``info["failure"]`` is
    ``"scene_collision"``, ``"human_contact"``, ``"object_dropped"``, ``"timeout"`` or None.

    ## Info

    ``reward_<term>``, ``is_success``, ``failure``, ``failure_contacts`` (the bodies that made a
    collision or contact failure, ``"robot body-other body"``), ``safety`` (SafetyReport),
    ``action_clipped`` (entries of the action that were clipped to [-1, 1]),
    ``object_holder``, ``palm_distance`` (m), ``facing`` (bool), ``task`` (the planner's structured state: human
    history [20, 66] so far, robot state and velocity, goals, layout, SDF-ready ``footprints``,
    episode index, ``dt``, ``human_controls_dim`` C: with ``human="optimized"`` the planner gives
    the human its controls through ``env.unwrapped.set_human_controls(u [k, C])``, one row per
    step, zeros when they run out), ``human_future_true`` (the recorded human frames from now on,
    ``[forecast_horizon, 66]``: the first ``human_future_true_length`` rows are recorded, the
    rest repeat the recording's last frame, so every info entry keeps its shape), and with ``forecast_every > 0`` ``human_forecast``
    ``[forecast_horizon, 66]`` (recomputed every ``forecast_every`` steps; the step it was made
    in ``human_forecast_step``).

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | ``human`` | ``"goal"`` | human controller: ``replay``, ``forecast``, ``goal``, ``blind``, ``optimized`` |
    | ``predictor`` | ``"pretrained"`` | the human predictor: ``"pretrained"``, ``"zerovel"``, a checkpoint path or a ``MotionPredictor`` |
    | ``layout`` | None | chair layout (None: the episode's) |
    | ``horizon`` | 160 | steps before truncation (0.05 s each) |
    | ``obs_mode`` | ``"flat"`` | ``"flat"`` or ``"dict"`` |
    | ``render_mode`` | None | ``"rgb_array"`` (headless EGL) or ``"human"`` |
    | ``camera`` | ``"overview"`` | ``overview``, ``top``, ``side``, ``pepper/CameraTop`` |
    | ``width``, ``height`` | 640, 480 | rgb_array frame size (pixels) |
    | ``episodes`` | ``"train"`` | episode split: ``train``, ``test``, ``val`` |
    | ``episode_count`` | 100 | episodes in the list |
    | ``episode_seed`` | 0 | seed of the list |
    | ``data_dir`` | None | MoGaze-format recordings (None: the default synthetic dataset) |
    | ``episode_list`` | None | inject a list of ``Episode`` objects |
    | ``forecast_every`` | 0 | steps between ``info["human_forecast"]`` updates (0: none; a rollout costs ~5 ms) |
    | ``forecast_horizon`` | 40 | forecast length (frames) |
    | ``predictor_threads`` | 1 | torch intra-op threads for predictor calls (None: torch's setting) |
    | ``handover_distance`` | 0.1 | palm distance (m) for the handover |
    | ``facing_angle`` | pi/3 | facing tolerance (rad) |
    | ``ssm`` | SSMParameters() | ISO/TS 15066 parameters |
    | ``rewards`` | HandoverRewards() | reward weights |

    ## Version History

    * v0: initial version.
    """

    TASK_CLASS = HandoverTask
    task: HandoverTask

    def __init__(
        self,
        *,
        facing_angle: float = math.pi / 3,
        rewards: HandoverRewards | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(HandoverTask(facing_angle=facing_angle, rewards=rewards), **kwargs)

    facing_angle = task_setting(
        "facing_angle", "The facing tolerance (rad; ``env.task.facing_angle``)."
    )
