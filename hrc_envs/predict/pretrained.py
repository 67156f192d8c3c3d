"""Weights shipped with the package, how to load them safely and how to reproduce them.

::

    from hrc_envs.predict import load_pretrained
    model = load_pretrained("pvred")             # controllable PVRED (fd_input), eval mode
    human = load_pretrained("goal_pvred")        # goal-conditioned PVRED (the reactive human)

The files live in ``hrc_envs/predict/weights/<name>.pt`` (inside the package, so inside the
wheel), one predictor checkpoint each: the model config and the weights, no optimiser state, loaded
with ``torch.load(weights_only=True)`` by :func:`hrc_envs.predict.load_checkpoint`. The folder is
overridden by the ``HRC_ENVS_WEIGHTS`` environment variable or the ``weights_dir`` argument.

They are trained on the default synthetic dataset (:func:`hrc_envs.data.synthetic.default_dataset`)
by the commands of :data:`PRETRAINED`; ``python -m hrc_envs.predict.pretrained --train`` runs them,
copies each ``best.pt`` here (stripped to config + weights) and fills the model card
``weights/MODEL_CARD.md``; ``--print-commands`` prints them (as does
``baselines/predict/train_shipped.sh``).

Sizing, for a 2-core CPU: one PVRED training step at batch 32 and hidden 128 takes about 95 ms on
one thread (about 82 ms on two threads of an idle machine); the two models train side by side, one
thread each. The options of :data:`PRETRAINED` (epochs over every training window, a window every 5
frames, Adam lr 1e-3) and the wall time of the run are in ``weights/MODEL_CARD.md``. (A first
sizing, 40 epochs of at most 350 steps at stride 2 and lr 1e-4, about 22 minutes per model, was
replaced by the lead's run.)
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shlex
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from hrc_envs.conventions import FPS
from hrc_envs.errors import InvalidInputError, UnknownNameError, did_you_mean
from hrc_envs.predict.base import MotionPredictor
from hrc_envs.predict.checkpoint import load_checkpoint, read_checkpoint, save_checkpoint

__all__ = [
    "PRETRAINED",
    "WEIGHTS_ENV",
    "PretrainedSpec",
    "available_pretrained",
    "export_weights",
    "load_pretrained",
    "pretrained_path",
    "reproduce_pretrained",
    "shipped_command",
    "train_argv",
    "weights_dir",
]

WEIGHTS_ENV = "HRC_ENVS_WEIGHTS"
"""Environment variable that replaces the package's weights folder (a directory path)."""

_PACKAGE_WEIGHTS = Path(__file__).resolve().parent / "weights"
_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")


@dataclass(frozen=True)
class PretrainedSpec:
    """One shipped predictor: what it is and the training options that make it.

    Attributes:
        name: file stem in the weights folder (``<name>.pt``) and the :func:`load_pretrained` name.
        arch: architecture (``--arch`` of ``hrc-envs predict train``).
        description: what uses it.
        train_options: options of ``hrc-envs predict train`` besides ``--arch``, ``--data`` and
            ``--out`` (the exact ones that produce the shipped file).
    """

    name: str
    arch: str
    description: str
    train_options: tuple[str, ...]


_SHIPPED_OPTIONS: tuple[str, ...] = (
    "--epochs", "10",
    "--batch-size", "32",
    "--hidden", "128",
    "--layers", "1",
    "--lr", "1e-3",
    "--seed", "0",
    "--no-progress",
)  # fmt: skip

PRETRAINED: dict[str, PretrainedSpec] = {
    s.name: s
    for s in (
        PretrainedSpec(
            "pvred",
            "pvred",
            "controllable PVRED (controls at fd_input): the planner and the 'optimized' and "
            "'forecast' humans",
            _SHIPPED_OPTIONS,
        ),
        PretrainedSpec(
            "goal_pvred",
            "goal_pvred",
            "goal-conditioned PVRED: the environments' default reactive human ('goal')",
            _SHIPPED_OPTIONS,
        ),
    )
}
"""The predictors this package ships, by name."""


def _check_name(name: Any) -> str:
    if not isinstance(name, str) or not _NAME.match(name):
        raise InvalidInputError(
            f"pretrained name must be a plain file stem (letters, digits, _ . -), got {name!r}"
        )
    return name


def weights_dir(directory: str | os.PathLike[str] | None = None) -> Path:
    """The folder the shipped weights are read from.

    Args:
        directory: use this folder; None takes ``$HRC_ENVS_WEIGHTS`` if set, else the package's
            ``hrc_envs/predict/weights``.
    """
    if directory is not None:
        return Path(directory)
    env = os.environ.get(WEIGHTS_ENV)
    return Path(env) if env else _PACKAGE_WEIGHTS


_weights_folder = weights_dir  # the functions below take an argument of the same name


def pretrained_path(name: str, weights_dir: str | os.PathLike[str] | None = None) -> Path:
    """Path of the weights file ``<name>.pt`` (which may not exist)."""
    return _weights_folder(weights_dir) / f"{_check_name(name)}.pt"


def available_pretrained(weights_dir: str | os.PathLike[str] | None = None) -> tuple[str, ...]:
    """Names :func:`load_pretrained` can load now (the ``*.pt`` files of the weights folder)."""
    folder = _weights_folder(weights_dir)
    if not folder.is_dir():
        return ()
    return tuple(sorted(p.stem for p in folder.glob("*.pt") if p.is_file()))


def train_argv(
    name: str, data: str | os.PathLike[str], run_dir: str | os.PathLike[str]
) -> list[str]:
    """The ``hrc-envs`` arguments that train the shipped ``name`` on ``data`` into ``run_dir``."""
    spec = _spec(name)
    return [
        "predict", "train", "--arch", spec.arch, "--data", str(data), "--out", str(run_dir),
        *spec.train_options,
    ]  # fmt: skip


def shipped_command(
    name: str, data: str | os.PathLike[str] | None = None, runs: str | os.PathLike[str] = "runs"
) -> str:
    """The shell command that trains the shipped ``name`` (``--data "$DATA"`` when data is None)."""
    marker = "@DATA@"
    line = "hrc-envs " + shlex.join(
        train_argv(name, marker if data is None else data, Path(runs) / name)
    )
    return line.replace(marker, '"$DATA"')


def _spec(name: str) -> PretrainedSpec:
    if name not in PRETRAINED:
        raise UnknownNameError(
            f"no shipped predictor named {name!r}; shipped: {', '.join(PRETRAINED)}."
            + did_you_mean(name, tuple(PRETRAINED))
        )
    return PRETRAINED[name]


def _reproduce_hint(name: str) -> str:
    if name not in PRETRAINED:
        return ""
    return (
        f" Produce it with `python -m hrc_envs.predict.pretrained --train --only {name}` (about "
        f"20 min on 2 CPU cores; it runs `{shipped_command(name)}` "
        "on the default synthetic dataset and copies best.pt here), or see "
        "baselines/predict/train_shipped.sh."
    )


def load_pretrained(
    name: str = "pvred",
    *,
    weights_dir: str | os.PathLike[str] | None = None,
    map_location: str | torch.device = "cpu",
) -> MotionPredictor:
    """A shipped predictor, in eval mode, loaded with ``torch.load(weights_only=True)``.

    Args:
        name: ``"pvred"`` (controllable PVRED, ``fd_input`` controls: the planner and the
            ``optimized``/``forecast`` humans) or ``"goal_pvred"`` (goal-conditioned: the
            environments' reactive human); any other ``<name>.pt`` of the folder also loads.
        weights_dir: folder to read from (default: ``$HRC_ENVS_WEIGHTS`` or the package's).
        map_location: device for the weights.

    Example:
        >>> model = load_pretrained("pvred")
        >>> model.rollout(history, 40).shape     # history [B, 20, 66] -> [B, 40, 66]

    Raises:
        UnknownNameError: no such weights file (the message lists those available and the command
            that produces a missing shipped one).
        DataFormatError: the file is not a readable predictor checkpoint.
    """
    path = pretrained_path(name, weights_dir)
    if not path.is_file():
        have = available_pretrained(weights_dir)
        raise UnknownNameError(
            f"no pretrained predictor {name!r} in {str(path.parent)!r} (no {path.name}); available: "
            f"{', '.join(have) if have else 'none'}."
            + did_you_mean(name, tuple(n for n in (*have, *PRETRAINED) if n != name))
            + _reproduce_hint(name)
        )
    return load_checkpoint(path, map_location=map_location)


def export_weights(
    checkpoint: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    extra: dict[str, Any] | None = None,
) -> Path:
    """Copy a training checkpoint's model to ``out`` with config and weights only.

    The optimiser and resume state are dropped; ``extra`` (small plain-Python metadata: command,
    data, metrics) replaces the checkpoint's own. The result loads with :func:`load_pretrained`.

    Args:
        checkpoint: a ``best.pt`` or ``checkpoint.pt`` of :func:`hrc_envs.predict.train`.
        out: target file (written atomically).
        extra: metadata to store (default: the checkpoint's ``extra``).
    """
    model = load_checkpoint(checkpoint)
    if extra is None:
        extra = dict(read_checkpoint(checkpoint).get("extra") or {})
    return save_checkpoint(model, out, extra=extra)


# ------------------------------------------------------------------------------ reproduction


def _default_data() -> Path:
    try:
        from hrc_envs.data.synthetic import default_dataset  # type: ignore[attr-defined]
    except ImportError as exc:
        raise InvalidInputError(
            "the default synthetic dataset (hrc_envs.data.synthetic.default_dataset) is not "
            f"available ({exc}); pass --data DIR with MoGaze-format recordings"
        ) from exc
    return Path(default_dataset())


def _data_summary(data: Path) -> dict[str, Any]:
    from hrc_envs.data import list_recordings

    names = list_recordings(data)
    participants = sorted({int(n.split("_")[0][1:]) for n in names})
    return {"dir": str(data), "recordings": names, "participants": participants}


def _test_metrics(model: MotionPredictor, data: Path) -> dict[str, Any]:
    """Table 3.1 errors at 0.5, 1, 2 s on the held-out participant (for the model card)."""
    from hrc_envs.predict.cli import _load_split, _windows
    from hrc_envs.predict.evaluation import evaluate

    split = _load_split(data, None, 0.2)
    windows = _windows(split.test, model.takes_goal, 20, 40, 10)
    table = evaluate(model, windows, (0.5, 1.0, 2.0), FPS)
    return {
        "test_windows": table.windows,
        "horizons_s": list(table.horizons_s),
        "base_position_m": [round(v, 4) for v in table.base_position_m],
        "mean_angle_rad": [round(v, 4) for v in table.mean_angle_rad],
    }


def _card_section(name: str, info: dict[str, Any]) -> str:
    m, d = info["metrics"], info["data"]
    rows = "\n".join(
        f"| {t:g} | {b:.3f} | {a:.3f} |"
        for t, b, a in zip(m["horizons_s"], m["base_position_m"], m["mean_angle_rad"], strict=True)
    )
    return (
        f"### `{name}`\n\n"
        f"- data: `{d['dir']}`: {len(d['recordings'])} recordings, participants "
        f"{d['participants']} (held out for test: {d['participants'][-1]})\n"
        f"- command: `{info['command']}`\n"
        f"- epochs: {info['epochs']} ({info['steps']} optimiser steps), best epoch "
        f"{info['best_epoch']}, validation loss {info['best_val_loss']:.4f}, training time "
        f"{info['train_minutes']:.1f} min on {info['machine']}\n"
        f"- file: `{name}.pt`, {info['size_kb']:.0f} kB\n\n"
        f"Held-out participant ({m['test_windows']} windows, 1 s observed, window every 10 frames):\n\n"
        "| horizon (s) | base position (m) | mean angle (rad) |\n| --- | --- | --- |\n"
        f"{rows}\n"
    )


def _fill_card(card: Path, name: str, section: str) -> None:
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    text = card.read_text() if card.is_file() else ""
    block = f"{begin}\n{section}{end}"
    if begin in text and end in text:
        head, rest = text.split(begin, 1)
        text = head + block + rest.split(end, 1)[1]
    else:
        text = text.rstrip("\n") + "\n\n" + block + "\n"
    card.write_text(text)


def reproduce_pretrained(
    names: Sequence[str] = tuple(PRETRAINED),
    *,
    data: str | os.PathLike[str] | None = None,
    runs: str | os.PathLike[str] = "runs",
    weights_dir: str | os.PathLike[str] | None = None,
    overrides: Sequence[str] = (),
    resume: bool = False,
    jobs: int = 2,
    threads: int = 1,
) -> dict[str, Path]:
    """Train the shipped predictors, export them to the weights folder, fill the model card.

    Each training runs as its own ``hrc-envs predict train`` process with ``OMP_NUM_THREADS`` set
    to ``threads``; ``jobs`` of them at once. On a 2-core machine two single-threaded runs side by
    side (the default) finish both models in about the time of one: a step at batch 32 takes about
    95 ms on one thread, against about 82 ms on two threads, and two-thread runs slow down many
    times over when anything else uses the cores.

    Args:
        names: which of :data:`PRETRAINED`.
        data: recordings folder (default: :func:`hrc_envs.data.synthetic.default_dataset`).
        runs: parent of the run directories (``runs/<name>``).
        weights_dir: where the exported ``<name>.pt`` and ``MODEL_CARD.md`` go (default: as
            :func:`weights_dir`).
        overrides: extra ``hrc-envs predict train`` options appended after the shipped ones (they
            win; for dry runs, e.g. ``["--epochs", "1", "--max-batches", "2"]``); they are written
            into the model card's command.
        resume: continue killed runs (``--resume``).
        jobs: trainings run at the same time (>= 1).
        threads: torch threads per training.

    Returns:
        ``{name: exported file}``.

    Raises:
        InvalidInputError: a training failed (its exit status and command are in the message).
    """
    for value, what in ((jobs, "jobs"), (threads, "threads")):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise InvalidInputError(f"{what} must be an int >= 1, got {value!r}")
    names = [_spec(n).name for n in names]
    data_dir = Path(data) if data is not None else _default_data()
    folder = _weights_folder(weights_dir)
    folder.mkdir(parents=True, exist_ok=True)
    card = folder / "MODEL_CARD.md"
    if not card.is_file() and (_PACKAGE_WEIGHTS / "MODEL_CARD.md").is_file():
        card.write_text((_PACKAGE_WEIGHTS / "MODEL_CARD.md").read_text())
    argvs = {
        n: [*train_argv(n, data_dir, Path(runs) / n), *overrides] + (["--resume"] if resume else [])
        for n in names
    }
    commands = {n: f"OMP_NUM_THREADS={threads} hrc-envs " + shlex.join(a) for n, a in argvs.items()}
    env = {**os.environ, "OMP_NUM_THREADS": str(threads), "MKL_NUM_THREADS": str(threads)}
    # the trainings import this very hrc_envs (not another copy on the path)
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH", "")) if p)
    minutes: dict[str, float] = {}
    pending = list(names)
    running: dict[str, tuple[subprocess.Popen[bytes], float]] = {}
    while pending or running:
        while pending and len(running) < jobs:
            name = pending.pop(0)
            print(commands[name], flush=True)
            cmd = [sys.executable, "-m", "hrc_envs.cli", *argvs[name]]
            running[name] = (subprocess.Popen(cmd, env=env), time.perf_counter())
        for name, (proc, t0) in list(running.items()):
            if proc.poll() is None:
                continue
            del running[name]
            if proc.returncode != 0:
                for other, _ in running.values():
                    other.terminate()
                raise InvalidInputError(
                    f"training {name!r} failed with exit status {proc.returncode}: {commands[name]}"
                )
            minutes[name] = (time.perf_counter() - t0) / 60
        time.sleep(0.2)
    out: dict[str, Path] = {}
    for name in names:
        run_dir = Path(runs) / name
        state = read_checkpoint(run_dir / "checkpoint.pt")["training"]
        model = load_checkpoint(run_dir / "best.pt")
        info: dict[str, Any] = {
            "command": commands[name],
            "data": _data_summary(data_dir),
            "epochs": len(state["history"]),
            "steps": int(state["steps"]),
            "best_epoch": int(state["best_epoch"]),
            "best_val_loss": float(state["best_loss"]),
            "train_minutes": minutes[name],
            "machine": f"{os.cpu_count()} CPU cores, {jobs} job(s) x {threads} thread(s), "
            f"torch {torch.__version__}",
            "metrics": _test_metrics(model, data_dir),
        }
        path = export_weights(run_dir / "best.pt", folder / f"{name}.pt", extra=info)
        info["size_kb"] = path.stat().st_size / 1024
        _fill_card(card, name, _card_section(name, info))
        print(f"{name}: wrote {path} ({info['size_kb']:.0f} kB)\n{json.dumps(info['metrics'])}")
        out[name] = path
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -m hrc_envs.predict.pretrained``: print, train or export the shipped weights."""
    parser = argparse.ArgumentParser(
        prog="python -m hrc_envs.predict.pretrained",
        description="Reproduce the predictor weights shipped in hrc_envs/predict/weights.",
    )
    action = parser.add_mutually_exclusive_group(required=True)
    action.add_argument("--train", action="store_true", help="train, export and fill MODEL_CARD.md")
    action.add_argument(
        "--print-commands", action="store_true", help="print the training commands and exit"
    )
    action.add_argument("--export", type=Path, metavar="CKPT", help="export one checkpoint")
    parser.add_argument(
        "--only", nargs="+", choices=tuple(PRETRAINED), default=list(PRETRAINED), metavar="NAME"
    )
    parser.add_argument("--name", help="--export: the weights name to write (<name>.pt)")
    parser.add_argument("--data", type=Path, help="recordings (default: the synthetic default)")
    parser.add_argument("--runs", type=Path, default=Path("runs"), help="run directories' parent")
    parser.add_argument(
        "--weights-dir", type=Path, help=f"target folder (default: ${WEIGHTS_ENV} or the package's)"
    )
    parser.add_argument("--resume", action="store_true", help="continue killed runs")
    parser.add_argument("--jobs", type=int, default=2, help="trainings at once (default: 2)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads each (default: 1)")
    parser.add_argument(
        "--override",
        default="",
        help="extra 'hrc-envs predict train' options, quoted (dry runs: \"--epochs 1 --max-batches 2\")",
    )
    args = parser.parse_args(argv)
    if args.print_commands:
        for name in args.only:
            print(shipped_command(name, args.data, args.runs))
        return 0
    if args.export is not None:
        if not args.name:
            parser.error("--export needs --name")
        path = export_weights(args.export, pretrained_path(args.name, args.weights_dir))
        print(f"wrote {path}")
        return 0
    reproduce_pretrained(
        args.only,
        data=args.data,
        runs=args.runs,
        weights_dir=args.weights_dir,
        overrides=shlex.split(args.override),
        resume=args.resume,
        jobs=args.jobs,
        threads=args.threads,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
