"""The package's exception types.

Every error raised on purpose by hrc_envs derives from :class:`HrcEnvsError`, so callers can catch the
whole family with one ``except``. The subclasses also derive from the matching builtin (``ValueError``,
``KeyError``, ...) so that generic code that expects those keeps working.
"""

from __future__ import annotations

import math

__all__ = [
    "DataFormatError",
    "HrcEnvsError",
    "InvalidInputError",
    "UnknownNameError",
    "check_number",
]


class HrcEnvsError(Exception):
    """Base class of every error hrc_envs raises on purpose."""


class InvalidInputError(HrcEnvsError, ValueError):
    """An argument has the wrong shape, type or value (the message says what is valid)."""


class UnknownNameError(HrcEnvsError, KeyError):
    """A name (layout, body, joint, architecture, ...) is not one of the known names."""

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
