"""One grammar for naming a predictor: what ``--predictor`` and ``predictor=`` accept.

A spec is a :class:`~hrc_envs.predict.MotionPredictor` (used as is); ``"zerovel"`` (no weights);
``"untrained-<arch>"`` (default size, torch seeded with ``seed``); an architecture or shipped
predictor name (its shipped weights, :func:`~hrc_envs.predict.load_pretrained`); or the path of a
checkpoint file.
"""

from __future__ import annotations

import os
from pathlib import Path

from hrc_envs.errors import InvalidInputError, UnknownNameError, did_you_mean
from hrc_envs.predict.base import MotionPredictor

__all__ = ["PredictorSpec", "load_predictor"]

PredictorSpec = MotionPredictor | str | os.PathLike[str]
"""What :func:`load_predictor` accepts."""


def load_predictor(spec: PredictorSpec, seed: int = 0) -> tuple[MotionPredictor, str]:
    """The predictor a spec names (see the module docstring) and a description of what was loaded.

    Raises:
        UnknownNameError: ``untrained-<arch>`` with an unknown architecture, or a shipped name
            whose weights are missing (the message names the command that makes them).
        InvalidInputError: the spec is none of the forms.
    """
    import torch

    from hrc_envs.predict.config import ARCHITECTURES
    from hrc_envs.predict.registry import build_predictor

    if isinstance(spec, MotionPredictor):
        return spec, f"{spec.arch} (given)"
    if isinstance(spec, str) and not isinstance(spec, os.PathLike):
        if spec == "zerovel":
            return build_predictor("zerovel"), "zerovel (no weights)"
        if spec.startswith("untrained-"):
            arch = spec.removeprefix("untrained-")
            if arch not in ARCHITECTURES:
                raise UnknownNameError(
                    f"unknown architecture {arch!r} in {spec!r}; valid: {', '.join(ARCHITECTURES)}"
                )
            torch.manual_seed(seed)
            return build_predictor(arch), f"{arch}, UNTRAINED (default size, torch seed {seed})"
        from hrc_envs.predict.pretrained import PRETRAINED, load_pretrained

        if spec in ARCHITECTURES or spec in PRETRAINED:
            return load_pretrained(spec), f"{spec} (shipped weights)"
    if isinstance(spec, str | os.PathLike) and Path(spec).is_file():
        from hrc_envs.predict.checkpoint import load_checkpoint

        return load_checkpoint(spec), f"checkpoint {Path(spec)}"
    raise InvalidInputError(
        f"predictor {spec!r} is neither an architecture ({', '.join(ARCHITECTURES)}), "
        "'untrained-<arch>', a MotionPredictor nor an existing checkpoint file."
        + (did_you_mean(spec, ARCHITECTURES) if isinstance(spec, str) else "")
    )
