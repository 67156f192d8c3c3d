"""The GRU encoder-decoder that basic GRU, residual GRU and PVRED share (thesis 3.4).

One stack of GRU layers reads the history (encoder) and then, with the same weights, predicts one
frame per step from its own previous prediction (decoder), as the tied sequence-to-sequence model
of Martinez et al. (2017) that the thesis builds on. The subclasses differ in three switches:

=================== ============================== ========================= ====================
class               GRU input per step             output                    frame
=================== ============================== ========================= ====================
:class:`BasicGRU`   pose (129)                     the next pose             world
:class:`ResidualGRU` pose (129)                    pose + output (residual)  world
:class:`PVRED`      pose without base x, y (127)   pose + output (residual)  heading of the last
                    + velocity (129)                                         observed frame
=================== ============================== ========================= ====================

Poses are internal 129-vectors (:mod:`hrc_envs.predict.representation`); with a goal, the six
relative goal features (:mod:`hrc_envs.predict.goal`) are appended to every decoder input (zeros in
the encoder). Controls are added where :mod:`hrc_envs.predict.controls` says.

**Weights are stored fused** for speed: ``fused_weight[l]`` stacks the matrix that consumes layer
``l``'s new hidden state (the next layer's input weights, or the output layer for the top layer) on
top of layer ``l``'s recurrent weights, so evaluation needs one matrix-vector product per layer and
step (the recurrent product for the next step comes with it). Gate order and equations are those of
:class:`torch.nn.GRU` (``r, z, n``; ``n = tanh(W_in x + b_in + r * (W_hn h + b_hn))``,
``h' = (1 - z) * n + z * h``).

**Inference** (eval mode, nothing requiring grad): :meth:`RecurrentPredictor.rollout_6d` runs
:class:`_Kernel`, the same network on preallocated torch buffers with the weights laid out once
for ``mm`` (bias as an extra input row), controls and goals included; one history on the CPU
(float32 or float64) runs on its NumPy twin instead, :class:`~hrc_envs.predict.cpu_kernel.
NumpyKernel` (a torch operation costs about 3 us here, a NumPy ufunc well under 1 us), history
preparation and the float64 conversion back to MoGaze states included. Both agree with the
autograd path to float32 rounding, not bit for bit, and zero controls still reproduce the
uncontrolled rollout exactly. Environments step one history with :class:`InferenceStepper`
(:meth:`RecurrentPredictor.inference_stepper`, NumPy), the vector env all its sub-envs'
histories with :class:`BatchInferenceStepper` (:meth:`RecurrentPredictor.
batch_inference_stepper`, torch). With autograd, :meth:`rollout_6d` and :meth:`step` share one
code path and agree bit for bit.

**Dropout** (training mode only) follows Keras' ``GRU(dropout, recurrent_dropout)`` which the
thesis's 0.2/0.2 refer to: one mask per sequence on every layer's input and one on the hidden state
fed to the recurrent weights (not on the state carried forward). Masks are drawn in :meth:`encode`
from the ``generator`` argument, so training is reproducible without touching the global RNG.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any, ClassVar, NamedTuple

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor, nn

from hrc_envs.errors import InvalidInputError
from hrc_envs.kinematics.human import JOINT_NAMES, STATE_DIM
from hrc_envs.predict.base import GOAL_DIM, MotionPredictor, _finite_array
from hrc_envs.predict.config import PredictorConfig
from hrc_envs.predict.controls import PLACEMENTS, ControlPlacement
from hrc_envs.predict.cpu_kernel import (
    Frame,
    NumpyKernel,
    NumpyWeights,
    prepare_history,
    relative_goal_features_into,
    rotation_6d_to_euler_into,
    world_poses,
)
from hrc_envs.predict.goal import goal_to_frame, relative_goal_features
from hrc_envs.predict.representation import (
    POSE6D_DIM,
    HeadingFrame,
    from_heading_frame,
    heading_frame,
    pose6d_to_state,
    state_to_pose6d,
    to_heading_frame,
)

__all__ = [
    "BatchInferenceStepper",
    "DropoutMasks",
    "InferenceStepper",
    "RecurrentPredictor",
    "RecurrentState",
    "rotation_6d_to_euler_numpy",
]


class DropoutMasks(NamedTuple):
    """Per-sequence dropout masks (already scaled by ``1 / (1 - p)``); None where p = 0.

    Attributes:
        inputs: per layer, ``[B, input size of the layer]``.
        recurrent: per layer, ``[B, hidden]``.
    """

    inputs: tuple[Tensor | None, ...]
    recurrent: tuple[Tensor | None, ...]


class RecurrentState(NamedTuple):
    """State of a recurrent predictor between steps (treat as opaque).

    Attributes:
        hidden: per layer ``[B, hidden]`` GRU states.
        gates: per layer ``[B, 3 hidden]`` recurrent pre-activations for the next step (evaluation
            mode), or None (training mode recomputes them with the dropout masks).
        frame: ``[B, 129]`` the next decoder input frame (internal pose, model frame).
        velocity: ``[B, 129]`` the next velocity input (PVRED), else None.
        controls: ``[B, D]`` the previous control, padded (finite-difference placements), or None
            for zeros.
        heading: the model frame (PVRED), else None.
        masks: dropout masks in training mode, else None.
    """

    hidden: tuple[Tensor, ...]
    gates: tuple[Tensor, ...] | None
    frame: Tensor
    velocity: Tensor | None
    controls: Tensor | None
    heading: HeadingFrame | None
    masks: DropoutMasks | None


class _Weights(NamedTuple):
    """Views of the fused parameters, taken once per call."""

    w_ih: tuple[Tensor, ...]
    b_ih: tuple[Tensor, ...]
    w_hh: tuple[Tensor, ...]
    b_hh: tuple[Tensor, ...]
    fused_w: tuple[Tensor, ...]
    fused_b: tuple[Tensor, ...]
    w_out: Tensor
    b_out: Tensor


def _gru(gi: Tensor, gh: Tensor, h: Tensor, hidden: int) -> Tensor:
    """One GRU update from input and recurrent pre-activations ``[B, 3H]`` (torch.nn.GRU maths)."""
    # split, not slicing: under autograd one SplitBackward per tensor instead of one
    # SliceBackward (a full-size zero gradient and a copy) per slice; same views, same values
    sizes = (2 * hidden, hidden)
    gi_rz, gi_n = gi.split(sizes, -1)
    gh_rz, gh_n = gh.split(sizes, -1)
    r, z = torch.sigmoid(gi_rz + gh_rz).split(hidden, -1)
    n = torch.tanh(torch.addcmul(gi_n, r, gh_n))
    return torch.lerp(n, h, z)


_POOL_SIZE = 4
"""Idle inference kernels kept per model (one per recent batch size, dtype and device)."""


class _KernelWeights(NamedTuple):
    """Weights of :class:`_Kernel`, transposed to ``[in, out]`` (contiguous) with the bias as an
    extra input row (the kernel's inputs end or start with a constant 1): one ``mm`` per product.

    Attributes:
        encoder: ``(W_ih, b_ih)`` of the first layer as stored (the encoder's one GEMM).
        decoder_in: ``[K, 3H]`` the first layer's input weights for a decoder row's input slice
            (see :class:`_Kernel`; zero rows for the base x, y that PVRED does not see).
        fused: per layer ``[H + 1, R_l + 3H]`` the fused weights with the bias row last.
        recurrent_top: ``[H + 1, 3H]`` the top layer's recurrent weights (encoder steps).
        b_hh: per layer ``[3H]`` recurrent biases (the gates of a zero state).
    """

    encoder: tuple[Tensor, Tensor]
    decoder_in: Tensor
    fused: tuple[Tensor, ...]
    recurrent_top: Tensor
    b_hh: tuple[Tensor, ...]

    @staticmethod
    def build(model: RecurrentPredictor) -> _KernelWeights:
        w = model._weights()
        pose, goal = POSE6D_DIM, GOAL_DIM if model.config.goal else 0
        w_in, b_in = w.w_ih[0], w.b_ih[0]
        # a decoder row's input slice: [goal (6)?, 1, x (129), d (129, PVRED only)]
        rows = [w_in[:, pose - 2 + pose :].t()] if goal else []
        rows.append(b_in[None])
        if model.velocity_input:
            rows += [w_in.new_zeros(2, w_in.shape[0]), w_in[:, : pose - 2 + pose].t()]
        else:
            rows.append(w_in[:, :pose].t())
        fused = tuple(
            torch.cat((fw.t(), fb[None]), 0).contiguous()
            for fw, fb in zip(w.fused_w, w.fused_b, strict=True)
        )
        top = torch.cat((w.w_hh[-1].t(), w.b_hh[-1][None]), 0).contiguous()
        return _KernelWeights(
            (w_in.detach(), b_in.detach()),
            torch.cat(rows, 0).contiguous(),
            fused,
            top,
            tuple(b.detach() for b in w.b_hh),
        )


class _Kernel:
    """The inference-only GRU encoder-decoder on preallocated buffers (no autograd).

    The decoder alternates between two rows ``[B, W]`` laid out as ``[goal features (6, goal
    models only), 1, x (129), d (129), gates (3H)]``: ``x`` the frame, ``d`` the network output
    that led to it (PVRED's velocity input), ``gates`` the top layer's recurrent pre-activations
    for the next step. A row's ``[goal, 1, x, d]`` slice is the next step's GRU input as it lies
    (weights reordered to match, the base x, y given zero weights, the constant 1 multiplying the
    bias row), and the top layer's fused product writes ``d`` and the gates straight into the
    other row. Per decoder step and layer: two ``mm`` and six element-wise operations. Every view
    is made once here (a view made from Python costs about as much as a small operation).

    Build it outside inference mode (``torch.inference_mode(False)``, no grad): its buffers are
    then normal tensors that the in-place steps may update in any mode; none requires grad, so no
    graph is recorded either way.

    Args:
        model: the predictor (eval mode, inference).
        inputs: ``[B, T, D]`` encoder inputs (:meth:`RecurrentPredictor._prepare`).
        frame: ``[B, 129]`` the first decoder frame; velocity: ``[B, 129]`` its velocity (PVRED).
    """

    def __init__(
        self, model: RecurrentPredictor, batch: int, dtype: torch.dtype, device: torch.device
    ) -> None:
        cfg = model.config
        self.weights = model._kernel_weights()
        size, layers, pose = cfg.hidden, cfg.layers, POSE6D_DIM
        two, three = 2 * size, 3 * size
        self.size, self.layers, self.residual = size, layers, model.residual
        self.key = (batch, dtype, device)
        opts = {"dtype": dtype, "device": device}
        pre = (GOAL_DIM if cfg.goal else 0) + 1
        base = pre + pose
        gates = base + pose
        rows = torch.empty(2, batch, gates + three, **opts)
        rows[:, :, : pre - 1].zero_()
        rows[:, :, pre - 1].fill_(1.0)
        self.k = 0
        self.goal = rows[:, :, : pre - 1].unbind(0)
        self.x = rows[:, :, pre:base].unbind(0)
        self.d = rows[:, :, base:gates].unbind(0)
        self.dg = rows[:, :, base:].unbind(0)  # [d | gates]: the top layer's mm output
        self.gates = rows[:, :, gates:].unbind(0)
        self.feat = rows[:, :, : gates if model.velocity_input else base].unbind(0)
        self.top_gh = tuple(
            zip(
                rows[:, :, gates : gates + two].unbind(0),
                rows[:, :, gates + two :].unbind(0),
                strict=True,
            )
        )
        # hidden states with a constant 1 appended (the bias row of the fused weights)
        h_aug = torch.ones(layers, batch, size + 1, **opts)
        h_aug[:, :, :size].zero_()
        self.h_aug = h_aug.unbind(0)
        self.h = h_aug[:, :, :size].unbind(0)
        rz = torch.empty(layers, batch, two, **opts)
        self.rz = tuple(
            zip(rz.unbind(0), rz[:, :, :size].unbind(0), rz[:, :, size:].unbind(0), strict=True)
        )
        self.n = torch.empty(layers, batch, size, **opts).unbind(0)
        self.gi0 = torch.empty(batch, three, **opts)
        self.gi0_parts = (self.gi0[:, :two], self.gi0[:, two:])
        # lower layers: [next layer's input gates | own recurrent gates]
        low = torch.empty(max(layers - 1, 1), batch, 2 * three, **opts)
        self.low = low.unbind(0)
        self.low_gi = tuple(
            zip(low[:, :, :two].unbind(0), low[:, :, two:three].unbind(0), strict=True)
        )
        self.low_gh = tuple(
            zip(
                low[:, :, three : three + two].unbind(0),
                low[:, :, three + two :].unbind(0),
                strict=True,
            )
        )
        self._h_all = h_aug[:, :, :size]
        self._low_gh_all = low[:, :, three:]
        self._top_out = rows[0, :, gates:]
        self._goal_all = rows[:, :, : pre - 1]
        # The products: for one history on the CPU NumPy's BLAS call (OpenBLAS) on views of the
        # same memory, which is about a third faster than torch.mm for these GEMVs (measured
        # by benchmarks/predictor.py); torch.mm otherwise. Both take ``out=``.
        use_np = device.type == "cpu" and batch == 1 and dtype in (torch.float32, torch.float64)
        conv: Callable[[Tensor], Any] = Tensor.numpy if use_np else (lambda t: t)
        self.mm: Callable[..., Any] = np.dot if use_np else torch.mm
        w = self.weights
        self.mm_feat = tuple(conv(t) for t in self.feat)
        self.mm_gi0 = conv(self.gi0)
        self.mm_dec_w = conv(w.decoder_in)
        self.mm_fused_w = tuple(conv(t) for t in w.fused)
        self.mm_rec_w = conv(w.recurrent_top)
        self.mm_h = tuple(conv(t) for t in self.h_aug)
        self.mm_low = tuple(conv(t) for t in self.low)
        self.mm_dg = tuple(conv(t) for t in self.dg)
        self.mm_top_out = conv(self._top_out)

    def start(self, inputs: Tensor, frame: Tensor, velocity: Tensor | None) -> _Kernel:
        """Run the encoder over ``inputs [B, T, D]`` from a zero state; the first decoder frame
        is ``frame [B, 129]`` with ``velocity [B, 129]`` (PVRED). Returns self."""
        weights, three, top = self.weights, 3 * self.size, self.layers - 1
        self.k = 0
        self._h_all.zero_()
        self._goal_all.zero_()
        if top:
            self._low_gh_all.copy_(torch.stack(tuple(b for b in weights.b_hh[:-1]))[:, None])
        top_out = self._top_out
        top_out.copy_(weights.b_hh[-1])
        if inputs.shape[1]:
            two = 2 * self.size
            w_in, b_in = weights.encoder
            gi_all = F.linear(inputs, w_in, b_in)
            enc = zip(gi_all[..., :two].unbind(1), gi_all[..., two:three].unbind(1), strict=True)
            cell, mm, low_gi = self._cell, self.mm, self.low_gi
            fused, h_aug, low = self.mm_fused_w, self.mm_h, self.mm_low
            top_w, out = self.mm_rec_w, self.mm_top_out
            for gi in enc:
                for layer in range(top):
                    cell(layer, gi, 0)
                    mm(h_aug[layer], fused[layer], out=low[layer])
                    gi = low_gi[layer]
                cell(top, gi, 0)
                mm(h_aug[top], top_w, out=out)
        self.x[0].copy_(frame)
        if velocity is not None:
            self.d[0].copy_(velocity)
        return self

    def _cell(self, layer: int, gi: tuple[Tensor, Tensor], k: int) -> None:
        """GRU update of ``layer`` from input gates ``gi`` (``[B, 2H]`` for r, z and ``[B, H]``
        for n); the recurrent ones are row ``k``'s (top layer) or the layer's own."""
        gh_rz, gh_n = self.top_gh[k] if layer == self.layers - 1 else self.low_gh[layer]
        rz, r, z = self.rz[layer]
        n, h = self.n[layer], self.h[layer]
        torch.add(gi[0], gh_rz, out=rz).sigmoid_()
        torch.addcmul(gi[1], r, gh_n, out=n).tanh_()
        torch.lerp(n, h, z, out=h)

    @property
    def frame(self) -> Tensor:
        """The current frame ``[B, 129]`` (model frame; a view, overwritten by the next step)."""
        return self.x[self.k]

    @property
    def velocity(self) -> Tensor:
        """The current velocity input ``[B, 129]`` (PVRED; a view)."""
        return self.d[self.k]

    @property
    def goal_features(self) -> Tensor:
        """Where the next step reads its goal features ``[B, 6]`` (goal models)."""
        return self.goal[self.k]

    def step(self, hidden_u: Tensor | None = None, output_u: Tensor | None = None) -> Tensor:
        """One decoder step; returns the new frame (see :attr:`frame`).

        Controls (:mod:`hrc_envs.predict.controls`) on the pose and velocity inputs are added to
        :attr:`frame` and :attr:`velocity` before the call; ``hidden_u [B, H]`` is added to the
        top layer's state (and its recurrent product to the gates), ``output_u [B, 129]`` to the
        output, as :meth:`RecurrentPredictor._advance` does.
        """
        top, k, mm, fused = self.layers - 1, self.k, self.mm, self.mm_fused_w
        nxt = 1 - k
        mm(self.mm_feat[k], self.mm_dec_w, out=self.mm_gi0)
        gi = self.gi0_parts
        for layer in range(top):
            self._cell(layer, gi, k)
            mm(self.mm_h[layer], fused[layer], out=self.mm_low[layer])
            gi = self.low_gi[layer]
        if hidden_u is not None:
            self.h[top].add_(hidden_u)
            self.gates[k].add_(torch.mm(hidden_u, self.weights.recurrent_top[: self.size]))
        self._cell(top, gi, k)
        mm(self.mm_h[top], fused[top], out=self.mm_dg[nxt])
        if output_u is not None:
            self.d[nxt].add_(output_u)
        x = self.x[nxt]
        if self.residual:
            torch.add(self.x[k], self.d[nxt], out=x)
        else:
            x.copy_(self.d[nxt])
        self.k = nxt
        return x


class InferenceStepper:
    """Step-by-step prediction of one history for environments: no autograd, preallocated.

    Made by :meth:`RecurrentPredictor.inference_stepper`. Equal to :meth:`~RecurrentPredictor.
    encode` followed by :meth:`~RecurrentPredictor.step` with the same goals, to float rounding
    (tested to 1e-6): the GRU runs on :class:`~hrc_envs.predict.cpu_kernel.NumpyKernel` (NumPy,
    one history), the goal features and the conversion back to a MoGaze state are computed in
    float64 from the network's frame, which is where the last bits differ (the network itself
    only ever sees its own state, in the model's dtype).
    """

    def __init__(self, model: RecurrentPredictor, history: Tensor) -> None:
        if history.dim() != 3 or history.shape[0] != 1:
            raise InvalidInputError(
                f"an inference stepper takes one history [1, k, 66], got {list(history.shape)}"
            )
        if history.device.type != "cpu" or history.dtype not in _NUMPY_DTYPES:
            raise InvalidInputError(
                "an inference stepper runs float32 or float64 models on the CPU; got a "
                f"{history.dtype} history on {history.device} (model.float() / .cpu(), or "
                "encode() and step())"
            )
        self.takes_goal = model.takes_goal
        self._kernel = kernel = model._numpy_kernel(history.dtype)
        inputs, frame, velocity, self._frame = model._prepare_one(history)
        kernel.start(inputs, frame, velocity)
        self._x = kernel.x
        self._g = kernel.goal
        self._state = np.empty(STATE_DIM)
        self._d6 = np.empty((6, 1, len(JOINT_NAMES)))
        # [3, 1, J] view of the state's Euler angles
        self._angles = self._state[3:].reshape(1, -1, 3).transpose(2, 0, 1)
        assert np.shares_memory(self._angles, self._state)

    def step(self, goal: np.ndarray | None = None) -> np.ndarray:
        """The next state ``[66]`` (float64, m and rad; a buffer overwritten by the next call);
        ``goal [6]`` world-frame palm and base targets (m) for goal-conditioned models."""
        kernel = self._kernel
        if self.takes_goal:
            if goal is None:
                raise InvalidInputError("a goal-conditioned predictor needs a goal [6] every step")
            g = np.asarray(goal, dtype=np.float64)
            if g.shape != (GOAL_DIM,) or not np.isfinite(g).all():
                raise InvalidInputError(f"goal must be a finite [{GOAL_DIM}] array, got {goal!r}")
            k = kernel.k
            relative_goal_features_into(g, self._x[k], self._frame, self._g[k])
        elif goal is not None:
            raise InvalidInputError("this predictor takes no goal; pass goal=None")
        kernel.step()
        return self._to_state(self._x[kernel.k])

    def _to_state(self, x: np.ndarray) -> np.ndarray:
        """A model-frame internal pose ``[129]`` to the world MoGaze state (float64)."""
        ox, oy, cos, sin = self._frame
        out, d6 = self._state, self._d6
        # base position and the base rotation's two columns, back to the world frame
        px, py, pz, ax, ay, az, bx, by, bz = x[:9].tolist()
        out[:3] = (cos * px - sin * py + ox, sin * px + cos * py + oy, pz)
        d6[:, 0] = x[3:].reshape(-1, 6).T
        d6[:, 0, 0] = (
            cos * ax - sin * ay,
            sin * ax + cos * ay,
            az,
            cos * bx - sin * by,
            sin * bx + cos * by,
            bz,
        )
        rotation_6d_to_euler_into(d6, self._angles)
        return out


class BatchInferenceStepper:
    """:class:`InferenceStepper` over ``B`` histories at once (the native vector env's humans).

    Made by :meth:`RecurrentPredictor.batch_inference_stepper`. Every :meth:`step` advances all
    ``B`` rows with one :class:`_Kernel` step (two matrix products per layer for the whole
    batch); :meth:`reset_rows` re-encodes some rows from new histories (a sub-env that starts a
    new episode) and leaves the others as they are. Each row equals :meth:`~RecurrentPredictor.
    encode` of its history followed by :meth:`~RecurrentPredictor.step` with its goals, to
    float32 rounding (a product over B rows may sum in another order than over one), also after
    a row reset. Buffers are preallocated; the goal features and the conversion back to MoGaze
    states run in float64 NumPy for all rows together, as :class:`InferenceStepper` does for one.

    Args:
        model: the predictor (eval mode).
        histories: ``[B, k, 66]`` observed states, one history per row.
    """

    def __init__(self, model: RecurrentPredictor, histories: Tensor) -> None:
        if model.training:
            raise InvalidInputError("an inference stepper needs the model in eval mode")
        histories = model._check_history(histories)
        if histories.device.type != "cpu":
            raise InvalidInputError(
                f"an inference stepper runs on the CPU; got histories on {histories.device}"
            )
        self.model = model
        self.batch = batch = int(histories.shape[0])
        self.takes_goal = model.takes_goal
        self._velocity_input = model.velocity_input
        with torch.inference_mode(False), torch.no_grad():  # see _Kernel
            inputs, frame, velocity, heading = model._prepare(histories.detach())
            kernel = _Kernel(model, batch, frame.dtype, frame.device)
            self._kernel = kernel.start(inputs, frame, velocity)
        self._dtype = frame.dtype
        # heading frames per row (float64): origin x, y and the heading's cos, sin
        self._heading = np.zeros((4, batch))
        self._heading[2] = 1.0
        if heading is not None:
            self._heading[:] = np.stack([t.double().numpy() for t in heading])
        self._x = [x.numpy() for x in kernel.x]
        self._g = [g.numpy() for g in kernel.goal]
        self._pose = np.empty((batch, POSE6D_DIM))
        self._states = np.empty((batch, STATE_DIM))
        joints = (STATE_DIM - 3) // 3
        # [6, B, J] and [3, B, J] views: the 6-D rotations in, the Euler angles out
        self._d6 = self._pose[:, 3:].reshape(batch, joints, 6).transpose(2, 0, 1)
        self._angles = self._states[:, 3:].reshape(batch, joints, 3).transpose(2, 0, 1)
        assert np.shares_memory(self._angles, self._states)
        assert np.shares_memory(self._d6, self._pose)

    def reset_rows(self, mask: Any, histories: Tensor) -> None:
        """Re-encode the rows where ``mask [B]`` (bool) is True from ``histories [m, k, 66]`` (one
        per True entry, in row order); the other rows keep their state."""
        rows = np.asarray(mask)
        if rows.shape != (self.batch,) or rows.dtype != np.bool_:
            raise InvalidInputError(
                f"reset_rows: mask must be a bool array of shape ({self.batch},), got "
                f"{np.shape(mask)} {getattr(rows, 'dtype', type(mask).__name__)}"
            )
        count = int(rows.sum())
        if count == 0:
            return
        model = self.model
        histories = model._check_history(histories)
        if histories.shape[0] != count:
            raise InvalidInputError(
                f"reset_rows: {count} row(s) selected but {histories.shape[0]} histories given "
                "(one [k, 66] history per True entry of the mask)"
            )
        index = torch.from_numpy(np.flatnonzero(rows))
        big = self._kernel
        with torch.inference_mode(False), torch.no_grad():
            inputs, frame, velocity, heading = model._prepare(histories.detach().to(self._dtype))
            small = model._kernel(frame)
            try:
                small.start(inputs, frame, velocity)
                k, three = big.k, 3 * big.size
                for layer in range(big.layers):
                    big.h[layer][index] = small.h[layer]
                    if layer < big.layers - 1:  # lower layers: their recurrent gates
                        big.low[layer][index, three:] = small.low[layer][:, three:]
                big.gates[k][index] = small.gates[0]
                big.x[k][index] = small.x[0]
                big.d[k][index] = small.d[0]
                big.goal[k][index] = 0.0
            finally:
                pool = model._kernels
                pool[small.key] = small
                while len(pool) > _POOL_SIZE:
                    pool.pop(next(iter(pool)))
        if heading is not None:
            self._heading[:, rows] = np.stack([t.double().numpy() for t in heading])

    def step(self, goals: np.ndarray | None = None) -> np.ndarray:
        """The next states ``[B, 66]`` (float64, m and rad; a buffer overwritten by the next
        call); ``goals [B, 6]`` world-frame palm and base targets (m) for goal-conditioned
        models, one row per history."""
        kernel = self._kernel
        if self.takes_goal:
            if goals is None:
                raise InvalidInputError(
                    f"a goal-conditioned predictor needs goals [{self.batch}, {GOAL_DIM}] every step"
                )
            g = np.asarray(goals, dtype=np.float64)
            if g.shape != (self.batch, GOAL_DIM) or not np.isfinite(g).all():
                raise InvalidInputError(
                    f"goals must be a finite [{self.batch}, {GOAL_DIM}] array (one goal per "
                    f"row), got shape {g.shape}"
                )
            self._goal_features(g, self._x[kernel.k], self._g[kernel.k])
        elif goals is not None:
            raise InvalidInputError("this predictor takes no goal; pass goals=None")
        kernel.step()
        return self._to_states(self._x[kernel.k])

    def _goal_features(self, goal: np.ndarray, x: np.ndarray, feats: np.ndarray) -> None:
        """:func:`~hrc_envs.predict.goal.relative_goal_features` of every row's goal."""
        ox, oy, cos, sin = (t[:, None] for t in self._heading)
        wx, wy = goal[:, 0::3] - ox, goal[:, 1::3] - oy  # palm, base targets: [B, 2]
        gx, gy = cos * wx + sin * wy, cos * wy - sin * wx  # world -> model frame
        pose = x[:, :5].astype(np.float64)
        ax, ay = pose[:, 3:4], pose[:, 4:5]
        inv = 1.0 / np.sqrt(ax * ax + ay * ay + 1e-12)
        c, s = ax * inv, ay * inv
        dx, dy = gx - pose[:, 0:1], gy - pose[:, 1:2]
        feats[:, 0::3] = c * dx + s * dy
        feats[:, 1::3] = c * dy - s * dx
        feats[:, 2::3] = goal[:, 2::3] - pose[:, 2:3]

    def _to_states(self, x: np.ndarray) -> np.ndarray:
        """Model-frame internal poses ``[B, 129]`` to world MoGaze states (float64)."""
        ox, oy, cos, sin = self._heading
        v, out = self._pose, self._states
        np.copyto(v, x)
        px, py = v[:, 0].copy(), v[:, 1]
        out[:, 0] = cos * px - sin * py + ox
        out[:, 1] = sin * px + cos * py + oy
        out[:, 2] = v[:, 2]
        for col in (3, 6):  # the base rotation's two 6-D columns, back to the world frame
            cx, cy = v[:, col].copy(), v[:, col + 1]
            v[:, col] = cos * cx - sin * cy
            v[:, col + 1] = sin * cx + cos * cy
        rotation_6d_to_euler_into(self._d6, self._angles)
        return out


def rotation_6d_to_euler_numpy(d6: np.ndarray) -> np.ndarray:
    """``[N, 6]`` (not necessarily orthonormal) -> intrinsic XYZ Euler ``[N, 3]`` (rad), float64.

    The NumPy twin of :func:`hrc_envs.predict.representation.pose6d_to_state`'s conversion
    (Gram-Schmidt, then ``b = asin(R02)``, ``a = atan2(-R12, R22)``, ``c = atan2(-R01, R00)``).
    """
    d6 = np.ascontiguousarray(np.asarray(d6, dtype=np.float64).T)
    out = np.empty((d6.shape[1], 3))
    rotation_6d_to_euler_into(d6, out.T)
    return out


_NUMPY_DTYPES = (torch.float32, torch.float64)
_TORCH_DTYPE = {np.dtype(np.float32): torch.float32, np.dtype(np.float64): torch.float64}


def _states_numpy(kernel: NumpyKernel, poses: np.ndarray, frame: Frame) -> np.ndarray:
    """Model-frame poses ``[T, 129]`` to world MoGaze states, converted in float64 (in
    ``kernel``'s work buffers) and cast back to the poses' dtype."""
    return kernel.to_states(poses, frame, poses.dtype)


def _world_numpy(_kernel: NumpyKernel, poses: np.ndarray, frame: Frame) -> np.ndarray:
    """Model-frame poses ``[T, 129]`` to the world (:func:`from_heading_frame`): a new array of
    the same dtype."""
    return world_poses(poses, frame)


class RecurrentPredictor(MotionPredictor):
    """Shared implementation of the GRU predictors; use :class:`BasicGRU`, :class:`ResidualGRU`
    or :class:`PVRED` (or :func:`hrc_envs.predict.build_predictor`).

    Args:
        config: the model's :class:`PredictorConfig` (default: the class's architecture with
            default sizes).
        **overrides: fields of the config to change (``hidden=64``, ``layers=2``, ...).

    Parameters (``[rows, cols]``, H = hidden, D = GRU input size, P = 129):
        input_weight ``[3H, D]``, input_bias ``[3H]``: the first layer's input weights;
        fused_weight[l] ``[R_l + 3H, H]``, fused_bias[l]: rows ``:R_l`` consume layer l's output
        (next layer's input weights, R_l = 3H, or the output layer, R_l = P, for the top layer),
        rows ``R_l:`` are layer l's recurrent weights.
    """

    archs: ClassVar[tuple[str, ...]] = ()
    residual: ClassVar[bool] = True
    velocity_input: ClassVar[bool] = False
    heading_relative: ClassVar[bool] = False

    def __init__(self, config: PredictorConfig | None = None, **overrides: Any) -> None:
        name = type(self).__name__
        if config is None:
            config = PredictorConfig(arch=self.archs[0], **overrides)
        elif overrides:
            config = replace(config, **overrides)
        if config.arch not in self.archs:
            raise InvalidInputError(
                f"{name} implements arch {' / '.join(map(repr, self.archs))}, got {config.arch!r}"
            )
        super().__init__(config)
        self.min_history = 2 if self.velocity_input else 1
        self._placement = self._check_placement(config)
        hidden, pose = config.hidden, POSE6D_DIM
        self._natural_controls = hidden if self._placement.target == "hidden" else pose
        self._controls = config.controls_dim or self._natural_controls
        if self._controls > self._natural_controls:
            raise InvalidInputError(
                f"controls_dim={self._controls} is larger than the {self._placement.target} size "
                f"{self._natural_controls} that placement {config.controls!r} adds to"
            )
        self.input_dim = (pose - 2 + pose if self.velocity_input else pose) + (
            GOAL_DIM if config.goal else 0
        )
        three = 3 * hidden
        rows = [three] * (config.layers - 1) + [pose]
        self._rows = tuple(rows)
        self.input_weight = nn.Parameter(torch.empty(three, self.input_dim))
        self.input_bias = nn.Parameter(torch.empty(three))
        self.fused_weight = nn.ParameterList(
            [nn.Parameter(torch.empty(r + three, hidden)) for r in rows]
        )
        self.fused_bias = nn.ParameterList([nn.Parameter(torch.empty(r + three)) for r in rows])
        self.reset_parameters()

    def _check_placement(self, config: PredictorConfig) -> ControlPlacement:
        assert config.controls is not None  # resolved by PredictorConfig for recurrent archs
        placement = PLACEMENTS[config.controls]
        if placement.velocity is not None and not self.velocity_input:
            valid = [n for n, p in PLACEMENTS.items() if p.velocity is None]
            raise InvalidInputError(
                f"control placement {config.controls!r} adds to the velocity input, which only "
                f"PVRED has; valid for {config.arch!r}: {', '.join(valid)}"
            )
        return placement

    def reset_parameters(self) -> None:
        """Initialise as :class:`torch.nn.GRU` (U(-1/sqrt(H), 1/sqrt(H))); a residual model's output
        layer starts ``output_scale`` times smaller with zero bias (near zero velocity)."""
        bound = 1.0 / math.sqrt(self.config.hidden)
        with torch.no_grad():
            for p in self.parameters():
                p.uniform_(-bound, bound)
            if self.residual:
                out = POSE6D_DIM
                self.fused_weight[-1][:out].mul_(self.config.output_scale)
                self.fused_bias[-1][:out].zero_()

    # ------------------------------------------------------------------ properties

    @property
    def controls_dim(self) -> int:
        """Size C of one control vector (``config.controls_dim`` or the placement's natural size)."""
        return self._controls

    @property
    def placement(self) -> ControlPlacement:
        """The control placement in use."""
        return self._placement

    def with_controls(self, placement: str, controls_dim: int | None = None) -> RecurrentPredictor:
        """The same trained network with controls at another placement (weights shared, not copied).

        The thesis trains without controls and chooses where to add them afterwards (Table 4.5).
        """
        config = replace(self.config, controls=placement, controls_dim=controls_dim)
        other = copy.copy(self)  # shares the parameter dictionaries
        other.config = config
        other._placement = other._check_placement(config)
        other._natural_controls = (
            config.hidden if other._placement.target == "hidden" else POSE6D_DIM
        )
        other._controls = controls_dim or other._natural_controls
        if other._controls > other._natural_controls:
            raise InvalidInputError(
                f"controls_dim={other._controls} is larger than the {other._placement.target} size "
                f"{other._natural_controls} that placement {placement!r} adds to"
            )
        return other

    # ------------------------------------------------------------------ internals

    def _weights(self) -> _Weights:
        three = 3 * self.config.hidden
        fw, fb = tuple(self.fused_weight), tuple(self.fused_bias)
        rows = self._rows
        return _Weights(
            w_ih=(self.input_weight, *tuple(w[:three] for w in fw[:-1])),
            b_ih=(self.input_bias, *tuple(b[:three] for b in fb[:-1])),
            w_hh=tuple(w[r:] for w, r in zip(fw, rows, strict=True)),
            b_hh=tuple(b[r:] for b, r in zip(fb, rows, strict=True)),
            fused_w=fw,
            fused_b=fb,
            w_out=fw[-1][: rows[-1]],
            b_out=fb[-1][: rows[-1]],
        )

    def _sample_masks(
        self, batch: int, like: Tensor, generator: torch.Generator | None
    ) -> DropoutMasks:
        cfg = self.config
        device = generator.device if generator is not None else like.device

        def mask(size: int, p: float) -> Tensor | None:
            if p <= 0:
                return None
            m = torch.empty(batch, size, dtype=like.dtype, device=device)
            m.bernoulli_(1.0 - p, generator=generator).div_(1.0 - p)
            return m.to(like.device)

        sizes = [self.input_dim] + [cfg.hidden] * (cfg.layers - 1)
        return DropoutMasks(
            tuple(mask(s, cfg.dropout) for s in sizes),
            tuple(mask(cfg.hidden, cfg.recurrent_dropout) for _ in range(cfg.layers)),
        )

    def _run_encoder(
        self, inputs: Tensor, masks: DropoutMasks | None, w: _Weights
    ) -> tuple[tuple[Tensor, ...], tuple[Tensor, ...] | None]:
        batch, steps = inputs.shape[:2]
        hidden, layers = self.config.hidden, self.config.layers
        three = 3 * hidden
        h = [inputs.new_zeros(batch, hidden) for _ in range(layers)]
        if masks is None:
            gates = [b.expand(batch, three) for b in w.b_hh]  # W_hh 0 + b_hh
            gi_all = F.linear(inputs, w.w_ih[0], w.b_ih[0]) if steps else inputs
            for t in range(steps):
                gi = gi_all[:, t]
                for layer in range(layers):
                    h[layer] = _gru(gi, gates[layer], h[layer], hidden)
                    if layer < layers - 1:
                        o = F.linear(h[layer], w.fused_w[layer], w.fused_b[layer])
                        gi, gates[layer] = o.split(three, 1)
                    else:
                        gates[layer] = F.linear(h[layer], w.w_hh[layer], w.b_hh[layer])
            return tuple(h), tuple(gates)
        m_in, m_rec = masks
        x = inputs if m_in[0] is None else inputs * m_in[0].unsqueeze(1)
        gi_all = F.linear(x, w.w_ih[0], w.b_ih[0]) if steps else x
        for t in range(steps):
            gi = gi_all[:, t]
            for layer in range(layers):
                hr = h[layer] if m_rec[layer] is None else h[layer] * m_rec[layer]
                gh = F.linear(hr, w.w_hh[layer], w.b_hh[layer])
                h[layer] = _gru(gi, gh, h[layer], hidden)
                if layer < layers - 1:
                    nxt = m_in[layer + 1]
                    inp = h[layer] if nxt is None else h[layer] * nxt
                    gi = F.linear(inp, w.w_ih[layer + 1], w.b_ih[layer + 1])
        return tuple(h), None

    def _advance(
        self,
        w: _Weights,
        hidden: tuple[Tensor, ...],
        gates: tuple[Tensor, ...] | None,
        x: Tensor,
        v: Tensor | None,
        masks: DropoutMasks | None,
        u: Tensor | None,
        du: Tensor | None,
        goal: Tensor | None,
    ) -> tuple[tuple[Tensor, ...], tuple[Tensor, ...] | None, Tensor, Tensor]:
        """One decoder step: returns (hidden, gates, next frame, next velocity input)."""
        pl = self._placement
        a, b = x, v
        hidden_u = out_u = None
        if u is not None:
            if pl.pose is not None:
                a = a + (u if pl.pose == "u" else du)
            if pl.velocity is not None:
                b = b + (u if pl.velocity == "u" else du)  # type: ignore[operator]
            if pl.hidden is not None:
                hidden_u = (u if pl.hidden == "u" else du).clone()  # fresh GEMM input
            if pl.output is not None:
                out_u = u if pl.output == "u" else du
        if self.velocity_input:
            parts = [a.split((2, POSE6D_DIM - 2), 1)[1], b]  # split: see _gru
        else:
            parts = [a]
        if goal is not None:
            parts.append(relative_goal_features(a, goal))
        # Every GEMM input is a freshly allocated tensor (the frame always is, see below): CPU
        # GEMM rounding depends on the input's strides and alignment, and a step must round the
        # same whether or not controls were added before it.
        feat = parts[0] if len(parts) == 1 else torch.cat(parts, dim=-1)
        size = self.config.hidden
        top = self.config.layers - 1
        new_h: list[Tensor] = []
        if masks is None:
            assert gates is not None
            new_g: list[Tensor] | None = []
            gi = F.linear(feat, w.w_ih[0], w.b_ih[0])
            for layer in range(top + 1):
                h, gh = hidden[layer], gates[layer]
                if layer == top and hidden_u is not None:
                    h = h + hidden_u
                    gh = gh + F.linear(hidden_u, w.w_hh[layer])
                h = _gru(gi, gh, h, size)
                o = F.linear(h, w.fused_w[layer], w.fused_b[layer])
                gi, g_next = o.split((self._rows[layer], 3 * size), 1)
                new_g.append(g_next)  # type: ignore[union-attr]
                new_h.append(h)
            d = gi
        else:
            new_g = None
            m_in, m_rec = masks
            gi = F.linear(feat if m_in[0] is None else feat * m_in[0], w.w_ih[0], w.b_ih[0])
            for layer in range(top + 1):
                h = hidden[layer]
                if layer == top and hidden_u is not None:
                    h = h + hidden_u
                hr = h if m_rec[layer] is None else h * m_rec[layer]
                h = _gru(gi, F.linear(hr, w.w_hh[layer], w.b_hh[layer]), h, size)
                new_h.append(h)
                if layer < top:
                    nxt = m_in[layer + 1]
                    gi = F.linear(
                        h if nxt is None else h * nxt, w.w_ih[layer + 1], w.b_ih[layer + 1]
                    )
            d = F.linear(new_h[-1], w.w_out, w.b_out)
        if out_u is not None:
            d = d + out_u
        nxt_frame = a + d if self.residual else d.clone()  # fresh, not a view of the GEMM output
        return tuple(new_h), None if new_g is None else tuple(new_g), nxt_frame, d

    def _pad(self, u: Tensor) -> Tensor:
        extra = self._natural_controls - self._controls
        return F.pad(u, (0, extra)) if extra else u

    # ------------------------------------------------------------------ public interface

    def _prepare(
        self, history: Tensor
    ) -> tuple[Tensor, Tensor, Tensor | None, HeadingFrame | None]:
        """Encoder inputs ``[B, T, D]``, first decoder frame and velocity, heading frame."""
        history = self._check_history(history)
        pose = state_to_pose6d(history)
        heading = None
        if self.heading_relative:
            heading = heading_frame(pose[:, -1])
            pose = to_heading_frame(pose, heading)
        if self.velocity_input:
            vel = pose[:, 1:] - pose[:, :-1]
            inputs = torch.cat((pose[:, 1:-1, 2:], vel[:, :-1]), dim=-1)
            velocity: Tensor | None = vel[:, -1]
        else:
            inputs = pose[:, :-1]
            velocity = None
        if self.config.goal:
            inputs = torch.cat((inputs, inputs.new_zeros(*inputs.shape[:2], GOAL_DIM)), dim=-1)
        frame = pose[:, -1].clone()  # fresh memory (see _advance)
        return inputs, frame, velocity, heading

    def encode(
        self, history: Tensor, *, generator: torch.Generator | None = None
    ) -> RecurrentState:
        """Run the encoder over ``history [B, k, 66]``; ``generator`` draws training dropout masks."""
        inputs, frame, velocity, heading = self._prepare(history)
        masks = self._sample_masks(frame.shape[0], frame, generator) if self.training else None
        hidden, gates = self._run_encoder(inputs, masks, self._weights())
        return RecurrentState(hidden, gates, frame, velocity, None, heading, masks)

    def _needs_autograd(self, *inputs: Any) -> bool:
        """Whether a rollout of these tensors (None and non-tensors ignored) records a graph."""
        if not torch.is_grad_enabled():
            return False
        if any(isinstance(t, Tensor) and t.requires_grad for t in inputs):
            return True
        return any(p.requires_grad for p in self._params())

    def _params(self) -> tuple[nn.Parameter, ...]:
        """The parameters in a fixed order, read without :meth:`nn.Module.parameters`' module
        traversal (which costs more than a decoder step on the inference paths)."""
        own, modules = self._parameters, self._modules
        return (
            own["input_weight"],  # type: ignore[return-value]
            own["input_bias"],
            *modules["fused_weight"]._parameters.values(),  # type: ignore[union-attr]
            *modules["fused_bias"]._parameters.values(),  # type: ignore[union-attr]
        )

    def _param_dtype(self) -> torch.dtype:
        return self._parameters["input_weight"].dtype  # type: ignore[union-attr]

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()  # pickling and deepcopy: without the inference caches
        for key in ("_kernel_cache", "_kernel_pool", "_numpy_cache", "_numpy_pool"):
            state.pop(key, None)
        return state

    def _kernel_weights(self) -> _KernelWeights:
        """The inference kernel's weight layout (cached until a parameter changes)."""
        params = self._params()
        first = params[0]
        key = (first.dtype, first.device, [(p.data_ptr(), p._version) for p in params])
        cached = self.__dict__.get("_kernel_cache")
        if cached is not None and cached[0] == key:
            return cached[1]
        with torch.inference_mode(False), torch.no_grad():  # normal tensors, usable anywhere
            weights = _KernelWeights.build(self)
        self.__dict__["_kernel_cache"] = (key, weights)
        return weights

    def _rollout_fast(
        self,
        inputs: Tensor,
        frame: Tensor,
        velocity: Tensor | None,
        horizon: int,
        controls: Tensor | None = None,
        goal: Tensor | None = None,
    ) -> Tensor:
        """Inference-only encoder + decoder (:class:`_Kernel`): ``[B, horizon, 129]``.

        No autograd or dropout; ``controls [B, horizon, C]`` (validated) and ``goal`` (in the
        model frame, ``[B, 6]`` or ``[B, horizon, 6]``) as in :meth:`rollout_6d`. Equal to
        :meth:`_run_encoder` + :meth:`_advance` to float rounding (the biases are summed inside
        the matrix products and the weights are laid out for ``mm``, so the last bits differ;
        tested to 1e-6 relative), with 6 tensor operations per decoder step and layer count 1
        instead of 17. Controls only add (in place) to the same values as in :meth:`_advance`,
        so zero controls reproduce this path's uncontrolled rollout bit for bit.
        """
        pl = self._placement
        none: tuple[None, ...] = (None,) * horizon
        terms: dict[str, Sequence[Tensor | None]] = {}
        if controls is not None:
            u = self._pad(controls)
            seqs = {"u": u.unbind(1)}
            if pl.uses_difference:
                seqs["du"] = torch.cat((u[:, :1], u[:, 1:] - u[:, :-1]), dim=1).unbind(1)
            for where in ("pose", "velocity", "hidden", "output"):
                term = getattr(pl, where)
                if term is not None:
                    terms[where] = seqs[term]
        pose_u, vel_u = terms.get("pose"), terms.get("velocity")
        hidden_u, output_u = terms.get("hidden", none), terms.get("output", none)
        goals: Sequence[Tensor] | None = None
        if goal is not None:
            goals = goal.unbind(1) if goal.dim() == 3 else (goal,) * horizon
        kernel = self._kernel(frame)
        try:
            kernel.start(inputs, frame, velocity)
            out = torch.empty(horizon, *frame.shape, dtype=frame.dtype, device=frame.device)
            step = kernel.step
            for k, x in enumerate(out.unbind(0)):
                if pose_u is not None:
                    kernel.frame.add_(pose_u[k])  # type: ignore[arg-type]
                if vel_u is not None:
                    kernel.velocity.add_(vel_u[k])  # type: ignore[arg-type]
                if goals is not None:
                    kernel.goal_features.copy_(relative_goal_features(kernel.frame, goals[k]))
                x.copy_(step(hidden_u[k], output_u[k]))
        finally:
            pool = self._kernels
            pool[kernel.key] = kernel
            while len(pool) > _POOL_SIZE:  # many batch sizes: keep the latest few
                pool.pop(next(iter(pool)))
        return out.transpose(0, 1)

    @property
    def _kernels(self) -> dict[tuple[Any, ...], _Kernel]:
        """Idle rollout kernels by (batch, dtype, device): their buffers are reused."""
        kernels = self.__dict__.get("_kernel_pool")
        if kernels is None:
            kernels = self.__dict__["_kernel_pool"] = {}
        return kernels

    def _kernel(self, like: Tensor) -> _Kernel:
        """An idle kernel for ``like``'s batch, dtype and device, taken from the pool (a new one
        when none is idle, e.g. in a nested or concurrent call, or after a weight change)."""
        key = (like.shape[0], like.dtype, like.device)
        kernel = self._kernels.pop(key, None)
        if kernel is None or kernel.weights is not self._kernel_weights():
            with torch.inference_mode(False), torch.no_grad():  # see _Kernel
                kernel = _Kernel(self, *key)
        return kernel

    def _numpy_weights(self) -> NumpyWeights:
        """The kernel weights as NumPy arrays (cached with :meth:`_kernel_weights`)."""
        weights = self._kernel_weights()
        cached = self.__dict__.get("_numpy_cache")
        if cached is not None and cached[0] is weights:
            return cached[1]
        w_in, b_in = weights.encoder
        inputs = w_in.shape[1] - (GOAL_DIM if self.config.goal else 0)
        numpy = NumpyWeights(
            w_in[:, :inputs].t().contiguous(),
            b_in,
            weights.decoder_in.numpy(),
            tuple(f.numpy() for f in weights.fused),
            weights.recurrent_top.numpy(),
            tuple(b.numpy() for b in weights.b_hh),
        )
        self.__dict__["_numpy_cache"] = (weights, numpy)
        return numpy

    def _numpy_kernel(self, dtype: torch.dtype) -> NumpyKernel:
        """An idle single-history NumPy kernel of ``dtype`` (float32 or float64): taken from the
        pool, or new (nested or concurrent use, a weight change); give it back with
        :meth:`_numpy_kernel_done`."""
        weights = self._numpy_weights()
        kernel = self.__dict__.setdefault("_numpy_pool", {}).pop(dtype, None)
        if kernel is None or kernel.weights is not weights:
            cfg = self.config
            kernel = NumpyKernel(
                weights,
                layers=cfg.layers,
                hidden=cfg.hidden,
                residual=self.residual,
                velocity_input=self.velocity_input,
                goal=cfg.goal,
                dtype=weights.decoder_in.dtype,
            )
        return kernel

    def _numpy_kernel_done(self, kernel: NumpyKernel) -> None:
        self.__dict__.setdefault("_numpy_pool", {})[_TORCH_DTYPE[kernel.x[0].dtype]] = kernel

    def _prepare_one(
        self, history: Tensor
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, Frame]:
        """:func:`~hrc_envs.predict.cpu_kernel.prepare_history` of one checked CPU history
        ``[1, k, 66]``: encoder inputs (no goal columns), first frame, velocity, heading."""
        return self._prepare_array(history.detach().numpy()[0])

    def _prepare_array(
        self, history: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, Frame]:
        """:meth:`_prepare_one` of the history as an array ``[k, 66]``."""
        return prepare_history(
            history, heading_relative=self.heading_relative, velocity_input=self.velocity_input
        )

    def _single_history(self, history: Tensor) -> np.ndarray | None:
        """``history [1, k, 66]`` as a NumPy array when it is one CPU history in the weights'
        dtype (float32 or float64) that passes every check of :meth:`_check_history`, else None
        (the caller then runs those checks, which raise or accept a batch). The array's shape
        and dtype are read in NumPy: torch attribute reads cost about a microsecond each."""
        if not history.is_cpu or history.dtype not in _NUMPY_DTYPES:
            return None
        array = history.detach().numpy()
        shape = array.shape
        if (
            len(shape) != 3
            or shape[0] != 1
            or shape[2] != STATE_DIM
            or shape[1] < self.min_history
            or history.dtype is not self._param_dtype()
            or not _finite_array(array)
        ):
            return None
        return array

    def _rollout_numpy(
        self,
        history: np.ndarray,
        horizon: int,
        controls: Tensor | None,
        goal: Tensor | None,
        convert: Callable[[NumpyKernel, np.ndarray, Frame], np.ndarray],
    ) -> np.ndarray:
        """One checked history ``[k, 66]`` (float32 or float64, the model's dtype) on
        :class:`~hrc_envs.predict.cpu_kernel.NumpyKernel`: ``convert(kernel, frames [horizon,
        129], frame)`` of the frames in the model frame (the history's dtype) and that frame,
        as plain floats.

        ``controls [1, horizon, C]`` and ``goal`` (``[1, 6]`` or ``[1, horizon, 6]``, world) are
        checked; they enter as in :meth:`_rollout_fast`.
        """
        terms: dict[str, np.ndarray] = {}
        if controls is not None:
            u = self._pad(controls.detach())[0]
            seqs = {"u": u}
            if self._placement.uses_difference:
                seqs["du"] = torch.cat((u[:1], u[1:] - u[:-1]), dim=0)
            for where in ("pose", "velocity", "hidden", "output"):
                term = getattr(self._placement, where)
                if term is not None:
                    terms[where] = seqs[term].numpy()
        goals = None
        if goal is not None:
            g = goal.detach()[0].double().numpy()
            goals = g if g.ndim == 2 else (g,) * horizon
        kernel = self._numpy_kernel(_TORCH_DTYPE[history.dtype])
        try:  # converted before the kernel goes back to the pool: the frames are its buffers
            inputs, frame, velocity, heading = kernel.prepare(
                history,
                heading_relative=self.heading_relative,
                velocity_input=self.velocity_input,
            )
            kernel.start(inputs, frame, velocity)
            if not terms and goals is None:
                return convert(kernel, kernel.run(horizon), heading)
            frames = kernel.run(
                horizon,
                terms.get("pose"),
                terms.get("velocity"),
                terms.get("hidden"),
                terms.get("output"),
                goals,
                heading,
            )
            return convert(kernel, frames, heading)
        finally:
            self._numpy_kernel_done(kernel)

    def inference_stepper(self, history: Tensor) -> InferenceStepper:
        """A fast batch-1 :meth:`encode` + :meth:`step` for environments (eval mode only).

        Args:
            history: ``[1, k, 66]`` observed states.

        Returns:
            An :class:`InferenceStepper`; its ``step(goal)`` returns the next state ``[66]``.
        """
        if self.training:
            raise InvalidInputError("inference_stepper needs the model in eval mode (model.eval())")
        return InferenceStepper(self, self._check_history(history))

    def batch_inference_stepper(self, histories: Tensor) -> BatchInferenceStepper:
        """A fast :meth:`encode` + :meth:`step` of ``B`` histories at once (eval mode only).

        Args:
            histories: ``[B, k, 66]`` observed states.

        Returns:
            A :class:`BatchInferenceStepper`; ``step(goals [B, 6])`` returns the next states
            ``[B, 66]`` and ``reset_rows(mask, histories)`` re-encodes some rows.
        """
        if self.training:
            raise InvalidInputError(
                "batch_inference_stepper needs the model in eval mode (model.eval())"
            )
        return BatchInferenceStepper(self, self._check_history(histories))

    def rollout_6d(
        self,
        history: Tensor,
        horizon: int,
        controls: Tensor | None = None,
        goal: Tensor | None = None,
        *,
        generator: torch.Generator | None = None,
    ) -> Tensor:
        horizon = self._check_horizon(horizon)
        fast = self._fast_rollout(history, horizon, controls, goal)
        if fast is not None:
            if isinstance(fast, Tensor):  # one history on the CPU, in NumPy
                return fast
            out, heading = fast
            return out if heading is None else from_heading_frame(out, heading)
        state = self.encode(history, generator=generator)
        return self._decode(state, horizon, controls, goal, from_state=False)

    def _decode(
        self,
        state: RecurrentState,
        horizon: int,
        controls: Tensor | None,
        goal: Tensor | None,
        *,
        from_state: bool,
    ) -> Tensor:
        """``horizon`` decoder steps from ``state``: ``[B, horizon, 129]`` in the world frame.

        ``from_state``: a finite-difference placement takes its first difference against the
        state's previous control (a continued rollout) instead of against zero (a fresh one)."""
        batch = state.frame.shape[0]
        controls = self._check_controls(controls, batch, horizon)
        goal = self._check_goal(goal, batch, horizon)
        fd = self._placement.uses_difference
        previous = state.controls if from_state and fd else None
        if controls is None and previous is not None:  # the last control drops to zero
            controls = previous.new_zeros(batch, horizon, self._controls)
        u_seq = du_seq = None
        if controls is not None:
            u_seq = self._pad(controls)
            if fd:
                first = u_seq[:, :1] if previous is None else u_seq[:, :1] - previous[:, None]
                du_seq = torch.cat((first, u_seq[:, 1:] - u_seq[:, :-1]), dim=1)
        g = None if goal is None else goal_to_frame(goal, state.heading)
        g_seq = g is not None and g.dim() == 3
        w = self._weights()
        hidden, gates, x, v, masks = (
            state.hidden,
            state.gates,
            state.frame,
            state.velocity,
            state.masks,
        )
        advance = self._advance
        # Per-step inputs unbound once: indexing ``seq[:, k]`` inside the loop would give every
        # step its own backward node that scatters into a full-size zero gradient (quadratic in
        # the horizon); one unbind has one backward (a stack).
        none: list[Tensor | None] = [None] * horizon
        us: Sequence[Tensor | None] = none if u_seq is None else u_seq.unbind(1)
        dus: Sequence[Tensor | None] = none if du_seq is None else du_seq.unbind(1)
        gs: Sequence[Tensor | None] = g.unbind(1) if g_seq else [g] * horizon  # type: ignore[union-attr]
        frames = []
        for k in range(horizon):
            hidden, gates, x, v = advance(w, hidden, gates, x, v, masks, us[k], dus[k], gs[k])
            frames.append(x)
        out = torch.stack(frames, dim=1)
        return out if state.heading is None else from_heading_frame(out, state.heading)

    def rollout_from(
        self,
        state: RecurrentState,
        horizon: int,
        controls: Tensor | None = None,
        goal: Tensor | None = None,
    ) -> Tensor:
        """MoGaze states ``[B, horizon, 66]`` predicted from a state of :meth:`encode` or
        :meth:`step` (or :meth:`observe`) instead of from a history.

        ``rollout_from(encode(h), T, u)`` equals ``rollout(h, T, u)``; after ``k`` steps with the
        controls ``u[:, :k]``, ``rollout_from(state, T - k, u[:, k:])`` continues that rollout
        exactly (finite-difference placements difference against the state's last control). A
        receding-horizon planner uses it to keep the human's recurrent state between re-solves
        instead of re-encoding a moved history window. Differentiable with respect to
        ``controls`` (the general, autograd path)."""
        if not isinstance(state, RecurrentState):
            raise InvalidInputError(
                f"{type(self).__name__}.rollout_from needs a state from encode(), step() or "
                f"observe(), got {type(state).__name__}"
            )
        horizon = self._check_horizon(horizon)
        return pose6d_to_state(self._decode(state, horizon, controls, goal, from_state=True))

    def observe(self, state: RecurrentState, observed: Tensor) -> RecurrentState:
        """``state`` with its next input frame replaced by an observed MoGaze state ``[B, 66]``.

        The recurrent state (what the network remembers of the past) is kept; the frame the next
        step starts from becomes the observation, and PVRED's velocity input moves by the same
        amount (the difference between observation and prediction), as if the step had
        predicted the observation."""
        if not isinstance(state, RecurrentState):
            raise InvalidInputError(
                f"{type(self).__name__}.observe needs a state from encode() or step(), got "
                f"{type(state).__name__}"
            )
        obs = torch.as_tensor(observed, dtype=state.frame.dtype, device=state.frame.device)
        if obs.shape != (state.frame.shape[0], STATE_DIM):
            raise InvalidInputError(
                f"observed must have shape [{state.frame.shape[0]}, {STATE_DIM}] (one MoGaze state "
                f"per history), got {tuple(obs.shape)}"
            )
        frame, heading = state.frame, state.heading
        world = frame if heading is None else from_heading_frame(frame, heading)
        both = state_to_pose6d(torch.stack((obs, pose6d_to_state(world)), dim=1))  # [B, 2, 129]
        if state.heading is not None:
            both = to_heading_frame(both, state.heading)
        # The network's 6-D rotations drift from orthonormal; the difference of the two
        # orthonormalised poses moves the frame without snapping it (observing the prediction
        # itself changes nothing).
        delta = both[:, 0] - both[:, 1]
        velocity = None if state.velocity is None else state.velocity + delta
        return state._replace(frame=state.frame + delta, velocity=velocity)

    def _fast_rollout(
        self, history: Any, horizon: int, controls: Any, goal: Any, *, states: bool = False
    ) -> tuple[Tensor, HeadingFrame | None] | Tensor | None:
        """The inference kernels' rollout, or None when autograd (or training) needs the
        general path: for one CPU history (:meth:`_rollout_numpy`) the finished result
        ``[1, horizon, 66]`` (``states``) or ``[1, horizon, 129]`` (world frame); else
        ``[B, horizon, 129]`` in the model frame from :class:`_Kernel` and the
        :class:`HeadingFrame` (None without one)."""
        if (
            self.training
            or not isinstance(history, Tensor)
            or self._needs_autograd(history, controls, goal)
        ):
            return None
        array = self._single_history(history)
        if array is None:  # anything but one valid CPU history: the full checks
            history = self._check_history(history)
        batch = history.shape[0]
        controls = self._check_controls(controls, batch, horizon)
        goal = self._check_goal(goal, batch, horizon)
        if array is not None:
            convert = _states_numpy if states else _world_numpy
            out = self._rollout_numpy(array[0], horizon, controls, goal, convert)
            return torch.from_numpy(out[None])
        inputs, frame, velocity, heading = self._prepare(history)
        g = None if goal is None else goal_to_frame(goal, heading)
        return self._rollout_fast(inputs, frame, velocity, horizon, controls, g), heading

    def rollout(
        self,
        history: Tensor,
        horizon: int,
        controls: Tensor | None = None,
        goal: Tensor | None = None,
    ) -> Tensor:
        """See :meth:`MotionPredictor.rollout`. One history on the CPU without autograd: the
        whole rollout runs in NumPy (:mod:`hrc_envs.predict.cpu_kernel`), the conversion back to
        MoGaze states in float64 (the float32 torch conversion costs more than the recurrent
        decoder there); the result agrees with ``pose6d_to_state(rollout_6d(...))`` to the
        float32 rounding of that conversion."""
        horizon = self._check_horizon(horizon)
        fast = self._fast_rollout(history, horizon, controls, goal, states=True)
        if fast is None:
            return pose6d_to_state(self.rollout_6d(history, horizon, controls, goal))
        if isinstance(fast, Tensor):
            return fast
        out, heading = fast
        return pose6d_to_state(out if heading is None else from_heading_frame(out, heading))

    def step(
        self,
        state: RecurrentState,
        controls_t: Tensor | None = None,
        goal: Tensor | None = None,
    ) -> tuple[Tensor, RecurrentState]:
        if not isinstance(state, RecurrentState):
            raise InvalidInputError(
                f"{type(self).__name__}.step needs the state from encode() or step(), got "
                f"{type(state).__name__}"
            )
        batch = state.frame.shape[0]
        controls_t = self._check_controls(controls_t, batch, None)
        goal = self._check_goal(goal, batch, None)
        fd = self._placement.uses_difference
        u = du = None
        if controls_t is not None:
            u = self._pad(controls_t)
        elif fd and state.controls is not None:
            u = torch.zeros_like(state.controls)
        if u is not None and fd:
            du = u if state.controls is None else u - state.controls
        g = None if goal is None else goal_to_frame(goal, state.heading)
        hidden, gates, x, v = self._advance(
            self._weights(), state.hidden, state.gates, state.frame, state.velocity, state.masks,
            u, du, g,
        )  # fmt: skip
        world = x if state.heading is None else from_heading_frame(x, state.heading)
        new_state = RecurrentState(
            hidden,
            gates,
            x,
            v if self.velocity_input else None,
            u if fd else None,
            state.heading,
            state.masks,
        )
        return pose6d_to_state(world), new_state
