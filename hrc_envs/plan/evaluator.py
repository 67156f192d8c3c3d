"""All constraint values and Jacobians of an iteration from one rollout, batched, cached per ``x``.

For a decision vector ``x`` the evaluator

1. shoots both agents once, each in NumPy with its hand-written vector-Jacobian product kept: the
   human with :meth:`HumanModel.linearized` (a recurrent predictor's decoder and state conversion,
   see :mod:`hrc_envs.predict.adjoint`; other predictors under autograd), the robot with
   :meth:`Problem.robot_linearized` (f^R), and the Pepper frames the constraints read (found
   once per problem) with :meth:`PepperKinematics.frames_linearized`; an agent that is not
   optimised is shot once, and its FK and features are shared by every iterate
   (:meth:`Trajectories.with_robot`). Every nonlinear constraint is evaluated on leaf copies of
   the two trajectories and of the Pepper frames;
2. for the Jacobian, back-propagates all rows at once through the constraint functions to the two
   trajectories (``torch.autograd.grad(..., is_grads_batched=True)``, a plain backward for a
   one-row group: one pass per group of constraints that read the same agents, so robot-only rows
   never traverse the human's FK graph), then pulls the rows that depend on the human back
   through the predictor, and those that depend on the robot through Pepper's FK and f^R, all
   rows at once (the human's FK and the constraint functions themselves stay under autograd). Rows
   whose gradient with respect to an agent's trajectory is zero are left out of its pullback
   (exactly, not by tolerance).
3. Linear constraints (Pepper's arm limits, robot-only) have a constant Jacobian, computed once.

ipopt asks for the constraints, then the Jacobian, at the same ``x``: the forward pass (and its
graph) is kept between those calls and the Jacobian is cached; a new ``x`` replaces both.
:attr:`ConstraintEvaluator.stats` counts forward passes, Jacobians and backward calls.

The Jacobian is handed to ipopt as a sparse structure: each nonlinear row is dense over the blocks
of the agents it reads (``x^H`` and/or ``x^R``), a linear row over its nonzero entries.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import torch

from hrc_envs.errors import InvalidInputError
from hrc_envs.kinematics.human import STATE_DIM as HUMAN_STATE_DIM
from hrc_envs.kinematics.pepper import CONTROL_DIM
from hrc_envs.kinematics.pepper import STATE_DIM as ROBOT_STATE_DIM
from hrc_envs.plan.constraints import Constraint

if TYPE_CHECKING:
    from hrc_envs.plan.problem import Problem
    from hrc_envs.plan.trajectories import Trajectories

__all__ = ["ConstraintEvaluator", "EvaluatorStats"]


@dataclass
class EvaluatorStats:
    """Counters of a :class:`ConstraintEvaluator` (reset with :meth:`reset`).

    Attributes:
        forwards: rollouts with graph (one per new ``x``).
        jacobians: Jacobians computed (cache misses).
        backward_calls: ``torch.autograd.grad`` calls made for Jacobians.
        forward_s, jacobian_s: time spent (s).
    """

    forwards: int = 0
    jacobians: int = 0
    backward_calls: int = 0
    forward_s: float = 0.0
    jacobian_s: float = 0.0
    extra: dict[str, float] = field(default_factory=dict)

    def reset(self) -> None:
        """Zero every counter."""
        self.forwards = self.jacobians = self.backward_calls = 0
        self.forward_s = self.jacobian_s = 0.0
        self.extra.clear()


class _Pass:
    """One forward pass at one ``x`` (kept for the Jacobian at the same ``x``)."""

    def __init__(self, key: bytes) -> None:
        self.key = key
        self.values: np.ndarray | None = None
        self.jacobian: np.ndarray | None = None  # dense nonlinear rows [m_nl, n]
        self.graph: tuple | None = None


class ConstraintEvaluator:
    """Values and Jacobians of all constraints of a :class:`~hrc_envs.plan.problem.Problem`."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        T = problem.horizon
        self.stats = EvaluatorStats()
        self._nonlinear: list[tuple[Constraint, slice]] = []
        self._linear: list[tuple[Constraint, slice]] = []
        start = 0
        for c in problem.constraints:
            rows = c.rows(T)
            block = slice(start, start + rows)
            (self._linear if c.linear else self._nonlinear).append((c, block))
            start += rows
        self.m = start
        self.n = problem.n
        self._nl_rows = np.concatenate(
            [np.arange(b.start, b.stop) for _, b in self._nonlinear] or [np.zeros(0, int)]
        ).astype(int)
        self._lin_rows = np.concatenate(
            [np.arange(b.start, b.stop) for _, b in self._linear] or [np.zeros(0, int)]
        ).astype(int)
        # nonlinear constraints grouped by the trajectories they read: each group is
        # back-propagated on its own, so robot-only rows never traverse the human's FK graph
        offsets = np.cumsum([0] + [b.stop - b.start for _, b in self._nonlinear])
        groups: dict[frozenset[str], tuple[list[np.ndarray], list[Constraint]]] = {}
        for k, (c, _b) in enumerate(self._nonlinear):
            key = frozenset(a for a in c.agents if a in ("human", "robot"))
            idx, members = groups.setdefault(key, ([], []))
            idx.append(np.arange(offsets[k], offsets[k + 1]))
            members.append(c)
        self._groups = [(np.concatenate(i).astype(int), mem) for i, mem in groups.values()]
        self._group_keys = list(groups)
        self._setup_linear()
        self._setup_structure()
        self._pass: _Pass | None = None
        self._fixed_human: Trajectories | None = None  # a human not optimised, with its features
        self._robot_frames: tuple[str, ...] | None = None  # the Pepper frames constraints read

    # ------------------------------------------------------------------ setup

    def _setup_linear(self) -> None:
        """Constant Jacobian and offset of the linear rows: ``g_lin(x) = g0 + J x``."""
        m_lin = self._lin_rows.size
        if m_lin == 0:
            self._lin_J = np.zeros((0, self.n))
            self._lin_g0 = np.zeros(0)
            return
        rows_J, rows_g = [], []
        for c, _ in self._linear:
            J, g0 = self._affine(c)
            rows_J.append(J)
            rows_g.append(g0)
        self._lin_J = np.concatenate(rows_J)
        self._lin_g0 = np.concatenate(rows_g)

    def _affine(self, c: Constraint) -> tuple[np.ndarray, np.ndarray]:
        """``(J [rows, n], g(0) [rows])`` of a linear constraint, ``g(x) = g(0) + J x``: a
        batched backward through the constraint to the robot states, then f^R's pullback. Linear
        constraints read only the robot (the human's shooting is not affine in its controls), so
        the predictor never runs here."""
        p = self.problem
        if "human" in c.agents:
            raise InvalidInputError(
                f"constraint {c.name!r} is marked linear but reads the human; only robot-only "
                "constraints can be linear (the human's shooting is not affine in its controls)"
            )
        T = p.horizon
        human = torch.zeros(T, HUMAN_STATE_DIM, dtype=p.dtype)  # not read
        if not p.n_robot:  # the robot is not optimised: its fixed plan, g constant
            g = c.evaluate(p.trajectories(human, p.shoot_robot(None))).reshape(-1)
            values = g.detach().numpy().astype(float)
            return np.zeros((values.size, self.n)), values
        lin = p.robot_linearized(np.zeros((T, CONTROL_DIM)))
        robot = torch.as_tensor(lin.states, dtype=p.dtype).requires_grad_(True)
        g = c.evaluate(p.trajectories(human, robot)).reshape(-1)
        (d_states,) = torch.autograd.grad(
            g, robot, torch.eye(g.shape[0], dtype=g.dtype), is_grads_batched=True,
            allow_unused=True, materialize_grads=True,
        )  # fmt: skip
        J = np.zeros((g.shape[0], self.n))
        J[:, p.n_human :] = lin.pullback(d_states.numpy()).reshape(g.shape[0], -1)
        return J, g.detach().numpy().astype(float)

    def _setup_structure(self) -> None:
        p = self.problem
        nh, nr = p.n_human, p.n_robot
        rows: list[np.ndarray] = []
        cols: list[np.ndarray] = []
        self._nl_cols: list[np.ndarray] = []  # per nonlinear constraint: its columns
        for c, block in self._nonlinear:
            c_cols = []
            if "human" in c.agents and nh:
                c_cols.append(np.arange(nh))
            if "robot" in c.agents and nr:
                c_cols.append(nh + np.arange(nr))
            cc = np.concatenate(c_cols) if c_cols else np.zeros(0, int)
            self._nl_cols.append(cc)
            r = np.arange(block.start, block.stop)
            rows.append(np.repeat(r, cc.size))
            cols.append(np.tile(cc, r.size))
        self._nl_nnz = int(sum(a.size for a in rows))
        lin_r, lin_c = np.nonzero(self._lin_J)
        rows.append(self._lin_rows[lin_r])
        cols.append(lin_c)
        self._lin_nz = (lin_r, lin_c)
        self.rows = np.concatenate(rows).astype(int) if rows else np.zeros(0, int)
        self.cols = np.concatenate(cols).astype(int) if cols else np.zeros(0, int)

    def structure(self) -> tuple[np.ndarray, np.ndarray]:
        """Row and column indices of the Jacobian's structural nonzeros (ipopt's structure)."""
        return self.rows, self.cols

    # ------------------------------------------------------------------ passes

    def _forward(self, x: np.ndarray) -> _Pass:
        x = np.ascontiguousarray(x, dtype=float)
        key = x.tobytes()
        if self._pass is not None and self._pass.key == key:
            return self._pass
        started = time.perf_counter()
        p = self.problem
        run = _Pass(key)
        values = np.empty(self.m)
        if self._lin_rows.size:
            values[self._lin_rows] = self._lin_g0 + self._lin_J @ x
        if self._nonlinear:
            pull_h = pull_r = h_leaf = r_leaf = None  # a leaf only for an agent being optimised
            if p.n_robot:  # f^R in NumPy, pulled back by hand (Problem.robot_linearized)
                lin_r = p.robot_linearized(x[p.n_human :].reshape(p.horizon, CONTROL_DIM))
                robot, pull_r = torch.as_tensor(lin_r.states, dtype=p.dtype), lin_r.pullback
            else:
                robot = p.shoot_robot(None)
            r_leaf = robot.detach().requires_grad_(p.n_robot > 0)
            if p.n_human:  # the predictor's pullback, not autograd (HumanModel.linearized)
                assert p.human_model is not None
                xh = x[: p.n_human].reshape(p.horizon, p.human_dim)
                human, pull_h = p.human_model.linearized(xh)
                h_leaf = human.detach().requires_grad_(True)
                traj = p.trajectories(h_leaf, r_leaf)
            else:  # a fixed human: shot once, its FK and features shared by every iterate
                if self._fixed_human is None:
                    self._fixed_human = p.trajectories(p.shoot_human(None).detach(), r_leaf)
                traj = self._fixed_human.with_robot(r_leaf)
            frames = f_leaf = None
            if p.n_robot:  # the Pepper frames the constraints read: NumPy FK, pulled back by hand
                if self._robot_frames is None:
                    self._robot_frames = self._frames_read(traj)
                if self._robot_frames:
                    frames = p.robot_kinematics.frames_linearized(lin_r.states, self._robot_frames)
                    f_leaf = torch.as_tensor(frames.positions, dtype=p.dtype).requires_grad_(True)
                    traj.provide_robot_frames(self._robot_frames, f_leaf)
            else:
                r_leaf = None
            groups = []
            for rows_idx, members in self._groups:
                g = torch.cat([c.evaluate(traj).reshape(-1) for c in members])
                values[self._nl_rows[rows_idx]] = g.detach().numpy()
                groups.append(g)
            run.graph = (pull_h, pull_r, h_leaf, r_leaf, frames, f_leaf, groups)
        run.values = values
        self._pass = run
        self.stats.forwards += 1
        self.stats.forward_s += time.perf_counter() - started
        return run

    def _frames_read(self, traj: Trajectories) -> tuple[str, ...]:
        """The Pepper frames the nonlinear constraints read: their ``robot_frames`` when every
        one that reads the robot declares them, else found by evaluating them once without a
        graph on a copy of ``traj`` that shares no features with it."""
        readers = [c for c, _block in self._nonlinear if "robot" in c.agents]
        if all(c.robot_frames is not None for c in readers):
            return tuple(dict.fromkeys(name for c in readers for name in c.robot_frames or ()))
        probe = self.problem.trajectories(traj.human.detach(), traj.robot.detach())
        with torch.no_grad():
            for c, _block in self._nonlinear:
                c.evaluate(probe)
        return probe.robot_frames_computed()

    def values(self, x: np.ndarray) -> np.ndarray:
        """All rows ``[m]`` at ``x`` (cached: a repeated ``x`` costs nothing)."""
        values = self._forward(x).values
        assert values is not None
        return values.copy()

    def _nonlinear_jacobian(self, run: _Pass) -> list[np.ndarray]:
        """Per nonlinear constraint, its Jacobian over its columns ``[rows, cols]``."""
        p = self.problem
        assert run.graph is not None
        pull_h, pull_r, h_leaf, r_leaf, frames, f_leaf, groups = run.graph
        m_nl = self._nl_rows.size
        dtype = p.dtype
        T = p.horizon
        dh = torch.zeros(m_nl, T, HUMAN_STATE_DIM, dtype=dtype)
        dr = torch.zeros(m_nl, T, ROBOT_STATE_DIM, dtype=dtype)
        df = None if f_leaf is None else torch.zeros(m_nl, *f_leaf.shape, dtype=dtype)
        last = len(self._groups) - 1
        for k, ((idx, _members), key, g) in enumerate(
            zip(self._groups, self._group_keys, groups, strict=True)
        ):
            read = [
                (a, t)
                for a, t in (("human", h_leaf), ("robot", r_leaf), ("frames", f_leaf))
                if ("robot" if a == "frames" else a) in key and t is not None
            ]
            leaves = [t for _a, t in read]
            if not leaves:  # rows of fixed agents only: constant, a zero Jacobian
                continue
            if g.shape[0] == 1:  # one row: a plain backward (vmap's batching costs a third more)
                grads = tuple(
                    gr[None]
                    for gr in torch.autograd.grad(
                        g[0], leaves, allow_unused=True, materialize_grads=True,
                        retain_graph=k < last,
                    )
                )  # fmt: skip
            else:
                eye = torch.eye(g.shape[0], dtype=dtype)
                grads = torch.autograd.grad(
                    g, leaves, eye, is_grads_batched=True, allow_unused=True,
                    materialize_grads=True, retain_graph=k < last,  # groups share cached features
                )  # fmt: skip
            self.stats.backward_calls += 1
            index = torch.as_tensor(idx)
            for (a, _t), grad in zip(read, grads, strict=True):
                {"human": dh, "robot": dr, "frames": df}[a][index] = grad  # type: ignore[index]
        if frames is not None and df is not None:  # the frames' rows back to the robot states
            reads = df.flatten(1).abs().amax(1) > 0
            if bool(reads.any()):
                dr[reads] += torch.as_tensor(frames.pullback(df[reads].numpy()), dtype=dtype)
        jac_h = jac_r = None
        if pull_h is not None:
            jac_h = torch.zeros(m_nl, p.n_human, dtype=dtype)
            needed = dh.flatten(1).abs().amax(1) > 0
            if bool(needed.any()):
                jh = pull_h(dh[needed])
                self.stats.backward_calls += 1
                jac_h[needed] = jh.flatten(1)
        if pull_r is not None:
            jac_r = torch.zeros(m_nl, p.n_robot, dtype=dtype)
            needed = dr.flatten(1).abs().amax(1) > 0
            if bool(needed.any()):
                jr = pull_r(dr[needed].numpy())
                self.stats.backward_calls += 1
                jac_r[needed] = torch.as_tensor(jr, dtype=dtype).flatten(1)
        blocks = []
        start = 0
        for (c, block), _cols in zip(self._nonlinear, self._nl_cols, strict=True):
            rows = block.stop - block.start
            parts = []
            if "human" in c.agents and jac_h is not None:
                parts.append(jac_h[start : start + rows])
            if "robot" in c.agents and jac_r is not None:
                parts.append(jac_r[start : start + rows])
            blocks.append(torch.cat(parts, dim=1).numpy() if parts else np.zeros((rows, 0)))
            start += rows
        return blocks

    def nonlinear_jacobian(self, x: np.ndarray) -> np.ndarray:
        """Dense Jacobian ``[m_nl, n]`` of the nonlinear rows (:attr:`nonlinear_rows` order),
        cached per ``x``."""
        run = self._forward(x)
        if run.jacobian is None:
            started = time.perf_counter()
            dense = np.zeros((self._nl_rows.size, self.n))
            if self._nonlinear:
                start = 0
                for block, cols in zip(self._nonlinear_jacobian(run), self._nl_cols, strict=True):
                    dense[start : start + block.shape[0], cols] = block
                    start += block.shape[0]
            run.jacobian = dense
            run.graph = None  # free the autograd graph
            self.stats.jacobians += 1
            self.stats.jacobian_s += time.perf_counter() - started
        return run.jacobian

    @property
    def nonlinear_blocks(self) -> list[tuple[int, np.ndarray]]:
        """Per nonlinear constraint, in row order: (number of rows, the columns it depends on)."""
        return [
            (b.stop - b.start, cols)
            for (_c, b), cols in zip(self._nonlinear, self._nl_cols, strict=True)
        ]

    @property
    def nonlinear_rows(self) -> np.ndarray:
        """Indices (into the ``m`` rows) of the nonlinear rows."""
        return self._nl_rows

    @property
    def linear_rows(self) -> np.ndarray:
        """Indices (into the ``m`` rows) of the linear rows."""
        return self._lin_rows

    @property
    def linear_matrix(self) -> np.ndarray:
        """Constant Jacobian ``[m_lin, n]`` of the linear rows."""
        return self._lin_J

    @property
    def linear_offset(self) -> np.ndarray:
        """Linear rows at ``x = 0``: ``g_lin(x) = offset + matrix @ x``."""
        return self._lin_g0

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Jacobian nonzeros at ``x`` in the order of :meth:`structure` (cached per ``x``)."""
        dense = self.nonlinear_jacobian(x)
        parts = []
        start = 0
        for (_c, block), cols in zip(self._nonlinear, self._nl_cols, strict=True):
            rows = block.stop - block.start
            parts.append(dense[start : start + rows][:, cols].ravel())
            start += rows
        parts.append(self._lin_J[self._lin_nz])
        return np.concatenate(parts) if parts else np.zeros(0)

    def jacobian_dense(self, x: np.ndarray) -> np.ndarray:
        """The Jacobian as a dense ``[m, n]`` array."""
        dense = np.zeros((self.m, self.n))
        dense[self._nl_rows] = self.nonlinear_jacobian(x)
        dense[self._lin_rows] = self._lin_J
        return dense

    def jacobian_one_backward_per_row(self, x: np.ndarray) -> np.ndarray:
        """The Jacobian the thesis's way, for comparison: per constraint one rollout and one
        backward pass per row (dense ``[m, n]``). Slow by design."""
        p = self.problem
        dense = np.zeros((self.m, self.n))
        for c, block in self._nonlinear + self._linear:
            xt = torch.as_tensor(np.asarray(x, dtype=float), dtype=p.dtype).clone()
            xt.requires_grad_(True)
            xh = xt[: p.n_human].reshape(p.horizon, p.human_dim) if p.n_human else None
            xr = xt[p.n_human :].reshape(p.horizon, CONTROL_DIM) if p.n_robot else None
            human, robot = p.shoot_tensors(xh, xr)
            g = c.evaluate(p.trajectories(human, robot)).reshape(-1)
            if not g.requires_grad:  # rows of agents that are not optimised: constant
                continue
            for i in range(g.shape[0]):
                (grad,) = torch.autograd.grad(
                    g[i], xt, retain_graph=i + 1 < g.shape[0], allow_unused=True
                )
                if grad is not None:
                    dense[block.start + i] = grad.numpy()
        return dense
