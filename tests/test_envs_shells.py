"""The Gymnasium, vector and PettingZoo envs are shells over the same task objects
(:mod:`hrc_envs.envs.tasks`): same episode and actions, same robot transitions."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from test_envs_support import controllable_predictor, episodes

import hrc_envs  # noqa: F401
from hrc_envs.envs import HandoverEnv, HandoverTask, HRCEnv, parallel_env
from hrc_envs.envs.observations import COMMON_FIELDS, TIME_FIELDS
from hrc_envs.envs.registration import ENV_IDS
from hrc_envs.envs.tasks import TASKS, AvoidanceTask, Task
from hrc_envs.envs.vector import HRCVectorEnv
from hrc_envs.errors import HrcEnvsError, InvalidInputError

IDS = {
    "handover": "HRC-Handover-v0",
    "avoidance": "HRC-Avoidance-v0",
    "pick_handover": "HRC-PickHandover-v0",
}
STEPS = 12


@pytest.mark.parametrize("task", sorted(IDS))
def test_gymnasium_vector_and_pettingzoo_envs_give_the_same_robot_transitions(task, monkeypatch):
    predictor = controllable_predictor()
    kwargs = {"episode_list": episodes(task), "predictor": predictor}
    single = gymnasium.make(IDS[task], human="optimized", **kwargs)
    vector = HRCVectorEnv(IDS[task], 1, human="optimized", **kwargs)
    multi = parallel_env(task, human_action="controls", **kwargs)
    shells = (single.unwrapped, vector.envs[0], multi.env)
    assert all(type(env.task) is TASKS[task] for env in shells)
    assert len({id(env.task) for env in shells}) == 3  # one task object per env, one class

    evaluated = []
    evaluate = TASKS[task].evaluate

    def counted(self, *args):
        evaluated.append(self)
        return evaluate(self, *args)

    monkeypatch.setattr(TASKS[task], "evaluate", counted)

    obs, _ = single.reset(seed=0, options={"episode": 1})
    vec_obs, _ = vector.reset(seed=0, options={"episode": 1})
    multi_obs, _ = multi.reset(seed=0, options={"episode": 1})
    assert np.array_equal(vec_obs[0], obs) and np.array_equal(multi_obs["robot"], obs)
    rng = np.random.default_rng(0)
    scale = multi.human_control_scale
    for step in range(STEPS):
        action = rng.uniform(-1.0, 1.0, 8)
        action[0] = abs(action[0])
        u = rng.uniform(-1.0, 1.0, multi.action_space("human").shape)
        # the human gets the same controls in every shell (PettingZoo: through its agent)
        single.unwrapped.set_human_controls(u[None] * scale)
        vector.envs[0].set_human_controls(u[None] * scale)
        obs, reward, terminated, truncated, info = single.step(action)
        vec_obs, rewards, terms, truncs, vec_infos = vector.step_list(action[None])
        observations, multi_rewards, terminations, truncations, infos = multi.step(
            {"robot": action, "human": u}
        )
        assert np.array_equal(vec_obs[0], obs), step
        assert np.array_equal(observations["robot"], obs), step
        assert rewards[0] == reward == multi_rewards["robot"], step
        assert (bool(terms[0]), bool(truncs[0])) == (terminated, truncated), step
        assert (terminations["robot"], truncations["robot"]) == (terminated, truncated), step
        for other in (vec_infos[0], infos["robot"]):
            assert other["is_success"] == info["is_success"]
            assert other["failure"] == info["failure"]
            for term in single.unwrapped.REWARD_TERMS:
                assert other[f"reward_{term}"] == info[f"reward_{term}"]
        if terminated or truncated:
            break
    assert len(evaluated) == 3 * (step + 1)  # every shell steps through its task object
    assert {id(t) for t in evaluated} == {id(env.task) for env in shells}


def test_env_classes_publish_their_tasks_layout_and_reward_terms():
    for env_id, entry in ENV_IDS.items():
        module, name = entry.split(":")
        cls = getattr(__import__(module, fromlist=[name]), name)
        task = cls.TASK_CLASS
        assert issubclass(task, Task) and TASKS[cls.TASK] is task, env_id
        assert cls.REWARD_TERMS == task.REWARD_TERMS
        assert cls.OBSERVATION_FIELDS == (*COMMON_FIELDS, *task.FIELDS, *TIME_FIELDS)


def test_an_env_refuses_another_tasks_object():
    class Mixed(HandoverEnv):
        def __init__(self, **kwargs):
            HRCEnv.__init__(self, AvoidanceTask(), **kwargs)

    with pytest.raises(InvalidInputError, match="Mixed drives a HandoverTask, got AvoidanceTask"):
        Mixed(episode_list=episodes("handover"))
    with pytest.raises(HrcEnvsError, match="shared base"):
        HRCEnv(HandoverTask())
    task = HandoverTask(facing_angle=0.5)
    assert task.facing_angle == 0.5 and task.world is None
