"""Resuming a planner experiment: reading back its rows, its run record and atomic writes.

A run of ``hrc-envs plan <name>`` keeps, next to ``<name>_episodes.csv``, a run record
``<name>_run.json``: the settings that decide the rows (episode list, seed, data, methods,
predictors, solver limits, ...) and one entry per chunk (the list positions it ran, the command,
the code commit, dates). ``--resume`` reads both, refuses a run with other settings
(:func:`check_settings`), keeps the rows of the episodes already done and runs the others.
"""

from __future__ import annotations

import csv
import datetime as _dt
import hashlib
import json
import math
import re
import subprocess
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hrc_envs.errors import InvalidInputError
from hrc_envs.files import atomic_write_text

__all__ = [
    "NOTES_HEADING",
    "check_settings",
    "code_state",
    "committed_in",
    "digest_episodes",
    "digest_model",
    "kept_notes",
    "load_run",
    "merge_rows",
    "now",
    "read_rows",
    "save_run",
]

NOTES_HEADING = "## Notes (added after the run)"
"""Heading of the hand-written notes that a resumed run keeps in ``<name>.md``."""

_INT = re.compile(r"^[+-]?\d+$")


def now() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()


def _parse(value: str) -> Any:
    """A CSV cell back to the value :mod:`csv` wrote: bool, int, float, None (empty) or str."""
    if value == "":
        return None
    if value in ("True", "False"):
        return value == "True"
    if _INT.match(value):
        return int(value)
    try:
        return float(value)
    except ValueError:
        return value


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The rows of an ``<name>_episodes.csv``, with the types they were written with.

    Floats were written by ``repr`` and read back exactly, so rewriting the rows gives the same
    text. Raises InvalidInputError for a file without an ``episode`` column.
    """
    with Path(path).open(newline="") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames is None or "episode" not in reader.fieldnames:
            raise InvalidInputError(
                f"{path} is not an episodes CSV of hrc-envs plan (no 'episode' column; "
                f"columns: {reader.fieldnames})"
            )
        rows = [{k: _parse(v) for k, v in row.items()} for row in reader]
    for i, row in enumerate(rows):
        if not isinstance(row["episode"], int):
            raise InvalidInputError(
                f"{path}: row {i + 2} has episode {row['episode']!r}, not an int"
            )
    return rows


def merge_rows(
    prior: Iterable[dict[str, Any]], new: Iterable[dict[str, Any]], order: Sequence[int]
) -> list[dict[str, Any]]:
    """The rows of ``prior`` and ``new`` grouped by episode, episodes in list ``order``.

    Within an episode the rows keep their order, so a resumed table is the uninterrupted one.
    """
    groups: dict[int, list[dict[str, Any]]] = {}
    for row in [*prior, *new]:
        groups.setdefault(int(row["episode"]), []).append(row)
    position = {index: i for i, index in enumerate(order)}
    unknown = sorted(set(groups) - set(position))
    if unknown:
        raise InvalidInputError(f"rows of episodes {unknown} are not in the episode list")
    return [row for index in sorted(groups, key=position.__getitem__) for row in groups[index]]


def digest_episodes(episodes: Sequence[Any]) -> str:
    """SHA-256 (16 hex digits) of what an episode list holds (arrays, recording, start, goals)."""
    h = hashlib.sha256()
    for ep in episodes:
        h.update(f"{ep.task}|{ep.index}|{ep.recording}|{ep.start}|{ep.layout}|{ep.object}".encode())
        h.update(f"|{ep.human_goal_frame}".encode())
        for array in (
            ep.offsets,
            ep.history,
            ep.future,
            ep.robot_start,
            ep.robot_goal,
            ep.human_goal,
        ):
            if array is not None:
                h.update(np.ascontiguousarray(array, dtype=np.float64).tobytes())
            h.update(b";")
    return h.hexdigest()[:16]


def digest_model(model: Any) -> str:
    """SHA-256 (16 hex digits) of a torch module's state (its weights); ``"none"`` without one."""
    state = getattr(model, "state_dict", None)
    if state is None:
        return "none"
    h = hashlib.sha256()
    for key, tensor in sorted(state().items()):
        h.update(key.encode())
        h.update(tensor.detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()[:16]


def code_state() -> dict[str, Any]:
    """The git commit of the installed package and its changed tracked files (None outside git)."""
    root = Path(__file__).resolve().parents[3]

    def git(*words: str) -> str | None:
        try:
            done = subprocess.run(
                ["git", *words], cwd=root, capture_output=True, text=True, timeout=20, check=True
            )
        except (OSError, subprocess.SubprocessError):
            return None
        return done.stdout

    commit = git("rev-parse", "HEAD")
    changed = git("status", "--porcelain", "--untracked-files=no", "--", "hrc_envs")
    return {
        "commit": commit.strip() if commit else None,
        "changed": [line[3:] for line in changed.splitlines() if line.strip()] if changed else [],
    }


def committed_in(path: Path) -> str | None:
    """The last commit that touched ``path`` (None outside git or uncommitted)."""
    try:
        done = subprocess.run(
            ["git", "log", "-1", "--format=%H", "--", path.name],
            cwd=path.parent, capture_output=True, text=True, timeout=20, check=True,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() or None


def load_run(path: Path) -> dict[str, Any]:
    """A run record (``<name>_run.json``)."""
    try:
        record = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise InvalidInputError(f"cannot read the run record {path}: {error}") from error
    if not isinstance(record, dict) or not {"settings", "chunks"} <= set(record):
        raise InvalidInputError(f"{path} is not a run record (needs 'settings' and 'chunks')")
    return record


def save_run(path: Path, record: Mapping[str, Any]) -> None:
    """Write a run record atomically."""
    atomic_write_text(Path(path), json.dumps(record, indent=1) + "\n")


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return a == b


def check_settings(old: Mapping[str, Any], new: Mapping[str, Any], where: str) -> None:
    """Raise InvalidInputError naming every setting where ``new`` differs from ``old``.

    Keys that ``old`` does not record (a run from before the key existed) are not compared.
    """
    differ = [
        f"{key}: {old[key]!r} there, {new.get(key)!r} now"
        for key in old
        if key in new and not _same(old[key], new[key])
    ]
    extra = [key for key in old if key not in new]
    if differ or extra:
        lines = differ + [f"{key}: {old[key]!r} there, not set now" for key in extra]
        raise InvalidInputError(
            f"--resume: the run in {where} was made with other settings ("
            + "; ".join(lines)
            + "); run with the same settings, or without --resume (or into another --out) "
            "to start afresh"
        )


def kept_notes(markdown: Path) -> str | None:
    """The hand-written ``## Notes (added after the run)`` section of ``markdown`` (to its end)."""
    if not markdown.is_file():
        return None
    text = markdown.read_text()
    at = text.find(NOTES_HEADING)
    return text[at:].rstrip() + "\n" if at >= 0 else None
