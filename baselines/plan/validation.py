"""What the validation scripts of this folder share: the per-setting summary, the JSON record and
the warm re-solve after one step."""

from __future__ import annotations

import dataclasses
import json
import statistics
import sys
from pathlib import Path
from typing import Any

from hrc_envs.plan import handover_task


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


def warm_problem(task: Any, episode: Any, cold: Any, predictor: Any, human_as: str, *,
                 shrink: bool, config: Any = None) -> Any:  # fmt: skip
    """The re-solve one 50 ms step after the cold solve ``cold`` of ``task`` (``episode``): Pepper
    moved as planned, the human as ``"planned"`` or as ``"recorded"`` (the episode's next frame
    observed), its model continued (``HumanModel.advanced``) over a shrinking or receding
    horizon, the robot's executed control as ``u_{-1}`` of its objective."""
    xh = cold.controls_human
    observed = None if human_as == "planned" else episode.future[0]
    human = task.human.advanced(xh[:1], observed, shrink=shrink)
    moved = dataclasses.replace(episode, robot_start=cold.robot[0])
    later = dataclasses.replace(handover_task(moved, predictor, config), human=human)
    return later.problem(
        later.select("human", "robot", "joint"), robot_previous_control=cold.controls_robot[0]
    )
