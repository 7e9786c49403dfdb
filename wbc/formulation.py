"""The QP of one tick, assembled into preallocated arrays, with or without the torques as variables.

Variables x = [q̈ (nv); τ (na); λ (nλ)].  With S the actuation selection (I for a fixed base,
[0 I] for a floating base) and J_c the stacked contact Jacobians:

    minimise    Σ_tasks w_i ‖A_i x − b_i‖² + ε ‖x‖²
    subject to  [M  −Sᵀ  −J_fᵀ] x = −h                      (dynamics, nv rows; J_f = J_c but for
                                                             sliding contacts, see tasks.PointContact)
                [J_c  0    0 ] x = a* − J̇_c v               (active contacts, one row per force component)
                [ 0   0    I ] x = 0                        (broken contacts: their λ rows instead)
                l ≤ C x ≤ u                                  (friction, normal bounds, limits)

In the solver's form: H = 2 Σ w AᵀA + 2ε I, g = −2 Σ w Aᵀb.  ε (``regularization``, default 0)
biases the solution towards x = 0; proxsuite, OSQP, Clarabel and PIQP accept a semidefinite H, and the
back ends that need a definite one (quadprog, DAQP) add their own tiny ε (see ``wbc.solvers``).

**τ eliminated** (``eliminate_torques=True``, TSID's choice).  The actuated rows of the dynamics give
τ = M_a q̈ + h_a − J_f,aᵀ λ (the rows of M, h, J_fᵀ that S selects), so x is an affine map of the
smaller y = [q̈; λ]:

    x = T y + t₀,    T = [[I, 0], [M_a, −J_f,aᵀ], [0, I]],    t₀ = [0; h_a; 0],

and the same problem over y is H_y = Tᵀ H T, g_y = Tᵀ (H t₀ + g), C_y = C T with bounds shifted by
C t₀, the equalities the unactuated dynamics rows [M_u, −J_f,uᵀ] y = −h_u (six for a floating base,
none for a fixed base) and the contact rows.  Its solution maps back through x = T y + t₀: the same τ,
q̈ and λ as the full problem (the substitution is exact; the solvers agree to their tolerance).  Every
task and constraint is written once, over x, and transformed here; a torque limit becomes a row of C_y
that changes with M each tick.

Per tick nothing is allocated: every block is preallocated and written in place, the task, contact and
constraint rows through views made once (``wbc.protocol``).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pinocchio as pin

from wbc.protocol import Constraint, Contact, Layout, Task, TickContext
from wbc.relaxation import RowGroup
from wbc.state import RobotState


class QPFormulation:
    """Owns the robot state, the layout and every row block; ``assemble`` fills them for one tick.

    After ``assemble``, the solver's problem is ``H, g, A, b, C, l, u`` over ``n`` variables (x, or y when
    ``eliminate_torques``), and ``full_solution(solution)`` returns x = [q̈; τ; λ].
    """

    def __init__(self, model: pin.Model, tasks: Sequence[Task], contacts: Sequence[Contact] = (),
                 constraints: Sequence[Constraint] = (), regularization: float = 0.0,
                 eliminate_torques: bool = False):
        self.state = RobotState(model)
        nv = model.nv
        na = nv - 6 if self.state.floating_base else nv
        names = [c.name for c in contacts]
        if len(set(names)) != len(names):
            raise ValueError(f"contact names must be unique, got {names}")
        layout = Layout(nv=nv, na=na)
        offset = 0
        for c in contacts:
            layout.contact_offsets[c.name] = offset
            layout.contact_dims[c.name] = c.dim
            offset += c.dim
        self.layout = layout
        self.tasks = list(tasks)
        self.contacts = list(contacts)
        self.constraints = list(constraints)
        if not (np.isfinite(regularization) and regularization >= 0):
            raise ValueError(f"regularization must be finite and >= 0, got {regularization}")
        self.regularization = float(regularization)
        self.eliminate_torques = bool(eliminate_torques)
        for piece in [*self.contacts, *self.tasks, *self.constraints]:
            piece.bind(layout, self.state)
        task_names = [t.name for t in self.tasks]
        if len(set(task_names)) != len(task_names):
            raise ValueError(f"task names must be unique, got {task_names}")
        nx, nf = layout.nx, layout.n_forces
        self.nx = nx
        self.n_in = sum(c.n_in for c in self.contacts) + sum(c.n_in for c in self.constraints)

        # --- the rows over x, written by the pieces through views made here once
        row = 0
        self.task_rows = {}
        for t in self.tasks:
            self.task_rows[t.name] = slice(row, row + t.dim)
            row += t.dim
        self.A_task = np.zeros((row, nx))
        self.b_task = np.zeros(row)
        self.w_task = np.concatenate([np.full(t.dim, t.weight) for t in self.tasks]) if self.tasks else np.zeros(0)
        self._WA = np.zeros_like(self.A_task)
        self._task_views = [(t, self.A_task[self.task_rows[t.name]], self.b_task[self.task_rows[t.name]],
                             self.task_rows[t.name]) for t in self.tasks]
        self.Jc = np.zeros((nf, nv))  # stacked contact Jacobians (rows of J_c q̈ = rc)
        self.Jf = np.zeros((nf, nv))  # stacked force Jacobians: J_fᵀ λ is the contacts' joint torque
        self.rc = np.zeros(nf)
        self.C_x = np.zeros((self.n_in, nx))
        self._C_contact = {c.name: np.zeros((c.n_in, c.dim)) for c in self.contacts}
        self._contact_views = []
        row_in = 0
        for c in self.contacts:
            o = layout.contact_offsets[c.name]
            rows, ineq = slice(o, o + c.dim), slice(row_in, row_in + c.n_in)
            self._contact_views.append((c, rows, ineq, layout.force_slice(c.name)))
            row_in += c.n_in
        self._constraint_views = []
        for con in self.constraints:
            ineq = slice(row_in, row_in + con.n_in)
            self._constraint_views.append((con, ineq))
            row_in += con.n_in
        self.l = np.zeros(self.n_in)  # bounds of the solver's C rows (over x, or over y when eliminated)
        self.u = np.zeros(self.n_in)
        self._l_x, self._u_x = (np.zeros(self.n_in), np.zeros(self.n_in)) if self.eliminate_torques else (self.l, self.u)
        self._eye = {d: np.eye(d) for d in {c.dim for c in self.contacts}}
        self._a = slice(nv - na, nv)  # the actuated rows of the dynamics (and columns of v)

        # --- the solver's problem
        if self.eliminate_torques:
            self.n = nv + nf
            self.n_eq = (nv - na) + nf
            self.T = np.zeros((nx, self.n))  # x = T y + t₀
            self.T[:nv, :nv] = np.eye(nv)
            self.T[nv + na:, nv:] = np.eye(nf)
            self.t0 = np.zeros(nx)
            self._HT = np.zeros((nx, self.n))
            self._Ht0 = np.zeros(nx)
            self.C = np.zeros((self.n_in, self.n))
        else:
            self.n = nx
            self.n_eq = nv + nf
            self.C = self.C_x
        self.H = np.zeros((self.n, self.n))
        self.g = np.zeros(self.n)
        self._Hx = np.zeros((nx, nx)) if self.eliminate_torques else self.H
        self._gx = np.zeros(nx) if self.eliminate_torques else self.g
        self.A = np.zeros((self.n_eq, self.n))
        self.b = np.zeros(self.n_eq)
        if not self.eliminate_torques:  # −Sᵀ in the dynamics rows: constant
            self.A[self._a, layout.tau] = -np.eye(na)
        self._diag = np.diag_indices(nx)
        self.weights_ok = True
        self._weights = [t.weight for t in self.tasks]  # the weights w_task holds (checked at build)
        self._C_written = False
        self._constant_C_x = all(p.constant_matrix for p in [*self.contacts, *self.constraints])
        # which rows of the solver's problem belong to which piece (the fallback names the ones it relaxes)
        self.n_dynamics = self.n_eq - nf  # the first rows of A: the dynamics (all nv, or the unactuated ones)
        self.row_groups = [RowGroup(f"contact {c.name!r}", "contact_rows",
                                    slice(self.n_dynamics + rows.start, self.n_dynamics + rows.stop), equality=True)
                           for c, rows, _, _ in self._contact_views]
        self.row_groups += [RowGroup(f"force bounds of contact {c.name!r}", "force_bounds", ineq)
                            for c, _, ineq, _ in self._contact_views if c.n_in]
        self.row_groups += [RowGroup(con.name, con.group, ineq) for con, ineq in self._constraint_views if con.n_in]

    @property
    def read_out(self) -> tuple[slice, slice, list[tuple[str, slice]]]:
        """Where a result's q̈, τ and each contact's force (by name) sit in x = [q̈; τ; λ]."""
        L = self.layout
        return L.qdd, L.tau, [(c.name, L.force_slice(c.name)) for c in self.contacts]

    @property
    def constant_C(self) -> bool:
        """True when the solver's inequality matrix C is the same every tick (the full formulation with
        built-in constraints; with τ eliminated C = C_x T changes with M): the solver need not get it again."""
        return not self.eliminate_torques and self._constant_C_x

    def update_state(self, q: np.ndarray, v: np.ndarray) -> None:
        self.state.update(q, v)

    def assemble(self, tick: TickContext) -> None:
        """Fill H, g, A, b, C, l, u for the current state (call ``update_state`` first)."""
        st, L = self.state, self.layout
        nv, nf = L.nv, L.n_forces
        self.A_task[:] = 0.0
        changed = False
        for i, (t, A, b, rows) in enumerate(self._task_views):
            t.fill(st, tick, A, b)
            if t.weight != self._weights[i]:  # weights may change between ticks (e.g. a task faded out)
                self._weights[i] = t.weight
                self.w_task[rows] = t.weight
                changed = True
        w = self.w_task
        if changed:  # NaN != NaN: a NaN weight is checked every tick
            self.weights_ok = bool(w.size == 0 or (w.min() >= 0.0 and np.isfinite(w.sum())))
        rewrite_C = not (self._C_written and self._constant_C_x)
        if rewrite_C:
            self.C_x[:] = 0.0
        for c, rows, ineq, cols in self._contact_views:
            Jc = self.Jc[rows]
            c.motion_rows(st, Jc, self.rc[rows])
            C_local = self._C_contact[c.name]
            if rewrite_C:
                C_local[:] = 0.0
            c.force_bounds(C_local, self._l_x[ineq], self._u_x[ineq])
            if rewrite_C:
                self.C_x[ineq, cols] = C_local
            self.Jf[rows] = c.force_jacobian(st, Jc) if c.active else 0.0
        for con, ineq in self._constraint_views:
            con.fill(st, tick, self.C_x[ineq], self._l_x[ineq], self._u_x[ineq])
        self._C_written = True
        if not self.weights_ok:  # a weight changed at run time to a bad value: the caller reports it
            return
        # the cost over x
        np.multiply(self.A_task, w[:, None], out=self._WA)
        Hx, gx = self._Hx, self._gx
        np.matmul(self.A_task.T, self._WA, out=Hx)
        Hx *= 2.0
        if self.regularization:
            Hx[self._diag] += 2.0 * self.regularization
        np.matmul(self._WA.T, self.b_task, out=gx)
        gx *= -2.0
        if self.eliminate_torques:
            self._assemble_eliminated(nv, nf)
        else:
            self._assemble_full(nv, nf)

    def _contact_equalities(self, A: np.ndarray, b: np.ndarray, row0: int, force_col0: int) -> None:
        """The rows J_c q̈ = rc of the active contacts (λ_c = 0 for broken ones), from row ``row0``."""
        for c, rows, _, _ in self._contact_views:
            r = slice(row0 + rows.start, row0 + rows.stop)
            A[r] = 0.0
            if c.active:
                A[r, :self.layout.nv] = self.Jc[rows]
                b[r] = self.rc[rows]
            else:
                A[r, force_col0 + rows.start:force_col0 + rows.stop] = self._eye[c.dim]
                b[r] = 0.0

    def _assemble_full(self, nv: int, nf: int) -> None:
        L, st, A = self.layout, self.state, self.A
        A[:nv, L.qdd] = st.M
        np.negative(self.Jf.T, out=A[:nv, L.forces])
        np.negative(st.h, out=self.b[:nv])
        self._contact_equalities(A, self.b, nv, nv + L.na)

    def _assemble_eliminated(self, nv: int, nf: int) -> None:
        L, st, T = self.layout, self.state, self.T
        a, na = self._a, L.na
        T[nv:nv + na, :nv] = st.M[a]  # τ = M_a q̈ − J_f,aᵀ λ + h_a
        T[nv:nv + na, nv:] = -self.Jf[:, a].T
        self.t0[nv:nv + na] = st.h[a]
        np.matmul(self._Hx, T, out=self._HT)
        np.matmul(T.T, self._HT, out=self.H)
        np.matmul(self._Hx, self.t0, out=self._Ht0)
        self._Ht0 += self._gx
        np.matmul(T.T, self._Ht0, out=self.g)
        np.matmul(self.C_x, T, out=self.C)
        shift = self.C_x @ self.t0
        np.subtract(self._l_x, shift, out=self.l)
        np.subtract(self._u_x, shift, out=self.u)
        n_u = nv - na  # the unactuated dynamics rows (a floating base's six)
        A = self.A
        if n_u:
            A[:n_u, :nv] = st.M[:n_u]
            A[:n_u, nv:] = -self.Jf[:, :n_u].T
            self.b[:n_u] = -st.h[:n_u]
        self._contact_equalities(A, self.b, n_u, nv)

    def full_solution(self, solution: np.ndarray) -> np.ndarray:
        """x = [q̈; τ; λ] of the solver's solution (y mapped through x = T y + t₀ when τ is eliminated)."""
        return self.T @ solution + self.t0 if self.eliminate_torques else solution

    def dynamics_residual(self, x: np.ndarray) -> float:
        """‖M q̈ + h − Sᵀτ − J_fᵀλ‖∞ (N m) of a solution x = [q̈; τ; λ] at the assembled state."""
        st, L = self.state, self.layout
        r = st.M @ x[L.qdd] + st.h - self.Jf.T @ x[L.forces]
        r[self._a] -= x[L.tau]
        return float(np.abs(r).max())
