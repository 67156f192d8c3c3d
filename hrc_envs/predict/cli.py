"""The ``hrc-envs predict`` commands: ``train``, ``eval``, ``search`` (wired into :mod:`hrc_envs.cli`).

::

    hrc-envs predict train --arch pvred --data DIR --out runs/pvred [--epochs 20 --resume ...]
    hrc-envs predict eval --data DIR --checkpoints zerovel runs/*/best.pt --out results/
    hrc-envs predict search --data DIR --grid small --max-steps 200 --workers 2 --out results/

All read MoGaze-format recordings from ``--data`` (:func:`hrc_envs.data.list_recordings`), split
them by participant (:func:`hrc_envs.data.split_by_participant`: the highest participant number
held out for test, 20 % of every other recording for validation) and cut 20 fps windows.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hrc_envs.conventions import FPS
from hrc_envs.errors import InvalidInputError
from hrc_envs.predict.config import ARCHITECTURES, DEFAULT_HORIZONS_S, PredictorConfig

__all__ = ["add_predict_commands", "evaluate_command", "search_command", "train_command"]

_TRAINABLE = tuple(a for a in ARCHITECTURES if a != "zerovel")


def add_predict_commands(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``predict train``, ``eval`` and ``search`` on an argparse ``subparsers`` object.

    Each sub-command sets ``func`` (call ``args.func(args)``; returns the exit status).
    """
    predict = subparsers.add_parser(
        "predict",
        help="train and evaluate human motion predictors",
        description="Train and evaluate the human motion predictors (zerovel, basic, residual, "
        "pvred, goal_pvred) on MoGaze-format data.",
    )
    sub = predict.add_subparsers(
        dest="predict_command", required=True, metavar="{train,eval,search}"
    )

    t = sub.add_parser(
        "train",
        help="train a predictor (resumable)",
        description="Train a predictor on the training and validation splits of --data; writes "
        "checkpoint.pt, best.pt and metrics.csv to --out.",
    )
    t.add_argument(
        "--arch", default="pvred", choices=_TRAINABLE, help="architecture (default: pvred)"
    )
    t.add_argument("--data", required=True, type=Path, help="directory of MoGaze-format recordings")
    t.add_argument("--out", required=True, type=Path, help="run directory")
    t.add_argument("--epochs", type=int, default=20, help="epochs (default: 20)")
    t.add_argument("--batch-size", type=int, default=32, help="windows per step (default: 32)")
    t.add_argument("--hidden", type=int, default=PredictorConfig.hidden, help="GRU hidden size")
    t.add_argument("--layers", type=int, default=PredictorConfig.layers, help="GRU layers")
    t.add_argument("--lr", type=float, default=1e-4, help="Adam learning rate (default: 1e-4)")
    t.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    t.add_argument("--resume", action="store_true", help="continue the run in --out")
    t.add_argument(
        "--goal", action="store_true", help="goal-conditioned (same as --arch goal_pvred)"
    )
    t.add_argument("--device", default="cpu", help="torch device (default: cpu)")
    t.add_argument("--history", type=int, default=20, help="observed frames (default: 20 = 1 s)")
    t.add_argument("--horizon", type=int, default=40, help="predicted frames (default: 40 = 2 s)")
    t.add_argument(
        "--stride", type=int, default=5, help="frames between training windows (default: 5)"
    )
    t.add_argument("--max-batches", type=int, default=None, help="cap on steps per epoch")
    t.add_argument("--test-participant", type=int, default=None, help="held-out participant")
    t.add_argument(
        "--val-fraction", type=float, default=0.2, help="validation share (default: 0.2)"
    )
    t.add_argument("--no-progress", action="store_true", help="no progress bar")
    t.set_defaults(func=train_command)

    e = sub.add_parser(
        "eval",
        help="thesis Table 3.1 on the held-out participant",
        description="Evaluate checkpoints (and 'zerovel') on the test split: base-position and "
        "mean-angle errors at each horizon, 1 s observed, 5 s predicted, a window every 10 frames. "
        "Prints the table and writes table.csv, table.txt and error_vs_horizon.png to --out.",
    )
    e.add_argument("--data", required=True, type=Path, help="directory of MoGaze-format recordings")
    e.add_argument(
        "--checkpoints",
        required=True,
        nargs="+",
        help="predictor checkpoints (best.pt files); the word 'zerovel' adds the baseline",
    )
    e.add_argument("--out", required=True, type=Path, help="output directory")
    e.add_argument(
        "--horizons",
        type=float,
        nargs="+",
        default=list(DEFAULT_HORIZONS_S),
        help="horizons in s (default: 0.5 1 1.5 2 3 5)",
    )
    e.add_argument("--history", type=int, default=20, help="observed frames (default: 20)")
    e.add_argument("--stride", type=int, default=10, help="frames between windows (default: 10)")
    e.add_argument("--test-participant", type=int, default=None, help="held-out participant")
    e.add_argument("--batch-size", type=int, default=256, help="windows per forward pass")
    e.add_argument("--device", default="cpu", help="torch device (default: cpu)")
    e.set_defaults(func=evaluate_command)

    s = sub.add_parser(
        "search",
        help="hyper-parameter grid search (thesis 3.5.3), locally or on Ray",
        description="Train a grid of predictors (batch 8/32/128 x layers 1/2/3 x hidden "
        "100/200/300 x 3 seeds for --grid full, per architecture) on a scaled-down budget and rank them by "
        "validation loss. Writes search.csv, search.md and search.png (Fig. 3.9) to --out; run "
        "directories under --out/runs make a killed search resumable. Locally a process pool "
        "(--workers); with --ray-address, Ray Tune trials on that cluster.",
    )
    s.add_argument("--data", required=True, type=Path, help="directory of MoGaze-format recordings")
    s.add_argument("--out", required=True, type=Path, help="output directory")
    s.add_argument(
        "--arch",
        nargs="+",
        default=["pvred"],
        choices=_TRAINABLE,
        help="architecture(s), each trained on the whole grid (default: pvred; the full grid is "
        "81 models per architecture, 'basic residual pvred' makes 243)",
    )
    s.add_argument(
        "--grid", default="small", choices=("small", "full"), help="grid (default: small)"
    )
    s.add_argument(
        "--max-steps", type=int, default=2000, help="optimiser steps per model (default: 2000)"
    )
    s.add_argument("--epochs", type=int, default=10, help="validations per model (default: 10)")
    s.add_argument("--lr", type=float, default=1e-4, help="Adam learning rate (default: 1e-4)")
    s.add_argument("--stride", type=int, default=5, help="frames between windows (default: 5)")
    s.add_argument("--history", type=int, default=20, help="observed frames (default: 20)")
    s.add_argument("--horizon", type=int, default=40, help="predicted frames (default: 40)")
    s.add_argument("--max-val-batches", type=int, default=None, help="cap on validation batches")
    s.add_argument("--workers", type=int, default=2, help="local processes (default: 2)")
    s.add_argument("--threads", type=int, default=1, help="torch threads per model (default: 1)")
    s.add_argument(
        "--ray-address",
        default=None,
        help="run on a Ray cluster through Ray Tune: 'auto', 'ray://HOST:10001', or 'local' "
        "(needs pip install 'ray[tune]')",
    )
    s.add_argument("--test-participant", type=int, default=None, help="held-out participant")
    s.set_defaults(func=search_command)
    return predict


def _load_split(data: Path, test_participant: int | None, val_fraction: float) -> Any:
    from hrc_envs.data import list_recordings, load_recording, split_by_participant

    if not data.is_dir():
        raise InvalidInputError(f"--data {str(data)!r} is not a directory")
    names = list_recordings(data)
    if not names:
        raise InvalidInputError(
            f"no MoGaze recordings (p<P>_<S>_human_data.hdf5 ...) in {str(data)!r}; make synthetic "
            "ones with 'hrc-envs data synth --out DIR'"
        )
    recordings = [load_recording(data, name) for name in names]
    return split_by_participant(recordings, test_participant, val_fraction)


def _windows(recordings: list[Any], goal: bool, history: int, future: int, stride: int) -> Any:
    from hrc_envs.data import MotionWindows
    from hrc_envs.predict.data import GoalWindows

    kind = GoalWindows if goal else MotionWindows
    return kind(recordings, input_frames=history, output_frames=future, stride=stride, fps=FPS)


def train_command(args: argparse.Namespace) -> int:
    """``hrc-envs predict train``: build the datasets, train, print where the results are."""
    from hrc_envs.predict.train import TrainConfig, train

    arch = "goal_pvred" if args.goal else args.arch
    if args.goal and args.arch not in ("pvred", "goal_pvred"):
        raise InvalidInputError(
            f"--goal trains goal_pvred; it cannot be combined with --arch {args.arch}"
        )
    predictor = PredictorConfig(
        arch=arch,
        hidden=args.hidden,
        layers=args.layers,
        history_frames=args.history,
        horizon=args.horizon,
    )
    config = TrainConfig(
        predictor=predictor,
        epochs=args.epochs,
        batch_size=args.batch_size,
        lr=args.lr,
        seed=args.seed,
        device=args.device,
        resume=args.resume,
        max_batches_per_epoch=args.max_batches,
        progress=not args.no_progress,
    )
    split = _load_split(args.data, args.test_participant, args.val_fraction)
    goal = predictor.goal
    train_set = _windows(split.train, bool(goal), args.history, args.horizon, args.stride)
    val_set = (
        _windows(split.val, bool(goal), args.history, args.horizon, args.stride)
        if split.val
        else None
    )
    if val_set is not None and len(val_set) == 0:
        val_set = None
    print(
        f"training {arch} on {len(train_set)} windows ({len(split.train)} pieces), validating on "
        f"{0 if val_set is None else len(val_set)} windows"
    )
    result = train(config, train_set, val_set, args.out)
    print(
        f"best epoch {result.best_epoch} (val loss {result.best_val_loss:.4f}): {result.best_checkpoint}\n"
        f"metrics: {result.metrics_csv}"
    )
    return 0


def evaluate_command(args: argparse.Namespace) -> int:
    """``hrc-envs predict eval``: Table 3.1 of every checkpoint on the held-out participant."""
    from hrc_envs.predict.checkpoint import load_checkpoint
    from hrc_envs.predict.evaluation import (
        evaluate,
        format_tables,
        horizon_frames,
        plot_error_vs_horizon,
        write_tables_csv,
    )
    from hrc_envs.predict.registry import build_predictor

    future = max(horizon_frames(args.horizons, FPS))
    models = []
    for spec in args.checkpoints:
        if spec == "zerovel":
            models.append(("zerovel", build_predictor("zerovel")))
        else:
            path = Path(spec)
            models.append((path, load_checkpoint(path, map_location=args.device)))
    counts: dict[str, int] = {}
    for _, m in models:
        counts[m.arch] = counts.get(m.arch, 0) + 1
    split = _load_split(args.data, args.test_participant, 0.2)
    windows: dict[bool, Any] = {}
    tables = {}
    for spec, model in models:
        name = model.arch
        if counts[name] > 1 and isinstance(spec, Path):
            name = f"{name} ({spec.parent.name}/{spec.stem})"
        goal = model.takes_goal
        if goal not in windows:
            windows[goal] = _windows(split.test, goal, args.history, future, args.stride)
        tables[name] = evaluate(
            model,
            windows[goal],
            args.horizons,
            FPS,
            batch_size=args.batch_size,
            device=args.device,
        )
    text = format_tables(tables)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "table.txt").write_text(text + "\n")
    write_tables_csv(tables, args.out / "table.csv")
    plot_error_vs_horizon(tables, args.out / "error_vs_horizon.png")
    print(
        f"wrote {args.out / 'table.csv'}, {args.out / 'table.txt'}, {args.out / 'error_vs_horizon.png'}"
    )
    return 0


def search_command(args: argparse.Namespace) -> int:
    """``hrc-envs predict search``: train the grid, write and print the ranking."""
    import shlex

    from hrc_envs.predict.search import (
        SearchConfig,
        format_search_table,
        run_search,
        search_grid,
        write_search_results,
    )

    config = SearchConfig(
        data=args.data,
        out_dir=args.out,
        archs=tuple(args.arch),
        grid=args.grid,
        max_steps=args.max_steps,
        epochs=args.epochs,
        lr=args.lr,
        history=args.history,
        horizon=args.horizon,
        stride=args.stride,
        max_val_batches=args.max_val_batches,
        workers=args.workers,
        threads=args.threads,
        ray_address=args.ray_address,
        test_participant=args.test_participant,
    )
    total = len(search_grid(config.grid, config.archs))
    where = (
        f"Ray at {args.ray_address}" if args.ray_address else f"{args.workers} local process(es)"
    )
    print(
        f"searching {total} models ({' + '.join(config.archs)}, {args.grid} grid, "
        f"{args.max_steps} steps each) on {where}"
    )

    def progress(result: Any, done: int, total: int) -> None:
        print(
            f"[{done}/{total}] {result.point.run_id}: val loss {result.val_loss:.4f} "
            f"(epoch {result.best_epoch}, {result.seconds:.0f} s)",
            flush=True,
        )

    results = run_search(config, on_result=progress)
    command = "hrc-envs " + shlex.join(sys.argv[1:]) if sys.argv[1:2] == ["predict"] else ""
    paths = write_search_results(results, args.out, command=command)
    print(format_search_table(results))
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point (``python -m hrc_envs.predict.cli predict train ...``)."""
    parser = argparse.ArgumentParser(prog="hrc-envs")
    add_predict_commands(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
