"""Saving and loading predictors: the config next to the weights, atomic writes, safe loading.

A checkpoint is a ``torch.save`` file of plain containers, tensors and numbers only::

    {"format": "hrc_envs.predictor", "version": 1, "config": {...PredictorConfig...},
     "state_dict": {...}, "extra": {...}, ["training": {...resume state...}]}

so it loads with ``torch.load(weights_only=True)`` (no arbitrary code runs on load). Writes go to
a temporary file in the target directory and then :func:`os.replace` it into place, so a crash
never leaves a truncated checkpoint behind.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch

from hrc_envs.errors import DataFormatError, InvalidInputError
from hrc_envs.files import atomic_write
from hrc_envs.predict.base import MotionPredictor
from hrc_envs.predict.config import PredictorConfig

__all__ = [
    "CHECKPOINT_FORMAT",
    "atomic_write",
    "load_checkpoint",
    "read_checkpoint",
    "save_checkpoint",
]

CHECKPOINT_FORMAT = "hrc_envs.predictor"
CHECKPOINT_VERSION = 1


def save_checkpoint(
    model: MotionPredictor,
    path: str | os.PathLike[str],
    *,
    extra: dict[str, Any] | None = None,
    training: dict[str, Any] | None = None,
) -> Path:
    """Write ``model`` (config + weights) to ``path`` atomically.

    Args:
        model: any :class:`MotionPredictor`.
        path: target file (parent directories are created).
        extra: small plain-Python metadata to store (metrics, data description, command).
        training: trainer state for resuming (written by :func:`hrc_envs.predict.train`).
    """
    if not isinstance(model, MotionPredictor):
        raise InvalidInputError(f"model must be a MotionPredictor, got {type(model).__name__}")
    payload: dict[str, Any] = {
        "format": CHECKPOINT_FORMAT,
        "version": CHECKPOINT_VERSION,
        "config": model.config.to_dict(),
        "state_dict": {k: v.detach().cpu() for k, v in model.state_dict().items()},
        "extra": dict(extra or {}),
    }
    if training is not None:
        payload["training"] = training
    return atomic_write(path, lambda tmp: torch.save(payload, tmp))


def read_checkpoint(
    path: str | os.PathLike[str], *, map_location: str | torch.device = "cpu"
) -> dict[str, Any]:
    """The raw checkpoint dictionary, loaded with ``weights_only=True`` and checked."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"checkpoint {str(path)!r} does not exist")
    try:
        data = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as exc:  # unpickling errors, truncated files, non-torch files
        raise DataFormatError(f"{path}: not a readable predictor checkpoint ({exc})") from exc
    if not isinstance(data, dict) or data.get("format") != CHECKPOINT_FORMAT:
        raise DataFormatError(f"{path}: not an hrc_envs predictor checkpoint (field 'format')")
    if data.get("version") != CHECKPOINT_VERSION:
        raise DataFormatError(
            f"{path}: checkpoint version {data.get('version')!r}, this hrc_envs reads version "
            f"{CHECKPOINT_VERSION}"
        )
    for key in ("config", "state_dict"):
        if not isinstance(data.get(key), dict):
            raise DataFormatError(f"{path}: checkpoint field {key!r} is missing or not a dict")
    return data


def load_checkpoint(
    path: str | os.PathLike[str], *, map_location: str | torch.device = "cpu"
) -> MotionPredictor:
    """The predictor stored in ``path`` (in eval mode, on ``map_location``).

    Raises:
        InvalidInputError: no such file.
        DataFormatError: not a predictor checkpoint, or weights that do not fit the config.
    """
    from hrc_envs.predict.registry import build_predictor

    data = read_checkpoint(path, map_location=map_location)
    try:
        config = PredictorConfig.from_dict(data["config"])
    except (InvalidInputError, KeyError) as exc:
        raise DataFormatError(f"{path}: invalid predictor config: {exc}") from exc
    model = build_predictor(config)
    try:
        model.load_state_dict(data["state_dict"])
    except RuntimeError as exc:
        raise DataFormatError(f"{path}: weights do not match the stored config: {exc}") from exc
    return model.to(map_location).eval()
