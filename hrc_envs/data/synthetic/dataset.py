"""Writing synthetic recordings and whole synthetic data sets in the MoGaze file format.

:func:`write_synthetic` writes a recording with :func:`hrc_envs.data.mogaze.write_recording` and
marks every file as synthetic (``attrs["source"] = SYNTHETIC_SOURCE`` on the file and on the human
file's ``data`` dataset); :func:`is_synthetic` reads the mark. :func:`generate_dataset` makes a data
set of several participants and sessions (``p{P}_{S}_*.hdf5``) plus a ``manifest.json`` and a
``README.txt`` that say the data are synthetic, optionally in parallel processes; the result does
not depend on the number of processes.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import tempfile
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import h5py

from hrc_envs.data.mogaze import Recording, recording_files, write_recording
from hrc_envs.data.synthetic.config import GENERATOR_VERSION, SynthConfig
from hrc_envs.data.synthetic.generator import SYNTHETIC_SOURCE, generate_recording
from hrc_envs.errors import InvalidInputError

__all__ = [
    "MANIFEST",
    "DatasetPlan",
    "generate_dataset",
    "is_synthetic",
    "plan_dataset",
    "write_synthetic",
]

MANIFEST = "manifest.json"
"""Name of the file that describes a synthetic data set (and marks it complete)."""

_README = """\
SYNTHETIC DATA - not MoGaze.

These files were made by the hrc_envs synthetic generator ({source}), in the MoGaze file format
(p<participant>_<session>_human_data.hdf5, _object_data.hdf5, _gaze_data.hdf5, _segmentations.hdf5,
120 Hz) so that code written for MoGaze reads them. The motion, the gaze and the task program are
generated; no person was recorded. Every file carries attrs["source"] = "{source}".
Regenerate with: hrc-envs data synth --out DIR --minutes {minutes:g} --seed {seed} --participants {participants}
"""


@dataclass(frozen=True)
class DatasetPlan:
    """The recordings of a data set: ``(participant, session, minutes)`` triples."""

    recordings: tuple[tuple[int, int, float], ...]

    @property
    def minutes(self) -> float:
        """Total length, min."""
        return float(sum(m for _, _, m in self.recordings))


def plan_dataset(
    minutes_total: float, participants: int, max_session_minutes: float
) -> DatasetPlan:
    """Split ``minutes_total`` evenly over ``participants`` participants, each share into sessions
    of at most ``max_session_minutes``."""
    if not (isinstance(minutes_total, int | float) and minutes_total > 0):
        raise InvalidInputError(f"minutes_total must be > 0 (min), got {minutes_total!r}")
    if isinstance(participants, bool) or not isinstance(participants, int) or participants < 1:
        raise InvalidInputError(f"participants must be an int >= 1, got {participants!r}")
    share = float(minutes_total) / participants
    sessions = max(1, math.ceil(share / max_session_minutes - 1e-9))
    per = share / sessions
    return DatasetPlan(
        tuple((p, s, per) for p in range(1, participants + 1) for s in range(1, sessions + 1))
    )


def _mark(path: Path) -> None:
    with h5py.File(path, "r+") as f:
        f.attrs.create("source", SYNTHETIC_SOURCE, dtype=h5py.string_dtype())
        if "data" in f:
            f["data"].attrs.create("source", SYNTHETIC_SOURCE, dtype=h5py.string_dtype())


def write_synthetic(directory: str | os.PathLike[str], recording: Recording) -> dict[str, Path]:
    """Write ``recording`` as MoGaze files into ``directory``, marked as synthetic.

    The files are written and marked in a temporary folder inside ``directory`` and then moved into
    place (the human file last), so an interrupted write leaves no unmarked or partial files.

    Returns:
        The paths written (keys human, objects, segments and gaze when there is gaze).
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=directory, prefix=".synth-"))
    try:
        written = write_recording(tmp, recording)
        umask = os.umask(0)
        os.umask(umask)
        for path in written.values():
            _mark(path)
            os.chmod(path, 0o666 & ~umask)
        final = recording_files(directory, recording.name)
        order = [k for k in written if k != "human"] + ["human"]
        if "gaze" not in written and final["gaze"].exists():
            final["gaze"].unlink()
        for kind in order:
            os.replace(written[kind], final[kind])
        return {kind: final[kind] for kind in written}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def is_synthetic(directory: str | os.PathLike[str], name: str) -> bool:
    """Whether recording ``name`` in ``directory`` was made by the synthetic generator."""
    path = recording_files(directory, name)["human"]
    with h5py.File(path, "r") as f:
        source = f.attrs.get("source", f["data"].attrs.get("source", "") if "data" in f else "")
    if isinstance(source, bytes):
        source = source.decode("utf-8")
    return str(source).startswith("hrc_envs synthetic generator")


class _Ticker:
    """Turns a recording's progress in seconds into bar updates in minutes (at most its share)."""

    def __init__(self, minutes: float, advance: Callable[[float], None]) -> None:
        self.minutes, self.advance, self.done = minutes, advance, 0.0

    def __call__(self, seconds: float) -> None:
        step = min(seconds / 60.0, self.minutes - self.done)
        self.done += step
        self.advance(step)

    def finish(self) -> None:
        self.advance(self.minutes - self.done)
        self.done = self.minutes


def _work(args: tuple) -> tuple[str, float]:
    out_dir, participant, session, minutes, seed, config = args
    import torch

    torch.set_num_threads(1)
    rec = generate_recording(participant, session, minutes, seed, config=config)
    write_synthetic(out_dir, rec)
    return rec.name, rec.duration / 60.0


def generate_dataset(
    out_dir: str | os.PathLike[str],
    minutes_total: float,
    seed: int,
    participants: int = 7,
    progress: bool = True,
    *,
    config: SynthConfig | None = None,
    workers: int = 1,
    on_progress: Callable[[float], None] | None = None,
) -> list[str]:
    """Generate a synthetic data set of ``minutes_total`` minutes into ``out_dir``.

    The time is split evenly over ``participants`` participants (p1 ... pN), each share into
    sessions of at most :attr:`SessionConfig.max_session_minutes`; recording ``p{P}_{S}`` is
    :func:`generate_recording` ``(P, S, minutes, seed)``, so the files depend only on the
    arguments (not on ``workers``). Also writes ``manifest.json`` and ``README.txt``.

    Args:
        out_dir: target folder (created if needed).
        minutes_total: total length, min.
        seed: the data set's seed.
        participants: number of participants.
        progress: show a tqdm progress bar (in minutes of motion) on stderr.
        config: generator parameters (default :class:`SynthConfig`).
        workers: processes to use (at most the number of recordings); 1 (the default) generates
            in this process. More use ``spawn``ed processes, so a calling script needs the usual
            ``if __name__ == "__main__":`` guard.
        on_progress: also called with the minutes finished since the last call.

    Returns:
        The recording names, in order.
    """
    from tqdm import tqdm

    cfg = config or SynthConfig()
    plan = plan_dataset(minutes_total, participants, cfg.session.max_session_minutes)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    n = len(plan.recordings)
    workers = max(1, min(n, int(workers)))
    bar = tqdm(
        total=round(plan.minutes, 2),
        unit="min",
        desc="synthetic data",
        disable=not progress,
        file=sys.stderr,
        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} min [{elapsed}<{remaining}]",
    )
    names: dict[tuple[int, int], str] = {}

    def advance(minutes: float) -> None:
        bar.update(max(0.0, min(minutes, bar.total - bar.n)))  # the total is rounded
        if on_progress is not None:
            on_progress(minutes)

    try:
        if workers == 1:
            for p, s, minutes in plan.recordings:
                tick = _Ticker(minutes, advance)
                rec = generate_recording(p, s, minutes, seed, config=cfg, progress=tick)
                write_synthetic(out, rec)
                tick.finish()
                names[(p, s)] = rec.name
        else:
            ctx = get_context("spawn")
            with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
                futures = {
                    pool.submit(_work, (out, p, s, m, seed, cfg)): (p, s, m)
                    for p, s, m in plan.recordings
                }
                for future in as_completed(futures):
                    p, s, m = futures[future]
                    names[(p, s)] = future.result()[0]
                    advance(m)
    finally:
        bar.close()
    ordered = [names[(p, s)] for p, s, _ in plan.recordings]
    manifest = {
        "source": SYNTHETIC_SOURCE,
        "synthetic": True,
        "generator_version": GENERATOR_VERSION,
        "seed": int(seed),
        "minutes": round(float(plan.minutes), 6),
        "participants": int(participants),
        "recordings": [
            {"name": names[(p, s)], "participant": p, "session": s, "minutes": m}
            for p, s, m in plan.recordings
        ],
    }
    (out / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
    (out / "README.txt").write_text(
        _README.format(
            source=SYNTHETIC_SOURCE,
            minutes=float(minutes_total),
            seed=int(seed),
            participants=int(participants),
        ),
        encoding="utf-8",
    )
    return ordered
