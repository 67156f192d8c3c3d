"""What the validation scripts of this folder share: the per-setting summary and the JSON record."""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path
from typing import Any


def summary(iterations: list[int], met: int, max_iter: int) -> dict[str, Any]:
    """Iteration counts of one setting, their median, how many hit ``max_iter``, how many met."""
    return {
        "iterations": iterations,
        "median": statistics.median(iterations) if iterations else None,
        "at_cap": sum(i >= max_iter for i in iterations),
        "met": met,
    }


def write_record(out: Path, script: str, argv: list[str] | None, results: dict[str, Any]) -> None:
    """``{"command", "results"}`` to ``out``, the command being ``python <script> <arguments>``."""
    out.parent.mkdir(parents=True, exist_ok=True)
    command = f"python {script} " + " ".join(sys.argv[1:] if argv is None else argv)
    out.write_text(json.dumps({"command": command, "results": results}, indent=1))
