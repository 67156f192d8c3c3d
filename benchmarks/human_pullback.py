"""The planner's human half: states and the pullback of k cotangents, by hand against autograd.

For the shipped PVRED and goal-conditioned PVRED on one handover episode (40 steps, planar
controls), times :meth:`HumanModel.linearized` (the decoder and the state conversion in NumPy,
their pullbacks by hand, what the constraint evaluator runs) against the same computation under
autograd (:meth:`HumanModel.rollout` with a graph, then one batched ``torch.autograd.grad``), and
prints the ratio measured in the same run. The products agree to float64 rounding (checked
here, and in ``tests/test_predict_adjoint.py``). Run: ``python benchmarks/human_pullback.py``.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

import numpy as np
import torch
from machine_info import best_ms, describe, write_json

from hrc_envs.episodes import load_episodes
from hrc_envs.plan import HumanModel, handover_task, planning_predictor
from hrc_envs.predict import load_pretrained


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rows", type=int, default=5, help="cotangents pulled back at once")
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument(
        "--out", type=Path, default=Path(__file__).parent / "results" / "human_pullback.json"
    )
    args = parser.parse_args()
    torch.set_num_threads(1)
    episode = load_episodes("handover", 1)[0]
    reference = handover_task(episode, planning_predictor(load_pretrained("pvred")))
    palm = reference.human_kinematics.palm_positions(torch.as_tensor(episode.future[-1]))[0]
    goal = np.concatenate([palm.numpy(), episode.future[-1][:3]])
    rng = np.random.default_rng(0)
    out: dict = {
        "command": "python benchmarks/human_pullback.py "
        + " ".join(shlex.quote(a) for a in sys.argv[1:]),
        "machine": describe(torch_threads=1),
        "rows": args.rows,
        "models": {},
    }
    print(f"one handover episode, 40 steps, planar controls, {args.rows} cotangents")
    for name in ("pvred", "goal_pvred"):
        model = planning_predictor(load_pretrained(name))
        hm = HumanModel(
            model, episode.history, reference.human.horizon, basis="planar",
            goal=goal if model.takes_goal else None,
        )  # fmt: skip
        x = 0.1 * rng.standard_normal((hm.horizon, hm.controls_dim))
        cot = torch.from_numpy(rng.standard_normal((args.rows, hm.horizon, 66)))

        def by_hand(
            hm: HumanModel = hm, x: np.ndarray = x, cot: torch.Tensor = cot
        ) -> torch.Tensor:
            _states, pullback = hm.linearized(x)
            return pullback(cot)

        def autograd(
            hm: HumanModel = hm, x: np.ndarray = x, cot: torch.Tensor = cot
        ) -> torch.Tensor:
            xt = torch.from_numpy(x).requires_grad_(True)
            (grad,) = torch.autograd.grad(hm.rollout(xt), xt, cot, is_grads_batched=True)
            return grad

        error = float((by_hand() - autograd()).abs().max() / autograd().abs().max())
        t_hand = best_ms(by_hand, args.repeats)
        t_auto = best_ms(autograd, args.repeats)
        out["models"][name] = {
            "by_hand_ms": t_hand, "autograd_ms": t_auto, "speed_up": t_auto / t_hand,
            "relative_difference": error,
        }  # fmt: skip
        print(
            f"  {name:10s} by hand {t_hand:6.2f} ms, autograd {t_auto:6.2f} ms: "
            f"{t_auto / t_hand:.1f}x faster (largest relative difference {error:.1e})"
        )
    write_json(args.out, out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
