"""stable-baselines3 glue: a saved policy as a robot controller, and the vector env as an SB3 VecEnv.

- :class:`SB3Controller` loads a policy zip saved by stable-baselines3 (PPO or SAC) and the
  observation-normalisation statistics it was trained with (``<name>_obsnorm.npz``: the running
  mean and variance of SB3's ``VecNormalize``, its clip and epsilon), and acts deterministically.
  :meth:`SB3Controller.pretrained` loads the policies shipped in
  ``hrc_envs/controllers/policies/`` (``<algo>_<task>.zip``; ``baselines/rl/train.py --ship``
  writes them).
- :class:`HRCVecEnv` presents :class:`~hrc_envs.envs.vector.HRCVectorEnv` (one batched predictor
  call per step) to stable-baselines3 as its ``VecEnv`` (same-step autoreset, ``terminal_observation``
  and ``TimeLimit.truncated`` in the infos, as SB3's own vector envs).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hrc_envs.errors import InvalidInputError, UnknownNameError

__all__ = ["ALGOS", "POLICY_DIR", "HRCVecEnv", "ObsNormalizer", "SB3Controller"]

POLICY_DIR = Path(__file__).resolve().parent / "policies"
"""Where the shipped policies lie (``<algo>_<task>.zip`` + ``<algo>_<task>_obsnorm.npz``)."""
ALGOS = ("ppo", "sac")
"""The stable-baselines3 algorithms a controller can load."""


def _algo_class(algo: str) -> Any:
    import stable_baselines3

    if algo not in ALGOS:
        raise UnknownNameError(f"unknown algorithm {algo!r}; valid: {', '.join(ALGOS)}")
    return getattr(stable_baselines3, algo.upper())


class ObsNormalizer:
    """SB3 ``VecNormalize``'s observation transform, from saved statistics.

    ``(obs - mean) / sqrt(var + epsilon)``, clipped to ``[-clip, clip]``.
    """

    def __init__(self, mean: np.ndarray, var: np.ndarray, clip: float, epsilon: float) -> None:
        self.mean = np.asarray(mean, dtype=np.float64)
        self.var = np.asarray(var, dtype=np.float64)
        if self.mean.shape != self.var.shape or self.mean.ndim != 1:
            raise InvalidInputError(
                f"normalisation mean and var must be 1-D of one size, got {self.mean.shape} and "
                f"{self.var.shape}"
            )
        self.clip, self.epsilon = float(clip), float(epsilon)
        self._scale = 1.0 / np.sqrt(self.var + self.epsilon)

    @classmethod
    def from_vec_normalize(cls, venv: Any) -> ObsNormalizer:
        """The statistics of an SB3 ``VecNormalize`` (``norm_obs=True``) now."""
        rms = venv.obs_rms
        return cls(rms.mean, rms.var, venv.clip_obs, venv.epsilon)

    @classmethod
    def load(cls, path: str | Path) -> ObsNormalizer:
        with np.load(path) as data:
            return cls(data["mean"], data["var"], float(data["clip"]), float(data["epsilon"]))

    def save(self, path: str | Path) -> None:
        np.savez(path, mean=self.mean, var=self.var, clip=self.clip, epsilon=self.epsilon)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        if obs.shape[-1] != self.mean.shape[0]:
            raise InvalidInputError(
                f"observation has {obs.shape[-1]} entries; this policy was trained on "
                f"{self.mean.shape[0]} (another env id?)"
            )
        return np.clip((obs - self.mean) * self._scale, -self.clip, self.clip).astype(np.float32)


class SB3Controller:
    """A saved stable-baselines3 policy as a robot controller (deterministic actions).

    Args:
        path: the policy zip (``model.save``); ``algo`` is read from the sidecar
            ``<stem>.json`` if there is one, else from the file name (``ppo_*`` / ``sac_*``).
        normalization: the ``*_obsnorm.npz`` statistics (default: ``<stem>_obsnorm.npz`` next to
            the zip if it exists; none: observations are used raw).
        algo: ``"ppo"`` or ``"sac"`` (overrides the guess).
        deterministic: the policy's mean action (default) or a sample.

    The policy sees only the flat observation (``obs_mode="flat"``).
    """

    name = "sb3"

    def __init__(
        self,
        path: str | Path,
        normalization: str | Path | None = None,
        *,
        algo: str | None = None,
        deterministic: bool = True,
        task: str | None = None,
    ) -> None:
        path = Path(path)
        if not path.is_file():
            raise InvalidInputError(f"no stable-baselines3 policy at {path}")
        meta_path = path.with_suffix(".json")
        meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
        algo = algo or meta.get("algo") or path.stem.split("_")[0].lower()
        self.algo = algo
        self.task = task or meta.get("task")
        self.model = _algo_class(algo).load(str(path), device="cpu")
        norm = normalization or path.with_name(path.stem + "_obsnorm.npz")
        self.normalizer = ObsNormalizer.load(norm) if Path(norm).is_file() else None
        self.deterministic = bool(deterministic)
        self.name = algo
        self.path = path

    @classmethod
    def pretrained(cls, algo: str = "ppo", task: str | None = None, **kwargs: Any) -> Any:
        """The shipped ``algo`` policy for ``task`` (``handover``, ``avoidance``, ...).

        Without ``task``, the policy is chosen at the first :meth:`reset` from
        ``info["task"]["task"]``, so ``hrc-envs rollout --controller ppo --env ID`` loads the
        policy of that env's task.

        Raises:
            UnknownNameError: unknown algorithm, or no shipped policy for the task (the message
                lists the shipped ones and the command that trains one).
        """
        if algo not in ALGOS:
            raise UnknownNameError(f"unknown algorithm {algo!r}; valid: {', '.join(ALGOS)}")
        if task is None:
            return _LazyPretrained(algo, kwargs)
        path = POLICY_DIR / f"{algo}_{task}.zip"
        if not path.is_file():
            shipped = sorted(p.stem for p in POLICY_DIR.glob("*.zip")) or ["none"]
            raise UnknownNameError(
                f"no shipped {algo} policy for the {task!r} task; shipped: {', '.join(shipped)}. "
                f"Train one with: python baselines/rl/train.py --algo {algo} --env <ID> --ship"
            )
        return cls(path, algo=algo, task=task, **kwargs)

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        del seed
        task = info.get("task", {}).get("task") if isinstance(info, dict) else None
        if self.task is not None and task is not None and task != self.task:
            raise InvalidInputError(
                f"this {self.algo} policy was trained on the {self.task!r} task, not {task!r}"
            )

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        del info
        obs = np.asarray(observation, dtype=np.float32)
        if self.normalizer is not None:
            obs = self.normalizer(obs)
        action, _ = self.model.predict(obs, deterministic=self.deterministic)
        return np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)


class _LazyPretrained:
    """A shipped policy picked by the task of the first episode it sees."""

    def __init__(self, algo: str, kwargs: dict[str, Any]) -> None:
        self.algo, self.name = algo, algo
        self._kwargs = kwargs
        self._inner: SB3Controller | None = None

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        task = info["task"]["task"]
        if self._inner is None or self._inner.task != task:
            self._inner = SB3Controller.pretrained(self.algo, task, **self._kwargs)
        self._inner.reset(seed, info)

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        if self._inner is None:
            raise InvalidInputError("call reset() before act()")
        return self._inner.act(observation, info)


def _vec_env_base() -> type:
    from stable_baselines3.common.vec_env import VecEnv

    return VecEnv


class HRCVecEnv(_vec_env_base()):  # type: ignore[misc]
    """:class:`~hrc_envs.envs.vector.HRCVectorEnv` as a stable-baselines3 ``VecEnv``.

    Args:
        env_id: the task id. num_envs: sub-envs. seed: base seed (sub-env i gets ``seed + i``).
        **env_kwargs: for every sub-env (``episodes="train"``, ``human``, ...), and the vector
            env's ``workers=`` (shards stepped in parallel processes).
    """

    def __init__(
        self, env_id: str, num_envs: int, seed: int | None = None, **env_kwargs: Any
    ) -> None:
        from hrc_envs.envs.vector import HRCVectorEnv

        self.venv = HRCVectorEnv(env_id, num_envs, autoreset_mode="SameStep", **env_kwargs)
        super().__init__(
            num_envs, self.venv.single_observation_space, self.venv.single_action_space
        )
        self._base_seed = seed
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seeds = [s for s in self._seeds] if any(s is not None for s in self._seeds) else None
        if seeds is None and self._base_seed is not None:
            seeds = [self._base_seed + i for i in range(self.num_envs)]
            self._base_seed = None  # later resets continue each sub-env's generator
        obs, _ = self.venv.reset(seed=seeds)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.clip(np.asarray(actions, dtype=np.float64), -1.0, 1.0)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        assert self._actions is not None
        obs, rewards, terms, truncs, infos = self.venv.step_list(self._actions)
        out = []
        for i, info in enumerate(infos):
            entry = {k: info[k] for k in ("is_success", "failure") if k in info}
            if "final_obs" in info:
                final = info["final_info"]
                entry = {
                    "is_success": final["is_success"],
                    "failure": final["failure"],
                    "terminal_observation": info["final_obs"],
                    "TimeLimit.truncated": bool(truncs[i] and not terms[i]),
                }
            out.append(entry)
        return obs, rewards.astype(np.float32), terms | truncs, out

    def close(self) -> None:
        self.venv.close()

    def _indices(self, indices: Any) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return self.venv.apply(self._indices(indices), "get", attr_name)

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        self.venv.apply(self._indices(indices), "set", attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
    ) -> list[Any]:
        return self.venv.apply(
            self._indices(indices), "call", method_name, *method_args, **method_kwargs
        )

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return list(self.venv.render())
