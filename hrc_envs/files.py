"""Writing files atomically: a temporary sibling first, then :func:`os.replace` onto the target.

A crash (or an exception in the writer) leaves the target either untouched or complete, never
half-written, and removes the temporary file.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = ["atomic_write", "atomic_write_text"]


def atomic_write(path: str | os.PathLike[str], write: Callable[[Path], object]) -> Path:
    """Call ``write(tmp)`` on a temporary file next to ``path``, then move it onto ``path``.

    The temporary file ends in ``path``'s suffix (``.tmp.png`` for ``x.png``), so writers that
    infer the format from the name (matplotlib, imageio) see the right one. The parent folder is
    created. Returns ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=f".tmp{path.suffix}", dir=path.parent
    )
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (no newline translation) to ``path`` atomically (:func:`atomic_write`)."""

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="") as f:
            f.write(text)

    return atomic_write(path, write)
