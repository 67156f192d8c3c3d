"""Build a predictor by architecture name."""

from __future__ import annotations

from dataclasses import fields, replace
from typing import Any

from hrc_envs.errors import InvalidInputError, UnknownNameError, did_you_mean
from hrc_envs.predict.base import MotionPredictor
from hrc_envs.predict.basic import BasicGRU
from hrc_envs.predict.config import ARCHITECTURES, PredictorConfig
from hrc_envs.predict.pvred import PVRED
from hrc_envs.predict.residual import ResidualGRU
from hrc_envs.predict.zerovel import ZeroVelocity

__all__ = ["available_architectures", "build_predictor"]

_CLASSES: dict[str, type[MotionPredictor]] = {
    "zerovel": ZeroVelocity,
    "basic": BasicGRU,
    "residual": ResidualGRU,
    "pvred": PVRED,
    "goal_pvred": PVRED,
}
assert tuple(_CLASSES) == ARCHITECTURES


def available_architectures() -> tuple[str, ...]:
    """The architecture names :func:`build_predictor` accepts."""
    return ARCHITECTURES


def build_predictor(arch: str | PredictorConfig = "pvred", **config: Any) -> MotionPredictor:
    """A new (untrained) predictor.

    Args:
        arch: an architecture name of :data:`~hrc_envs.predict.ARCHITECTURES`, or a whole
            :class:`PredictorConfig`.
        **config: :class:`PredictorConfig` fields (``hidden=200, layers=2, controls="output"``);
            with a config as ``arch``, fields to change.

    Example:
        >>> model = build_predictor("pvred", hidden=64)
        >>> model.rollout(torch.zeros(1, 20, 66), 40).shape
        torch.Size([1, 40, 66])

    Raises:
        UnknownNameError: unknown architecture (with a "did you mean").
        InvalidInputError: unknown or invalid config fields.
    """
    names = tuple(f.name for f in fields(PredictorConfig))
    unknown = [k for k in config if k not in names or k == "arch"]
    if unknown:
        raise InvalidInputError(
            f"unknown predictor option(s) {unknown}; valid: {', '.join(n for n in names if n != 'arch')}."
            + did_you_mean(unknown[0], names)
        )
    if isinstance(arch, PredictorConfig):
        cfg = replace(arch, **config) if config else arch
    elif isinstance(arch, str):
        if arch not in _CLASSES:
            raise UnknownNameError("predictor architecture", arch, ARCHITECTURES)
        cfg = PredictorConfig(arch=arch, **config)
    else:
        raise InvalidInputError(
            f"arch must be an architecture name or a PredictorConfig, got {type(arch).__name__}"
        )
    return _CLASSES[cfg.arch](cfg)  # type: ignore[call-arg]
