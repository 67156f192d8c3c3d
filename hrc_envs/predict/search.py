"""Hyper-parameter search over the predictor's sizes (thesis 3.5.3 and Fig. 3.9).

The grid of thesis 3.5.3: every combination of batch size 8/32/128, GRU layers 1/2/3 and hidden
size 100/200/300, three seeds each. That product is 81 models per architecture; the thesis's count
of 243 models needs a fifth three-valued factor, which could not be checked here: several
architectures (``archs=("basic", "residual", "pvred")``, ``--arch basic residual pvred``) give 243.
:func:`run_search` trains such a grid on a scaled-down budget (``max_steps`` optimiser steps per
model) and collects each model's best validation loss::

    results = run_search(SearchConfig(data="DIR", grid="small", max_steps=200, workers=2))
    write_search_results(results, "results/search")   # CSV, Markdown and the Fig. 3.9 plot

or ``hrc-envs predict search --data DIR --grid full --max-steps 2000 --workers 2 --out DIR``.
Locally the models train in a :class:`concurrent.futures.ProcessPoolExecutor` (``workers``
processes, ``threads`` torch threads each); with ``ray_address`` they run as Ray Tune trials on a
Ray cluster (``pip install "ray[tune]"``, imported only then). Each model's run directory
(``out_dir/runs/<id>``) holds its resumable checkpoint, so a killed search started again with the
same arguments continues where it stopped.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import os
import statistics
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, NamedTuple

from hrc_envs.errors import InvalidInputError, UnknownNameError, did_you_mean
from hrc_envs.predict.checkpoint import atomic_write

__all__ = [
    "GRIDS",
    "SearchConfig",
    "SearchPoint",
    "SearchResult",
    "format_search_table",
    "plot_search",
    "run_search",
    "search_grid",
    "train_point",
    "write_search_results",
]


class SearchPoint(NamedTuple):
    """One model of the grid.

    Attributes:
        arch: architecture.
        batch_size: windows per optimiser step.
        layers: stacked GRU layers.
        hidden: GRU hidden size per layer.
        seed: training seed (initialisation, shuffling, augmentation, dropout).
    """

    arch: str
    batch_size: int
    layers: int
    hidden: int
    seed: int

    @property
    def run_id(self) -> str:
        """Directory name of the model's run: ``pvred_b32_l2_h200_s0``."""
        return f"{self.arch}_b{self.batch_size}_l{self.layers}_h{self.hidden}_s{self.seed}"

    @property
    def label(self) -> str:
        """The configuration without the seed: ``pvred b32 l2 h200``."""
        return f"{self.arch} b{self.batch_size} l{self.layers} h{self.hidden}"


GRIDS: dict[str, dict[str, tuple[int, ...]]] = {
    "full": {
        "batch_size": (8, 32, 128),
        "layers": (1, 2, 3),
        "hidden": (100, 200, 300),
        "seed": (0, 1, 2),
    },
    "small": {"batch_size": (32,), "layers": (1, 2), "hidden": (100, 200), "seed": (0,)},
}
"""Named grids (per architecture): ``full`` is the thesis's 3 x 3 x 3 x 3 seeds = 81 models,
``small`` 4 models."""

GRID_KEYS: tuple[str, ...] = ("batch_size", "layers", "hidden", "seed")
"""The keys of a grid dictionary (the architecture comes from :attr:`SearchConfig.archs`)."""


def _check_archs(archs: Any) -> tuple[str, ...]:
    from hrc_envs.predict.config import ARCHITECTURES

    valid = tuple(a for a in ARCHITECTURES if a != "zerovel")
    if isinstance(archs, str):
        archs = (archs,)
    archs = tuple(archs)
    bad = [a for a in archs if a not in valid]
    if not archs or bad or len(set(archs)) != len(archs):
        raise InvalidInputError(
            f"search architectures must be distinct trainable ones ({', '.join(valid)}), got "
            f"{list(archs)}" + (did_you_mean(str(bad[0]), valid) if bad else "")
        )
    return archs


def search_grid(
    grid: str | dict[str, Sequence[int]] = "full", archs: Sequence[str] | str = ("pvred",)
) -> list[SearchPoint]:
    """The models of a grid, in the order architecture, batch size, layers, hidden size, seed.

    Args:
        grid: a name of :data:`GRIDS` or a dictionary with the keys :data:`GRID_KEYS`
            (``batch_size``, ``layers``, ``hidden``, ``seed``), each a sequence of ints.
        archs: architectures, each trained on the whole grid.
    """
    archs = _check_archs(archs)
    if isinstance(grid, str):
        if grid not in GRIDS:
            raise UnknownNameError(
                f"unknown search grid {grid!r}; valid: {', '.join(GRIDS)}."
                + did_you_mean(grid, tuple(GRIDS))
            )
        grid = dict(GRIDS[grid])
    keys = GRID_KEYS
    if not isinstance(grid, dict) or sorted(grid) != sorted(keys):
        got = sorted(grid) if isinstance(grid, dict) else type(grid).__name__
        raise InvalidInputError(f"a search grid needs exactly the keys {list(keys)}, got {got}")
    for key in keys:
        values = grid[key]
        minimum = 0 if key == "seed" else 1
        if not values or not all(
            isinstance(v, int) and not isinstance(v, bool) and v >= minimum for v in values
        ):
            raise InvalidInputError(
                f"search grid {key!r} must be a non-empty list of ints >= {minimum}, got {values!r}"
            )
    return [SearchPoint(*p) for p in itertools.product(archs, *(tuple(grid[k]) for k in keys))]


@dataclass(frozen=True)
class SearchConfig:
    """A hyper-parameter search: the data, the grid, the budget and where it runs.

    Attributes:
        data: directory of MoGaze-format recordings (split by participant as ``predict train``:
            the highest participant held out, the last 20 % of every other recording validates).
        out_dir: where ``runs/<id>/`` and the result tables go.
        archs: architectures, each trained on the whole grid (``pvred``, ``goal_pvred``,
            ``residual``, ``basic``; a single name is accepted).
        grid: a name of :data:`GRIDS` or a grid dictionary (see :func:`search_grid`).
        max_steps: optimiser steps per model, spread over ``epochs`` epochs (the scaled-down
            budget); None trains ``epochs`` full passes. With a fixed step budget a larger batch
            sees more windows.
        epochs: epochs per model (validation after each; the best one counts).
        lr: Adam learning rate.
        history: observed frames (20 = 1 s).
        horizon: predicted frames in training and validation (40 = 2 s).
        stride: frames between windows.
        max_val_batches: cap on validation batches of 256 windows (None: all).
        workers: local processes training models at the same time.
        threads: torch threads per process (or per Ray trial: CPUs it reserves).
        ray_address: None trains locally; else the address of a Ray cluster for :func:`ray.init`
            (``"auto"``, ``"ray://host:10001"``) or ``"local"`` to start Ray on this machine.
        test_participant: participant held out (None: the highest); never trained or validated on.
    """

    data: str | os.PathLike[str]
    out_dir: str | os.PathLike[str]
    archs: tuple[str, ...] | str = ("pvred",)
    grid: str | dict[str, Sequence[int]] = "full"
    max_steps: int | None = 2000
    epochs: int = 10
    lr: float = 1e-4
    history: int = 20
    horizon: int = 40
    stride: int = 5
    max_val_batches: int | None = None
    workers: int = 2
    threads: int = 1
    ray_address: str | None = None
    test_participant: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "archs", _check_archs(self.archs))
        search_grid(self.grid, self.archs)  # validates
        for name in ("epochs", "history", "horizon", "stride", "workers", "threads"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InvalidInputError(f"SearchConfig.{name} must be an int >= 1, got {value!r}")
        for name in ("max_steps", "max_val_batches"):
            value = getattr(self, name)
            if value is not None and (
                isinstance(value, bool) or not isinstance(value, int) or value < 1
            ):
                raise InvalidInputError(
                    f"SearchConfig.{name} must be None or an int >= 1, got {value!r}"
                )

    @property
    def steps_per_epoch(self) -> int | None:
        """Cap on optimiser steps per epoch that spreads ``max_steps`` over ``epochs``."""
        return None if self.max_steps is None else max(1, math.ceil(self.max_steps / self.epochs))


class SearchResult(NamedTuple):
    """What one model of the grid reached.

    Attributes:
        point: the model's :class:`SearchPoint`.
        val_loss: best validation loss (eq. 3.6) over its epochs.
        val_base_error_m: base-position error at the last predicted frame in that epoch (m).
        best_epoch: the epoch of ``val_loss`` (1-based).
        steps: optimiser steps trained.
        seconds: wall time of its training (s; 0 when it was already complete).
        run_dir: its run directory (on the machine that trained it).
    """

    point: SearchPoint
    val_loss: float
    val_base_error_m: float
    best_epoch: int
    steps: int
    seconds: float
    run_dir: str

    def row(self) -> dict[str, Any]:
        """A flat dictionary (one CSV row)."""
        data = self.point._asdict()
        data.update({k: getattr(self, k) for k in self._fields if k != "point"})
        return data


# ----------------------------------------------------------------------------- one model

_DATASETS: dict[tuple[Any, ...], tuple[Any, Any]] = {}  # per process: (train, val) windows


def _datasets(config: SearchConfig, arch: str) -> tuple[Any, Any]:
    """Training and validation windows of ``config.data`` for ``arch`` (cached per process)."""
    from hrc_envs.predict.cli import _load_split, _windows

    goal = arch == "goal_pvred"
    key = (str(config.data), config.test_participant, goal, config.history, config.horizon, config.stride)  # fmt: skip
    if key not in _DATASETS:
        split = _load_split(Path(config.data), config.test_participant, 0.2)
        train_set = _windows(split.train, goal, config.history, config.horizon, config.stride)
        val_set = _windows(split.val, goal, config.history, config.horizon, config.stride)
        if len(train_set) == 0 or len(val_set) == 0:
            raise InvalidInputError(
                f"{config.data}: the search needs training and validation windows, got "
                f"{len(train_set)} and {len(val_set)} (longer recordings or a smaller --stride)"
            )
        _DATASETS[key] = (train_set, val_set)
    return _DATASETS[key]


def train_point(config: SearchConfig, point: SearchPoint) -> SearchResult:
    """Train (or resume, or just read back) one model of the grid; returns its result."""
    import torch

    from hrc_envs.predict.config import PredictorConfig
    from hrc_envs.predict.train import TrainConfig, train

    torch.set_num_threads(config.threads)
    train_set, val_set = _datasets(config, point.arch)
    train_config = TrainConfig(
        predictor=PredictorConfig(
            arch=point.arch,
            hidden=point.hidden,
            layers=point.layers,
            history_frames=config.history,
            horizon=config.horizon,
        ),
        epochs=config.epochs,
        batch_size=point.batch_size,
        lr=config.lr,
        seed=point.seed,
        max_batches_per_epoch=config.steps_per_epoch,
        max_val_batches=config.max_val_batches,
        progress=False,
        resume=True,
        tensorboard=False,
    )
    run_dir = Path(config.out_dir) / "runs" / point.run_id
    t0 = time.perf_counter()
    result = train(train_config, train_set, val_set, run_dir)
    best = result.history[result.best_epoch - 1]
    return SearchResult(
        point,
        float(result.best_val_loss),
        float(best.val_base_error_m),
        result.best_epoch,
        result.history[-1].steps,
        time.perf_counter() - t0,
        str(run_dir),
    )


# ----------------------------------------------------------------------------- the search


def run_search(
    config: SearchConfig,
    *,
    on_result: Callable[[SearchResult, int, int], None] | None = None,
) -> list[SearchResult]:
    """Train every model of ``config.grid``; results in grid order.

    Args:
        config: the :class:`SearchConfig`.
        on_result: called as ``on_result(result, done, total)`` when a model finishes (progress).

    Raises:
        InvalidInputError: bad data; Ray requested but not installed.
    """
    points = search_grid(config.grid, config.archs)
    for arch in config.archs:
        _datasets(config, arch)  # fail early, in this process, on bad data
    if config.ray_address is not None:
        results = _run_ray(config, points, on_result)
    elif config.workers == 1:
        results = []
        for i, point in enumerate(points):
            results.append(train_point(config, point))
            if on_result is not None:
                on_result(results[-1], i + 1, len(points))
    else:
        results = _run_pool(config, points, on_result)
    order = {p: i for i, p in enumerate(points)}
    return sorted(results, key=lambda r: order[r.point])


def _run_pool(
    config: SearchConfig,
    points: list[SearchPoint],
    on_result: Callable[[SearchResult, int, int], None] | None,
) -> list[SearchResult]:
    import multiprocessing

    # spawn, not fork: forking a process whose torch thread pool has started can deadlock.
    context = multiprocessing.get_context("spawn")
    results: list[SearchResult] = []
    with ProcessPoolExecutor(max_workers=config.workers, mp_context=context) as pool:
        futures = [pool.submit(train_point, config, p) for p in points]
        try:
            for future in as_completed(futures):
                results.append(future.result())
                if on_result is not None:
                    on_result(results[-1], len(results), len(points))
        except BaseException:
            for f in futures:
                f.cancel()
            raise
    return results


def _run_ray(
    config: SearchConfig,
    points: list[SearchPoint],
    on_result: Callable[[SearchResult, int, int], None] | None,
) -> list[SearchResult]:
    """The grid as Ray Tune trials (one trial per model, ``threads`` CPUs each)."""
    try:
        import ray
        from ray import tune
    except ImportError as exc:
        raise InvalidInputError(
            f"--ray-address needs Ray Tune ({exc}); install it with pip install 'ray[tune]', or "
            "leave --ray-address out to search locally"
        ) from exc
    keys = SearchPoint._fields  # the Tune grid: the same cartesian product
    values = {k: sorted({getattr(p, k) for p in points}) for k in keys}
    base = asdict(config)
    base["data"] = str(Path(config.data).resolve())
    base["out_dir"] = str(Path(config.out_dir).resolve())
    base["ray_address"] = None

    def trainable(params: dict[str, Any]) -> None:
        from hrc_envs.predict.search import SearchConfig, SearchPoint, train_point

        point = SearchPoint(params["arch"], *(int(params[k]) for k in SearchPoint._fields[1:]))
        result = train_point(SearchConfig(**params["config"]), point)
        tune.report(result.row())

    address = None if config.ray_address == "local" else config.ray_address
    started = not ray.is_initialized()
    if started:
        ray.init(address=address, num_cpus=os.cpu_count() if address is None else None)
    try:
        grid_results = _fit_tune(tune, trainable, config, keys, values, base)
    finally:
        if started:
            ray.shutdown()
    results: list[SearchResult] = []
    for r in grid_results:
        if r.error is not None:
            raise InvalidInputError(f"a Ray Tune trial failed: {r.error}")
        m = r.metrics
        point = SearchPoint(m["arch"], *(int(m[k]) for k in keys[1:]))
        results.append(
            SearchResult(
                point,
                float(m["val_loss"]),
                float(m["val_base_error_m"]),
                int(m["best_epoch"]),
                int(m["steps"]),
                float(m["seconds"]),
                str(m["run_dir"]),
            )
        )
        if on_result is not None:
            on_result(results[-1], len(results), len(points))
    wanted = set(points)
    return [r for r in results if r.point in wanted]


def _fit_tune(
    tune: Any,
    trainable: Callable[[dict[str, Any]], None],
    config: SearchConfig,
    keys: tuple[str, ...],
    values: dict[str, list[int]],
    base: dict[str, Any],
) -> Any:
    """Run the Tune grid (one trial per model) and return its ``ResultGrid``."""
    tuner = tune.Tuner(
        tune.with_resources(trainable, {"cpu": config.threads}),
        param_space={
            **{k: tune.grid_search(values[k]) for k in keys},
            "config": base,
        },
        tune_config=tune.TuneConfig(metric="val_loss", mode="min"),
        run_config=tune.RunConfig(
            name="predictor_search",
            storage_path=str(Path(config.out_dir).resolve() / "ray"),
            verbose=0,
        ),
    )
    return tuner.fit()


# ----------------------------------------------------------------------------- reporting


class _Summary(NamedTuple):
    label: str
    point: SearchPoint  # seed of the best run
    mean: float
    std: float
    best: float
    base_m: float
    seeds: int


def _summaries(results: Sequence[SearchResult]) -> list[_Summary]:
    groups: dict[tuple[Any, ...], list[SearchResult]] = {}
    for r in results:
        groups.setdefault(r.point[:4], []).append(r)
    out = []
    for rs in groups.values():
        losses = [r.val_loss for r in rs]
        best = min(rs, key=lambda r: r.val_loss)
        out.append(
            _Summary(
                best.point.label,
                best.point,
                statistics.fmean(losses),
                statistics.stdev(losses) if len(losses) > 1 else 0.0,
                best.val_loss,
                statistics.fmean(r.val_base_error_m for r in rs),
                len(rs),
            )
        )
    return sorted(out, key=lambda s: s.mean)


def format_search_table(results: Sequence[SearchResult], *, header: str = "") -> str:
    """Markdown: one row per configuration (mean over seeds), best first."""
    if not results:
        raise InvalidInputError("no search results to tabulate")
    lines = [header.rstrip() + "\n"] if header else []
    lines += [
        "| rank | arch | batch | layers | hidden | seeds | val loss mean | std | best | "
        "val base error (m) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for i, s in enumerate(_summaries(results), 1):
        p = s.point
        lines.append(
            f"| {i} | {p.arch} | {p.batch_size} | {p.layers} | {p.hidden} | {s.seeds} | {s.mean:.4f} | "
            f"{s.std:.4f} | {s.best:.4f} | {s.base_m:.3f} |"
        )
    return "\n".join(lines) + "\n"


def plot_search(results: Sequence[SearchResult], path: str | os.PathLike[str]) -> Path:
    """Fig. 3.9's counterpart: validation loss of every model against its configuration.

    One column per configuration (architecture, batch, layers, hidden), ordered by mean validation loss; a dot
    per seed and a bar at the mean. Matplotlib Agg canvas (no display needed).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if not results:
        raise InvalidInputError("no search results to plot")
    summaries = _summaries(results)
    by_label: dict[str, list[float]] = {}
    for r in results:
        by_label.setdefault(r.point.label, []).append(r.val_loss)
    fig = Figure(figsize=(max(5.0, 0.32 * len(summaries) + 2), 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    batches = sorted({s.point.batch_size for s in summaries})
    palette = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
    colours = {b: palette[i % len(palette)] for i, b in enumerate(batches)}
    for i, s in enumerate(summaries):
        colour = colours.get(s.point.batch_size, "tab:gray")
        ys = by_label[s.label]
        ax.scatter([i] * len(ys), ys, s=14, color=colour, alpha=0.7)
        ax.plot([i - 0.3, i + 0.3], [s.mean, s.mean], color=colour, lw=2)
    ax.set_xticks(range(len(summaries)), [s.label for s in summaries], rotation=90, fontsize=7)
    ax.set(ylabel="validation loss (eq. 3.6)", title="predictor configurations (best first)")
    for b, c in colours.items():
        ax.scatter([], [], color=c, label=f"batch {b}")
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)
    path = Path(path)
    suffix = path.suffix.lstrip(".") or "png"
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format=suffix, dpi=120))


def write_search_results(
    results: Sequence[SearchResult], out_dir: str | os.PathLike[str], *, command: str = ""
) -> tuple[Path, Path, Path]:
    """Write ``search.csv`` (one row per model), ``search.md`` (per configuration) and
    ``search.png`` (:func:`plot_search`) to ``out_dir``; ``command`` heads the Markdown."""
    if not results:
        raise InvalidInputError("no search results to write")
    out = Path(out_dir)
    buf = io.StringIO()
    rows = [r.row() for r in results]
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    text = buf.getvalue()
    csv_path = atomic_write(out / "search.csv", lambda tmp: tmp.write_text(text))
    header = "# Predictor hyper-parameter search (thesis 3.5.3)\n"
    if command:
        header += f"\n```bash\n{command}\n```\n"
    header += (
        f"\n{len(results)} models; validation loss eq. 3.6 on the validation split, best epoch.\n"
    )
    md = format_search_table(results, header=header)
    md_path = atomic_write(out / "search.md", lambda tmp: tmp.write_text(md))
    png_path = plot_search(results, out / "search.png")
    return csv_path, md_path, png_path
