"""The native vector env (``gymnasium.make_vec``) against single envs with the same seeds.

The batched predictor step (hrc_envs.envs.humans.GoalHumanBatch on a BatchInferenceStepper) is the
same float32 GRU maths as N batch-1 steps, but a matrix product over 16 rows may sum in another
order than over one row, so observations agree to float32
rounding (about 1e-4 after 40 steps here), not bit for bit; everything discrete (terminations,
truncations, success, failure, object holder) must agree exactly.
"""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import hrc_envs  # noqa: F401
from hrc_envs.envs.humans import GoalHuman, GoalHumanBatch, ReplayHuman
from hrc_envs.envs.vector import HRCVectorEnv
from hrc_envs.errors import HrcEnvsError, InvalidInputError, UnknownNameError
from hrc_envs.predict import ZeroVelocity
from hrc_envs.predict.recurrent import BatchInferenceStepper, InferenceStepper

EPISODES = 8
"""Episodes per list: a short certified list keeps the suite fast on a clean cache."""
OBS_ATOL = 2e-3
REWARD_ATOL = 1e-3


def _singles(n: int, env_id: str = "HRC-Handover-v0", **kwargs):
    return [gymnasium.make(env_id, episode_count=EPISODES, **kwargs) for _ in range(n)]


def _run_against_singles(vec, singles, steps, seed, rng, same_step=False):
    n = len(singles)
    obs, _ = vec.reset(seed=seed)
    single_obs = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    np.testing.assert_allclose(obs, np.stack(single_obs), atol=OBS_ATOL)
    autoreset = [False] * n
    ends = 0
    for _ in range(steps):
        actions = rng.uniform(-1.0, 1.0, (n, 8)).astype(np.float32)
        obs, rewards, terms, truncs, infos = vec.step_list(actions)
        for i, env in enumerate(singles):
            if autoreset[i]:
                o, info = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, info = env.step(actions[i])
            autoreset[i] = (te or tr) and not same_step
            assert (bool(terms[i]), bool(truncs[i])) == (te, tr)
            assert rewards[i] == pytest.approx(r, abs=REWARD_ATOL)
            got = infos[i]
            if same_step and (te or tr):
                ends += 1
                np.testing.assert_allclose(got["final_obs"], o, atol=OBS_ATOL)
                assert got["final_info"]["is_success"] == info["is_success"]
                assert got["final_info"]["failure"] == info["failure"]
                o, info = env.reset()
            assert got["is_success"] == info["is_success"]
            assert got["failure"] == info["failure"]
            assert got["object_holder"] == info["object_holder"]
            assert got["task"]["episode"] == info["task"]["episode"]
            np.testing.assert_allclose(obs[i], o, atol=OBS_ATOL)
            ends += int(te or tr) if not same_step else 0
    return ends


def test_make_vec_uses_the_native_vector_env():
    vec = gymnasium.make_vec("HRC-Handover-v0", num_envs=2, episode_count=EPISODES)
    assert isinstance(vec.unwrapped, HRCVectorEnv)
    assert vec.observation_space.shape == (2, *vec.single_observation_space.shape)
    assert vec.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    vec.close()


def test_vector_env_steps_as_single_envs_with_the_same_seeds_over_resets():
    n = 2
    vec = HRCVectorEnv("HRC-Handover-v0", n, episode_count=EPISODES, horizon=20)
    singles = _singles(n, horizon=20, max_episode_steps=20)
    ends = _run_against_singles(vec, singles, 48, seed=11, rng=np.random.default_rng(1))
    assert ends >= n  # every sub-env went through at least one reset


def test_same_step_autoreset_reports_final_observation_and_info():
    n = 2
    vec = HRCVectorEnv(
        "HRC-Handover-v0",
        n,
        episode_count=EPISODES,
        autoreset_mode="SameStep",
        episodes="test",
        horizon=20,
    )
    ends = _run_against_singles(
        vec, _singles(n, episodes="test", horizon=20, max_episode_steps=20), 42, seed=5,
        rng=np.random.default_rng(2),
        same_step=True,
    )  # fmt: skip
    assert ends >= n


def test_humans_are_stepped_in_one_batched_predictor_call_per_step(monkeypatch):
    vec = HRCVectorEnv("HRC-Handover-v0", 4, episode_count=EPISODES)
    vec.reset(seed=0)
    calls = []
    original = BatchInferenceStepper.step

    def counting(self, goals=None):
        calls.append(np.shape(goals))
        return original(self, goals)

    def forbidden(*args, **kwargs):
        raise AssertionError("a per-env predictor call in the vector env")

    monkeypatch.setattr(BatchInferenceStepper, "step", counting)
    monkeypatch.setattr(InferenceStepper, "step", forbidden)
    monkeypatch.setattr(vec.predictor, "step", forbidden)
    for _ in range(3):
        vec.step(np.zeros((4, 8), dtype=np.float32))
    assert calls == [(4, 6)] * 3


def test_a_sub_env_reset_mid_episode_re_encodes_only_its_row():
    """Sub-env 1 restarts (another seed) after 5 steps while 0 and 2 go on: all three still
    step as single envs, so the reset row got its new history and the others kept theirs."""
    n = 3
    vec = HRCVectorEnv("HRC-Handover-v0", n, episode_count=EPISODES)
    singles = _singles(n)
    rng = np.random.default_rng(3)
    vec.reset(seed=20)
    for i, env in enumerate(singles):
        env.reset(seed=20 + i)
    for t in range(12):
        if t == 5:
            mask = np.array([False, True, False])
            obs, _ = vec.reset(seed=[None, 99, None], options={"reset_mask": mask})
            o, _ = singles[1].reset(seed=99)
            np.testing.assert_allclose(obs[1], o, atol=OBS_ATOL)
        actions = rng.uniform(-1.0, 1.0, (n, 8)).astype(np.float32)
        obs, rewards, terms, truncs, _ = vec.step_list(actions)
        for i, env in enumerate(singles):
            o, r, te, tr, _ = env.step(actions[i])
            assert (bool(terms[i]), bool(truncs[i])) == (te, tr)
            assert rewards[i] == pytest.approx(r, abs=REWARD_ATOL)
            np.testing.assert_allclose(obs[i], o, atol=OBS_ATOL)


@pytest.mark.parametrize(("fast", "size"), [(True, 3), (False, 3), (True, 1)])
def test_goal_human_batch_rows_step_as_single_goal_humans(fast, size):
    """GoalHumanBatch (batched inference stepper, general predictor step, a batch of one)
    against one GoalHuman per row, with the last row reset to another episode half-way."""
    env = gymnasium.make("HRC-Handover-v0", episode_count=EPISODES).unwrapped
    model, episodes = env.predictor, env.episodes
    batched = [GoalHuman(model, fast=fast) for _ in range(size)]
    alone = [GoalHuman(model, fast=fast) for _ in range(size)]
    batch = GoalHumanBatch(batched)
    assert batch.fast is fast and all(h.batch is batch for h in batched)
    for i in range(size):
        batched[i].reset(episodes[i], 40)
        alone[i].reset(episodes[i], 40)
    goals = np.random.default_rng(4).uniform(-1.0, 1.0, (10, size, 6)) + [1.0, 0.0, 1.0] * 2
    for t, g in enumerate(goals):
        if t == 4:
            batched[-1].reset(episodes[5], 40)
            alone[-1].reset(episodes[5], 40)
        batch.step(g)
        for i in range(size):
            got, expected = batched[i].step(g[i]), alone[i].step(g[i])
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-4)


def test_goal_human_batch_refuses_misuse_with_clear_errors():
    env = gymnasium.make("HRC-Handover-v0", episode_count=EPISODES).unwrapped
    model, episode = env.predictor, env.episodes[0]
    humans = [GoalHuman(model) for _ in range(2)]
    batch = GoalHumanBatch(humans)
    humans[0].reset(episode, 40)
    with pytest.raises(HrcEnvsError, match=r"row\(s\) \[1\] were never reset"):
        batch.step(np.zeros((2, 6)))
    humans[1].reset(episode, 40)
    with pytest.raises(HrcEnvsError, match="call the batch's step"):
        humans[0].step(np.zeros(6))
    with pytest.raises(InvalidInputError, match=r"finite \[2, 6\]"):
        batch.step(np.zeros((3, 6)))
    batch.step(np.zeros((2, 6)), rows=[0])
    with pytest.raises(HrcEnvsError, match="human_goal"):
        humans[0].step(np.ones(6))
    with pytest.raises(HrcEnvsError, match="call the batch's step"):
        humans[1].step(np.zeros(6))  # row 1 was not among the stepping rows
    assert humans[0].step(np.zeros(6)).shape == (66,)
    with pytest.raises(InvalidInputError, match="one GoalHumanBatch"):
        GoalHumanBatch(humans)
    with pytest.raises(InvalidInputError, match="share one predictor"):
        GoalHumanBatch([GoalHuman(model), GoalHuman(ZeroVelocity())])
    with pytest.raises(InvalidInputError, match="GoalHuman"):
        GoalHumanBatch([ReplayHuman()])


def test_batched_info_has_masks_and_per_env_values():
    vec = HRCVectorEnv("HRC-Handover-v0", 2, episode_count=EPISODES)
    vec.reset(seed=0)
    _, _, _, _, info = vec.step(np.zeros((2, 8), dtype=np.float32))
    assert info["is_success"].shape == (2,) and info["_is_success"].all()
    assert info["task"]["step"].tolist() == [1, 1]


def test_reset_takes_one_episode_index_per_sub_env():
    vec = HRCVectorEnv("HRC-Handover-v0", 2, episode_count=EPISODES, episodes="test")
    _, info = vec.reset(seed=0, options={"episode": [3, 7]})
    assert info["task"]["episode"].tolist() == [3, 7]


def test_bad_actions_raise_and_leave_every_sub_env_unchanged_wide_ones_are_clipped():
    vec = HRCVectorEnv("HRC-Handover-v0", 2, episode_count=EPISODES)
    obs, _ = vec.reset(seed=0)
    bad = np.zeros((2, 8))
    bad[1, 3] = np.nan
    with pytest.raises(InvalidInputError, match="sub-env 1"):
        vec.step(bad)
    with pytest.raises(InvalidInputError, match=r"\(2, 8\)"):
        vec.step(np.zeros((3, 8)))
    assert [env._t for env in vec.envs] == [0, 0]
    good, *_ = vec.step(np.zeros((2, 8)))
    assert good.shape == obs.shape
    wide = np.zeros((2, 8))
    wide[1, :2] = 4.0  # one row out of range: clipped and counted in that sub-env only
    _, _, _, _, info = vec.step(wide)
    assert info["action_clipped"].tolist() == [0, 2]


def test_step_before_reset_and_bad_arguments_are_errors():
    vec = HRCVectorEnv("HRC-Handover-v0", 1, episode_count=EPISODES)
    with pytest.raises(InvalidInputError, match="reset"):
        vec.step(np.zeros((1, 8)))
    with pytest.raises(InvalidInputError, match="num_envs"):
        HRCVectorEnv("HRC-Handover-v0", 0, episode_count=EPISODES)
    with pytest.raises(InvalidInputError, match="NextStep"):
        HRCVectorEnv("HRC-Handover-v0", 1, episode_count=EPISODES, autoreset_mode="sometimes")
    with pytest.raises(UnknownNameError, match="HRC-Handover-v0"):
        HRCVectorEnv("HRC-Handoff-v0", 1)


def _same(a, b) -> bool:
    """Deep equality of batched infos (arrays by value and dtype, objects by value)."""
    if isinstance(a, dict) or isinstance(b, dict):
        return (
            isinstance(a, dict)
            and isinstance(b, dict)
            and list(a) == list(b)
            and all(_same(a[k], b[k]) for k in a)
        )
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)):
            return False
        if a.dtype != b.dtype or a.shape != b.shape:
            return False
        if a.dtype == object:
            return all(_same(x, y) for x, y in zip(a.ravel(), b.ravel(), strict=True))
        return bool(np.array_equal(a, b, equal_nan=True))
    if isinstance(a, tuple | list):
        return type(a) is type(b) and len(a) == len(b) and all(map(_same, a, b))
    if a is b:
        return True
    try:
        return bool(a == b)
    except (TypeError, ValueError):
        return repr(a) == repr(b)


@pytest.mark.parametrize("n", [1, 3])
def test_batched_infos_are_what_inserting_each_sub_env_info_in_turn_gives(n):
    vec = HRCVectorEnv(
        "HRC-Handover-v0", n, episode_count=EPISODES, autoreset_mode="SameStep", horizon=12
    )

    def one_by_one(infos):
        out: dict = {}
        for i, info in enumerate(infos):
            if info is not None:
                out = vec._add_info(out, info, i)
        return out

    _, infos = vec.reset_list(seed=3)
    assert _same(vec._batch_infos(infos), one_by_one(infos))
    if n == 3:
        _, infos = vec.reset_list(options={"reset_mask": np.array([False, True, False])})
        assert infos[0] is None and infos[2] is None
        assert _same(vec._batch_infos(infos), one_by_one(infos))
    rng = np.random.default_rng(4)
    finals = 0
    for _ in range(30):
        *_, infos = vec.step_list(rng.uniform(-1, 1, (n, 8)))
        finals += sum("final_info" in info for info in infos)
        assert _same(vec._batch_infos(infos), one_by_one(infos))
    assert finals >= n  # the final_obs / final_info entries were covered
    # values that do not fit a typed array (a None after floats, a shape change) are boxed
    mixed = [{"a": 1.5, "b": np.zeros(2)}, {"a": None, "b": np.zeros(3)}, None][:n]
    assert _same(vec._batch_infos(mixed), one_by_one(mixed))
    vec.close()


def test_sharded_vector_env_steps_as_single_envs_with_the_same_seeds():
    """workers=2: sub-envs 1 and 2 run in a worker process; the transitions are still those of single
    envs seeded seed + i, through episode ends (NEXT_STEP autoreset)."""
    n = 3
    vec = HRCVectorEnv("HRC-Handover-v0", n, workers=2, episode_count=EPISODES, horizon=20)
    assert vec.workers == 2
    with pytest.raises(HrcEnvsError, match="get_attr"):
        _ = vec.envs
    singles = _singles(n, horizon=20, max_episode_steps=20)
    ends = _run_against_singles(vec, singles, 46, seed=11, rng=np.random.default_rng(1))
    assert ends >= n
    assert vec.get_attr("episode_index") == tuple(s.unwrapped.episode_index for s in singles)
    assert vec.call("human_heading") is not None
    vec.set_attr("handover_distance", [0.1, 0.2, 0.3])
    assert vec.get_attr("handover_distance") == (0.1, 0.2, 0.3)
    vec.apply([2, 0], "set", "handover_distance", 0.25)  # across both shards
    assert vec.apply([0, 1, 2], "get", "handover_distance") == [0.25, 0.2, 0.25]
    (heading,) = vec.apply([2], "call", "human_heading")
    assert heading == pytest.approx(singles[2].unwrapped.human_heading(), abs=1e-3)
    with pytest.raises(InvalidInputError, match="out of range"):
        vec.apply([3], "get", "handover_distance")
    _, info = vec.reset(seed=0, options={"episode": [1, 2, 3]})
    assert info["task"]["episode"].tolist() == [1, 2, 3]
    vec.close()


def test_a_worker_error_is_raised_in_the_caller_not_a_hang():
    with pytest.raises(InvalidInputError, match="horizon"):
        HRCVectorEnv("HRC-Handover-v0", 2, workers=2, episode_count=EPISODES, horizon=0)
    vec = HRCVectorEnv("HRC-Handover-v0", 2, workers=2, episode_count=EPISODES)
    vec.reset(seed=0)
    with pytest.raises(AttributeError, match="no_such_method"):
        vec.call("no_such_method")  # raised here and in the worker: both answers gathered
    with pytest.raises(AttributeError, match=r"shard 1 .*traceback"):
        vec._remote(1).request("call_with", "no_such_method", (), {})
    obs, *_ = vec.step(np.zeros((2, 8)))  # the shards are still in step
    assert obs.shape == (2, vec.single_observation_space.shape[0])
    vec._remote(1)._process.kill()
    with pytest.raises(HrcEnvsError, match="died"):
        vec.step(np.zeros((2, 8)))
    vec.close()
