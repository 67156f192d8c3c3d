"""A native vectorised form of the HRC task environments (``gymnasium.make_vec``).

:class:`HRCVectorEnv` runs ``num_envs`` copies of one task environment in one process. Each
sub-env is the ordinary single environment (its own :class:`~hrc_envs.envs.world.World`, i.e. its
own ``MjData``, episode list, random generator and task object, :mod:`hrc_envs.envs.tasks`), so
physics, rewards, observations and infos are exactly the single env's code, driven through its
public methods. What is batched is the human: with the default ``goal`` human,
all sub-envs share one predictor and their humans form one
:class:`~hrc_envs.envs.humans.GoalHumanBatch`, so every vector step makes **one** batched
predictor step for all humans (a :class:`~hrc_envs.predict.recurrent.BatchInferenceStepper`
over ``num_envs`` rows; a sub-env that resets re-encodes only its row) instead of ``num_envs``
batch-1 steps. Each row gets the goal its sub-env's last info reported
(``info["task"]["human_goal"]``, the goal that env's next step passes to its human; the human
checks they agree). Other human controllers (``replay``, ``forecast``, ``optimized``) are stepped
per sub-env.

``gymnasium.make_vec("HRC-Handover-v0", num_envs=N)`` builds it (the ids register it as their
``vector_entry_point``); ``vectorization_mode="sync"`` / ``"async"`` still give gymnasium's
wrappers around N single envs. Same seeds, same transitions: ``reset(seed=s)`` seeds sub-env i
with ``s + i`` like gymnasium's own vector envs, and a sub-env of this class steps exactly as a
``gymnasium.make`` env reset with that seed (``tests/test_envs_vector.py``).

Autoreset follows gymnasium's modes (``autoreset_mode=``): ``NEXT_STEP`` (default; the step after
an episode's end resets that sub-env and returns its first observation with reward 0),
``SAME_STEP`` (the finished sub-env is reset in the same step; its last observation and info are
in ``info["final_obs"]`` / ``info["final_info"]``) and ``DISABLED``. :meth:`HRCVectorEnv.step_list`
returns per-sub-env info dicts instead of gymnasium's batched info (what stable-baselines3's
``VecEnv`` adapter, :class:`hrc_envs.controllers.sb3.HRCVecEnv`, uses).

**Cores.** ``workers=k`` (default 1) splits the sub-envs into ``k`` contiguous shards stepped at
the same time: shard 0 in this process, the others each in a worker process
(:mod:`hrc_envs.envs.shards`) as an in-process vector env of their rows (one batched predictor
call per shard and step). The transitions are the same as with ``workers=1`` (sub-env ``i`` is
still seeded ``s + i``); only the predictor's batch is per shard. Processes, not threads: most of a
step is Python that holds the GIL (``benchmarks/vector_scaling.py`` prints the profile). With
``workers > 1`` the sub-env objects live in the workers, so :attr:`HRCVectorEnv.envs` is not
available; use :meth:`~HRCVectorEnv.call`, :meth:`~HRCVectorEnv.get_attr` and
:meth:`~HRCVectorEnv.set_attr`.
"""

from __future__ import annotations

import importlib
import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space, concatenate, create_empty_array

from hrc_envs.envs.base import ACTION_DIM, HRCEnv
from hrc_envs.envs.humans import HUMAN_CONTROLLERS, GoalHumanBatch, resolve_predictor
from hrc_envs.envs.registration import ENV_IDS, MAX_EPISODE_STEPS
from hrc_envs.envs.shards import ShardProcess
from hrc_envs.errors import HrcEnvsError, InvalidInputError, UnknownNameError
from hrc_envs.predict.base import MotionPredictor

__all__ = [
    "HRCVectorEnv",
    "avoidance_vector",
    "handover_vector",
    "make_vector_env",
    "pick_handover_vector",
]


_SCALARS = (int, float, bool)
"""Python scalar types a batched info keeps in a typed array (as gymnasium's vector envs)."""


_ONE_TRUE = np.ones(1, dtype=np.bool_)


def _batch_one(info: dict[str, Any]) -> dict[str, Any]:
    """:meth:`HRCVectorEnv._batch_infos` of one sub-env (nothing to box: one value per key)."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        if key == "final_obs":
            array: Any = np.empty(1, dtype=object)
            array[0] = value
        elif isinstance(value, dict):
            array = _batch_one(value)
        elif type(value) in _SCALARS or isinstance(value, np.number):
            array = np.array([value], dtype=type(value))
        elif isinstance(value, np.ndarray):
            array = value[None].copy()
        else:
            array = np.empty(1, dtype=object)
            array[0] = value
        out[key], out[f"_{key}"] = array, _ONE_TRUE.copy()
    return out


def _env_class(env_id: str) -> type[HRCEnv]:
    if env_id not in ENV_IDS:
        raise UnknownNameError(f"unknown env id {env_id!r}; valid: {', '.join(ENV_IDS)}")
    module, name = ENV_IDS[env_id].split(":")
    return getattr(importlib.import_module(module), name)


class HRCVectorEnv(VectorEnv):
    """``num_envs`` sub-envs of one HRC task, humans stepped in one batched predictor call.

    Args:
        env_id: one of :data:`~hrc_envs.envs.registration.ENV_IDS`.
        num_envs: number of sub-envs (>= 1).
        max_episode_steps: truncation after this many steps of an episode, as gymnasium's
            ``TimeLimit`` (default: the registered 40; None: only the env's own ``horizon``).
        autoreset_mode: ``"NextStep"`` (default), ``"SameStep"`` or ``"Disabled"`` (or an
            :class:`gymnasium.vector.AutoresetMode`).
        workers: shards stepped in parallel (default 1: everything in this process; at most
            ``num_envs``); shard 0 runs here, each other one in a spawned worker process. About
            the number of free cores is the useful most.
        **env_kwargs: passed to every sub-env (``human``, ``horizon``, ``episodes``, ...); a
            ``predictor`` spec is resolved once and the model shared.

    Attributes:
        envs: the sub-envs (:class:`~hrc_envs.envs.base.HRCEnv`, unwrapped; ``workers=1`` only).
        predictor: the shared predictor (None for a ``replay`` human; shard 0's with workers).
        batched: whether the humans are stepped in one batched call (``goal`` human).
        humans: the sub-envs' humans as one :class:`~hrc_envs.envs.humans.GoalHumanBatch` (None
            unless batched; shard 0's humans with workers).
        workers: the number of shards.
    """

    def __init__(
        self,
        env_id: str = "HRC-Handover-v0",
        num_envs: int = 1,
        *,
        max_episode_steps: int | None = MAX_EPISODE_STEPS,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        workers: int = 1,
        **env_kwargs: Any,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) or num_envs < 1:
            raise InvalidInputError(f"num_envs must be an int >= 1, got {num_envs!r}")
        if isinstance(workers, bool) or not isinstance(workers, int | np.integer) or workers < 1:
            raise InvalidInputError(f"workers must be an int >= 1, got {workers!r}")
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool)
            or not isinstance(max_episode_steps, int | np.integer)
            or max_episode_steps < 1
        ):
            raise InvalidInputError(
                f"max_episode_steps must be None or an int >= 1, got {max_episode_steps!r}"
            )
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            valid = ", ".join(repr(m.value) for m in AutoresetMode)
            raise InvalidInputError(
                f"autoreset_mode must be one of {valid}, got {autoreset_mode!r}"
            ) from None
        cls = _env_class(env_id)
        human = env_kwargs.get("human", "goal")
        if human not in HUMAN_CONTROLLERS:
            raise UnknownNameError(
                f"unknown human controller {human!r}; valid: {', '.join(HUMAN_CONTROLLERS)}."
            )
        self.workers = min(int(workers), int(num_envs))
        self._shards: list[HRCVectorEnv | ShardProcess] = []
        self._bounds: list[tuple[int, int]] = []
        if self.workers > 1:
            self._start_shards(env_id, int(num_envs), max_episode_steps, mode, env_kwargs)
            return
        kind = HUMAN_CONTROLLERS[human].predictor_kind
        needs_model = kind is not None or env_kwargs.get("forecast_every", 0)
        self.predictor: MotionPredictor | None = None
        if needs_model:
            spec = env_kwargs.get("predictor", "pretrained")
            self.predictor = resolve_predictor(spec, kind or "plain")
            env_kwargs = {**env_kwargs, "predictor": self.predictor}
        self.env_id = env_id
        self.num_envs = int(num_envs)
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.autoreset_mode = mode
        self._envs: list[HRCEnv] = [cls(**env_kwargs) for _ in range(self.num_envs)]
        self.batched = human in ("goal", "blind")
        self.humans: GoalHumanBatch | None = None
        if self.batched:  # every sub-env keeps its own GoalHuman; the batch steps them all
            self.humans = GoalHumanBatch([env.human for env in self.envs])

        first = self.envs[0]
        self.metadata = {**type(first).metadata, "autoreset_mode": mode}
        self.render_mode = first.render_mode
        self._set_spaces(first.observation_space, first.action_space)

    def _set_spaces(self, observation_space: Any, action_space: Any) -> None:
        self.single_observation_space = observation_space
        self.single_action_space = action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._observations = create_empty_array(
            self.single_observation_space, self.num_envs, fn=np.zeros
        )
        self._obs_list: list[Any] = [None] * self.num_envs
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)
        self._needs_reset = np.ones(self.num_envs, dtype=bool)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._goals = np.zeros((self.num_envs, 6))  # each sub-env's next human goal
        self._np_random_seed = None

    def _start_shards(
        self,
        env_id: str,
        n: int,
        max_episode_steps: int | None,
        mode: AutoresetMode,
        env_kwargs: dict[str, Any],
    ) -> None:
        """Shard 0 here, the others in worker processes (started first, so they build their
        sub-envs while this process builds its own)."""
        # equal shards; a remainder goes to the workers (this process also gathers the answers
        # and batches the infos, so shard 0 is never the larger one)
        k = self.workers
        sizes = [n // k + (1 if i >= k - n % k else 0) for i in range(k)]
        edges = np.concatenate([[0], np.cumsum(sizes)])
        self._bounds = [(int(a), int(b)) for a, b in itertools.pairwise(edges)]
        kwargs = {
            **env_kwargs,
            "max_episode_steps": max_episode_steps,
            "autoreset_mode": mode.value,
        }
        remotes: list[ShardProcess] = []
        try:
            for k, (lo, hi) in enumerate(self._bounds[1:], start=1):
                remotes.append(ShardProcess(env_id, hi - lo, kwargs, k, lo))
            lo, hi = self._bounds[0]
            local = HRCVectorEnv(env_id, hi - lo, workers=1, **kwargs)
            for remote in remotes:
                remote.started()
        except BaseException:
            for remote in remotes:
                remote.close(timeout=1.0)
            raise
        self._shards = [local, *remotes]
        self.predictor = local.predictor
        self.batched = local.batched
        self.humans = local.humans
        self.env_id = env_id
        self.num_envs = n
        self.max_episode_steps = local.max_episode_steps
        self.autoreset_mode = mode
        self.metadata = dict(local.metadata)
        self.render_mode = local.render_mode
        self._set_spaces(local.single_observation_space, local.single_action_space)

    @property
    def envs(self) -> list[HRCEnv]:
        """The sub-envs (``workers=1`` only: with workers they live in other processes)."""
        if self._shards:
            raise HrcEnvsError(
                f"this vector env runs its sub-envs in {self.workers} shards (workers="
                f"{self.workers}), so they are not objects of this process; use call(), "
                "get_attr() or set_attr(), or workers=1"
            )
        return self._envs

    # ------------------------------------------------------------------ gymnasium API

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[Any, dict[str, Any]]:
        """Reset sub-envs: ``seed`` int -> ``seed + i``, or one per sub-env; ``options`` go to
        every sub-env, except ``"reset_mask"`` (bool ``[num_envs]``: reset only those) and an
        ``"episode"`` given as a sequence (one episode index per sub-env)."""
        obs, infos = self.reset_list(seed=seed, options=options)
        return obs, self._batch_infos(infos)

    def reset_list(
        self,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[Any, list[dict[str, Any] | None]]:
        """As :meth:`reset`, but the infos as a list of per-sub-env dicts (None for a sub-env
        that ``reset_mask`` left alone)."""
        n = self.num_envs
        if seed is None or isinstance(seed, int | np.integer):
            seeds: list[int | None] = [None if seed is None else int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise InvalidInputError(
                    f"reset(seed=...) needs one seed per sub-env ({n}), got {len(seeds)}"
                )
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(n, dtype=bool)
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise InvalidInputError(
                    f"options['reset_mask'] must be a bool array of shape ({n},) with at least "
                    f"one True, got {mask!r}"
                )
        episodes = options.get("episode")
        if episodes is not None and not isinstance(episodes, int | np.integer):
            episodes = list(episodes)
            if len(episodes) != n:
                raise InvalidInputError(
                    f"options['episode'] as a sequence needs one index per sub-env ({n}), got "
                    f"{len(episodes)}"
                )
        infos: list[dict[str, Any] | None] = [None] * n
        if self._shards:
            return self._reset_shards(seeds, mask, episodes, options)
        rows = [int(i) for i in np.flatnonzero(mask)]
        for i in rows:
            sub_options = dict(options)
            if isinstance(episodes, list):
                sub_options["episode"] = episodes[i]
            self._obs_list[i], infos[i] = self._reset_one(i, seeds[i], sub_options)
        self._autoreset[mask] = False
        return self._batch_observations(), infos

    def _reset_shards(
        self,
        seeds: list[int | None],
        mask: np.ndarray,
        episodes: Any,
        options: dict[str, Any],
    ) -> tuple[Any, list[dict[str, Any] | None]]:
        """:meth:`reset_list` over the shards (the workers' first, then shard 0 meanwhile)."""
        jobs: dict[int, tuple[str, tuple[Any, ...]]] = {}
        for k, (lo, hi) in enumerate(self._bounds):
            if not mask[lo:hi].any():
                continue
            sub_options = {**options, "reset_mask": mask[lo:hi].copy()}
            if isinstance(episodes, list):
                sub_options["episode"] = episodes[lo:hi]
            jobs[k] = ("reset_list", (seeds[lo:hi], sub_options))
        results = self._on_shards(jobs)
        infos: list[dict[str, Any] | None] = [None] * self.num_envs
        for k, (obs, shard_infos) in results.items():
            lo, hi = self._bounds[k]
            self._put_observations(lo, hi, obs)
            infos[lo:hi] = shard_infos
            self._needs_reset[lo:hi] &= ~mask[lo:hi]
            self._autoreset[lo:hi] &= ~mask[lo:hi]
        return self._copy_observations(), infos

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One step of every sub-env (batched info as gymnasium's vector envs)."""
        obs, rewards, terms, truncs, infos = self.step_list(actions)
        return obs, rewards, terms, truncs, self._batch_infos(infos)

    def step_list(
        self, actions: Any
    ) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """As :meth:`step`, but the infos as a list of per-sub-env dicts; in ``SAME_STEP`` mode a
        finished sub-env's dict has ``final_obs`` and ``final_info``."""
        n = self.num_envs
        actions = self._check_actions(actions)
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset.any():
            done = np.flatnonzero(self._autoreset).tolist()
            raise InvalidInputError(
                f"sub-env(s) {done} ended their episode; with autoreset_mode='Disabled' call "
                "reset(options={'reset_mask': ...}) for them before step()"
            )
        if self._needs_reset.any():
            todo = np.flatnonzero(self._needs_reset).tolist()
            raise InvalidInputError(f"call reset() before step() (sub-env(s) {todo} not reset)")
        resetting = (
            self._autoreset.copy()
            if self.autoreset_mode == AutoresetMode.NEXT_STEP
            else np.zeros(n, dtype=bool)
        )
        if self._shards:
            return self._step_shards(actions)
        stepping = [i for i in range(n) if not resetting[i]]
        if self.batched and stepping:
            self._step_humans(stepping)
        rewards = np.zeros(n)
        terms = np.zeros(n, dtype=bool)
        truncs = np.zeros(n, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(n)]
        for i in range(n):
            env = self.envs[i]
            if resetting[i]:
                self._obs_list[i], infos[i] = self._reset_one(i, None, None)
                continue
            obs, reward, term, trunc, info = env.step(actions[i])
            self._goals[i] = info["task"]["human_goal"]
            self._elapsed[i] += 1
            if self.max_episode_steps is not None and self._elapsed[i] >= self.max_episode_steps:
                trunc = True
            rewards[i], terms[i], truncs[i] = reward, term, trunc
            if self.autoreset_mode == AutoresetMode.SAME_STEP and (term or trunc):
                final_obs, final_info = obs, info
                obs, info = self._reset_one(i, None, None)
                info = {**info, "final_obs": final_obs, "final_info": final_info}
            self._obs_list[i], infos[i] = obs, info
        self._autoreset = terms | truncs
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            self._autoreset[:] = False
        return self._batch_observations(), rewards, terms, truncs, infos

    def _step_shards(
        self, actions: np.ndarray
    ) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """:meth:`step_list` over the shards: the workers get their rows first, shard 0 steps
        meanwhile, then every answer is gathered (all of them, before an error is raised)."""
        n = self.num_envs
        results = self._on_shards(
            {k: ("step_list", (actions[lo:hi],)) for k, (lo, hi) in enumerate(self._bounds)}
        )
        rewards = np.zeros(n)
        terms = np.zeros(n, dtype=bool)
        truncs = np.zeros(n, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(n)]
        for k, (lo, hi) in enumerate(self._bounds):
            obs, rewards[lo:hi], terms[lo:hi], truncs[lo:hi], infos[lo:hi] = results[k]
            self._put_observations(lo, hi, obs)
        self._autoreset = terms | truncs
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            self._autoreset[:] = False
        return self._copy_observations(), rewards, terms, truncs, infos

    @property
    def _local(self) -> HRCVectorEnv:
        shard = self._shards[0]
        assert isinstance(shard, HRCVectorEnv)
        return shard

    def _remote(self, k: int) -> ShardProcess:
        shard = self._shards[k]
        assert isinstance(shard, ShardProcess)
        return shard

    def _on_shards(self, jobs: dict[int, tuple[str, tuple[Any, ...]]]) -> dict[int, Any]:
        """Run ``jobs[k] = (method, args)`` on shard ``k`` (a method of
        :data:`~hrc_envs.envs.shards.COMMANDS`): the workers' jobs are sent first, shard 0's
        runs here meanwhile, then every answer is gathered before the first error is raised
        (a worker is never left with an unread answer)."""
        for k, (method, args) in jobs.items():
            if k > 0:
                self._remote(k).send(method, *args)
        results: dict[int, Any] = {}
        errors: list[BaseException] = []
        for k in sorted(jobs, key=lambda k: k != 0):  # shard 0 first, then the workers
            method, args = jobs[k]
            try:
                if k == 0:
                    results[k] = getattr(self._local, method)(*args)
                else:
                    results[k] = self._remote(k).receive()
            except BaseException as exc:
                errors.append(exc)
        if errors:
            raise errors[0]
        return results

    def _each_shard(self, command: str, *args: Any) -> tuple[Any, ...]:
        """``command`` on every shard, the results in sub-env order."""
        results = self._on_shards({k: (command, args) for k in range(len(self._shards))})
        return tuple(value for k in range(len(self._shards)) for value in results[k])

    def _put_observations(self, lo: int, hi: int, obs: Any) -> None:
        if isinstance(self._observations, np.ndarray):
            self._observations[lo:hi] = obs
        else:
            for key, value in obs.items():
                self._observations[key][lo:hi] = value

    def _copy_observations(self) -> Any:
        if isinstance(self._observations, np.ndarray):
            return self._observations.copy()
        return {k: v.copy() for k, v in self._observations.items()}

    def render(self) -> tuple[Any, ...]:
        """Each sub-env's :meth:`~hrc_envs.envs.base.HRCEnv.render`."""
        if self._shards:
            return self._each_shard("render")
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs: Any) -> None:
        if self._shards:
            shards, self._shards = self._shards, []
            self._envs = []
            for shard in shards:
                shard.close()
            return
        for env in self.envs:
            env.close()

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Each sub-env's attribute ``name`` (called with the arguments if callable)."""
        if self._shards:
            return self._each_shard("call_with", name, args, kwargs)
        out = []
        for env in self.envs:
            attr = getattr(env, name)
            out.append(attr(*args, **kwargs) if callable(attr) else attr)
        return tuple(out)

    def call_with(self, name: str, args: Sequence[Any], kwargs: dict[str, Any]) -> tuple[Any, ...]:
        """:meth:`call` with the arguments as one sequence and one dict (what the workers run)."""
        return self.call(name, *args, **kwargs)

    def apply(
        self, indices: Sequence[int], op: str, name: str, *args: Any, **kwargs: Any
    ) -> list[Any]:
        """``op`` on the sub-envs ``indices`` only (in that order): ``"get"`` attribute ``name``,
        ``"set"`` it to ``args[0]``, or ``"call"`` the method ``name(*args, **kwargs)``; the
        results (None for ``"set"``). What stable-baselines3's ``VecEnv`` methods with
        ``indices=`` need; works with and without workers.

        Raises:
            InvalidInputError: an index out of range or an unknown ``op``.
        """
        if op not in ("get", "set", "call"):
            raise InvalidInputError(f"op must be 'get', 'set' or 'call', got {op!r}")
        rows = [int(i) for i in indices]
        bad = [i for i in rows if not 0 <= i < self.num_envs]
        if bad:
            raise InvalidInputError(
                f"sub-env indices {bad} out of range; valid: 0 .. {self.num_envs - 1}"
            )
        if not self._shards:
            out: list[Any] = []
            for i in rows:
                env = self.envs[i]
                if op == "get":
                    out.append(getattr(env, name))
                elif op == "set":
                    setattr(env, name, args[0])
                    out.append(None)
                else:
                    out.append(getattr(env, name)(*args, **kwargs))
            return out
        by_shard: dict[int, list[int]] = {}
        for i in rows:
            k = next(k for k, (lo, hi) in enumerate(self._bounds) if lo <= i < hi)
            by_shard.setdefault(k, []).append(i)
        answers = self._on_shards(
            {
                k: (
                    "apply_with",
                    ([i - self._bounds[k][0] for i in members], op, name, args, kwargs),
                )
                for k, members in by_shard.items()
            }
        )
        results: dict[int, Any] = {}
        for k, members in by_shard.items():
            results.update(zip(members, answers[k], strict=True))
        return [results[i] for i in rows]

    def apply_with(
        self,
        indices: Sequence[int],
        op: str,
        name: str,
        args: Sequence[Any],
        kwargs: dict[str, Any],
    ) -> list[Any]:
        """:meth:`apply` with the arguments as one sequence and one dict (what workers run)."""
        return self.apply(indices, op, name, *args, **kwargs)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Each sub-env's attribute ``name``."""
        if self._shards:
            return self._each_shard("get_attr", name)
        return tuple(getattr(env, name) for env in self.envs)

    def set_attr(self, name: str, values: Any) -> None:
        """Set attribute ``name`` of every sub-env (one value, or a sequence of one per env)."""
        if not isinstance(values, list | tuple):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise InvalidInputError(
                f"set_attr needs one value per sub-env ({self.num_envs}), got {len(values)}"
            )
        if self._shards:
            self._on_shards(
                {
                    k: ("set_attr", (name, list(values[lo:hi])))
                    for k, (lo, hi) in enumerate(self._bounds)
                }
            )
            return
        for env, value in zip(self.envs, values, strict=True):
            setattr(env, name, value)

    # ------------------------------------------------------------------ internals

    def _check_actions(self, actions: Any) -> np.ndarray:
        """``actions`` as a float64 ``(num_envs, 8)`` array: shape and finiteness checked for
        every row before any sub-env moves; out-of-range values are clipped by the sub-envs."""
        valid = f"a ({self.num_envs}, {ACTION_DIM}) array in [-1, 1] (one row per sub-env)"
        try:
            a = np.array(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidInputError(f"actions must be {valid}; got {actions!r}") from None
        if a.shape != (self.num_envs, ACTION_DIM):
            raise InvalidInputError(f"actions must be {valid}; got shape {a.shape}")
        finite = np.isfinite(a)
        if not finite.all():
            i = int(np.flatnonzero(~finite.all(axis=1))[0])
            bad = np.flatnonzero(~finite[i]).tolist()
            raise InvalidInputError(
                f"sub-env {i}: action has NaN/inf at index {bad}; actions must be {valid}"
            )
        return a  # (each sub-env clips its row and counts it in its info["action_clipped"])

    def _reset_one(
        self, i: int, seed: int | None, options: dict[str, Any] | None
    ) -> tuple[Any, dict[str, Any]]:
        obs, info = self.envs[i].reset(seed=seed, options=options)
        self._goals[i] = info["task"]["human_goal"]
        self._elapsed[i] = 0
        self._needs_reset[i] = False
        return obs, info

    def _step_humans(self, stepping: list[int]) -> None:
        """One batched predictor step for all humans; the frames go to the stepping sub-envs'
        humans, each with the goal its env passes in its ``step`` (the last info's)."""
        assert self.humans is not None
        self.humans.step(self._goals, stepping)

    def _batch_infos(self, infos: Sequence[dict[str, Any] | None]) -> dict[str, Any]:
        """Gymnasium's batched info of the per-sub-env ``infos`` (None: no info from that
        sub-env), built key by key over all sub-envs at once; the same dict as inserting each
        sub-env's info in turn with :meth:`_add_info` (gymnasium's way), at a fraction of the
        cost (it was an eighth of a 16-env vector step)."""
        n = self.num_envs
        if n == 1:
            return _batch_one(infos[0]) if infos[0] is not None else {}
        present = [i for i, info in enumerate(infos) if info is not None]
        keys: dict[str, None] = {}
        for i in present:
            keys.update(dict.fromkeys(infos[i]))  # type: ignore[arg-type]
        out: dict[str, Any] = {}
        everyone = len(present) == n
        all_true = np.ones(n, dtype=np.bool_)
        for key in keys:
            rows = [i for i in present if key in infos[i]]  # type: ignore[operator]
            values = [infos[i][key] for i in rows]  # type: ignore[index]
            full = everyone and len(rows) == n
            if full:
                mask = all_true.copy()
            else:
                mask = np.zeros(n, dtype=np.bool_)
                mask[rows] = True
            first = values[0]
            if isinstance(first, dict) and key != "final_obs":
                sub: list[dict[str, Any] | None] = [None] * n
                for i, value in zip(rows, values, strict=True):
                    sub[i] = value
                out[key], out[f"_{key}"] = self._batch_infos(sub), mask
                continue
            shape: tuple[int, ...] = ()
            dtype: Any = object
            if key != "final_obs":
                if type(first) in _SCALARS or isinstance(first, np.number):
                    dtype = type(first)
                elif isinstance(first, np.ndarray):
                    shape, dtype = first.shape, first.dtype
            boxed_at = None  # the first value that does not fit a typed array
            if dtype is not object:
                for j, value in enumerate(values):
                    if isinstance(value, (*_SCALARS, np.number)):
                        fits = not shape
                    else:
                        fits = isinstance(value, np.ndarray) and value.shape == shape
                    if not fits:
                        boxed_at = j
                        break
            array: Any
            if dtype is object or boxed_at is not None:
                array = np.full(n, None, dtype=object)
                start = boxed_at or 0
                if start:  # what _add_info stored before boxing: elements of a typed array
                    typed = np.zeros((start, *shape), dtype=dtype)
                    for j in range(start):
                        typed[j] = values[j]
                        array[rows[j]] = typed[j]
                for j in range(start, len(values)):
                    array[rows[j]] = values[j]
            elif full:
                array = (
                    np.stack(values).astype(dtype, copy=False)
                    if shape
                    else np.array(values, dtype=dtype)
                )
            else:
                array = np.zeros((n, *shape), dtype=dtype)
                if shape:
                    for i, value in zip(rows, values, strict=True):
                        array[i] = value
                else:
                    array[rows] = values
            out[key], out[f"_{key}"] = array, mask
        return out

    def _add_info(
        self, vector_infos: dict[str, Any], env_info: dict[str, Any], env_num: int
    ) -> dict[str, Any]:
        """Gymnasium's batched info (``key`` arrays with ``_key`` masks), but arrays whose shape
        differs between sub-envs (no env info does; a user wrapper's might) and unknown objects
        go into object arrays."""
        n = self.num_envs
        for key, value in env_info.items():
            if isinstance(value, dict) and key != "final_obs":
                array: Any = self._add_info(vector_infos.get(key, {}), value, env_num)
            else:
                array = vector_infos.get(key)
                if array is None:
                    if key != "final_obs" and (
                        type(value) in (int, float, bool) or isinstance(value, np.number)
                    ):
                        array = np.zeros(n, dtype=type(value))
                    elif key != "final_obs" and isinstance(value, np.ndarray):
                        array = np.zeros((n, *value.shape), dtype=value.dtype)
                    else:
                        array = np.full(n, None, dtype=object)
                if array.dtype != object and (
                    not isinstance(value, np.ndarray | np.number | int | float | bool)
                    or np.shape(value) != array.shape[1:]
                ):
                    boxed = np.full(n, None, dtype=object)
                    for j in np.flatnonzero(vector_infos[f"_{key}"]):
                        boxed[j] = array[j]
                    array = boxed
                array[env_num] = value
            mask = vector_infos.get(f"_{key}")
            if mask is None:
                mask = np.zeros(n, dtype=np.bool_)
            mask[env_num] = True
            vector_infos[key], vector_infos[f"_{key}"] = array, mask
        return vector_infos

    def _batch_observations(self) -> Any:
        self._observations = concatenate(
            self.single_observation_space, self._obs_list, self._observations
        )
        return self._copy_observations()


def make_vector_env(env_id: str, num_envs: int = 1, **kwargs: Any) -> HRCVectorEnv:
    """:class:`HRCVectorEnv` of ``env_id`` (what the ids' ``vector_entry_point`` calls)."""
    return HRCVectorEnv(env_id, num_envs, **kwargs)


def handover_vector(num_envs: int = 1, **kwargs: Any) -> HRCVectorEnv:
    """``gymnasium.make_vec("HRC-Handover-v0", num_envs)``'s creator."""
    return HRCVectorEnv("HRC-Handover-v0", num_envs, **kwargs)


def avoidance_vector(num_envs: int = 1, **kwargs: Any) -> HRCVectorEnv:
    """``gymnasium.make_vec("HRC-Avoidance-v0", num_envs)``'s creator."""
    return HRCVectorEnv("HRC-Avoidance-v0", num_envs, **kwargs)


def pick_handover_vector(num_envs: int = 1, **kwargs: Any) -> HRCVectorEnv:
    """``gymnasium.make_vec("HRC-PickHandover-v0", num_envs)``'s creator."""
    return HRCVectorEnv("HRC-PickHandover-v0", num_envs, **kwargs)
