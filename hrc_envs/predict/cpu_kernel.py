"""The GRU predictors' inference kernel for one history on the CPU, in NumPy (no autograd).

For one history every tensor of the recurrent network is a vector of a few hundred numbers: a
matrix-vector product (GEMV) takes 5-10 us here and an element-wise operation well under 1 us in
NumPy (a ufunc with an ``out`` buffer) but about 3 us in torch, whose per-call dispatch costs more
than the arithmetic. :class:`NumpyKernel` is therefore the same network as
:class:`hrc_envs.predict.recurrent._Kernel` (same row layout, same fused weights, same GEMVs) with
every operation a NumPy call on preallocated buffers: OpenBLAS ``dot`` for the products, ufuncs
for the gates (the encoder's one GEMM over the observed frames stays in torch, whose MKL is the
fastest here for that shape). The calls of a whole encoder pass and of a whole rollout are laid
out once as lists of ``(function, arguments)`` pairs, so running them is one Python loop over
prebuilt calls that allocates nothing.

The helpers around it do the rest of a single-history rollout without torch: the MoGaze history
to the model's inputs (:func:`prepare_history`, two rows of the 6-D per call and the heading turn
as one complex product), world goals to goal features (:func:`relative_goal_features_into`), and
the predicted frames back to MoGaze states, computed in float64 (:func:`poses_to_states`,
:func:`rotation_6d_to_euler_into`: the Euler angles as ratios of cross products, 13 whole-array
operations of which the atan2 and the asin are two thirds of the time).

Agreement: equal to the autograd path to float32 rounding (the products sum in another order, the
gates use NumPy's ``tanh`` and SciPy's ``expit`` instead of torch's); controls are added in place
to the same values as there, so zero controls reproduce the uncontrolled rollout bit for bit.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np
import torch
from scipy.special import expit

from hrc_envs.kinematics.human import JOINT_NAMES, STATE_DIM
from hrc_envs.predict.base import GOAL_DIM
from hrc_envs.predict.representation import POSE6D_DIM as _POSE

__all__ = [
    "NumpyKernel",
    "NumpyWeights",
    "poses_to_states",
    "prepare_history",
    "relative_goal_features_into",
    "rotation_6d_to_euler_into",
    "world_poses",
]

_JOINTS = len(JOINT_NAMES)

Frame = tuple[float, float, float, float]
"""A heading frame as plain floats: origin x, y (m) and the heading's cos, sin."""

IDENTITY: Frame = (0.0, 0.0, 1.0, 0.0)

_Call = tuple[Callable[..., Any], tuple[Any, ...]]

# NumPy's functions without their ``__array_function__`` dispatch (about 0.5 us a call here,
# a tenth of a GEMV); the buffers are plain ndarrays, so no override could apply
_dot: Callable[..., Any] = getattr(np.dot, "_implementation", np.dot)
_copyto: Callable[..., Any] = getattr(np.copyto, "_implementation", np.copyto)


class NumpyWeights(NamedTuple):
    """:class:`~hrc_envs.predict.recurrent._KernelWeights` as NumPy arrays (shared memory).

    Attributes:
        encoder_w_t: ``[D, 3H]`` the first layer's input weights (transposed, a torch tensor: the
            encoder's one GEMM runs in torch), without the goal columns (the encoder's goal
            inputs are zeros).
        encoder_b_t: ``[3H]`` its bias (torch).
        decoder_in: ``[K, 3H]`` the decoder row's input slice to the first layer's gates.
        fused: per layer ``[H + 1, R_l + 3H]`` (bias row last).
        recurrent_top: ``[H + 1, 3H]`` the top layer's recurrent weights (encoder steps).
        b_hh: per layer ``[3H]`` recurrent biases.
    """

    encoder_w_t: torch.Tensor
    encoder_b_t: torch.Tensor
    decoder_in: np.ndarray
    fused: tuple[np.ndarray, ...]
    recurrent_top: np.ndarray
    b_hh: tuple[np.ndarray, ...]


class NumpyKernel:
    """The inference-only GRU encoder-decoder for one history, on NumPy buffers.

    A decoder *row* ``[W]`` is laid out as in :class:`~hrc_envs.predict.recurrent._Kernel`:
    ``[goal features (6, goal models), 1, x (129), d (129), gates (3H)]``. A step from row ``a``
    to row ``b``: the first layer's product reads ``a``'s ``[goal, 1, x, d]`` (``[goal, 1, x]``
    without the velocity input), every layer runs its GRU update on its state, the top layer's
    fused product writes ``d`` and the next recurrent gates into ``b``, and ``b``'s ``x`` becomes
    ``a``'s ``x`` plus ``d`` (residual models) or ``d``. Per step and layer that is two GEMVs and
    eight ufuncs (``r, z = expit(gi + gh)``, ``n = tanh(gi_n + r gh_n)``, ``h = n + z (h - n)``).

    :meth:`step` alternates between two rows (the environments' stepper); :meth:`run` (a whole
    rollout without controls or goals) steps along a *tape* of ``horizon + 1`` rows, so the
    predicted frames are left in place, with no copy per step. The encoder's and the tape's
    calls are built once per length and kept for the next call of the same length, and so are
    the buffers and calls of :meth:`prepare` (history to inputs) and :meth:`to_states` (frames
    to MoGaze states) for a single-history rollout.

    Args:
        weights: the model's :class:`NumpyWeights`.
        layers, hidden: GRU depth and width.
        residual: whether the next frame is the previous one plus the output.
        velocity_input: whether a row's ``d`` is a GRU input (PVRED).
        goal: whether the model takes goal features.
        dtype: float32 or float64.
    """

    def __init__(
        self,
        weights: NumpyWeights,
        *,
        layers: int,
        hidden: int,
        residual: bool,
        velocity_input: bool,
        goal: bool,
        dtype: np.dtype[Any] | type,
    ) -> None:
        self.weights = weights
        self.layers, self.size, self.residual = layers, hidden, residual
        self.dtype = np.dtype(dtype)
        size, two, three, top = hidden, 2 * hidden, 3 * hidden, layers - 1
        pre = (GOAL_DIM if goal else 0) + 1
        self._pre, self._base, self._gates = pre, pre + _POSE, pre + 2 * _POSE
        self._feat_end = self._gates if velocity_input else self._base
        self._rows = rows = self._new_rows(2)
        self.k = 0
        self.goal = tuple(rows[:, : pre - 1])
        self.x = tuple(rows[:, pre : self._base])
        self.d = tuple(rows[:, self._base : self._gates])
        self.gates = tuple(rows[:, self._gates :])
        self._h_aug = h_aug = np.ones((layers, size + 1), dtype)  # state and a constant 1
        self._h_all = h_aug[:, :size]
        self.h = tuple(self._h_all)
        self._rz = np.empty((layers, two), dtype)
        self._n = np.empty((layers, size), dtype)
        self._tmp = np.empty((layers, size), dtype)
        self._gi0 = np.empty(three, dtype)
        # lower layers: [next layer's input gates | own recurrent gates]
        self._low = np.empty((max(top, 1), 2 * three), dtype)
        self._decoder = [self._decoder_step(rows[k], rows[1 - k]) for k in (0, 1)]
        self._encoder: tuple[int, np.ndarray, torch.Tensor, list[_Call]] | None = None
        self._tape: tuple[int, np.ndarray, list[_Call], list[tuple[list[_Call], ...]]] | None = None
        # the plans of prepare() and to_states(), and the torch view of the last encoder input
        self._history_plan: _HistoryPlan | None = None
        self._states_plan: _StatesPlan | None = None
        self._inputs: tuple[np.ndarray, torch.Tensor] | None = None

    def _new_rows(self, count: int) -> np.ndarray:
        rows = np.zeros((count, self._gates + 3 * self.size), self.dtype)
        rows[:, self._pre - 1] = 1.0
        return rows

    def _cell(self, layer: int, gi: np.ndarray, gh: np.ndarray) -> list[_Call]:
        """The GRU update of ``layer`` from input gates ``gi [3H]`` and recurrent ``gh [3H]``."""
        size, two = self.size, 2 * self.size
        rz, n, t, h = self._rz[layer], self._n[layer], self._tmp[layer], self.h[layer]
        add, mul = np.add, np.multiply
        return [
            (add, (gi[:two], gh[:two], rz)),
            (expit, (rz, rz)),
            (mul, (rz[:size], gh[two:], n)),
            (add, (n, gi[two:], n)),
            (np.tanh, (n, n)),
            (np.subtract, (h, n, t)),
            (mul, (t, rz[size:], t)),
            (add, (n, t, h)),
        ]

    def _layers(
        self, gi: np.ndarray, gh_top: np.ndarray, top_weight: np.ndarray, top_out: np.ndarray
    ) -> tuple[list[_Call], list[_Call]]:
        """One step through the layers from the first layer's input gates ``gi``: the lower
        layers' calls, and the top layer's (recurrent gates ``gh_top``, then the product with
        ``top_weight`` into ``top_out``)."""
        three, top, fused = 3 * self.size, self.layers - 1, self.weights.fused
        lower: list[_Call] = []
        for layer in range(top):
            lower += self._cell(layer, gi, self._low[layer, three:])
            lower.append((_dot, (self._h_aug[layer], fused[layer], self._low[layer])))
            gi = self._low[layer, :three]
        upper = self._cell(top, gi, gh_top)
        upper.append((_dot, (self._h_aug[top], top_weight, top_out)))
        return lower, upper

    def _decoder_step(
        self, src: np.ndarray, dst: np.ndarray
    ) -> tuple[list[_Call], list[_Call], list[_Call], list[_Call]]:
        """The calls of a decoder step from row ``src`` to row ``dst``: all of them, and split
        where hidden and output controls go (before the top layer, before the residual)."""
        pre, base, gates = self._pre, self._base, self._gates
        w = self.weights
        head, body = self._layers(self._gi0, src[gates:], w.fused[-1], dst[base:])
        head.insert(0, (_dot, (src[: self._feat_end], w.decoder_in, self._gi0)))
        x_src, x_dst, d_dst = src[pre:base], dst[pre:base], dst[base:gates]
        if self.residual:
            tail: list[_Call] = [(np.add, (x_src, d_dst, x_dst))]
        else:
            tail = [(_copyto, (x_dst, d_dst))]
        return head + body + tail, head, body, tail

    @property
    def frame(self) -> np.ndarray:
        """The current frame ``[129]`` (model frame; a view, overwritten by the next steps)."""
        return self.x[self.k]

    @property
    def velocity(self) -> np.ndarray:
        """The current velocity input ``[129]`` (PVRED; a view)."""
        return self.d[self.k]

    @property
    def goal_features(self) -> np.ndarray:
        """Where the next step reads its goal features ``[6]`` (goal models)."""
        return self.goal[self.k]

    def start(self, inputs: np.ndarray, frame: np.ndarray, velocity: np.ndarray | None) -> None:
        """Run the encoder over ``inputs [T, D]`` (without goal columns) from a zero state; the
        first decoder frame is ``frame [129]`` with ``velocity [129]`` (PVRED)."""
        w, top, three = self.weights, self.layers - 1, 3 * self.size
        self.k = 0
        self._h_all.fill(0.0)
        if self._pre > 1:
            self._rows[:, : self._pre - 1] = 0.0
        if top:
            self._low[:, three:] = w.b_hh[:top]
        self.gates[0][:] = w.b_hh[top]
        steps = inputs.shape[0]
        if steps:
            if self._encoder is None or self._encoder[0] != steps:
                gi_all = np.empty((steps, three), self.dtype)
                calls: list[_Call] = []
                for gi in gi_all:  # the top product writes the gates into row 0, where the
                    lower, upper = self._layers(gi, self.gates[0], w.recurrent_top, self.gates[0])
                    calls += lower + upper  # next encoder step and the first decoder step read
                self._encoder = (steps, gi_all, torch.from_numpy(gi_all), calls)
            _, _, gi_t, calls = self._encoder
            # the input gates of every observed frame in one GEMM (torch's MKL is faster than
            # OpenBLAS for this shape here); the inputs of prepare() are the same array each
            # time, so is their torch view
            cached = self._inputs
            if cached is not None and cached[0] is inputs:
                inputs_t = cached[1]
            else:
                inputs_t = torch.from_numpy(inputs)
                self._inputs = (inputs, inputs_t)
            torch.addmm(w.encoder_b_t, inputs_t, w.encoder_w_t, out=gi_t)
            for fn, args in calls:
                fn(*args)
        self.x[0][:] = frame
        if velocity is not None:
            self.d[0][:] = velocity

    def prepare(
        self, history: np.ndarray, *, heading_relative: bool, velocity_input: bool
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, Frame]:
        """:func:`prepare_history` of ``history [k, 66]`` into this kernel's buffer (its plan
        kept for the next history of the same length): the results are overwritten by the next
        call, so pass them to :meth:`start` first."""
        plan = self._history_plan
        key = (history.shape[0], history.dtype, heading_relative, velocity_input)
        if plan is None or plan.key != key:
            plan = self._history_plan = _HistoryPlan(
                key[0], key[1], heading_relative=heading_relative, velocity_input=velocity_input
            )
        return plan.run(history)

    def to_states(self, poses: np.ndarray, frame: Frame, dtype: np.dtype[Any] | type) -> np.ndarray:
        """:func:`poses_to_states` with this kernel's work buffers (a new result array)."""
        plan = self._states_plan
        if plan is None or plan.steps != poses.shape[0]:
            plan = self._states_plan = _StatesPlan(poses.shape[0])
        return plan.run(poses, frame, dtype)

    def step(self, hidden_u: np.ndarray | None = None, output_u: np.ndarray | None = None) -> None:
        """One decoder step; the new frame is :attr:`frame` afterwards.

        Controls on the pose and velocity inputs are added to :attr:`frame` and :attr:`velocity`
        before the call; ``hidden_u [H]`` is added to the top layer's state (and its recurrent
        product to the gates), ``output_u [129]`` to the output, as the autograd path does.
        """
        k = self.k
        every, head, body, tail = self._decoder[k]
        if hidden_u is None and output_u is None:
            for fn, args in every:
                fn(*args)
        else:
            for fn, args in head:
                fn(*args)
            if hidden_u is not None:
                self._h_all[-1] += hidden_u
                self.gates[k] += np.dot(hidden_u, self.weights.recurrent_top[: self.size])
            for fn, args in body:
                fn(*args)
            if output_u is not None:
                self.d[1 - k] += output_u
            for fn, args in tail:
                fn(*args)
        self.k = 1 - k

    def run(
        self,
        horizon: int,
        pose_u: Sequence[np.ndarray] | None = None,
        velocity_u: Sequence[np.ndarray] | None = None,
        hidden_u: Sequence[np.ndarray] | None = None,
        output_u: Sequence[np.ndarray] | None = None,
        goals: Sequence[np.ndarray] | None = None,
        frame: Frame = IDENTITY,
    ) -> np.ndarray:
        """``horizon`` decoder steps along the tape, right after :meth:`start`: the frames
        ``[horizon, 129]`` (model frame; may be a view of the kernel's buffers, valid until its
        next use; the kernel needs :meth:`start` again before it).

        Per-step controls (``[C]`` each, padded to the target's size) are added where
        :meth:`step` says, goals (``[6]`` world palm and base targets, float64; ``frame`` the
        model frame) become the step's goal features. The same calls on the same buffers run
        with and without them, so zero controls give the uncontrolled frames bit for bit.
        """
        if self._tape is None or self._tape[0] != horizon:
            tape = self._new_rows(horizon + 1)
            steps = [self._decoder_step(src, dst)[1:] for src, dst in itertools.pairwise(tape)]
            calls: list[_Call] = [(_copyto, (tape[0], self._rows[0]))]  # as start() left it
            for head, body, tail in steps:
                calls += head + body + tail
            self._tape = (horizon, tape, calls, steps)
        _, tape, calls, steps = self._tape
        pre, base, gates = self._pre, self._base, self._gates
        if (
            pose_u is None
            and velocity_u is None
            and hidden_u is None
            and output_u is None
            and goals is None
        ):
            for fn, args in calls:
                fn(*args)
            return tape[1:, pre:base]
        np.copyto(tape[0], self._rows[0])
        top_w = self.weights.recurrent_top[: self.size]
        # the frames are copied out as they are made: the next step's pose control changes the
        # tape's copy (which is the next step's input)
        out = np.empty((horizon, _POSE), self.dtype)
        for i, (head, body, tail) in enumerate(steps):
            row = tape[i]
            if pose_u is not None:
                row[pre:base] += pose_u[i]
            if velocity_u is not None:
                row[base:gates] += velocity_u[i]
            if goals is not None:
                relative_goal_features_into(goals[i], row[pre:base], frame, row[: pre - 1])
            for fn, args in head:
                fn(*args)
            if hidden_u is not None:
                self._h_all[-1] += hidden_u[i]
                row[gates:] += np.dot(hidden_u[i], top_w)
            for fn, args in body:
                fn(*args)
            if output_u is not None:
                tape[i + 1, base:gates] += output_u[i]
            for fn, args in tail:
                fn(*args)
            out[i] = tape[i + 1, pre:base]
        return out


def world_poses(poses: np.ndarray, frame: Frame) -> np.ndarray:
    """Model-frame poses ``[N, 129]`` in the world (:func:`~hrc_envs.predict.representation.
    from_heading_frame`): the base position and both base 6-D columns turned by the frame's
    heading, the position moved by its origin; a new array of the same dtype."""
    out = poses.copy()
    if frame == IDENTITY:
        return out
    ox, oy, cos, sin = frame
    x, y = poses[:, 0:9:3], poses[:, 1:9:3]  # base position, base 6-D columns
    out[:, 0:9:3] = cos * x - sin * y
    out[:, 1:9:3] = sin * x + cos * y
    out[:, 0] += ox
    out[:, 1] += oy
    return out


def relative_goal_features_into(
    goal: np.ndarray, x: np.ndarray, frame: Frame, out: np.ndarray
) -> None:
    """:func:`~hrc_envs.predict.goal.relative_goal_features` of a world goal ``[6]`` (palm and
    base targets, m) for the model-frame pose ``x [129]``, in float64, written to ``out [6]``."""
    ox, oy, cos, sin = frame
    px, py, pz, bx, by, bz = goal.tolist()
    x0, y0, z0, ax, ay = x[:5].tolist()
    inv = 1.0 / math.sqrt(ax * ax + ay * ay + 1e-12)
    c, s = ax * inv, ay * inv
    feats = []
    for wx, wy, wz in ((px, py, pz), (bx, by, bz)):
        # world -> model frame (goal_to_frame), then relative to the current base
        dx = cos * (wx - ox) + sin * (wy - oy) - x0
        dy = cos * (wy - oy) - sin * (wx - ox) - y0
        feats += (c * dx + s * dy, c * dy - s * dx, wz - z0)
    out[:] = feats


def _xy_pairs(buf: np.ndarray, rows: int, count: int) -> np.ndarray:
    """The ``(x, y)`` pairs of the first ``count`` xyz vectors of every row of the 2-D C-ordered
    ``buf`` (its first ``rows`` rows) as one complex view ``[rows, count]``: a rotation about z is
    then one complex product, a shift in x, y one complex sum."""
    item = buf.itemsize
    kind = np.complex64 if buf.dtype == np.float32 else np.complex128
    return np.ndarray((rows, count), kind, buffer=buf, offset=0, strides=(buf.strides[0], 3 * item))


class _HistoryPlan:
    """:func:`prepare_history` for histories of ``k`` frames: its buffer, its views and its
    calls that read only the buffer, made once (a view costs about as much as a ufunc call on
    these small arrays). Not reentrant: one plan serves one caller (a kernel) at a time, and
    what :meth:`run` returns is overwritten by its next call."""

    def __init__(
        self, k: int, dtype: np.dtype[Any], *, heading_relative: bool, velocity_input: bool
    ) -> None:
        self.key = (k, dtype, heading_relative, velocity_input)
        width = 2 * _POSE if velocity_input else _POSE
        arrays = np.empty(k * (width + 12 * _JOINTS), dtype)  # the result and the work rows
        buf = arrays[: k * width].reshape(k, width)
        pose = buf[:, :_POSE]
        # sin and cos of the three angles of every joint, as rows [sa, sb, sc, ca, cb, cc]
        work = arrays[k * width :].reshape(12, k, _JOINTS)
        trig, u, p, q = work[:6], work[6:8], work[8:10], work[10:12]
        self.sin, self.cos = trig[:3], trig[3:]
        sa_ca, sc_cc, ca_sa, cc_sc = trig[0::3], trig[2::3], trig[3::-3], trig[5:1:-3]
        r6 = pose[:, 3:].reshape(k, _JOINTS, 6).transpose(2, 0, 1)
        # euler_xyz_to_rotation_6d: the first two columns of Rx(a) Ry(b) Rz(c), two rows a call
        self.rotations: list[_Call] = [
            (np.multiply, (trig[1], cc_sc, u)),  # sb cc, sb sc
            (np.multiply, (sa_ca, u, p)),  # sa sb cc, ca sb sc
            (np.multiply, (ca_sa, sc_cc, q)),  # ca sc, sa cc
            (np.add, (p, q, r6[1::4])),  # R10 = sa sb cc + ca sc, R21 = ca sb sc + sa cc
            (np.multiply, (sa_ca, sc_cc, p)),  # sa sc, ca cc
            (np.multiply, (ca_sa, u, q)),  # ca sb cc, sa sb sc
            (np.subtract, (p, q, r6[2:5:2])),  # R20 = sa sc - ca sb cc, R11 = ca cc - sa sb sc
            (np.multiply, (trig[4], cc_sc, r6[0::3])),  # R00 = cb cc, cb sc
            (np.negative, (r6[3], r6[3])),  # R01 = -cb sc
        ]
        self.position = pose[:, :3]
        self.last = pose[-1]
        self.heading_relative = heading_relative
        # the base position and the base's two 6-D columns as complex (x, y) pairs
        self.xy = _xy_pairs(buf, k, 3)
        self.xy_position = self.xy[:, 0]
        self.velocity: _Call | None = None
        if velocity_input:
            self.velocity = (np.subtract, (pose[1:], pose[:-1], buf[1:, _POSE:]))
            self.out = (buf[1:-1, 2:], self.last, buf[-1, _POSE:])
        else:
            self.out = (pose[:-1], self.last, None)

    def run(self, history: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, Frame]:
        """:func:`prepare_history` of ``history [k, 66]`` (views of the plan's buffer)."""
        angles = history[:, 3:].reshape(-1, _JOINTS, 3).transpose(2, 0, 1)
        np.sin(angles, self.sin)
        np.cos(angles, self.cos)
        for fn, args in self.rotations:
            fn(*args)
        np.copyto(self.position, history[:, :3])
        frame = IDENTITY
        if self.heading_relative:  # heading_frame of the last frame, then to_heading_frame
            ox, oy, _, ax, ay = self.last[:5].tolist()
            norm = math.sqrt(ax * ax + ay * ay)
            cos, sin = (ax / norm, ay / norm) if norm > 1e-9 else (1.0, 0.0)
            frame = (ox, oy, cos, sin)
            # the base position and the base's two 6-D columns turned about z by minus the
            # heading
            np.subtract(self.xy_position, complex(ox, oy), self.xy_position)
            np.multiply(self.xy, complex(cos, -sin), self.xy)
        if self.velocity is not None:
            fn, args = self.velocity
            fn(*args)
        inputs, first, velocity = self.out
        return inputs, first, velocity, frame


def prepare_history(
    history: np.ndarray, *, heading_relative: bool, velocity_input: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, Frame]:
    """One MoGaze history ``[k, 66]`` to the kernel's inputs, in the history's dtype.

    As :meth:`~hrc_envs.predict.recurrent.RecurrentPredictor._prepare` (Euler XYZ to 6-D, then
    the heading frame of the last frame for PVRED): returns the encoder inputs ``[T, D]`` (no
    goal columns), the first decoder frame ``[129]``, its velocity ``[129]`` (PVRED, else None)
    and the heading frame (identity without one). The arrays are views of one new buffer
    ``[k, 258]`` whose rows are ``[pose, pose - previous pose]``, so that PVRED's encoder inputs
    (pose without base x, y, then velocity) are a view of it with no copy. (A kernel keeps the
    plan of this, :meth:`NumpyKernel.prepare`, and reuses its buffer.)
    """
    plan = _HistoryPlan(
        history.shape[0],
        history.dtype,
        heading_relative=heading_relative,
        velocity_input=velocity_input,
    )
    return plan.run(history)


class _StatesPlan:
    """:func:`poses_to_states` for sequences of ``steps`` frames: its work buffers, their views
    and the calls of the conversion, made once. Not reentrant (one caller at a time); the
    states it returns are new arrays."""

    def __init__(self, steps: int) -> None:
        self.steps = steps
        # the two 6-D columns of every joint as rows [x1 y1 z1 x1 y1, x2 y2 z2 x2 y2] (float64)
        cols = np.empty((10, steps, _JOINTS))
        pair = cols.reshape(2, 5, steps, _JOINTS)
        self.columns = pair[:, :3]
        self.repeat = (pair[:, 3:], pair[:, :2])
        self.base = base = np.empty((steps, 9))
        self.xy = _xy_pairs(base, steps, 3)
        self.xy_position = self.xy[:, 0]
        self.position = base[:, :3]
        # the base joint's rows of the columns, and the turned base columns in that order
        self.joint0 = (pair[:, :3, :, 0], base[:, 3:].reshape(steps, 2, 3).transpose(1, 2, 0))
        self.angles = np.empty((3, steps, _JOINTS))  # contiguous: atan2 and asin write fastest
        self.euler = _euler_calls(cols, self.angles)

    def run(self, poses: np.ndarray, frame: Frame, dtype: np.dtype[Any] | type) -> np.ndarray:
        """:func:`poses_to_states` of ``poses [steps, 129]``."""
        steps = self.steps
        out = np.empty((steps, STATE_DIM), dtype)
        d6 = poses[:, 3:].reshape(steps, _JOINTS, 6).transpose(2, 0, 1)
        np.copyto(self.columns, d6.reshape(2, 3, steps, _JOINTS))
        if frame == IDENTITY:
            out[:, :3] = poses[:, :3]
        else:  # the base position and the base's two 6-D columns back to the world frame
            ox, oy, cos, sin = frame
            np.copyto(self.base, poses[:, :9])
            np.multiply(self.xy, complex(cos, sin), self.xy)
            np.add(self.xy_position, complex(ox, oy), self.xy_position)
            out[:, :3] = self.position
            np.copyto(*self.joint0)
        np.copyto(*self.repeat)
        for fn, args in self.euler:
            fn(*args)
        np.copyto(out[:, 3:].reshape(steps, _JOINTS, 3).transpose(2, 0, 1), self.angles)
        return out


def poses_to_states(
    poses: np.ndarray, frame: Frame = IDENTITY, dtype: np.dtype[Any] | type = np.float64
) -> np.ndarray:
    """Model-frame internal poses ``[T, 129]`` to world MoGaze states ``[T, 66]``, computed in
    float64 and written as ``dtype``.

    As :func:`~hrc_envs.predict.representation.from_heading_frame` then
    :func:`~hrc_envs.predict.representation.pose6d_to_state`. Float64 is what ``b = asin(R02)``
    needs near gimbal lock (``|R02|`` near 1, where a float32 rounding of ``R02``, 6e-8, would
    move ``b`` by up to 3.5e-4 rad); the other angles would do in float32, but NumPy's atan2
    and asin cost the same in both here (scalar libm), so everything stays in float64. Each
    frame's result depends on that frame only (element-wise operations). (A kernel keeps the
    plan of this, :meth:`NumpyKernel.to_states`, and reuses its buffers.)
    """
    return _StatesPlan(poses.shape[0]).run(poses, frame, dtype)


def rotation_6d_to_euler_into(d6: np.ndarray, out: np.ndarray) -> None:
    """6-D rotations ``d6 [6, ...]`` (not necessarily orthonormal) to intrinsic XYZ Euler angles
    written to ``out [3, ...]`` (rad, any strides; computed in float64).

    The NumPy fused form of
    :func:`hrc_envs.kinematics.rotations.rotation_6d_to_euler_xyz_elementwise` (Gram-Schmidt, then
    ``b = asin(R02)``, ``a = atan2(-R12, R22)``, ``c = atan2(-R01, R00)``), in the form of
    :func:`_euler_calls`.
    """
    shape = d6.shape[1:]
    cols = np.empty((10, *shape))
    pair = cols.reshape(2, 5, *shape)
    np.copyto(pair[:, :3], d6.reshape(2, 3, *shape))
    np.copyto(pair[:, 3:], pair[:, :2])
    for fn, args in _euler_calls(cols, out):
        fn(*args)


_TINY = 1e-300  # added to |c1 x c2|^2: exactly parallel columns give finite angles


def _euler_calls(cols: np.ndarray, angles: np.ndarray) -> list[_Call]:
    """The calls that write the intrinsic XYZ Euler angles ``a, b, c`` of 6-D rotations to
    ``angles [3, ...]`` (rad; contiguous rows are written fastest) from ``cols [10, ...]``: the
    float64 rows ``x1 y1 z1 x1 y1 x2 y2 z2 x2 y2`` of the rotations' two columns ``c1``, ``c2``
    (each column's first two components repeated, so that the cross product's factors are
    views).

    Gram-Schmidt makes ``u = c1 / |c1|``, ``v`` (``c2`` minus its part along ``u``, normed) and
    ``u x v = w / |w|`` with ``w = c1 x c2`` and ``|w| = |c1| |c2 - (c2.u) u|``. Every angle is
    a ratio of these, so no vector needs norming: ``-R12 / R22 = -w_y / w_z``,
    ``R02 = w_x / |w|`` and ``-R01 / R00 = (c1 x w)_x / (x1 |w|)`` (``c1 x (c1 x c2) =
    c1 (c1.c2) - c2 |c1|^2``; both sides of each ratio carry the same positive factor). The
    same maths as the reference in 13 whole-array operations instead of about 30, and no
    division by a norm. ``|w_x| <= |w|`` holds in floating point too (``sqrt(fl(x^2)) = |x|``
    and the sum of squares is at least ``fl(w_x^2)``), so ``asin`` needs no clamp. The
    components are multiplied in pairs, so columns must stay within about 1e-75 and 1e75 in
    size (the network's are of order one).
    """
    work = np.empty((10, *cols.shape[1:]))
    # rows: w (0-2), -w_y (3), scratch (4-6), |w| (7), then atan2's x (w_z and x1 |w|, rows 2 and
    # 8) and y (-w_y and (c1 x w)_x, rows 3 and 9): both atan2 in one call on rows 6 apart
    w, q, s, neg_wy = work[0:3], work[4:7], work[7], work[3]
    sum_of_squares = functools.partial(np.add.reduce, axis=0, out=s, initial=_TINY)
    return [
        (np.multiply, (cols[1:4], cols[7:10], w)),  # y1 z2, z1 x2, x1 y2
        (np.multiply, (cols[2:5], cols[6:9], q)),  # z1 y2, x1 z2, y1 x2
        (np.subtract, (q[1], w[1], neg_wy)),
        (np.subtract, (w, q, w)),  # w = c1 x c2
        (np.multiply, (w, w, q)),
        (sum_of_squares, (q,)),
        (np.sqrt, (s, s)),  # |w|
        (np.divide, (w[0], s, q[0])),
        (np.arcsin, (q[0], angles[1])),  # b = asin(R02)
        (np.multiply, (cols[1:3], work[2:4], q[:2])),  # y1 w_z, -z1 w_y
        (np.add, (q[0], q[1], work[9])),  # (c1 x w)_x
        (np.multiply, (cols[0], s, work[8])),  # x1 |w|
        # a = atan2(-R12, R22), c = atan2(-R01, R00)
        (np.arctan2, (work[3::6], work[2::6], angles[0::2])),
    ]
