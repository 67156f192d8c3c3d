"""Shooting the human through a motion predictor: controls ``u^H [T, C]`` -> states ``[T, 66]``.

The planner's human decision variables are the controls of a controllable predictor (thesis
chapter 4; :mod:`hrc_envs.predict.controls` says where they enter the network). They are optimised
in *per-second* units: the predictor receives ``u^H = control_scale · x^H`` with
``control_scale = dt`` by default, so that ``x^H`` of a pose-input control reads as a velocity
offset (m/s for the base, 1/s for 6-D rotation entries), of the order of the robot's controls
(m/s, rad/s). That keeps the weightings ``alpha^H``/``alpha^R`` of the objective commensurate and
the NLP well scaled.

Predictors without controls (``zerovel``) are made controllable by *integrated additive controls*
on the 66-vector, ``s_t = s_pred_t + control_scale · sum_{k <= t} x_k`` on the first ``C``
coordinates (the base translation first) — the "pose" placement of the recurrent models, so the
four architectures of the chapter-4 comparison are planned the same way.

``basis="planar"`` gives the human three controls whatever the predictor: base velocity offsets
along x and y (m/s; in the model's frame: the world for ``zerovel``/``basic``/``residual``, the
heading frame of the last observed frame for PVRED — a rotation, which the isotropic cost does not
see) and a yaw-rate offset (rad/s). They are mapped into the predictor's pose
controls by a fixed ``[3, P]`` matrix: unit vectors on the base position, and for the yaw the
derivative of the base 6-D rotation under a turn about the vertical, ``z × c`` for both stored
columns ``c`` of the last observed base rotation (in the model's frame: PVRED's heading frame), i.e.
a first-order turn (for ``zerovel``: the ``baseRotZ`` angle). So the human can walk *and turn*
with three numbers per step instead of the 129 of full-body controls.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence

import numpy as np
import torch
from torch import Tensor

from hrc_envs.conventions import FPS
from hrc_envs.errors import InvalidInputError
from hrc_envs.kinematics.human import STATE_DIM
from hrc_envs.predict.adjoint import (
    StatesLinearization,
    decode_linearized,
    supports_linearized,
)
from hrc_envs.predict.base import GOAL_DIM, MotionPredictor
from hrc_envs.predict.recurrent import RecurrentState

__all__ = ["HumanModel", "planning_predictor"]


def planning_predictor(
    predictor: MotionPredictor, dtype: torch.dtype = torch.float64
) -> MotionPredictor:
    """``predictor`` ready for planning: evaluation mode, weights in ``dtype``, no weight gradients.

    Returns the same object when it already is; otherwise a deep copy (the caller's model is never
    changed). Prepare a model once per experiment and pass it to every :class:`HumanModel`.
    """
    if not isinstance(predictor, MotionPredictor):
        raise InvalidInputError(
            f"predictor must be a hrc_envs.predict.MotionPredictor, got {type(predictor).__name__}"
        )
    params = list(predictor.parameters())
    ready = not predictor.training and all(p.dtype == dtype and not p.requires_grad for p in params)
    if ready:
        return predictor
    model = copy.deepcopy(predictor).to(dtype).eval()
    for p in model.parameters():
        p.requires_grad_(False)
    return model


class HumanModel:
    """A predictor bound to one observed history: the human half of a planning problem.

    Args:
        predictor: any :class:`~hrc_envs.predict.MotionPredictor` (converted by
            :func:`planning_predictor`).
        history: ``[k, 66]`` observed MoGaze states (m, rad), oldest first, 20 fps.
        horizon: predicted steps ``T``.
        controls_dim: control size ``C``; None keeps the predictor's (``zerovel``: 66). For a
            recurrent predictor a different size (or ``placement``) re-binds the same weights with
            :meth:`~hrc_envs.predict.RecurrentPredictor.with_controls`.
        placement: control placement (recurrent predictors); None keeps the predictor's.
        control_scale: ``u^H = control_scale · x^H`` (default ``dt = 1/fps``).
        goal: ``[6]`` right-palm and base targets for a goal-conditioned predictor, else None.
        basis: None (the first ``controls_dim`` coordinates of the predictor's controls) or
            ``"planar"`` (three controls: base x, y velocity and yaw rate offsets, see the module
            docstring; ``controls_dim`` must then be None or 3).
        dtype: computation dtype (float64 by default: ipopt works in double precision).
    """

    def __init__(
        self,
        predictor: MotionPredictor,
        history: np.ndarray | Tensor,
        horizon: int,
        *,
        controls_dim: int | None = None,
        placement: str | None = None,
        control_scale: float | None = None,
        goal: Sequence[float] | Tensor | None = None,
        basis: str | None = None,
        dtype: torch.dtype = torch.float64,
    ) -> None:
        if isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 1:
            raise InvalidInputError(f"horizon must be an int >= 1 (steps), got {horizon!r}")
        model = planning_predictor(predictor, dtype)
        hist = torch.as_tensor(np.asarray(history, dtype=np.float64)).to(dtype)
        if hist.ndim != 2 or hist.shape[-1] != STATE_DIM:
            raise InvalidInputError(
                f"history must have shape [k, {STATE_DIM}] (MoGaze states), got {tuple(hist.shape)}"
            )
        self.dtype = dtype
        self.horizon = horizon
        self.history = hist[None]
        fps = float(getattr(model.config, "fps", FPS))
        self.control_scale = 1.0 / fps if control_scale is None else float(control_scale)
        self.additive = model.controls_dim is None
        if basis not in (None, "planar"):
            raise InvalidInputError(f"unknown control basis {basis!r}; valid: None, 'planar'")
        if basis == "planar" and controls_dim not in (None, 3):
            raise InvalidInputError(
                "basis='planar' has 3 controls (x, y, yaw); pass controls_dim=None"
            )
        self.basis_name = basis
        self._basis: Tensor | None = None
        if self.additive:
            if placement is not None:
                raise InvalidInputError(
                    f"predictor {model.arch!r} takes no controls, so it has no placement; the "
                    "planner adds integrated controls to its output instead"
                )
            if basis == "planar":
                dim = 3
                self._basis = torch.zeros(3, STATE_DIM, dtype=dtype)
                self._basis[0, 0] = self._basis[1, 1] = self._basis[2, 5] = 1.0  # x, y, baseRotZ
            else:
                dim = STATE_DIM if controls_dim is None else int(controls_dim)
                if not 1 <= dim <= STATE_DIM:
                    raise InvalidInputError(f"controls_dim must be in 1..{STATE_DIM}, got {dim}")
        else:
            if basis == "planar":
                model = model.with_controls(placement or model.config.controls, None)  # type: ignore[operator]
                if (
                    getattr(model, "placement", None) is not None
                    and model.placement.target != "pose"
                ):
                    raise InvalidInputError(
                        f"basis='planar' needs a pose-space placement, not {model.config.controls!r}"
                    )
                self._basis = self._planar_basis(model, hist, dtype)
                dim = 3
            else:
                if placement is not None or controls_dim is not None:
                    model = model.with_controls(  # type: ignore[operator]
                        placement or model.config.controls, controls_dim
                    )
                dim = int(model.controls_dim)  # type: ignore[arg-type]
        self.model = model
        self.controls_dim = dim
        self.goal: Tensor | None = None
        if model.takes_goal:
            if goal is None:
                raise InvalidInputError(
                    f"predictor {model.arch!r} is goal-conditioned: pass goal [{GOAL_DIM}]"
                )
            g = torch.as_tensor(goal, dtype=dtype)
            if g.shape != (GOAL_DIM,):
                raise InvalidInputError(f"goal must have shape [{GOAL_DIM}], got {tuple(g.shape)}")
            self.goal = g[None]
        elif goal is not None:
            raise InvalidInputError(f"predictor {model.arch!r} takes no goal; pass goal=None")
        self._initial: Tensor | None = None
        self._start: RecurrentState | None = None  # set by advanced(): continue, not re-encode
        self._encoded: RecurrentState | None = None  # the history's encoder state (linearized)
        self.previous_control: np.ndarray | None = None
        """``[C]`` the decision control executed last (set by :meth:`advanced`; None: zeros), the
        human's ``u_{-1}`` in the planner's finite-difference objective."""

    @staticmethod
    def _planar_basis(model: MotionPredictor, history: Tensor, dtype: torch.dtype) -> Tensor:
        """``[3, P]``: base x, base y and a first-order base turn in the model's pose space."""
        from hrc_envs.predict.representation import (
            heading_frame,
            state_to_pose6d,
            to_heading_frame,
        )

        pose = state_to_pose6d(history[-1:].to(dtype))  # [1, 129]
        if getattr(model, "heading_relative", False):
            pose = to_heading_frame(pose, heading_frame(pose))
        size = int(model.controls_dim)  # type: ignore[arg-type]
        basis = torch.zeros(3, size, dtype=dtype)
        basis[0, 0] = basis[1, 1] = 1.0
        c1, c2 = pose[0, 3:6], pose[0, 6:9]
        for offset, c in ((3, c1), (6, c2)):
            basis[2, offset : offset + 3] = torch.stack([-c[1], c[0], torch.zeros_like(c[0])])
        return basis

    def _goal(self, batch: int) -> Tensor | None:
        return None if self.goal is None else self.goal.expand(batch, GOAL_DIM)

    def initial(self) -> Tensor:
        """The uncontrolled prediction ``[T, 66]`` (zero controls), computed once, no graph."""
        if self._initial is None:
            with torch.no_grad():
                self._initial = self._predict(None)
        return self._initial

    def _predict(self, u: Tensor | None) -> Tensor:
        """The predictor's states ``[T, 66]`` for predictor-space controls ``u [T, D]``."""
        batch_u = None if u is None else u[None]
        if self._start is not None:
            return self.model.rollout_from(self._start, self.horizon, batch_u, self._goal(1))[0]  # type: ignore[attr-defined]
        return self.model.rollout(self.history, self.horizon, batch_u, self._goal(1))[0]

    def _predictor_controls(self, x: Tensor) -> Tensor:
        u = x.to(self.dtype) * self.control_scale
        return u if self._basis is None else u @ self._basis

    def advanced(
        self,
        executed: np.ndarray | Tensor,
        observed: np.ndarray | Tensor | None = None,
        *,
        shrink: bool = False,
    ) -> HumanModel:
        """This model ``k`` steps later, for a receding- or shrinking-horizon re-solve.

        ``executed [k, C]`` are the first ``k`` rows of the decision controls that were planned
        (per-second units). A recurrent predictor *keeps its recurrent state*: the new model
        continues the rollout after those ``k`` steps
        (:meth:`~hrc_envs.predict.RecurrentPredictor.rollout_from`), with the same control basis
        and model frame, so ``advanced(x[:k]).rollout(x[k:] + tail)`` reproduces the old plan's
        states ``k`` steps on. Re-encoding the moved history window instead forgets the controls
        and the oldest frames and starts the re-solve up to 26 cm away from the plan it is
        warm-started from (``benchmarks/planner.py``). ``observed [66]`` (the human's state
        actually observed after the ``k`` steps) replaces the predicted frame the next step
        starts from (:meth:`~hrc_envs.predict.RecurrentPredictor.observe`). Predictors without
        recurrent state (``zerovel``) get the moved history window, which continues them exactly.
        The history window moves either way (``sample`` reads it). ``shrink``: the new model's
        horizon is ``k`` steps shorter, so that it ends when this one does (a shrinking-horizon
        MPC towards a fixed handover time); else it keeps the horizon (a receding one)."""
        x = torch.as_tensor(np.asarray(executed, dtype=np.float64)).to(self.dtype)
        if x.ndim != 2 or x.shape[1] != self.controls_dim or not 1 <= x.shape[0] <= self.horizon:
            raise InvalidInputError(
                f"executed controls must have shape [k, {self.controls_dim}] with 1 <= k <= "
                f"{self.horizon}, got {tuple(x.shape)}"
            )
        k = x.shape[0]
        if shrink and k >= self.horizon:
            raise InvalidInputError(
                f"shrinking a {self.horizon}-step horizon by {k} steps leaves nothing to plan"
            )
        obs = None
        if observed is not None:
            obs = torch.as_tensor(np.asarray(observed, dtype=np.float64)).to(self.dtype)
            if obs.shape != (STATE_DIM,):
                raise InvalidInputError(
                    f"observed must be one MoGaze state [{STATE_DIM}], got {tuple(obs.shape)}"
                )
        new = copy.copy(self)
        new._initial = None
        new.horizon = self.horizon - k if shrink else self.horizon
        new.previous_control = x[-1].numpy().astype(np.float64)
        with torch.no_grad():
            if self.additive:
                padded = torch.cat([x, x.new_zeros(self.horizon - k, self.controls_dim)])
                frames = self.rollout(padded)[:k].clone()
            else:
                state = self._start if self._start is not None else self.model.encode(self.history)
                u = self._predictor_controls(x)
                steps = []
                for t in range(k):
                    frame, state = self.model.step(state, u[t][None], self._goal(1))
                    steps.append(frame[0])
                frames = torch.stack(steps)
                if obs is not None:
                    state = self.model.observe(state, obs[None])  # type: ignore[attr-defined]
                new._start = state
        if obs is not None:
            frames[-1] = obs
        new.history = torch.cat([self.history[0, k:], frames])[None]
        return new

    def rollout(self, x: Tensor) -> Tensor:
        """Human states ``[T, 66]`` for decision controls ``x [T, C]`` (per-second units).

        Differentiable with respect to ``x``.
        """
        if x.shape != (self.horizon, self.controls_dim):
            raise InvalidInputError(
                f"human controls must have shape [{self.horizon}, {self.controls_dim}], got "
                f"{tuple(x.shape)}"
            )
        u = self._predictor_controls(x)
        if self.additive:
            offset = torch.cumsum(u, dim=0)
            pad = STATE_DIM - offset.shape[-1]
            if pad:
                offset = torch.cat([offset, offset.new_zeros(self.horizon, pad)], dim=-1)
            return self.initial() + offset
        return self._predict(u)

    def linearized(self, x: np.ndarray) -> tuple[Tensor, Callable[[Tensor], Tensor]]:
        """States ``[T, 66]`` for decision controls ``x [T, C]`` and their pullback.

        The pullback maps cotangents ``[k, T, 66]`` of the states to ``[k, T, C]`` of ``x``:
        row ``i`` is ``cotangent[i] · d states / d x``, what a Jacobian needs for the ``k``
        constraint rows that read the human. A recurrent predictor (evaluation mode, with or
        without a goal input) runs its decoder and the conversion to MoGaze states in NumPy and
        back-propagates through both by hand (:mod:`hrc_envs.predict.adjoint`), from an encoder
        state computed once per model. ``zerovel`` goes through autograd (:meth:`rollout`).
        Both give the same values and products to float64 rounding."""
        x_np = np.asarray(x, dtype=np.float64)
        if x_np.shape != (self.horizon, self.controls_dim):
            raise InvalidInputError(
                f"human controls must have shape [{self.horizon}, {self.controls_dim}], got "
                f"{tuple(x_np.shape)}"
            )
        xt = torch.from_numpy(x_np).to(self.dtype)
        if self.additive or not supports_linearized(self.model):
            xt.requires_grad_(True)
            states = self.rollout(xt)

            def autograd_pullback(cotangent: Tensor) -> Tensor:
                (grad,) = torch.autograd.grad(states, xt, cotangent, is_grads_batched=True)
                return grad

            return states, autograd_pullback
        state = self._start
        if state is None:
            if self._encoded is None:
                with torch.no_grad():
                    self._encoded = self.model.encode(self.history)  # type: ignore[attr-defined]
            state = self._encoded
        with torch.no_grad():
            u = self._predictor_controls(xt).numpy()
        lin = decode_linearized(self.model, state, u, self.horizon, self._goal(1))  # type: ignore[arg-type]
        heading = None if state.heading is None else tuple(float(t[0]) for t in state.heading)
        conversion = StatesLinearization(lin.frames, heading)  # type: ignore[arg-type]
        scale, basis = self.control_scale, self._basis

        def decoder_pullback(cotangent: Tensor) -> Tensor:
            d_frames = conversion.pullback(cotangent.detach().numpy())
            d_u = torch.from_numpy(lin.pullback(d_frames))
            return scale * (d_u if basis is None else d_u @ basis.T)

        states = torch.from_numpy(conversion.states)
        return states, decoder_pullback

    def sample(
        self, count: int, std: float, generator: torch.Generator | None = None
    ) -> tuple[Tensor, Tensor]:
        """``count`` futures ``[count, T, 66]`` from Gaussian noise on the encoder state.

        For a recurrent predictor the noise (std ``std``) is added to the top GRU layer's state
        after the encoder, through the predictor's ``"hidden"`` control placement at the first
        decoder step; for ``zerovel`` to the last observed frame. Returns ``(futures, noise)``.
        """
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise InvalidInputError(f"count must be a positive int, got {count!r}")
        history = self.history.expand(count, -1, -1)
        with torch.no_grad():
            if self.additive:
                noise = torch.randn(count, STATE_DIM, generator=generator, dtype=self.dtype) * std
                return self.initial()[None] + noise[:, None, :], noise
            hidden = self.model.with_controls("hidden")  # type: ignore[operator]
            size = int(hidden.controls_dim)
            noise = torch.randn(count, size, generator=generator, dtype=self.dtype) * std
            controls = torch.zeros(count, self.horizon, size, dtype=self.dtype)
            controls[:, 0] = noise
            return hidden.rollout(history, self.horizon, controls, self._goal(count)), noise
