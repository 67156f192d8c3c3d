"""The two-agent PettingZoo environment: the robot and the human both act.

    python examples/pettingzoo_loop.py [--steps 40]

The human's action here is a goal offset for the goal-conditioned predictor (``human_action=
"goal"``); both agents act at random, which is enough to see the loop and the rewards.
"""

from __future__ import annotations

import argparse

import hrc_envs


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--task", default="handover")
    p.add_argument("--steps", type=int, default=40)
    args = p.parse_args(argv)
    env = hrc_envs.parallel_env(args.task, episode_count=3)
    env.reset(seed=0)
    for agent in env.agents:
        env.action_space(agent).seed(0)
    totals = {agent: 0.0 for agent in env.possible_agents}
    for step in range(args.steps):
        actions = {agent: env.action_space(agent).sample() for agent in env.agents}
        _, rewards, _, _, infos = env.step(actions)
        for agent, reward in rewards.items():
            totals[agent] += reward
        if not env.agents:  # the episode ended for both
            print(f"episode over after {step + 1} steps: {infos['robot']['failure']}")
            env.reset()
    print("returns:", {agent: round(total, 2) for agent, total in totals.items()})
    env.close()


if __name__ == "__main__":
    main()
