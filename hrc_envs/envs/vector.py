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
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space, concatenate, create_empty_array

from hrc_envs.envs.base import ACTION_DIM, ACTION_TOLERANCE, HRCEnv
from hrc_envs.envs.humans import HUMAN_CONTROLLERS, GoalHumanBatch, resolve_predictor
from hrc_envs.envs.registration import ENV_IDS, MAX_EPISODE_STEPS
from hrc_envs.errors import InvalidInputError, UnknownNameError
from hrc_envs.predict.base import MotionPredictor

__all__ = [
    "HRCVectorEnv",
    "avoidance_vector",
    "handover_vector",
    "make_vector_env",
    "pick_handover_vector",
]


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
        **env_kwargs: passed to every sub-env (``human``, ``horizon``, ``episodes``, ...); a
            ``predictor`` spec is resolved once and the model shared.

    Attributes:
        envs: the sub-envs (:class:`~hrc_envs.envs.base.HRCEnv`, unwrapped).
        predictor: the shared predictor (None for a ``replay`` human).
        batched: whether the humans are stepped in one batched call (``goal`` human).
        humans: the sub-envs' humans as one :class:`~hrc_envs.envs.humans.GoalHumanBatch` (None
            unless batched).
    """

    def __init__(
        self,
        env_id: str = "HRC-Handover-v0",
        num_envs: int = 1,
        *,
        max_episode_steps: int | None = MAX_EPISODE_STEPS,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        **env_kwargs: Any,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) or num_envs < 1:
            raise InvalidInputError(f"num_envs must be an int >= 1, got {num_envs!r}")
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
        self.envs: list[HRCEnv] = [cls(**env_kwargs) for _ in range(self.num_envs)]
        self.batched = human in ("goal", "blind")
        self.humans: GoalHumanBatch | None = None
        if self.batched:  # every sub-env keeps its own GoalHuman; the batch steps them all
            self.humans = GoalHumanBatch([env.human for env in self.envs])

        first = self.envs[0]
        self.metadata = {**type(first).metadata, "autoreset_mode": mode}
        self.render_mode = first.render_mode
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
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
        rows = [int(i) for i in np.flatnonzero(mask)]
        for i in rows:
            sub_options = dict(options)
            if isinstance(episodes, list):
                sub_options["episode"] = episodes[i]
            self._obs_list[i], infos[i] = self._reset_one(i, seeds[i], sub_options)
        self._autoreset[mask] = False
        vector_info: dict[str, Any] = {}
        for i in rows:
            vector_info = self._add_info(vector_info, infos[i], i)
        return self._batch_observations(), vector_info

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One step of every sub-env (batched info as gymnasium's vector envs)."""
        obs, rewards, terms, truncs, infos = self.step_list(actions)
        vector_info: dict[str, Any] = {}
        for i, info in enumerate(infos):
            if info is not None:
                vector_info = self._add_info(vector_info, info, i)
        return obs, rewards, terms, truncs, vector_info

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

    def render(self) -> tuple[Any, ...]:
        """Each sub-env's :meth:`~hrc_envs.envs.base.HRCEnv.render`."""
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Each sub-env's attribute ``name`` (called with the arguments if callable)."""
        out = []
        for env in self.envs:
            attr = getattr(env, name)
            out.append(attr(*args, **kwargs) if callable(attr) else attr)
        return tuple(out)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Each sub-env's attribute ``name``."""
        return tuple(getattr(env, name) for env in self.envs)

    def set_attr(self, name: str, values: Any) -> None:
        """Set attribute ``name`` of every sub-env (one value, or a sequence of one per env)."""
        if not isinstance(values, list | tuple):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise InvalidInputError(
                f"set_attr needs one value per sub-env ({self.num_envs}), got {len(values)}"
            )
        for env, value in zip(self.envs, values, strict=True):
            setattr(env, name, value)

    # ------------------------------------------------------------------ internals

    def _check_actions(self, actions: Any) -> np.ndarray:
        """``actions`` as a float64 ``(num_envs, 8)`` array, clipped to [-1, 1] within the
        single env's tolerance; every row is checked before any sub-env moves."""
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
        outside = np.abs(a) > 1.0 + ACTION_TOLERANCE
        if outside.any():
            i = int(np.flatnonzero(outside.any(axis=1))[0])
            bad = np.flatnonzero(outside[i]).tolist()
            raise InvalidInputError(
                f"sub-env {i}: action out of range at index {bad} ({a[i, bad].tolist()}); the "
                "valid range is [-1, 1] per element (scaled by Pepper's limits)"
            )
        np.clip(a, -1.0, 1.0, out=a)
        return a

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

    def _add_info(
        self, vector_infos: dict[str, Any], env_info: dict[str, Any], env_num: int
    ) -> dict[str, Any]:
        """Gymnasium's batched info (``key`` arrays with ``_key`` masks), but arrays whose shape
        differs between sub-envs (``human_future_true`` near an episode's end) and unknown
        objects go into object arrays."""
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
        if isinstance(self._observations, np.ndarray):
            return self._observations.copy()
        return {k: v.copy() for k, v in self._observations.items()}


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
