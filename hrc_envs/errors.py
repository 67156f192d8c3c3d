"""The package's exception types.

Every error raised on purpose by hrc_envs derives from :class:`HrcEnvsError`, so callers can catch the
whole family with one ``except``. The subclasses also derive from the matching builtin (``ValueError``,
``KeyError``, ...) so that generic code that expects those keeps working.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable

__all__ = [
    "DataFormatError",
    "HrcEnvsError",
    "InvalidInputError",
    "UnknownNameError",
    "check_number",
    "closest",
    "did_you_mean",
]

_UNSET = object()


class HrcEnvsError(Exception):
    """Base class of every error hrc_envs raises on purpose."""


class InvalidInputError(HrcEnvsError, ValueError):
    """An argument has the wrong shape, type or value (the message says what is valid)."""


class UnknownNameError(HrcEnvsError, KeyError):
    """A name (layout, body, joint, architecture, ...) is not one of the known names.

    ``UnknownNameError(kind, name, valid)`` builds the message itself: ``unknown <kind> <name!r>;
    valid <kind>s: <valid>. Did you mean <closest>?``; ``UnknownNameError(message)`` takes a
    message written by the caller.
    """

    def __init__(self, kind: str, name: object = _UNSET, valid: Iterable[str] = ()) -> None:
        if name is _UNSET:
            super().__init__(kind)
            return
        names = tuple(valid)
        super().__init__(
            f"unknown {kind} {name!r}; valid {kind}s: {', '.join(map(repr, names))}."
            + did_you_mean(name, names)
        )

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0]) if self.args else ""


class DataFormatError(HrcEnvsError, ValueError):
    """A data file does not follow the expected format (the message names the file and the field)."""


def check_number(
    value: object,
    name: str,
    what: str,
    *,
    at_least: bool = False,
    optional: bool = False,
) -> None:
    """Raise ``InvalidInputError("<name> must be <what>, got <value!r>")`` unless ``value`` is a
    finite int or float that is > 0 (``>= 0`` with ``at_least``), or None with ``optional``."""
    if optional and value is None:
        return
    if not (
        isinstance(value, int | float)
        and math.isfinite(value)
        and (value >= 0 if at_least else value > 0)
    ):
        raise InvalidInputError(f"{name} must be {what}, got {value!r}")


def closest(name: object, valid: Iterable[str], n: int = 1) -> list[str]:
    """The (up to ``n``) names of ``valid`` closest to ``name``, best first (difflib, cutoff 0.5)."""
    return difflib.get_close_matches(str(name), list(valid), n=n, cutoff=0.5)


def did_you_mean(name: object, valid: Iterable[str], n: int = 1) -> str:
    """`` Did you mean 'x'?`` (`` Did you mean: 'x', 'y'?`` for ``n > 1``) for the names of
    ``valid`` closest to ``name``; the empty string if none is close."""
    close = closest(name, valid, n)
    if not close:
        return ""
    if n == 1:
        return f" Did you mean {close[0]!r}?"
    return f" Did you mean: {', '.join(map(repr, close))}?"
