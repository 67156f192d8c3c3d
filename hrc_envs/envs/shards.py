"""Worker processes for the native vector env's ``workers=`` option (one shard of sub-envs each).

:class:`~hrc_envs.envs.vector.HRCVectorEnv` with ``workers=k`` splits its ``num_envs`` sub-envs
into ``k`` contiguous shards. Shard 0 runs in the calling process; each other shard is an
ordinary in-process :class:`~hrc_envs.envs.vector.HRCVectorEnv` of its sub-envs (one batched
predictor call per step for its rows) hosted by a :class:`ShardProcess`. A vector step sends each
worker its rows of the actions, steps shard 0 meanwhile, then gathers the workers' results, so on
k cores the k shards step at the same time.

Why processes and not threads: MuJoCo releases the GIL in ``mj_step`` and torch in its kernels,
but that is about a fifth of a step (``benchmarks/vector_scaling.py`` prints the profile); the
rest (the participant's navigation and body layers, safety queries, observations, infos) is Python
that holds the GIL, so threads cannot run it in parallel.

Each worker is a fresh interpreter (``python -c``, connected by a socket pair; no state inherited
from a parent that already initialised torch's thread pools or a renderer, and, unlike
multiprocessing's ``spawn``, the caller's main script is not imported again, so scripts need no
``if __name__ == "__main__"`` guard), one torch thread each. A
worker that fails reports its exception, which is raised again in the caller with the worker's
traceback in the message; a worker that dies is reported with its exit code, never waited on
forever.
"""

from __future__ import annotations

import os
import pickle
import signal
import socket
import subprocess
import sys
import traceback
from collections.abc import Callable
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from hrc_envs.errors import HrcEnvsError

__all__ = ["ShardProcess", "worker_main"]

_POLL_S = 0.5
"""How often (s) a caller waiting for a worker checks that it is still alive."""
_START_TIMEOUT_S = 600.0
"""A worker that has not built its shard after this long is reported as hung (a cold episode
list cache can take minutes to certify)."""


COMMANDS = ("step_list", "reset_list", "call_with", "apply_with", "get_attr", "set_attr", "render")
"""The :class:`~hrc_envs.envs.vector.HRCVectorEnv` methods a worker runs for its caller (a
command is the method's name)."""


def worker_main() -> None:
    """A worker's entry point: ``sys.argv[1]`` is the file descriptor of its socket."""
    # Ctrl-C in a terminal reaches the whole process group: the caller handles it (and closes
    # its workers); a worker ends when its socket closes
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    conn = Connection(int(sys.argv[1]))
    try:
        env_id, num_envs, kwargs = conn.recv()
    except BaseException as exc:
        _send_error(conn, exc)
        return
    _serve(conn, env_id, num_envs, kwargs)


def _serve(conn: Any, env_id: str, num_envs: int, kwargs: dict[str, Any]) -> None:
    """The worker's loop: build the shard, then answer ``(command, args)`` messages."""
    try:
        import torch

        torch.set_num_threads(1)
        from hrc_envs.envs.vector import HRCVectorEnv

        vec = HRCVectorEnv(env_id, num_envs, workers=1, **kwargs)
    except BaseException as exc:  # reported to the caller, which raises it
        _send_error(conn, exc)
        conn.close()
        return
    conn.send(("ok", None))
    handlers: dict[str, Callable[..., Any]] = {name: getattr(vec, name) for name in COMMANDS}
    while True:
        try:
            command, args = conn.recv()
        except (EOFError, OSError):  # the caller went away
            break
        if command == "close":
            vec.close()
            conn.send(("ok", None))
            break
        try:
            result = handlers[command](*args)
        except BaseException as exc:
            _send_error(conn, exc)
            continue
        conn.send(("ok", result))
    conn.close()


def _send_error(conn: Any, exc: BaseException) -> None:
    text = "".join(traceback.format_exception(exc))
    try:
        payload = pickle.dumps(exc)
    except Exception:
        payload = None
    conn.send(("error", (payload, text)))


class ShardProcess:
    """One worker process hosting ``num_envs`` sub-envs as an in-process vector env.

    Args:
        env_id, num_envs, kwargs: what the worker builds (``HRCVectorEnv(env_id, num_envs,
            **kwargs)``).
        index: the shard's number (for messages).
        first_env: the global index of the shard's first sub-env (for messages).
    """

    def __init__(
        self, env_id: str, num_envs: int, kwargs: dict[str, Any], index: int, first_env: int
    ) -> None:
        self.index = index
        self.first_env = first_env
        self.num_envs = num_envs
        ours, theirs = socket.socketpair()
        env = dict(os.environ)
        env.setdefault("OMP_NUM_THREADS", "1")
        package_root = str(Path(__file__).resolve().parents[2])  # where hrc_envs is importable
        env["PYTHONPATH"] = os.pathsep.join(
            p for p in (package_root, env.get("PYTHONPATH", "")) if p
        )
        try:
            self._process = subprocess.Popen(
                [
                    sys.executable,
                    "-c",
                    "from hrc_envs.envs.shards import worker_main; worker_main()",
                    str(theirs.fileno()),
                ],
                pass_fds=(theirs.fileno(),),
                env=env,
            )
        finally:
            theirs.close()
        self._conn = Connection(ours.detach())
        self._busy = False
        self.closed = False
        self._conn.send((env_id, num_envs, kwargs))

    def started(self) -> None:
        """Wait until the worker has built its shard (raises its error if it could not)."""
        self._receive(timeout=_START_TIMEOUT_S)

    def send(self, command: str, *args: Any) -> None:
        """Start ``command`` in the worker; collect its result with :meth:`receive`."""
        if self.closed:
            raise HrcEnvsError(f"vector env shard {self.index} is closed")
        try:
            self._conn.send((command, args))
        except (BrokenPipeError, OSError):
            raise self._died() from None
        self._busy = True

    def receive(self) -> Any:
        """The result of the command sent last (re-raises the worker's exception)."""
        self._busy = False
        return self._receive(timeout=None)

    def request(self, command: str, *args: Any) -> Any:
        self.send(command, *args)
        return self.receive()

    def close(self, timeout: float = 5.0) -> None:
        if self.closed:
            return
        self.closed = True
        try:
            if self._busy:
                self._receive(timeout=timeout)
            if self._process.poll() is None:
                self._conn.send(("close", ()))
                self._receive(timeout=timeout)
        except (HrcEnvsError, OSError, EOFError):
            pass
        self._conn.close()
        try:
            self._process.wait(timeout)
        except subprocess.TimeoutExpired:
            self._process.terminate()
            try:
                self._process.wait(timeout)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()

    # ------------------------------------------------------------------ internals

    def _died(self) -> HrcEnvsError:
        try:
            code = self._process.wait(1.0)
        except subprocess.TimeoutExpired:
            code = None
        return HrcEnvsError(
            f"vector env shard {self.index} (sub-envs {self.first_env}.."
            f"{self.first_env + self.num_envs - 1}, worker pid {self._process.pid}) died with "
            f"exit code {code}"
        )

    def _receive(self, timeout: float | None) -> Any:
        waited = 0.0
        while not self._conn.poll(_POLL_S):
            waited += _POLL_S
            if self._process.poll() is not None and not self._conn.poll(0):
                raise self._died()
            if timeout is not None and waited >= timeout:
                raise HrcEnvsError(
                    f"vector env shard {self.index} (worker pid {self._process.pid}) gave no "
                    f"answer in {timeout:.0f} s"
                )
        try:
            status, payload = self._conn.recv()
        except (EOFError, OSError):
            raise self._died() from None
        if status == "ok":
            return payload
        blob, text = payload
        where = (
            f"in vector env shard {self.index} (sub-envs {self.first_env}.."
            f"{self.first_env + self.num_envs - 1}); the worker's traceback:\n{text}"
        )
        exc: BaseException | None = None
        if blob is not None:
            try:
                exc = pickle.loads(blob)
            except Exception:
                exc = None
        again: BaseException | None = None
        if isinstance(exc, Exception) and exc.args and isinstance(exc.args[0], str):
            try:  # the worker's exception type, its message and where it came from
                again = type(exc)(f"{exc.args[0]} [{where}]")
            except TypeError:
                again = None
        if again is not None:
            raise again from exc
        raise HrcEnvsError(f"{type(exc).__name__ if exc else 'error'} {where}") from exc
