"""What a benchmark ran on: one description shared by every script under ``benchmarks/``.

The scripts run as ``python benchmarks/<name>.py``, so this module is importable as
``machine_info`` (the script's folder is first on ``sys.path``).
"""

from __future__ import annotations

import importlib
import json
import os
import platform
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

LIBRARIES = ("torch", "mujoco", "gymnasium", "numpy")


def best_ms(fn: Callable[[], object], repeats: int) -> float:
    """The fastest of ``repeats`` calls of ``fn`` after one warm-up call (ms): on a shared machine
    the minimum is the cost, the rest is other processes."""
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return 1e3 * min(times)


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux, else what ``platform`` says)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or ""


def describe(**extra: Any) -> dict[str, Any]:
    """CPU, cores, Python, platform, library versions and the load average now, plus ``extra``."""
    info: dict[str, Any] = {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "platform": platform.platform(),
    }
    for name in LIBRARIES:
        try:
            info[name] = importlib.import_module(name).__version__
        except ImportError:
            info[name] = None
    info["load_average_at_start"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    info.update(extra)
    return info


def write_json(path: str | Path, payload: Any) -> Path:
    """Write a benchmark's JSON (indented, newline-terminated), creating the folder."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(payload, indent=2) + "\n")
    return target
