"""The tasks measure something: certified lists the oracle wins, a participant that keeps clear
of Pepper, and a standing Pepper that does not win."""

from __future__ import annotations

import numpy as np
import pytest

from hrc_envs.controllers.oracle import OracleController
from hrc_envs.envs import AvoidanceEnv, HandoverEnv
from hrc_envs.envs.base import DEFAULT_HORIZON
from hrc_envs.envs.episode_lists import certified_episodes
from hrc_envs.envs.participant import ParticipantSettings

COUNTS = {"handover": 4, "avoidance": 3}
CLASSES = {"handover": HandoverEnv, "avoidance": AvoidanceEnv}


def _play(env, index: int, controller=None) -> tuple[dict, list[float]]:
    """Play episode ``index``; (last info, base-to-base distances of every step)."""
    obs, info = env.reset(options={"episode": index})
    if controller is not None:
        controller.reset(None, info)
    world = env.unwrapped.world
    gaps = []
    while True:
        action = np.zeros(8) if controller is None else controller.act(obs, info)
        obs, _, terminated, truncated, info = env.step(action)
        human = world.data.xpos[world.human_base_body][:2]
        gaps.append(float(np.hypot(*(human - world.robot_state()[:2]))))
        if terminated or truncated:
            return info, gaps


@pytest.mark.parametrize("task", sorted(COUNTS))
def test_the_oracle_wins_every_episode_of_a_certified_list(task):
    episodes, certificate = certified_episodes(task, COUNTS[task], 0, None, "test", DEFAULT_HORIZON)
    assert len(episodes) == certificate.count == COUNTS[task]
    assert certificate.played == certificate.count + len(certificate.rejected)
    assert 0.0 <= certificate.rejection_rate < 1.0
    env = CLASSES[task](episode_list=episodes)
    for i in range(len(episodes)):
        info, _ = _play(env, i, OracleController())
        assert info["is_success"], (task, i, info["failure"], info["failure_contacts"])


@pytest.mark.parametrize("task", sorted(COUNTS))
def test_the_participant_keeps_clear_of_a_standing_pepper_and_pepper_does_not_win(task):
    episodes, _ = certified_episodes(task, COUNTS[task], 0, None, "test", DEFAULT_HORIZON)
    env = CLASSES[task](episode_list=episodes)
    keep_clear = ParticipantSettings().keep_clear
    for i in range(len(episodes)):
        info, gaps = _play(env, i)  # Pepper stands, arm down, for the whole episode
        assert min(gaps) >= keep_clear - 1e-6, (task, i, min(gaps))
        assert info["failure"] == "timeout" and not info["is_success"], (task, i)


@pytest.mark.parametrize("task", ["avoidance", "pick_handover"])
def test_participant_placement_keeps_pepper_off_the_humans_way(task):
    """Pepper's start (and avoidance goal) keep ``path_clearance`` from the human's way to its
    goal, and the human's part fits in the horizon at ``walk_pace`` (pick-handover: the way back
    to Pepper too)."""
    from pathlib import Path

    from hrc_envs.data.synthetic import default_dataset
    from hrc_envs.episodes import (
        FPS,
        HANDOVER_STANDOFF,
        PARTICIPANT_PLACEMENT,
        _split_recordings,
        iter_episodes,
    )

    place = PARTICIPANT_PLACEMENT
    recordings = _split_recordings(str(Path(default_dataset()).resolve()), "val")
    stream = iter_episodes(task, recordings, 0, horizon=DEFAULT_HORIZON, placement=place)
    for _, ep in zip(range(12), stream, strict=False):
        way = np.concatenate([ep.history[-1:, :2], ep.future[: ep.human_goal_frame + 1, :2]])
        ends = [ep.robot_start[:2]] + ([ep.robot_goal] if task == "avoidance" else [])
        for end in ends:
            assert np.hypot(*(way - end).T).min() >= place.path_clearance
        walk = np.linalg.norm(np.diff(way, axis=0), axis=1).sum() / place.walk_pace + 1.5
        if task == "pick_handover":
            back = float(np.hypot(*(way[-1] - ep.robot_start[:2]))) - HANDOVER_STANDOFF
            walk += max(0.0, back) / place.walk_pace + 1.5
        assert walk <= DEFAULT_HORIZON / FPS


def test_a_damaged_list_cache_is_reported_and_made_again(tmp_path, monkeypatch):
    from hrc_envs.envs import episode_lists

    path = tmp_path / "handover-list.pkl"
    monkeypatch.setattr(episode_lists, "_cache_file", lambda *args: path)
    certified_episodes.cache_clear()
    try:
        first, _ = certified_episodes("handover", 2, 0, None, "test", DEFAULT_HORIZON)
        assert path.is_file()
        path.write_bytes(path.read_bytes()[:100])  # a torn file
        certified_episodes.cache_clear()
        with pytest.warns(RuntimeWarning, match="damaged"):
            again, _ = certified_episodes("handover", 2, 0, None, "test", DEFAULT_HORIZON)
        assert [(e.recording, e.start) for e in again] == [(e.recording, e.start) for e in first]
        assert episode_lists._load(path) is not None  # written whole again
        path.write_bytes(b"not a pickle")
        certified_episodes.cache_clear()
        with pytest.warns(RuntimeWarning, match="damaged"):
            certified_episodes("handover", 1, 0, None, "test", DEFAULT_HORIZON)
    finally:
        certified_episodes.cache_clear()


def test_every_shipped_list_is_of_the_current_version_and_placement():
    """A LIST_VERSION bump or a placement change needs the shipped lists re-made
    (``python -m hrc_envs.envs.episode_lists``)."""
    import json

    from hrc_envs.envs import episode_lists
    from hrc_envs.episodes import PARTICIPANT_PLACEMENT

    for task in ("handover", "avoidance", "pick_handover"):
        for split, seed, count in episode_lists.SHIPPED_LISTS:
            path = episode_lists._shipped_file(task, split, seed, DEFAULT_HORIZON)
            shipped = json.loads(path.read_text())
            assert shipped["list_version"] == episode_lists.list_version(task), path
            assert shipped["placement"] == repr(PARTICIPANT_PLACEMENT), path
            assert len(shipped["episodes"]) == count, path
            assert shipped["played"] == count + len(shipped["rejected"]), path


@pytest.mark.parametrize("task", ["handover", "avoidance"])
def test_a_shipped_list_is_what_placement_and_the_oracle_make(task, tmp_path, monkeypatch):
    """With an empty cache a shipped list is read without certifying anything; its first
    episodes are the placement's own (same candidates, same Pepper), and a candidate it
    rejected is one the oracle loses."""
    from hrc_envs.data.synthetic import default_dataset
    from hrc_envs.envs import episode_lists
    from hrc_envs.episodes import PARTICIPANT_PLACEMENT, _split_recordings, iter_episodes

    monkeypatch.setattr(episode_lists, "_cache_file", lambda *args: tmp_path / "list.pkl")

    def no_certifying(*args):
        raise AssertionError("certified although a shipped list was at hand")

    monkeypatch.setattr(episode_lists, "_certify", no_certifying)
    certified_episodes.cache_clear()
    try:
        shipped, certificate = certified_episodes(task, 100, 0, None, "test", DEFAULT_HORIZON)
    finally:
        certified_episodes.cache_clear()
    assert len(shipped) == 100 and certificate.played == 100 + len(certificate.rejected)
    directory = str(default_dataset().resolve())
    stream = iter_episodes(
        task,
        _split_recordings(directory, "test"),
        0,
        horizon=DEFAULT_HORIZON,
        placement=PARTICIPANT_PLACEMENT,
    )
    first_lost = certificate.rejected[0]
    placed = [next(stream) for _ in range(max(first_lost + 1, 4))]
    won = [ep for ep in placed if ep.index not in certificate.rejected][:3]
    for fresh, listed in zip(won, shipped[:3], strict=True):
        assert (fresh.recording, fresh.start) == (listed.recording, listed.start)
        assert np.array_equal(fresh.robot_start, listed.robot_start)
        assert np.array_equal(fresh.future, listed.future)
    env = CLASSES[task](episode_list=[placed[first_lost]])  # the oracle loses it again
    info, _ = _play(env, 0, OracleController())
    assert not info["is_success"]


def test_a_shipped_list_for_other_data_is_not_used(tmp_path, monkeypatch):
    import json

    from hrc_envs.data.synthetic import default_dataset
    from hrc_envs.envs import episode_lists

    source = episode_lists._shipped_file("handover", "test", 0, DEFAULT_HORIZON)
    shipped = json.loads(source.read_text())
    directory = str(default_dataset().resolve())
    monkeypatch.setattr(episode_lists, "SHIPPED_DIR", tmp_path)
    target = episode_lists._shipped_file("handover", "test", 0, DEFAULT_HORIZON)
    target.write_text(json.dumps(shipped))
    state = episode_lists._shipped_state("handover", "test", 0, DEFAULT_HORIZON, directory)
    assert state is not None and len(state["accepted"]) == 100
    shipped["episodes"][5]["frames"] = "0" * 16  # as if the recordings were different
    target.write_text(json.dumps(shipped))
    assert episode_lists._shipped_state("handover", "test", 0, DEFAULT_HORIZON, directory) is None
    shipped["list_version"] = -1
    target.write_text(json.dumps(shipped))
    assert episode_lists._shipped_state("handover", "test", 0, DEFAULT_HORIZON, directory) is None
