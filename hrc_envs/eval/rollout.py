"""Headless rollout evaluation: run a controller on an environment's episode list, score, tabulate.

``evaluate(env_id, controller, episodes=N)`` runs episodes ``0..N-1`` of the environment's seeded
list (the same list the planner experiments use), in parallel worker processes (or on a Ray cluster),
and returns one :class:`EpisodeResult` per episode; :func:`summarize` and :func:`format_table` turn
them into the table the ``hrc-envs rollout`` command prints.

Forecast error compares each forecast the environment published (``info["human_forecast"]``, made
at step s) with what the human then actually did in the simulation (steps s+1 ...), with the
predictor metrics of thesis Table 3.1 (base position in m, mean joint angle in rad): it shows how
wrong the forecast was that a controller may have relied on.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import torch

from hrc_envs.conventions import FPS
from hrc_envs.errors import InvalidInputError, UnknownNameError
from hrc_envs.eval.metrics import ldlj, neg_mean_squared_jerk, sparc, travel_distance

__all__ = [
    "CONTROLLERS",
    "EpisodeResult",
    "check_controller_options",
    "controller_options",
    "evaluate",
    "format_table",
    "make_controller",
    "results_to_json",
    "run_episode",
    "summarize",
]


def _trajopt(**kwargs: Any):
    from hrc_envs.controllers.trajopt import TrajOptController

    return TrajOptController(**kwargs)  # (its defaults are ROLLOUT_SETTINGS)


def _sb3(algo: str) -> Callable[..., Any]:
    def build(policy: str | None = None, **kwargs: Any):
        """Your policy file (``policy=PATH``: an SB3 zip, with ``<stem>_obsnorm.npz`` beside
        it when it was trained with normalised observations), else the shipped one."""
        from hrc_envs.controllers.sb3 import SB3Controller

        if policy is not None:
            return SB3Controller(policy, algo=algo, **kwargs)
        return SB3Controller.pretrained(algo, **kwargs)

    return build


def _zero(**kwargs: Any):
    from hrc_envs.controllers import ZeroController

    return ZeroController(**kwargs)


def _scripted(**kwargs: Any):
    from hrc_envs.controllers import ScriptedController

    return ScriptedController(**kwargs)


def _oracle(**kwargs: Any):
    from hrc_envs.controllers import OracleController

    return OracleController(**kwargs)


CONTROLLERS: dict[str, Callable[..., Any]] = {
    "zero": _zero,
    "oracle": _oracle,
    "scripted": _scripted,
    "trajopt": _trajopt,
    "ppo": _sb3("ppo"),
    "sac": _sb3("sac"),
}
"""Controller factories by name (``hrc-envs rollout --controller NAME``)."""


def controller_options(name: str) -> tuple[str, ...]:
    """The keyword options controller ``name`` takes (``hrc-envs rollout --controller-option``)."""
    import inspect

    from hrc_envs.controllers import OracleController, ScriptedController, ZeroController
    from hrc_envs.controllers.sb3 import SB3Controller
    from hrc_envs.controllers.trajopt import TrajOptController

    targets: dict[str, Callable[..., Any]] = {
        "zero": ZeroController,
        "oracle": OracleController,
        "scripted": ScriptedController,
        "trajopt": TrajOptController,
        "ppo": SB3Controller.pretrained,
        "sac": SB3Controller.pretrained,
    }
    if name not in targets:
        raise UnknownNameError(
            f"unknown controller {name!r}; valid controllers: {', '.join(CONTROLLERS)}"
        )
    params = list(inspect.signature(targets[name]).parameters.values())
    names = []
    if name in ("ppo", "sac"):  # pretrained(algo, task, **kwargs) passes kwargs to __init__
        params += list(inspect.signature(SB3Controller).parameters.values())
        names.append("policy")  # a policy file of your own instead of the shipped one
    skip = {"self", "algo", "path"}  # the algorithm is the name; the file is ``policy``
    names += [p.name for p in params if p.name not in skip and p.kind is not p.VAR_KEYWORD]
    return tuple(dict.fromkeys(names))


def _imported(spec: str) -> Callable[..., Any]:
    """``"module:attribute"`` -> the attribute (a controller class or factory of your own)."""
    import importlib

    module, _, attribute = spec.partition(":")
    try:
        target = getattr(importlib.import_module(module), attribute)
    except (ImportError, AttributeError) as error:
        raise InvalidInputError(
            f"controller {spec!r}: cannot import {attribute!r} from {module!r} ({error}); a "
            "controller of your own is given as 'module:Class' (importable, e.g. on PYTHONPATH)"
        ) from None
    if not callable(target):
        raise InvalidInputError(f"controller {spec!r} is not a class or factory")
    return target


def make_controller(name: str, **kwargs: Any):
    """Build a robot controller by name (see :data:`CONTROLLERS`), with keyword options
    (:func:`controller_options`; for ``trajopt`` they change :data:`ROLLOUT_SETTINGS`).

    A controller of your own is named ``"module:Class"``: ``Class(**kwargs)`` must give an
    object with ``reset(seed, info)`` and ``act(observation, info)`` (see
    :class:`hrc_envs.controllers.base.Controller`)."""
    if ":" in name:
        return _imported(name)(**kwargs)
    if name not in CONTROLLERS:
        raise UnknownNameError(
            f"unknown controller {name!r}; valid controllers: {', '.join(CONTROLLERS)} or "
            "'module:Class' for your own"
        )
    if kwargs:
        check_controller_options(name, kwargs)
    return CONTROLLERS[name](**kwargs)


def check_controller_options(name: str, options: dict[str, Any]) -> None:
    """Raise a clear error naming the valid options if ``options`` has a key controller ``name``
    does not take."""
    valid = controller_options(name)
    unknown = sorted(set(options) - set(valid))
    if unknown:
        raise InvalidInputError(
            f"controller {name!r} has no option {', '.join(map(repr, unknown))}; valid "
            f"options: {', '.join(valid)}"
        )


@dataclass(frozen=True)
class EpisodeResult:
    """What one episode scored (SI units; distances in m, times in s, angles in rad).

    ``failure_contacts`` names the bodies that made a ``human_contact`` or ``scene_collision``
    failure, ``"robot body-other body"`` (e.g. ``"r_wrist-table"``; the env's
    ``info["failure_contacts"]`` at the step it ended). ``human_contact_steps`` counts the steps
    with a contact Pepper caused (``info["contact_by"] == "robot"``), ``human_made_contact_steps``
    those the human made with a standing Pepper (``"human"``); a handover's allowed hand
    contacts are neither.
    """

    env_id: str
    controller: str
    episode: int
    success: bool
    failure: str | None
    steps: int
    episode_return: float
    human_travel: float
    robot_travel: float
    robot_sparc: float
    robot_ldlj: float
    robot_neg_ms_jerk: float
    min_human_robot_distance: float
    human_contact_steps: int
    scene_collision_steps: int
    ssm_violation_steps: int
    forecast_base_error: float
    forecast_angle_error: float
    controller_ms_per_step: float
    controller_stats: dict[str, Any] = field(default_factory=dict)
    failure_contacts: tuple[str, ...] = ()
    human_made_contact_steps: int = 0
    frames: list[np.ndarray] = field(default_factory=list, repr=False, compare=False)


def _smoothness(speed: np.ndarray) -> tuple[float, float, float]:
    if speed.size < 3 or float(np.max(speed)) <= 1e-9:
        return math.nan, math.nan, math.nan  # the robot did not move: smoothness is undefined
    return sparc(speed, FPS), ldlj(speed, FPS), neg_mean_squared_jerk(speed, FPS)


def _forecast_errors(
    forecasts: list[tuple[int, np.ndarray]], executed: np.ndarray
) -> tuple[float, float]:
    """Mean base-position and angle error of each forecast against the executed human states."""
    from hrc_envs.predict.evaluation import base_position_error, mean_angle_error

    base, angle = [], []
    for step, forecast in forecasts:
        truth = executed[step + 1 : step + 1 + len(forecast)]
        if len(truth) == 0:
            continue
        pred = torch.as_tensor(forecast[: len(truth)], dtype=torch.float64)
        true = torch.as_tensor(truth, dtype=torch.float64)
        base.append(float(base_position_error(pred, true).mean()))
        angle.append(float(mean_angle_error(pred, true).mean()))
    if not base:
        return math.nan, math.nan
    return float(np.mean(base)), float(np.mean(angle))


def _controller_stats(controller: Any) -> dict[str, Any]:
    """Per-episode planner figures of a controller that records its solves (``solves``)."""
    solves = getattr(controller, "solves", None)
    if not solves:
        return {}
    return {
        "solves": len(solves),
        "iterations": [int(s.iterations) for s in solves],
        "solve_time_s": [round(float(s.time_s), 3) for s in solves],
        "statuses": dict(Counter(s.status for s in solves)),
        "warm_solves": int(sum(bool(s.warm) for s in solves)),
        "plans_used": int(sum(bool(s.used) for s in solves)),
    }


def _frame(env: Any, controller: Any, step: int, ghosts: bool, ghost_every: int) -> np.ndarray:
    """The current frame, with the controller's plan drawn as ghosts when it has one."""
    preview = getattr(controller, "plan_preview", None) if ghosts else None
    plan = preview() if callable(preview) else None
    if plan is None:
        return env.render()
    from hrc_envs.envs.rendering import plan_ghosts

    shapes = plan_ghosts(
        plan.human,
        plan.robot,
        human_offsets=plan.human_offsets,
        first=max(0, step - plan.step),
        every=ghost_every,
    )
    base = env.unwrapped
    return base.render_camera(base.camera, ghosts=shapes)


def run_episode(
    env,
    controller,
    episode: int,
    *,
    env_id: str = "",
    record: bool = False,
    ghosts: bool = True,
    ghost_every: int = 10,
) -> EpisodeResult:
    """Run episode ``episode`` of ``env`` with ``controller`` to its end and score it.

    Args:
        env: a Gymnasium HRC environment (``gymnasium.make(...)``); ``record`` needs
            ``render_mode="rgb_array"``.
        controller: an object with ``reset(seed, info)`` and ``act(observation, info)``.
        record: keep a frame per step in ``frames``.
        ghosts: draw the controller's plan (``controller.plan_preview()``, when it has one) into
            the recorded frames: the predicted human every ``ghost_every`` plan steps and the
            robot's planned base and palm paths.
    """
    obs, info = env.reset(seed=episode, options={"episode": episode})
    controller.reset(episode, info)
    humans = [np.array(info["task"]["human_history"][-1])]
    robots = [np.array(info["task"]["robot_state"])]
    forecasts: list[tuple[int, np.ndarray]] = []
    frames = [_frame(env, controller, 0, ghosts, ghost_every)] if record else []
    total, steps, think = 0.0, 0, 0.0
    min_distance, contacts, human_made, collisions, ssm = math.inf, 0, 0, 0, 0
    last_forecast = None
    while True:
        if "human_forecast" in info and info.get("human_forecast_step") != last_forecast:
            last_forecast = info.get("human_forecast_step")
            forecasts.append((len(humans) - 1, np.array(info["human_forecast"])))
        started = time.perf_counter()
        action = controller.act(obs, info)
        think += time.perf_counter() - started
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        steps += 1
        humans.append(np.array(info["task"]["human_history"][-1]))
        robots.append(np.array(info["task"]["robot_state"]))
        report = info["safety"]
        min_distance = min(min_distance, float(report.min_distance))
        contacts += info.get("contact_by") == "robot"
        human_made += info.get("contact_by") == "human"
        collisions += bool(report.scene_collisions)
        ssm += bool(report.ssm_violation)
        if record:
            frames.append(_frame(env, controller, steps, ghosts, ghost_every))
        if terminated or truncated:
            break
    human, robot = np.array(humans), np.array(robots)
    speed = np.linalg.norm(np.diff(robot[:, :2], axis=0), axis=1) * FPS
    s, l, j = _smoothness(speed)
    f_base, f_angle = _forecast_errors(forecasts, human)
    failure = info.get("failure")
    return EpisodeResult(
        env_id=env_id,
        controller=getattr(controller, "name", type(controller).__name__),
        episode=episode,
        success=bool(info.get("is_success", False)),
        failure=failure,
        steps=steps,
        episode_return=total,
        human_travel=travel_distance(human[:, :2]),
        robot_travel=travel_distance(robot[:, :2]),
        robot_sparc=s,
        robot_ldlj=l,
        robot_neg_ms_jerk=j,
        min_human_robot_distance=min_distance,
        human_contact_steps=contacts,
        scene_collision_steps=collisions,
        ssm_violation_steps=ssm,
        forecast_base_error=f_base,
        forecast_angle_error=f_angle,
        controller_ms_per_step=1e3 * think / max(steps, 1),
        controller_stats=_controller_stats(controller),
        failure_contacts=tuple(info.get("failure_contacts") or ()),
        human_made_contact_steps=human_made,
        frames=frames,
    )


def _worker(
    job: tuple[str, str, dict[str, Any], dict[str, Any], Sequence[int]],
) -> list[EpisodeResult]:
    import gymnasium

    import hrc_envs  # noqa: F401  (registers the environments)

    env_id, controller_name, env_kwargs, controller_kwargs, episodes = job
    torch.set_num_threads(1)
    env = gymnasium.make(env_id, **env_kwargs)
    controller = make_controller(controller_name, **controller_kwargs)
    try:
        return [run_episode(env, controller, i, env_id=env_id) for i in episodes]
    finally:
        env.close()


def evaluate(
    env_id: str,
    controller: str | Any,
    episodes: int = 20,
    *,
    workers: int = 1,
    ray_address: str | None = None,
    env_kwargs: dict[str, Any] | None = None,
    controller_kwargs: dict[str, Any] | None = None,
    progress: bool = True,
    record: int = 0,
    camera: str = "overview",
) -> list[EpisodeResult]:
    """Run episodes ``0..episodes-1`` of ``env_id``'s test list with a controller, in parallel.

    Args:
        controller: a name of :data:`CONTROLLERS` (built with ``controller_kwargs``), or a
            controller object of your own (``reset(seed, info)``, ``act(observation, info)``),
            which runs in this process (``workers=1``, no Ray).
        workers: local worker processes (1 = in this process). ray_address: run the episodes as Ray
            tasks on that cluster instead (``"auto"`` for a running local one).
        env_kwargs: passed to ``gymnasium.make`` (default: the held-out ``episodes="test"`` list).
        record: episodes ``0..record-1`` are run in this process with ``render_mode="rgb_array"``
            and keep their frames (``EpisodeResult.frames``, seen from ``camera``): the video is
            of the evaluated episodes themselves. The camera is checked before any episode runs.
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise InvalidInputError(f"episodes must be a positive int, got {episodes!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidInputError(f"workers must be a positive int, got {workers!r}")
    if isinstance(record, bool) or not isinstance(record, int) or not 0 <= record <= episodes:
        raise InvalidInputError(
            f"record must be an int in 0..episodes ({episodes}), got {record!r}"
        )
    import gymnasium  # (hrc_envs, imported with this module, registered the ids)

    if env_id not in gymnasium.registry:
        from hrc_envs.envs.registration import ENV_IDS

        raise UnknownNameError(f"unknown env id {env_id!r}; valid: {', '.join(ENV_IDS)}")
    env_kwargs = {"episodes": "test", **(env_kwargs or {})}
    controller_kwargs = dict(controller_kwargs or {})
    if isinstance(controller, str):
        if ":" in controller:
            _imported(controller)  # importable before any episode runs
        elif controller not in CONTROLLERS:
            raise UnknownNameError(
                f"unknown controller {controller!r}; valid controllers: "
                f"{', '.join(CONTROLLERS)} or 'module:Class' for your own"
            )
        elif controller_kwargs:
            check_controller_options(controller, controller_kwargs)
        label = controller
    else:
        if not (
            callable(getattr(controller, "reset", None))
            and callable(getattr(controller, "act", None))
        ):
            raise InvalidInputError(
                f"controller must be a name ({', '.join(CONTROLLERS)}) or an object with "
                f"reset(seed, info) and act(observation, info), got {type(controller).__name__}"
            )
        if workers != 1 or ray_address is not None or controller_kwargs:
            raise InvalidInputError(
                "a controller object runs in this process: use workers=1, no ray_address and "
                "no controller_kwargs (or pass a controller name)"
            )
        label = getattr(controller, "name", type(controller).__name__)
    from tqdm import tqdm

    results: list[EpisodeResult] = []
    here = None if isinstance(controller, str) else controller

    def run_here(indices: Sequence[int], **render: Any) -> None:
        """Episodes in this process (recorded when ``render`` names a render mode)."""
        nonlocal here
        env = gymnasium.make(env_id, **render, **env_kwargs)  # (a bad camera fails here)
        try:
            if here is None:
                here = make_controller(controller, **controller_kwargs)
            for i in tqdm(indices, desc=f"{label} on {env_id}", disable=not progress):
                results.append(run_episode(env, here, i, env_id=env_id, record=bool(render)))
        finally:
            env.close()

    if record:
        run_here(range(record), render_mode="rgb_array", camera=camera)
    remaining = list(range(record, episodes))
    if not remaining:
        pass
    elif ray_address is not None:  # one Ray task per episode: a cluster spreads them all
        try:
            import ray
        except ImportError as error:
            raise InvalidInputError(
                "--ray-address needs Ray: pip install 'hrc_envs[ray]'"
            ) from error
        try:
            ray.init(address=ray_address, ignore_reinit_error=True)
        except (ConnectionError, RuntimeError, ValueError) as error:  # no cluster, bad address
            first = str(error).strip().splitlines()[0] if str(error).strip() else ""
            raise InvalidInputError(
                f"could not connect to Ray at {ray_address!r} ({type(error).__name__}: {first}); "
                "start one with 'ray start --head' or pass a cluster address (ray://HOST:10001 "
                "needs Ray's client: pip install 'hrc_envs[ray]')"
            ) from error
        remote = ray.remote(_worker)
        pending = [
            remote.remote((env_id, controller, env_kwargs, controller_kwargs, [i]))
            for i in remaining
        ]
        with tqdm(total=len(pending), desc=f"{label} on {env_id}", disable=not progress) as bar:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                results.extend(ray.get(done[0]))
                bar.update(1)
    elif workers == 1 or here is not None:
        run_here(remaining)
    else:
        chunks = [remaining[i::workers] for i in range(min(workers, len(remaining)))]
        jobs = [(env_id, controller, env_kwargs, controller_kwargs, chunk) for chunk in chunks]
        with ProcessPoolExecutor(max_workers=len(jobs)) as pool:
            for part in tqdm(
                pool.map(_worker, jobs),
                total=len(jobs),
                desc=f"{label} on {env_id}",
                disable=not progress,
            ):
                results.extend(part)
    return sorted(results, key=lambda r: r.episode)


def summarize(results: Sequence[EpisodeResult]) -> dict[str, Any]:
    """Aggregate figures of a list of episode results (means ignore undefined values)."""
    if not results:
        raise InvalidInputError("summarize needs at least one episode result")

    def mean(name: str) -> float:
        values = np.array([getattr(r, name) for r in results], dtype=float)
        values = values[np.isfinite(values)]
        return float(values.mean()) if values.size else math.nan

    failures = Counter(r.failure or "none" for r in results if not r.success)
    contacts = Counter(pair for r in results if not r.success for pair in r.failure_contacts)
    planner = _planner_summary(results)
    return {
        "env_id": results[0].env_id,
        "controller": results[0].controller,
        "episodes": len(results),
        "success_rate": float(np.mean([r.success for r in results])),
        "human_travel_m": mean("human_travel"),
        "robot_travel_m": mean("robot_travel"),
        "robot_sparc": mean("robot_sparc"),
        "robot_ldlj": mean("robot_ldlj"),
        "robot_neg_ms_jerk": mean("robot_neg_ms_jerk"),
        "min_distance_m": float(np.min([r.min_human_robot_distance for r in results])),
        "mean_min_distance_m": mean("min_human_robot_distance"),
        "human_contact_episodes": int(sum(r.human_contact_steps > 0 for r in results)),
        "human_made_contact_episodes": int(sum(r.human_made_contact_steps > 0 for r in results)),
        "scene_collision_episodes": int(sum(r.scene_collision_steps > 0 for r in results)),
        "ssm_violation_steps": int(sum(r.ssm_violation_steps for r in results)),
        "forecast_base_error_m": mean("forecast_base_error"),
        "forecast_angle_error_rad": mean("forecast_angle_error"),
        "controller_ms_per_step": mean("controller_ms_per_step"),
        "failures": dict(failures),
        "failure_contacts": dict(contacts.most_common()),
        **({"planner": planner} if planner else {}),
    }


def _planner_summary(results: Sequence[EpisodeResult]) -> dict[str, Any]:
    """Solve figures over the episodes of a planning controller (empty for other controllers)."""
    stats = [r.controller_stats for r in results if r.controller_stats]
    if not stats:
        return {}
    first_it = [s["iterations"][0] for s in stats]
    first_t = [s["solve_time_s"][0] for s in stats]
    rest_it = [i for s in stats for i in s["iterations"][1:]]
    rest_t = [t for s in stats for t in s["solve_time_s"][1:]]
    statuses: Counter[str] = Counter()
    for s in stats:
        statuses.update(s["statuses"])
    return {
        "solves_per_episode": float(np.mean([s["solves"] for s in stats])),
        "first_solve_iterations": float(np.mean(first_it)),
        "first_solve_time_s": float(np.mean(first_t)),
        "resolve_iterations": float(np.mean(rest_it)) if rest_it else math.nan,
        "resolve_time_s": float(np.mean(rest_t)) if rest_t else math.nan,
        "statuses": dict(statuses),
    }


_COLUMNS = (
    ("controller", "controller", "{}"),
    ("episodes", "episodes", "{}"),
    ("success", "success_rate", "{:.0%}"),
    ("human travel (m)", "human_travel_m", "{:.2f}"),
    ("robot travel (m)", "robot_travel_m", "{:.2f}"),
    ("SPARC", "robot_sparc", "{:.2f}"),
    ("LDLJ", "robot_ldlj", "{:.2f}"),
    ("-ms jerk", "robot_neg_ms_jerk", "{:.1f}"),
    ("min dist (m)", "min_distance_m", "{:.2f}"),
    ("contact eps", "human_contact_episodes", "{}"),
    ("human-made contact eps", "human_made_contact_episodes", "{}"),
    ("collision eps", "scene_collision_episodes", "{}"),
    ("SSM steps", "ssm_violation_steps", "{}"),
    ("forecast base (m)", "forecast_base_error_m", "{:.3f}"),
    ("forecast angle (rad)", "forecast_angle_error_rad", "{:.3f}"),
    ("ctrl ms/step", "controller_ms_per_step", "{:.2f}"),
)


def format_table(summaries: Sequence[dict[str, Any]]) -> str:
    """A Markdown table, one row per summary, then each row's failure breakdown."""
    head = "| " + " | ".join(c[0] for c in _COLUMNS) + " |"
    rule = "|" + "|".join(" --- " for _ in _COLUMNS) + "|"
    rows = []
    for s in summaries:
        cells = []
        for _, key, fmt in _COLUMNS:
            value = s[key]
            cells.append(
                "n/a" if isinstance(value, float) and math.isnan(value) else fmt.format(value)
            )
        rows.append("| " + " | ".join(cells) + " |")
    lines = [head, rule, *rows, ""]
    for s in summaries:
        breakdown = ", ".join(f"{k}: {v}" for k, v in sorted(s["failures"].items())) or "none"
        touching = ", ".join(f"{k} {v}" for k, v in s.get("failure_contacts", {}).items())
        bodies = f" (touching: {touching})" if touching else ""
        lines.append(f"failures of {s['controller']} on {s['env_id']}: {breakdown}{bodies}")
    return "\n".join(lines)


def results_to_json(results: Sequence[EpisodeResult]) -> list[dict[str, Any]]:
    """Episode results as JSON-ready dicts (without video frames)."""
    out = []
    for r in results:
        row = asdict(r)
        row.pop("frames")
        out.append(
            {
                k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in row.items()
            }
        )
    return out
