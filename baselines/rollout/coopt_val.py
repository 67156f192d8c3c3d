"""Validation-only: the co-optimisation as an MPC of both agents in the PettingZoo env.

    python baselines/rollout/coopt_val.py --variants ours_4hz,ours_10hz_it2 --episodes 20 --out OUT.json

The thesis's co-optimisation plans the human's predictor controls and Pepper's controls
together. In the Gymnasium env the human ignores the plan (it is the goal-conditioned model), so
the rollout MPC plans Pepper alone (``ROLLOUT_SETTINGS``). In the PettingZoo env with
``human_action="controls"`` the human agent's predictor is the same controllable PVRED the
planner uses, and it executes the plan's human controls (``TrajOptController.human_action``):
the setting the co-optimisation was made for. This script runs ``TrajOptController("ours")``
there on the *validation* list of the handover task, with each variant of :data:`VARIANTS`, and
reports successes, failure kinds and bodies, and the re-solves' wall times against the
re-planning period (a re-plan every ``k`` steps is a ``20/k`` Hz MPC; it would keep up in real
time if every re-solve after the first, cold one took at most ``k · 50`` ms). One thread.
"""

from __future__ import annotations

from typing import Any

from settings_val import Tally, run_cli

from hrc_envs.controllers.trajopt import ROLLOUT_SETTINGS, TrajOptController
from hrc_envs.envs.parallel import parallel_env

BASE: dict[str, Any] = {**ROLLOUT_SETTINGS, "method": "ours", "predictor": "pvred"}
"""The rollout settings (:data:`~hrc_envs.controllers.trajopt.ROLLOUT_SETTINGS`) with the
co-optimisation of both agents instead of predict-then-plan, and the planning predictor the
human agent runs."""

VARIANTS: dict[str, dict[str, Any]] = {
    "ours_4hz": {},  # re-plan every 5 steps (4 Hz), up to 40 iterations
    "ours_10hz_it4": {"replan_every": 2, "max_iter": 4},
    "ours_10hz_it2": {"replan_every": 2, "max_iter": 2},
    # the env's human_control_scale (control per unit action, default 0.05: the human agent's
    # base offsets are clipped at 1 m/s) raised, so that the human can execute the plan
    "ours_4hz_scale025": {"human_control_scale": 0.25},
    # or the plan's human controls bounded to what the env executes at the default scale
    "ours_4hz_bound": {"human_bound": (1.0, 1.0, 1.0)},
}
"""Changes to :data:`BASE`; ``human_control_scale`` goes to the env, the rest to the controller."""


def run_variant(name: str, episodes: list[int]) -> dict[str, Any]:
    """Every episode of the list with one variant: successes, failures, re-solve times."""
    settings = {**BASE, **VARIANTS[name]}
    env_kwargs = {k: settings.pop(k) for k in ("human_control_scale",) if k in settings}
    env = parallel_env("handover", "controls", episodes="val", **env_kwargs)
    tally = Tally()
    try:
        for episode in episodes:
            ctrl = TrajOptController(**settings)
            observations, infos = env.reset(seed=episode, options={"episode": episode})
            ctrl.reset(episode, infos["robot"])
            info = infos["robot"]
            while env.agents:
                robot = ctrl.act(observations["robot"], infos["robot"])
                human = ctrl.human_action(infos["human"], scale=env.human_control_scale)
                observations, _, _, _, infos = env.step({"robot": robot, "human": human})
                info = infos.get("robot", info)
            success = bool(info.get("is_success"))
            tally.add(episode, success, info.get("failure"), info.get("failure_contacts"), ctrl)
    finally:
        env.close()
    return {
        **tally.summary(settings, settings["replan_every"] * 0.05, len(episodes)),
        "env": env_kwargs,
    }


def main(argv: list[str] | None = None) -> None:
    run_cli(argv, __doc__.splitlines()[0], VARIANTS, run_variant, "baselines/rollout/coopt_val.py")


if __name__ == "__main__":
    main()
