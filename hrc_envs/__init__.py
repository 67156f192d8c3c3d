"""hrc_envs: human-robot collaboration environments in the MoGaze kitchen (MuJoCo, Gymnasium, PettingZoo)."""

from __future__ import annotations

import os as _os

if "MUJOCO_GL" not in _os.environ and not _os.environ.get("DISPLAY"):
    # Headless by default: EGL works on servers without X (osmesa fails at teardown with mujoco 4).
    _os.environ["MUJOCO_GL"] = "egl"


from hrc_envs.errors import DataFormatError, HrcEnvsError, InvalidInputError, UnknownNameError

__version__ = "0.1.0"

__all__ = [
    "DataFormatError",
    "HrcEnvsError",
    "InvalidInputError",
    "UnknownNameError",
    "__version__",
    "parallel_env",
]

from hrc_envs.envs.registration import register_envs as _register_envs

_register_envs()


def _one_torch_thread_in_a_forked_child() -> None:
    """A process forked after torch started its OpenMP threads deadlocks in its first parallel
    torch operation (GNU OpenMP is not fork-safe): Gymnasium's ``AsyncVectorEnv`` and SB3's
    ``SubprocVecEnv`` fork their workers after making an env in the parent. A forked child
    therefore runs torch on one thread, as one env per worker process wants anyway."""
    import sys

    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


_os.register_at_fork(after_in_child=_one_torch_thread_in_a_forked_child)


def parallel_env(task: str = "handover", **kwargs):
    """The PettingZoo ``ParallelEnv`` of a task with agents ``robot`` and ``human``.

    See :func:`hrc_envs.envs.parallel.parallel_env` for the arguments.
    """
    from hrc_envs.envs.parallel import parallel_env as make

    return make(task, **kwargs)
