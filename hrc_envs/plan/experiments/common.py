"""Shared pieces of the planner experiments: configuration, rows, summaries, writing results."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hrc_envs.conventions import FPS
from hrc_envs.eval.metrics import ldlj, neg_mean_squared_jerk, sparc, travel_distance
from hrc_envs.files import atomic_write, atomic_write_text
from hrc_envs.plan.experiments.resume import merge_rows
from hrc_envs.plan.methods import MethodConfig
from hrc_envs.plan.success import SuccessCriteria
from hrc_envs.plan.tasks import TaskConfig

__all__ = [
    "ExperimentConfig",
    "ExperimentResult",
    "episodes_done",
    "markdown_table",
    "smoothness",
    "summarise",
    "write_results",
    "write_rows",
]


@dataclass(frozen=True)
class ExperimentConfig:
    """Settings of an experiment run.

    Attributes:
        task: constraint parameters of the tasks.
        method: solver and baseline settings.
        criteria: success thresholds.
        progress: print one line per episode and method.
        time_budget_s: wall time (s) after which no further episode is started (None: no
            limit; at least one episode is always run). The episodes run in list order, so a run
            cut by the budget holds the first ``k`` episodes of the same seeded list;
            :func:`episodes_done` counts them.
        prior_rows: rows of episodes done before (a resumed run, read back from its
            ``_episodes.csv``): their episodes are not run again and their rows are part of the
            result, in list order.
        on_episode: called with all rows (prior and new, in list order) after each episode
            (a checkpoint; ``hrc-envs plan`` writes the episodes CSV there).
    """

    task: TaskConfig = field(default_factory=TaskConfig)
    method: MethodConfig = field(default_factory=MethodConfig)
    criteria: SuccessCriteria = field(default_factory=SuccessCriteria)
    progress: bool = False
    time_budget_s: float | None = None
    prior_rows: tuple[dict[str, Any], ...] = ()
    on_episode: Callable[[list[dict[str, Any]]], None] | None = None

    def out_of_time(self, started: float) -> bool:
        """Whether the time budget, counted from ``started`` (``time.perf_counter()``), is spent."""
        import time

        return self.time_budget_s is not None and time.perf_counter() - started > self.time_budget_s

    def done_episodes(self) -> set[int]:
        """Indices of the episodes that :attr:`prior_rows` cover."""
        return {int(row["episode"]) for row in self.prior_rows}

    def combined(
        self, new: Sequence[dict[str, Any]], episodes: Sequence[Any]
    ) -> list[dict[str, Any]]:
        """:attr:`prior_rows` and ``new`` rows, by episode in the order of ``episodes``."""
        if not self.prior_rows:
            return list(new)
        return merge_rows(self.prior_rows, new, [ep.index for ep in episodes])


def episodes_done(rows: Iterable[dict[str, Any]]) -> int:
    """How many distinct episodes the rows of an experiment cover."""
    return len({row["episode"] for row in rows})


@dataclass(frozen=True, eq=False)
class ExperimentResult:
    """Per-episode rows and the summary table of one experiment.

    Attributes:
        name: experiment name (file stem of the written results).
        rows: one dict per episode and method (and predictor / parameter).
        summary: one dict per group (method, ...), the table's rows.
        columns: summary columns in display order.
        title: table title.
        notes: lines written under the table.
        plot: ``plot(result, path)`` draws the experiment's figure.
        tables: extra named summary tables (``{title: (rows, columns)}``).
    """

    name: str
    rows: list[dict[str, Any]]
    summary: list[dict[str, Any]]
    columns: list[str]
    title: str
    notes: list[str] = field(default_factory=list)
    plot: Callable[[ExperimentResult, Path], None] | None = None
    tables: dict[str, tuple[list[dict[str, Any]], list[str]]] = field(default_factory=dict)


def smoothness(robot: np.ndarray, start: np.ndarray) -> dict[str, float]:
    """Travel distance and smoothness of a robot base trajectory (metrics of Table 5.1/5.2).

    Args:
        robot: ``[T, 8]`` states after each step; start: ``[8]`` the state before.

    Returns ``robot_travel`` (m), ``sparc``, ``ldlj``, ``neg_msj`` of the base speed profile
    (NaN for a base that does not move).
    """
    xy = np.concatenate([np.asarray(start, dtype=float)[None, :2], np.asarray(robot)[:, :2]])
    speed = np.linalg.norm(np.diff(xy, axis=0), axis=1) * FPS
    out = {"robot_travel": travel_distance(xy)}
    if speed.max() < 1e-3:  # at rest (a numerical crawl has no meaningful smoothness)
        out.update(sparc=math.nan, ldlj=math.nan, neg_msj=math.nan)
    else:
        out.update(
            sparc=sparc(speed, FPS),
            ldlj=ldlj(speed, FPS),
            neg_msj=neg_mean_squared_jerk(speed, FPS),
        )
    return out


def _mean(values: Iterable[Any]) -> float:
    vals = [
        float(v) for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))
    ]
    return float(np.mean(vals)) if vals else math.nan


def summarise(
    rows: Sequence[dict[str, Any]], by: Sequence[str], metrics: Sequence[str]
) -> list[dict[str, Any]]:
    """Mean of ``metrics`` per group of ``by`` columns, in first-seen order; adds ``episodes``.

    Boolean metrics become rates (fractions in [0, 1]); NaNs are skipped.
    """
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(tuple(row.get(k) for k in by), []).append(row)
    out = []
    for key, members in groups.items():
        entry: dict[str, Any] = dict(zip(by, key, strict=True))
        entry["episodes"] = len(members)
        for m in metrics:
            entry[m] = _mean(r.get(m) for r in members)
        out.append(entry)
    return out


def _fmt(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if math.isnan(value):
            return "–"
        return f"{value:.3f}" if abs(value) < 1000 else f"{value:.0f}"
    return str(value)


def markdown_table(rows: Sequence[dict[str, Any]], columns: Sequence[str]) -> str:
    """A GitHub Markdown table of ``rows`` (dicts) with ``columns``."""
    lines = [
        "| " + " | ".join(columns) + " |",
        "|" + "|".join("---" for _ in columns) + "|",
    ]
    for row in rows:
        lines.append("| " + " | ".join(_fmt(row.get(c, "")) for c in columns) + " |")
    return "\n".join(lines)


def _write_csv(
    path: Path, rows: Sequence[dict[str, Any]], columns: Sequence[str] | None = None
) -> None:
    cols = list(columns) if columns else sorted({k for r in rows for k in r})
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=cols, extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: row.get(k, "") for k in cols})
    atomic_write_text(path, text.getvalue())


def write_rows(path: str | Path, rows: Sequence[dict[str, Any]]) -> None:
    """Write the per-episode rows (an ``_episodes.csv``) atomically, columns in first-seen order."""
    _write_csv(Path(path), rows, list(dict.fromkeys(k for r in rows for k in r)))


def write_results(
    result: ExperimentResult,
    out_dir: str | Path,
    command: str,
    *,
    header: Sequence[str] = (),
    sections: Sequence[str] = (),
    kept_notes: str | None = None,
) -> dict[str, Path]:
    """Write ``<name>.md`` (command, table, notes), ``<name>.csv`` (summary),
    ``<name>_episodes.csv`` (rows) and ``<name>.png`` (the plot) to ``out_dir``, each atomically
    (a temporary file renamed into place).

    ``sections``: Markdown lines after the notes (a resumed run's chunks); ``kept_notes``: a
    hand-written section carried over from the previous ``<name>.md``, written last.

    Returns the written paths by kind (``markdown``, ``csv``, ``episodes``, ``plot``).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "markdown": out / f"{result.name}.md",
        "csv": out / f"{result.name}.csv",
        "episodes": out / f"{result.name}_episodes.csv",
    }
    lines = [f"# {result.title}", "", f"Command: `{command}`", ""]
    lines += [*header, ""] if header else []
    lines += [markdown_table(result.summary, result.columns), ""]
    for title, (rows, columns) in result.tables.items():
        lines += [f"## {title}", "", markdown_table(rows, columns), ""]
    if result.notes:
        lines += [*result.notes, ""]
    lines += [*sections, ""] if sections else []
    if kept_notes:
        lines += [kept_notes.rstrip(), ""]
    write_rows(paths["episodes"], result.rows)
    _write_csv(paths["csv"], result.summary, result.columns)
    atomic_write_text(paths["markdown"], "\n".join(lines))
    if result.plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        paths["plot"] = out / f"{result.name}.png"
        atomic_write(paths["plot"], lambda tmp: result.plot(result, tmp))
    return paths


def bar_plot(metric: str, label: str) -> Callable[[ExperimentResult, Path], None]:
    """A plot function: one bar per summary row (its first column) for ``metric``."""

    def plot(result: ExperimentResult, path: Path) -> None:
        import matplotlib.pyplot as plt

        key = result.columns[0]
        names = [str(r[key]) for r in result.summary]
        values = [r.get(metric, math.nan) for r in result.summary]
        fig, ax = plt.subplots(figsize=(max(4.0, 0.9 * len(names) + 1), 3.2))
        ax.bar(names, values, color="tab:blue")
        ax.set_ylabel(label)
        ax.set_title(result.title, fontsize=9)
        ax.tick_params(axis="x", rotation=30)
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        plt.close(fig)

    return plot
