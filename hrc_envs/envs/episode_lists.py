"""The environments' episode lists: placed for the participant and certified winnable.

A list is drawn with :func:`hrc_envs.episodes.iter_episodes` and
:data:`~hrc_envs.episodes.PARTICIPANT_PLACEMENT` (Pepper's start and goal clear of the human's
path and of the furniture, the human's stop off Pepper's line), then every candidate is played
once in its environment, with the default human (the participant with the shipped predictor),
by the privileged :class:`~hrc_envs.controllers.oracle.OracleController`. A candidate the oracle
does not win is rejected; the list is the first ``count`` that it wins, so a shorter list is a
prefix of a longer one with the same seed. The certificate (:class:`Certificate`) says how many
candidates were played and rejected.

Lists are cached on disk, because a list of 100 costs about a minute to certify: under
:func:`hrc_envs.data.synthetic.cache.cache_root`, keyed by task, split, seed, horizon, the data
(folder, recordings' names, sizes and modification times), the placement's settings and
:data:`LIST_VERSION`. Files are written atomically; a damaged one is reported (a
``RuntimeWarning``) and made again. Bump :data:`LIST_VERSION` whenever the human, the oracle, the
placement or the task rules change, and re-make the shipped lists.

The package ships the lists of :data:`SHIPPED_LISTS` for the default synthetic data set
(:data:`SHIPPED_DIR`, made by ``python -m hrc_envs.envs.episode_lists``): each episode's
candidate index, Pepper's placement and a digest of its recorded frames. With an empty cache a
list is rebuilt from them in about a second when the version, the placement settings and every
digest match (other data: certified as above).
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import pickle
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hrc_envs.episodes import (
    PARTICIPANT_PLACEMENT,
    SPLITS,
    TASKS,
    Episode,
    _split_recordings,
    iter_episodes,
    recorded_episode,
)
from hrc_envs.errors import InvalidInputError, UnknownNameError
from hrc_envs.files import atomic_write, atomic_write_text

__all__ = ["LIST_VERSION", "Certificate", "certified_episodes"]

LIST_VERSION = 2
"""Version of the certified lists (part of the cache key); a task in :data:`TASK_LIST_VERSIONS`
has its own (bump that one when a change acts on that task only)."""

TASK_LIST_VERSIONS: dict[str, int] = {"avoidance": 3}
"""Per-task versions: avoidance 3, the participant routes behind a moving Pepper's sweep
(:attr:`~hrc_envs.envs.participant.ParticipantSettings.sweep`; it acts on a recorded way only,
so the handover and pick-handover lists, played with a Pepper that stands during the pick, stay
as they were)."""


def list_version(task: str) -> int:
    """The list version of ``task`` (its own, else :data:`LIST_VERSION`)."""
    return TASK_LIST_VERSIONS.get(task, LIST_VERSION)


_BATCH = 16


@dataclass(frozen=True)
class Certificate:
    """How a certified list was made.

    Attributes:
        task, split, seed, horizon: what the list is.
        count: episodes in the list (all won by the oracle when it was made).
        played: candidates the oracle played to find them.
        rejected: original candidate indices (in :func:`iter_episodes` order) the oracle lost.
    """

    task: str
    split: str
    seed: int
    horizon: int
    count: int
    played: int
    rejected: tuple[int, ...]

    @property
    def rejection_rate(self) -> float:
        """Share of the played candidates that were rejected."""
        return len(self.rejected) / self.played if self.played else 0.0


def _data_fingerprint(directory: str) -> str:
    """What the list depends on besides the code: the data folder, its recordings (names,
    sizes and modification times: a regenerated or edited data set gets new lists) and the
    placement's settings."""
    parts = [directory, repr(PARTICIPANT_PLACEMENT)]
    folder = Path(directory)
    if folder.is_dir():
        for entry in sorted(folder.iterdir()):
            if entry.suffix == ".hdf5":
                stat = entry.stat()
                parts.append(f"{entry.name}:{stat.st_size}:{stat.st_mtime_ns}")
    return hashlib.sha1("\n".join(parts).encode("utf-8")).hexdigest()[:10]


def _cache_file(task: str, split: str, seed: int, horizon: int, directory: str) -> Path:
    from hrc_envs.data.synthetic.cache import cache_root

    digest = _data_fingerprint(directory)
    name = f"{task}-{split}-seed{seed}-h{horizon}-{digest}-v{list_version(task)}.pkl"
    return cache_root() / "episode_lists" / name


_STATE_KEYS = frozenset({"accepted", "played", "rejected", "exhausted"})


def _load(path: Path) -> dict[str, Any] | None:
    """The cached state of a list, or None when there is none; a damaged file is reported
    (one warning) and made again."""
    if not path.is_file():
        return None
    try:
        with path.open("rb") as f:
            state = pickle.load(f)
        if not isinstance(state, dict) or set(state) != _STATE_KEYS:
            raise ValueError("not an episode-list state")
        return state
    except Exception as exc:  # any damage: a torn, truncated or foreign file
        warnings.warn(
            f"the cached episode list {path} is damaged ({type(exc).__name__}: {exc}); "
            "making it again",
            RuntimeWarning,
            stacklevel=3,
        )
        return None


SHIPPED_DIR = Path(__file__).resolve().parent / "shipped_lists"
"""Certified lists shipped with the package for the default synthetic data set (JSON, one per
task, split, seed and horizon): a fresh machine builds them from the recordings in a second
instead of certifying them for minutes."""


def _frames_digest(episode: Episode) -> str:
    """A digest of the recorded frames an episode plays (history and future)."""
    frames = np.ascontiguousarray(np.concatenate([episode.history, episode.future]))
    return hashlib.sha1(frames.astype(np.float64).tobytes()).hexdigest()[:16]


def _shipped_file(task: str, split: str, seed: int, horizon: int) -> Path:
    return SHIPPED_DIR / f"{task}-{split}-seed{seed}-h{horizon}.json"


def _array(value: Any) -> np.ndarray | None:
    return None if value is None else np.array(value, dtype=float)


def _shipped_state(
    task: str, split: str, seed: int, horizon: int, directory: str
) -> dict[str, Any] | None:
    """The state of a shipped list when it was made on exactly this data, else None: the list
    version and placement settings must match and every episode's recorded frames must have
    the digest they had when the list was certified."""
    path = _shipped_file(task, split, seed, horizon)
    if not path.is_file():
        return None
    shipped = json.loads(path.read_text())
    if shipped["list_version"] != list_version(task) or shipped["placement"] != repr(
        PARTICIPANT_PLACEMENT
    ):
        return None
    recordings = {r.name: r for r in _split_recordings(directory, split)}
    history = 20  # iter_episodes' history_frames
    accepted = []
    for entry in shipped["episodes"]:
        rec = recordings.get(entry["recording"])
        start = entry["start"]
        if rec is None or not history <= start <= rec.num_frames - horizon:
            return None
        episode = recorded_episode(
            task,
            entry["index"],
            rec,
            start,
            horizon,
            history,
            robot_start=_array(entry["robot_start"]),
            robot_goal=_array(entry["robot_goal"]),
            human_goal=_array(entry["human_goal"]),
            human_goal_frame=entry["human_goal_frame"],
            object=entry["object"],
        )
        if _frames_digest(episode) != entry["frames"] or episode.layout != entry["layout"]:
            return None
        accepted.append(episode)
    return {
        "accepted": accepted,
        "played": shipped["played"],
        "rejected": list(shipped["rejected"]),
        "exhausted": shipped["exhausted"],
    }


def ship_list(task: str, split: str, seed: int, count: int, horizon: int = 160) -> Path:
    """Certify a list on the default synthetic data set (or take it from the cache) and write
    it to :data:`SHIPPED_DIR` (maintainers: after a :data:`LIST_VERSION` bump,
    ``python -m hrc_envs.envs.episode_lists``)."""
    certified_episodes(task, count, seed, None, split, horizon)  # certify (or read the cache)
    from hrc_envs.data.synthetic import default_dataset

    directory = str(Path(default_dataset()).resolve())
    state = _load(_cache_file(task, split, seed, horizon, directory))
    assert state is not None

    def listed(value: Any) -> Any:
        return None if value is None else [float(x) for x in value]

    last = state["accepted"][count - 1].index
    episodes = [
        {
            "index": ep.index,
            "recording": ep.recording,
            "start": ep.start,
            "layout": ep.layout,
            "robot_start": listed(ep.robot_start),
            "robot_goal": listed(ep.robot_goal),
            "human_goal": listed(ep.human_goal),
            "human_goal_frame": ep.human_goal_frame,
            "object": ep.object,
            "frames": _frames_digest(ep),
        }
        for ep in state["accepted"][:count]
    ]
    shipped = {
        "task": task,
        "split": split,
        "seed": seed,
        "horizon": horizon,
        "list_version": list_version(task),
        "placement": repr(PARTICIPANT_PLACEMENT),
        "data": Path(directory).name,
        "played": last + 1,
        "rejected": [r for r in state["rejected"] if r <= last],
        "exhausted": False,
        "episodes": episodes,
    }
    path = _shipped_file(task, split, seed, horizon)
    return atomic_write_text(path, json.dumps(shipped, indent=0) + "\n")


SHIPPED_LISTS: tuple[tuple[str, int, int], ...] = (
    ("train", 0, 100),  # gymnasium.make's default list
    ("val", 0, 40),  # training's validation curve, settings
    ("test", 0, 100),  # the comparisons
    ("test", 1, 100),  # the second list seed of the comparisons
)
"""(split, seed, count) of the lists shipped for every task."""


def _play(env: Any, index: int) -> bool:
    from hrc_envs.controllers.oracle import OracleController

    oracle = OracleController()
    obs, info = env.reset(options={"episode": index})
    oracle.reset(None, info)
    while True:
        obs, _, terminated, truncated, info = env.step(oracle.act(obs, info))
        if terminated or truncated:
            return bool(info["is_success"])


def _certify(task: str, candidates: list[Episode], horizon: int) -> list[bool]:
    from hrc_envs.envs.avoidance import AvoidanceEnv
    from hrc_envs.envs.handover import HandoverEnv
    from hrc_envs.envs.pick_handover import PickHandoverEnv

    cls = {"handover": HandoverEnv, "avoidance": AvoidanceEnv, "pick_handover": PickHandoverEnv}
    env = cls[task](episode_list=candidates, horizon=horizon)
    try:
        return [_play(env, i) for i in range(len(candidates))]
    finally:
        env.close()


def _save(path: Path, state: dict[str, Any]) -> None:
    """Write the list's state atomically (a reader never sees a torn file)."""
    atomic_write(path, lambda tmp: tmp.write_bytes(pickle.dumps(state)))


@functools.lru_cache(maxsize=32)
def certified_episodes(
    task: str, count: int | None, seed: int, data_dir: str | None, split: str, horizon: int
) -> tuple[tuple[Episode, ...], Certificate]:
    """The first ``count`` oracle-won episodes of ``task`` (see the module's description);
    ``count=None``: every candidate is played and all the won ones are returned (the
    certificate of the whole split).

    Raises:
        UnknownNameError: unknown split. InvalidInputError: the candidates ran out before
            ``count`` episodes were won.
    """
    if split not in SPLITS:
        raise UnknownNameError(f"unknown split {split!r}; valid splits: {', '.join(SPLITS)}")
    if data_dir is None:
        from hrc_envs.data.synthetic import default_dataset

        data_dir = str(default_dataset())
    directory = str(Path(data_dir).resolve())
    path = _cache_file(task, split, seed, horizon, directory)
    state = _load(path)
    if state is None:
        state = _shipped_state(task, split, seed, horizon, directory)
        if state is not None:
            _save(path, state)
    if state is None:
        state = {"accepted": [], "played": 0, "rejected": [], "exhausted": False}
    want = math.inf if count is None else count
    if len(state["accepted"]) < want and not state["exhausted"]:
        recordings = _split_recordings(directory, split)
        stream = iter_episodes(
            task, recordings, seed, horizon=horizon, placement=PARTICIPANT_PLACEMENT
        )
        for _ in range(state["played"]):  # skip what was played before
            next(stream, None)
        while len(state["accepted"]) < want:
            batch = [ep for _, ep in zip(range(_BATCH), stream, strict=False)]
            if not batch:
                state["exhausted"] = True
                break
            for episode, won in zip(batch, _certify(task, batch, horizon), strict=True):
                if won:
                    state["accepted"].append(episode)
                else:
                    state["rejected"].append(episode.index)
            state["played"] += len(batch)
            _save(path, state)  # after every batch: an interrupted certification resumes
        _save(path, state)
    accepted = state["accepted"]
    if count is None:
        count = len(accepted)
        if not count:
            raise InvalidInputError(f"no {task} episode of the {split!r} split could be certified")
    if len(accepted) < count:
        raise InvalidInputError(
            f"only {len(accepted)} of {count} {task} episodes of the {split!r} split could be "
            "certified; use fewer episodes or more data"
        )
    episodes = tuple(
        Episode(**{**ep.__dict__, "index": i}) for i, ep in enumerate(accepted[:count])
    )
    # the certificate of exactly this prefix: candidates played up to its last episode
    last = accepted[count - 1].index
    if count == len(accepted) and state["exhausted"]:
        last = state["played"] - 1  # the whole split: every candidate played
    rejected = tuple(r for r in state["rejected"] if r <= last)
    certificate = Certificate(task, split, seed, horizon, count, last + 1, rejected)
    return episodes, certificate


if __name__ == "__main__":  # python -m hrc_envs.envs.episode_lists: re-make the shipped lists
    for _task in TASKS:
        for _split, _seed, _count in SHIPPED_LISTS:
            print(ship_list(_task, _split, _seed, _count), flush=True)
