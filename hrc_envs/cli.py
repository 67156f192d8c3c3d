"""The hrc-envs command: 'hrc-envs VERB --help' describes each verb."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from hrc_envs.conventions import FPS
from hrc_envs.errors import HrcEnvsError


def _render(args: argparse.Namespace) -> int:
    from hrc_envs.render import render_rgb, save_png
    from hrc_envs.scene import compose_scene

    scene = compose_scene(args.layout, robot=not args.no_robot, human=not args.no_human)
    image = render_rgb(scene.model, scene.home_data(), args.camera, args.width, args.height)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    save_png(image, out)
    print(
        f"wrote {out} ({args.width}x{args.height}, camera {args.camera!r}, layout {args.layout!r})"
    )
    return 0


def _controller_options(controller: str, pairs: list[str]) -> dict[str, object]:
    """``KEY=VALUE`` strings as controller keyword options: values read as Python literals
    (numbers, True/False/None, quoted strings), else kept as strings; keys checked against the
    controller's options (a clear error, before any episode runs)."""
    import ast

    from hrc_envs.errors import InvalidInputError
    from hrc_envs.eval.rollout import check_controller_options

    options: dict[str, object] = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or not key.isidentifier():
            raise InvalidInputError(
                f"--controller-option takes KEY=VALUE (e.g. replan_every=2), got {pair!r}"
            )
        try:
            options[key] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            options[key] = text
    if ":" not in controller:  # (a controller of one's own takes what its class takes)
        check_controller_options(controller, options)
    return options


def _rollout(args: argparse.Namespace) -> int:
    import json

    from hrc_envs.errors import InvalidInputError
    from hrc_envs.eval.rollout import evaluate, format_table, results_to_json, summarize

    env_kwargs = {
        "episodes": "test",
        "episode_seed": args.episode_seed,
        "episode_count": args.episodes,
        "human": args.human,
        "forecast_every": args.forecast_every,
    }
    options = _controller_options(args.controller, args.controller_option)
    if args.policy is not None:
        if args.controller not in ("ppo", "sac"):
            raise InvalidInputError(
                f"--policy is a stable-baselines3 policy file: use it with --controller ppo or "
                f"sac, not {args.controller!r}"
            )
        if not Path(args.policy).is_file():
            raise InvalidInputError(f"--policy: no file {args.policy}")
        options["policy"] = args.policy
    record = 0
    if args.video:
        if args.video_episodes < 1:
            raise InvalidInputError(f"--video-episodes must be >= 1, got {args.video_episodes}")
        record = min(args.video_episodes, args.episodes)
    results = evaluate(
        args.env,
        args.controller,
        args.episodes,
        workers=args.workers,
        ray_address=args.ray_address,
        env_kwargs=env_kwargs,
        controller_kwargs=options,
        record=record,
        camera=args.camera,
    )
    summary = summarize(results)
    print(format_table([summary]))
    if "planner" in summary:
        p = summary["planner"]
        print(
            f"planner: {p['solves_per_episode']:.1f} solves per episode; first solve "
            f"{p['first_solve_iterations']:.0f} iterations, {p['first_solve_time_s']:.1f} s; "
            f"re-solves {p['resolve_iterations']:.0f} iterations, {p['resolve_time_s']:.1f} s "
            f"(means); statuses {p['statuses']}"
        )
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        payload = {
            "command": "hrc-envs " + shlex.join(args.argv),
            "summary": summary,
            "episodes": results_to_json(results),
        }
        out.write_text(json.dumps(payload, indent=2) + "\n")
        print(f"wrote {out}")
    if args.video:
        import imageio.v3 as iio

        # the evaluated episodes' own frames (a planner's plan drawn as translucent ghosts)
        frames = [frame for result in results[:record] for frame in result.frames]
        video = Path(args.video)
        video.parent.mkdir(parents=True, exist_ok=True)
        iio.imwrite(video, frames, fps=FPS, codec="libx264", macro_block_size=1)
        print(f"wrote {video} ({len(frames)} frames, episodes 0..{record - 1})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from hrc_envs import __version__

    parser = argparse.ArgumentParser(prog="hrc-envs", description=__doc__)
    parser.add_argument("--version", action="version", version=f"hrc-envs {__version__}")
    verbs = parser.add_subparsers(dest="command", required=True, metavar="VERB")

    render = verbs.add_parser(
        "render",
        help="render the kitchen with Pepper and the human to a PNG (headless)",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    render.add_argument("--layout", default="apart", help="chair layout: apart, together or side")
    render.add_argument(
        "--camera", default="overview", help="camera name (overview, top, side, ...)"
    )
    render.add_argument("--out", default="kitchen.png", help="output PNG path")
    render.add_argument("--width", type=int, default=960)
    render.add_argument("--height", type=int, default=720)
    render.add_argument("--no-robot", action="store_true", help="leave Pepper out")
    render.add_argument("--no-human", action="store_true", help="leave the human avatar out")
    render.set_defaults(func=_render)

    data = verbs.add_parser("data", help="make, inspect and render MoGaze-format motion data")
    data_verbs = data.add_subparsers(dest="data_command", required=True, metavar="VERB")
    from hrc_envs.data.cli import add_data_commands

    add_data_commands(data_verbs)
    from hrc_envs.data.synthetic.cli import add_synth_command

    add_synth_command(data_verbs)

    rollout = verbs.add_parser(
        "rollout",
        help="run a robot controller on an environment's held-out episodes and tabulate",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    rollout.add_argument("--env", default="HRC-Handover-v0", help="environment id")
    rollout.add_argument(
        "--controller",
        default="scripted",
        help="zero, scripted, oracle, trajopt, ppo, sac, or your own as module:Class",
    )
    rollout.add_argument(
        "--policy",
        default=None,
        metavar="PATH",
        help="with --controller ppo or sac: your own policy zip (baselines/rl/train.py writes "
        "OUT/<algo>_<task>.zip and its _obsnorm.npz) instead of the shipped one",
    )
    rollout.add_argument("--episode-seed", type=int, default=0, help="seed of the test list")
    rollout.add_argument(
        "--episodes", type=int, default=20, help="episodes 0..N-1 of the test list"
    )
    rollout.add_argument(
        "--controller-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a controller setting, repeatable; e.g. for trajopt replan_every=2 and max_iter=4 "
        "(a 10 Hz MPC that re-solves in real time on a 2-core CPU)",
    )
    rollout.add_argument(
        "--human", default="goal", help="human controller: replay, forecast, goal, blind, optimized"
    )
    rollout.add_argument(
        "--forecast-every",
        type=int,
        default=5,
        help="score a human forecast every N steps (0: off)",
    )
    rollout.add_argument("--workers", type=int, default=1, help="worker processes")
    rollout.add_argument("--ray-address", default=None, help="run on this Ray cluster")
    rollout.add_argument("--out", default=None, help="write the summary and per-episode JSON here")
    rollout.add_argument(
        "--video",
        default=None,
        help="write an mp4 of the first episodes (recorded while they are evaluated) here",
    )
    rollout.add_argument(
        "--video-episodes", type=int, default=3, help="episodes in the video (at most --episodes)"
    )
    rollout.add_argument("--camera", default="overview", help="camera of the video")
    rollout.set_defaults(func=_rollout)

    from hrc_envs.predict.cli import add_predict_commands

    add_predict_commands(verbs)
    from hrc_envs.plan.cli import add_plan_commands

    add_plan_commands(verbs)
    return parser


def main(argv: list[str] | None = None) -> int:
    words = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(words)
    args.argv = words  # the command line the result records say made them
    try:
        return int(args.func(args) or 0)
    except HrcEnvsError as error:
        print(f"hrc-envs {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
