"""The planner's human rollout with hand-written vector-Jacobian products (NumPy): a recurrent
predictor's decoder steps and the conversion of its poses to MoGaze states.

The planner needs, at every ipopt iteration, the predicted human trajectory for one control
sequence and the products of a few cotangents (one per constraint row that reads the human) with
its Jacobian. Under autograd a 40-step decoder rollout is about 1,500 small torch operations; at
these sizes (hidden 128, one history) the dispatch and the graph bookkeeping cost several times
the arithmetic: for the shipped PVRED a forward pass with graph took 15.6 ms against 3.8 ms
without, and the batched backward of five cotangents 25 ms more, where this module's forward
and pullback take 3 ms and 10 ms (one quiet core).

:func:`decode_linearized` runs the same decoder steps as :meth:`RecurrentPredictor._advance`
(evaluation mode: no dropout; with the relative goal features of a goal-conditioned model) in
NumPy and keeps the values the backward needs (the GRU gates of every step and layer); :meth:`DecoderLinearization.pullback` back-propagates
any number of cotangents at once through the recurrence: per step and layer two products of
``[k, rows] x [rows, H]`` and a dozen element-wise operations. :class:`StatesLinearization` does
the same for the conversion of the predicted poses to MoGaze states (heading turn, Gram-Schmidt,
Euler angles), whose autograd graph over the horizon also cost several times its arithmetic.

Notation (one step, see :mod:`hrc_envs.predict.controls`)::

    a = x + [pose term]        b = v + [velocity term]
    gi = W_ih feat(a, b) + b_ih,  per layer: h' = GRU(gi, g, h [+ hidden term]),  [gi', g'] = F h' + f
    d = gi'_top [+ output term],   x' = a + d (residual) or d,   v' = d

with the GRU of :class:`torch.nn.GRU`: ``r, z = sigmoid(gi_rz + g_rz)``,
``n = tanh(gi_n + r * g_n)``, ``h' = n + z (h - n)``. The backward is the exact transpose of
these equations (tested against autograd to float64 rounding); the frames it starts from (the
state after the encoder, or after earlier steps) are constants.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.special import expit

from hrc_envs.kinematics.rotations import GRAM_SCHMIDT_EPS as _EPS
from hrc_envs.predict.cpu_kernel import IDENTITY, Frame, world_poses
from hrc_envs.predict.goal import goal_to_frame
from hrc_envs.predict.recurrent import RecurrentPredictor, RecurrentState
from hrc_envs.predict.representation import POSE6D_DIM

__all__ = [
    "DecoderLinearization",
    "StatesLinearization",
    "decode_linearized",
    "supports_linearized",
]

_P = POSE6D_DIM


def supports_linearized(model: Any) -> bool:
    """Whether :func:`decode_linearized` handles ``model``: a recurrent predictor (with or
    without a goal input) in evaluation mode."""
    return isinstance(model, RecurrentPredictor) and not model.training


class DecoderLinearization:
    """The decoder frames of one rollout and the values their vector-Jacobian product needs.

    Attributes:
        frames: ``[T, 129]`` the predicted internal poses in the model's frame (for PVRED the
            heading frame of the state, else the world).
    """

    def __init__(
        self,
        model: RecurrentPredictor,
        frames: np.ndarray,
        tape: list[list[tuple[np.ndarray, ...]]],
        weights: dict[str, Any],
        controls_dim: int,
        goal_tape: list[tuple[np.ndarray, ...] | None],
    ) -> None:
        self.frames = frames
        self._model = model
        self._tape = tape
        self._goal_tape = goal_tape
        self._w = weights
        self._controls = controls_dim

    def pullback(self, cotangent: np.ndarray) -> np.ndarray:
        """``[k, T, 129]`` cotangents of :attr:`frames` -> ``[k, T, C]`` of the controls.

        Row ``i`` of the result is ``cotangent[i] · d frames / d controls`` (summed over frames and
        coordinates), for the controls as given to :func:`decode_linearized` (unpadded).

        A row whose cotangent is zero after step ``L`` (a constraint on a window of the horizon)
        has a zero adjoint there, so the backward recurrence carries at step ``k`` only the rows
        with ``L >= k``: sorted by ``L``, they are a prefix of the arrays. (For the handover's
        rows, four 0.5 s scene windows and the handover, that is 30 % fewer row-steps but only
        8 % less time: the small products cost about the same for 2 rows as for 5.)"""
        model, w, tape = self._model, self._w, self._tape
        steps = len(tape)
        cot = np.asarray(cotangent, dtype=self.frames.dtype)
        if cot.ndim != 3 or cot.shape[1:] != self.frames.shape:
            raise ValueError(
                f"cotangent must have shape [k, {steps}, {_P}], got {tuple(cot.shape)}"
            )
        rows = cot.shape[0]
        nonzero = np.abs(cot).max(axis=2) > 0  # [k, T]
        last = np.where(nonzero.any(1), steps - 1 - np.argmax(nonzero[:, ::-1], axis=1), -1)
        order = np.argsort(-last, kind="stable")
        cot, last = cot[order], last[order]
        pl = model.placement
        hidden = model.config.hidden
        layers = model.config.layers
        top = layers - 1
        dtype = cot.dtype
        natural = hidden if pl.target == "hidden" else _P
        lam_u = np.zeros((rows, steps, natural), dtype)  # cotangent of u_k
        lam_du = np.zeros((rows, steps, natural), dtype)  # of du_k = u_k - u_{k-1}
        lam_x = np.zeros((rows, _P), dtype)  # of the frame entering the next step
        lam_v = np.zeros((rows, _P), dtype) if model.velocity_input else None
        lam_h = [np.zeros((rows, hidden), dtype) for _ in range(layers)]
        lam_g = [np.zeros((rows, 3 * hidden), dtype) for _ in range(layers)]
        fused, w_ih0, w_hh_top = w["fused"], w["w_ih0"], w["w_hh_top"]
        # the gates' derivative factors of every step at once, per layer: the cotangent of the
        # gate pre-activations (r, z, n) is lam_hn * factors[k], that of the hidden-side ones
        # the same times (1, 1, r); lam_h carries lam_hn * z
        factors, hidden_side, keep = [], [], []
        for layer in range(layers):
            per_step = [tape[k][layer] for k in range(steps)]  # (r, z, n, h, g_n) of each step
            r, z, n, h, g_n = (np.stack(v) for v in zip(*per_step, strict=True))
            d_n = (1.0 - z) * (1.0 - n * n)
            factors.append(np.stack((d_n * g_n * r * (1.0 - r), (h - n) * z * (1.0 - z), d_n), 1))
            hidden_side.append(np.concatenate((np.ones((steps, 2 * hidden), dtype), r), 1))
            keep.append(z)

        def add(term: str | None, k: int, value: np.ndarray) -> None:
            if term == "u":
                lam_u[: value.shape[0], k, : value.shape[1]] += value
            elif term == "du":
                lam_du[: value.shape[0], k, : value.shape[1]] += value

        for k in range(steps - 1, -1, -1):
            a = int(np.count_nonzero(last >= k))  # the rows carried at this step: a prefix
            if a == 0:
                continue
            lam_next = cot[:a, k] + lam_x[:a]  # cotangent of x_{k+1}
            lam_d = lam_next if lam_v is None else lam_next + lam_v[:a]
            add(pl.output, k, lam_d)
            lam_o = np.concatenate((lam_d, lam_g[top][:a]), axis=1)
            lam_hu = None
            for layer in range(top, -1, -1):
                lam_hn = lam_o @ fused[layer] + lam_h[layer][:a]
                lam_gi = (lam_hn[:, None, :] * factors[layer][k]).reshape(a, 3 * hidden)
                lam_gh = lam_gi * hidden_side[layer][k]
                lam_h[layer][:a] = lam_hn * keep[layer][k]
                if layer == top and pl.hidden is not None:
                    lam_hu = lam_h[layer][:a] + lam_gh @ w_hh_top
                lam_g[layer][:a] = lam_gh
                if layer > 0:
                    lam_o = np.concatenate((lam_gi, lam_g[layer - 1][:a]), axis=1)
            if lam_hu is not None:
                add(pl.hidden, k, lam_hu)
            lam_feat = lam_gi @ w_ih0
            lam_a = lam_next.copy() if model.residual else np.zeros_like(lam_next)
            goal_terms = self._goal_tape[k]
            if goal_terms is not None:
                _goal_features_pullback(goal_terms, lam_feat[:, -6:], lam_a)
            if model.velocity_input:
                assert lam_v is not None
                lam_a[:, 2:] += lam_feat[:, : _P - 2]
                lam_b = lam_feat[:, _P - 2 : 2 * _P - 2]
                add(pl.velocity, k, lam_b)
                lam_v[:a] = lam_b
            else:
                lam_a += lam_feat[:, :_P]
            add(pl.pose, k, lam_a)
            lam_x[:a] = lam_a
        # du_k = u_k - u_{k-1} (u_{-1} is the state's previous control, a constant)
        lam_u += lam_du
        lam_u[:, :-1] -= lam_du[:, 1:]
        out = np.empty((rows, steps, self._controls), dtype)
        out[order] = lam_u[:, :, : self._controls]
        return out


def _goal_features(pose: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    """:func:`hrc_envs.predict.goal.relative_goal_features` of one pose ``[129]`` and goal
    ``[6]`` (same frame), and the terms its pullback needs."""
    ax, ay = pose[3], pose[4]
    rho = np.sqrt(ax * ax + ay * ay + 1e-12)
    cos, sin = ax / rho, ay / rho
    d = goal.reshape(2, 3) - pose[:3]  # palm and base targets minus the base position
    features = np.stack((cos * d[:, 0] + sin * d[:, 1], cos * d[:, 1] - sin * d[:, 0], d[:, 2]), 1)
    return features.reshape(-1), (np.array([ax, ay, rho, cos, sin]), d)


def _goal_features_pullback(
    terms: tuple[np.ndarray, ...], cotangent: np.ndarray, lam_pose: np.ndarray
) -> None:
    """Add the pullback of :func:`_goal_features` (cotangents ``[k, 6]``) to ``lam_pose [k, 129]``."""
    (ax, ay, rho, cos, sin), d = terms
    lam = cotangent.reshape(-1, 2, 3)
    l0, l1, l2 = lam[..., 0], lam[..., 1], lam[..., 2]  # [k, 2]
    lam_pose[:, 0] += (-cos * l0 + sin * l1).sum(1)
    lam_pose[:, 1] += (-sin * l0 - cos * l1).sum(1)
    lam_pose[:, 2] -= l2.sum(1)
    lam_cos = (l0 * d[:, 0] + l1 * d[:, 1]).sum(1)
    lam_sin = (l0 * d[:, 1] - l1 * d[:, 0]).sum(1)
    rho3 = rho**3
    lam_pose[:, 3] += (lam_cos * (rho * rho - ax * ax) - lam_sin * ax * ay) / rho3
    lam_pose[:, 4] += (lam_sin * (rho * rho - ay * ay) - lam_cos * ax * ay) / rho3


def _numpy_weights(model: RecurrentPredictor) -> dict[str, Any]:
    w = model._weights()

    def arr(t: Any) -> np.ndarray:
        return t.detach().cpu().numpy()

    return {
        "w_ih0": arr(w.w_ih[0]),
        "b_ih0": arr(w.b_ih[0]),
        "fused": [arr(f) for f in w.fused_w],
        "fused_b": [arr(b) for b in w.fused_b],
        "w_hh_top": arr(w.w_hh[-1]),
        "rows": model._rows,
    }


def decode_linearized(
    model: RecurrentPredictor,
    state: RecurrentState,
    controls: np.ndarray | None,
    horizon: int,
    goal: Any = None,
) -> DecoderLinearization:
    """``horizon`` decoder steps of ``model`` from ``state`` (one history) with ``controls
    [horizon, C]`` (None: zeros), kept for :meth:`DecoderLinearization.pullback`.

    The same steps as :meth:`RecurrentPredictor.rollout_from` (finite-difference placements
    difference the first control against the state's previous one), equal to float64 rounding
    (the products sum in another order). ``goal``: a goal-conditioned model's world-frame goal
    ``[1, 6]`` or ``[1, horizon, 6]`` (a tensor, as for ``rollout_from``), else None.
    ``model`` must satisfy :func:`supports_linearized`."""
    if not supports_linearized(model):
        raise ValueError(
            "decode_linearized needs a recurrent predictor in eval mode (model.eval())"
        )
    if state.frame.shape[0] != 1:
        raise ValueError(f"decode_linearized takes one history, got {state.frame.shape[0]}")
    goals = None  # [horizon, 6] in the model's frame
    checked = model._check_goal(goal, 1, horizon)
    if checked is not None:
        g = goal_to_frame(checked, state.heading).detach().cpu().numpy()[0]
        goals = np.broadcast_to(g, (horizon, g.shape[-1]))
    pl = model.placement
    hidden, layers = model.config.hidden, model.config.layers
    top = layers - 1
    w = _numpy_weights(model)
    dtype = w["w_ih0"].dtype
    size = model.controls_dim
    natural = hidden if pl.target == "hidden" else _P
    u = np.zeros((horizon, natural), dtype)
    if controls is not None:
        c = np.asarray(controls, dtype=dtype)
        if c.shape != (horizon, size):
            raise ValueError(f"controls must have shape [{horizon}, {size}], got {c.shape}")
        u[:, :size] = c
    du = None
    if pl.uses_difference:
        du = np.empty_like(u)
        du[1:] = u[1:] - u[:-1]
        du[0] = u[0]
        if state.controls is not None:
            du[0] -= state.controls[0].detach().cpu().numpy()

    def term(kind: str | None, k: int) -> np.ndarray | None:
        if kind is None:
            return None
        return u[k] if kind == "u" else du[k]  # type: ignore[index]

    x = state.frame[0].detach().cpu().numpy().astype(dtype)
    v = None if state.velocity is None else state.velocity[0].detach().cpu().numpy().astype(dtype)
    hs = [h[0].detach().cpu().numpy().astype(dtype) for h in state.hidden]
    assert state.gates is not None  # evaluation mode
    gs = [g[0].detach().cpu().numpy().astype(dtype) for g in state.gates]
    fused, fused_b, rows = w["fused"], w["fused_b"], w["rows"]
    h2 = 2 * hidden
    frames = np.empty((horizon, _P), dtype)
    tape: list[list[tuple[np.ndarray, ...]]] = []
    goal_tape: list[tuple[np.ndarray, ...] | None] = []
    for k in range(horizon):
        a = x
        t_pose = term(pl.pose, k)
        if t_pose is not None:
            a = a + t_pose
        b = v
        t_vel = term(pl.velocity, k)
        if t_vel is not None:
            b = b + t_vel  # type: ignore[operator]
        parts = [a[2:], b] if model.velocity_input else [a]
        goal_terms = None
        if goals is not None:
            features, goal_terms = _goal_features(a, goals[k])
            parts.append(features)
        feat = parts[0] if len(parts) == 1 else np.concatenate(parts)  # type: ignore[arg-type]
        gi = w["w_ih0"] @ feat + w["b_ih0"]
        step: list[tuple[np.ndarray, ...]] = []
        for layer in range(layers):
            h, gh = hs[layer], gs[layer]
            hu = term(pl.hidden, k) if layer == top else None
            if hu is not None:
                h = h + hu
                gh = gh + w["w_hh_top"] @ hu
            rz = expit(gi[:h2] + gh[:h2])
            r, z = rz[:hidden], rz[hidden:]
            g_n = gh[h2:]
            n = np.tanh(gi[h2:] + r * g_n)
            h_new = n + z * (h - n)
            step.append((r, z, n, h, g_n))
            o = fused[layer] @ h_new + fused_b[layer]
            gi, gs[layer] = o[: rows[layer]], o[rows[layer] :]
            hs[layer] = h_new
        tape.append(step)
        goal_tape.append(goal_terms)
        d = gi
        t_out = term(pl.output, k)
        if t_out is not None:
            d = d + t_out
        x = a + d if model.residual else d.copy()
        v = d
        frames[k] = x
    return DecoderLinearization(model, frames, tape, w, size, goal_tape)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis (broadcasting; ``np.cross`` costs several times more here)."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx), axis=-1)


class StatesLinearization:
    """Internal poses in a model frame -> MoGaze states, with the pullback (NumPy).

    The same maths as ``pose6d_to_state(from_heading_frame(frames, heading))``: the heading
    turn of the base, Gram-Schmidt of every joint's two 6-D columns, intrinsic XYZ Euler angles
    ``a = atan2(-R12, R22)``, ``b = asin(R02)``, ``c = atan2(-R01, R00)`` (norms clamped at
    ``1e-12``, ``R02`` at ``[-1, 1]``, as
    :func:`~hrc_envs.kinematics.rotations.rotation_6d_to_euler_xyz_elementwise`, against which it
    is tested). The derivative terms are computed once here; a
    pullback is a few whole-array products over all cotangents at once.

    Attributes:
        states: ``[T, 66]`` MoGaze states (m, rad).
    """

    def __init__(self, frames: np.ndarray, heading: Frame | None) -> None:
        steps = frames.shape[0]
        self._heading = IDENTITY if heading is None else heading
        world = world_poses(frames, self._heading)
        d6 = world[:, 3:].reshape(steps, -1, 6)
        a1, a2 = d6[..., :3], d6[..., 3:]
        n1_raw = np.sqrt((a1 * a1).sum(-1, keepdims=True))
        n1 = np.maximum(n1_raw, _EPS)
        b1 = a1 / n1
        dot = (b1 * a2).sum(-1, keepdims=True)
        u = a2 - dot * b1
        n2_raw = np.sqrt((u * u).sum(-1, keepdims=True))
        n2 = np.maximum(n2_raw, _EPS)
        b2 = u / n2
        r = _cross(b1, b2)  # third column (R02, R12, R22)
        r02 = np.clip(r[..., 0], -1.0, 1.0)
        angles = np.stack(
            (
                np.arctan2(-r[..., 1], r[..., 2]),
                np.arcsin(r02),
                np.arctan2(-b2[..., 0], b1[..., 0]),
            ),
            axis=-1,
        )
        self.states = np.concatenate((world[:, :3], angles.reshape(steps, -1)), axis=1)
        # derivative terms (zero where the forward clamps)
        with np.errstate(divide="ignore", invalid="ignore"):
            inside = np.abs(r[..., 0]) < 1.0
            self._d_b = np.where(inside, 1.0 / np.sqrt(np.where(inside, 1.0 - r02 * r02, 1.0)), 0.0)
            q_a = r[..., 1] ** 2 + r[..., 2] ** 2
            q_c = b1[..., 0] ** 2 + b2[..., 0] ** 2
            q_a = np.where(q_a > 0, q_a, np.inf)
            q_c = np.where(q_c > 0, q_c, np.inf)
        self._da_dr12, self._da_dr22 = -r[..., 2] / q_a, r[..., 1] / q_a
        self._dc_db1x, self._dc_db2x = b2[..., 0] / q_c, -b1[..., 0] / q_c
        self._b1, self._b2, self._a2, self._dot = b1, b2, a2, dot
        self._inv_n1 = np.where(n1_raw > _EPS, 1.0 / n1, 1.0 / _EPS)
        self._inv_n2 = np.where(n2_raw > _EPS, 1.0 / n2, 1.0 / _EPS)
        self._n1_free = n1_raw > _EPS  # the norm's own derivative only where not clamped
        self._n2_free = n2_raw > _EPS

    def pullback(self, cotangent: np.ndarray) -> np.ndarray:
        """``[k, T, 66]`` cotangents of :attr:`states` -> ``[k, T, 129]`` of the frames."""
        cot = np.asarray(cotangent, dtype=self.states.dtype)
        if cot.ndim != 3 or cot.shape[1:] != self.states.shape:
            raise ValueError(
                f"cotangent must have shape [k, {self.states.shape[0]}, {self.states.shape[1]}], "
                f"got {tuple(cot.shape)}"
            )
        k, steps = cot.shape[:2]
        lam = cot[:, :, 3:].reshape(k, steps, -1, 3)
        lam_a, lam_b, lam_c = lam[..., 0], lam[..., 1], lam[..., 2]
        b1, b2 = self._b1, self._b2
        lam_r = np.stack((lam_b * self._d_b, lam_a * self._da_dr12, lam_a * self._da_dr22), axis=-1)
        lam_b1 = _cross(b2, lam_r)
        lam_b2 = _cross(lam_r, b1)
        lam_b1[..., 0] += lam_c * self._dc_db1x
        lam_b2[..., 0] += lam_c * self._dc_db2x
        # b2 = u / |u|
        proj = (b2 * lam_b2).sum(-1, keepdims=True)
        lam_u = (lam_b2 - np.where(self._n2_free, b2 * proj, 0.0)) * self._inv_n2
        # u = a2 - (b1 . a2) b1
        b1_lu = (b1 * lam_u).sum(-1, keepdims=True)
        lam_a2 = lam_u - b1 * b1_lu
        lam_b1 -= self._dot * lam_u + self._a2 * b1_lu
        # b1 = a1 / |a1|
        proj = (b1 * lam_b1).sum(-1, keepdims=True)
        lam_a1 = (lam_b1 - np.where(self._n1_free, b1 * proj, 0.0)) * self._inv_n1
        d6 = np.concatenate((lam_a1, lam_a2), axis=-1).reshape(k, steps, -1)
        out = np.concatenate((cot[:, :, :3], d6), axis=-1)
        # the transpose of the heading turn: the turn by minus the angle, no shift
        _ox, _oy, cos, sin = self._heading
        return world_poses(out.reshape(k * steps, -1), (0.0, 0.0, cos, -sin)).reshape(out.shape)
