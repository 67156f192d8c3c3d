"""Call the trajectory-optimisation planner (ipopt) as a controller on one handover episode.

    python examples/planner_episode.py [--max-iter 20]

``TrajOptController`` plans Pepper's next 2 s with the predicted human every few steps (model
predictive control). Its default settings are those the committed results were made with
(``hrc_envs.controllers.trajopt.ROLLOUT_SETTINGS``); here the iteration cap is lowered so the
example runs in seconds. The planner's statistics of each solve are in ``controller.solves``.
"""

from __future__ import annotations

import argparse

import gymnasium

from hrc_envs.controllers.trajopt import TrajOptController
from hrc_envs.eval.rollout import run_episode


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--episode", type=int, default=0)
    p.add_argument("--max-iter", type=int, default=20)
    args = p.parse_args(argv)
    env = gymnasium.make("HRC-Handover-v0", episodes="test", episode_count=args.episode + 1)
    controller = TrajOptController(max_iter=args.max_iter)  # the rollout settings otherwise
    result = run_episode(env, controller, args.episode, env_id="HRC-Handover-v0")
    print(
        f"episode {args.episode}: success {result.success} ({result.failure or 'none'}), "
        f"{result.steps} steps, {len(controller.solves)} solves, "
        f"{result.controller_ms_per_step:.0f} ms of planning per step"
    )
    env.close()


if __name__ == "__main__":
    main()
