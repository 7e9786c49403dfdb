"""The QP controller: one QP per tick over x = [q̈; τ; λ], or over [q̈; λ] with τ eliminated
(``wbc.formulation``), and its fallback chain when a tick's QP has no solution.

Fallback chain (each step only when the one before failed):
  1. the QP, warm-started from the previous tick (proxsuite);
  2. the same QP from a cold start (``wbc.solvers.ProxsuiteSolver``);
  3. the QP with the rows of one constraint group relaxed through heavily penalised slacks, group after
     group, then all together (``wbc.relaxation``): status ``RELAXED``, the message names the group that
     gave way and by how much, τ is clipped to the torque limits;
  4. the safe torque (gravity compensation at the last finite configuration plus joint damping, clipped to
     the limits), status ``SOLVER_FAILED``.
The next tick starts again from step 1 (from a cold start), so the controller recovers as soon as the
cause goes away.

Near a singularity (``singularity_check``): every ``singularity_check_period`` ticks — and every tick while
the last check found one — the controller measures how close its primary rows (the active contacts' J_c and
the q̈ rows of the tasks whose weight is at least ``primary_weight_ratio`` of the largest) are to losing rank:
ρ = σ_r / σ_max of their stack, r the rank the rows have by design (``wbc.conditioning``).  Below
``singularity_tolerance`` the tick's status is ``NEAR_SINGULARITY`` (a good tick: the torque is the QP's own
solution) and its message names the rows, ρ, and how far the primary tasks are missed.

Two implementations of the same tick (``path``): the Python formulation, and the compiled tick of
``wbc.native`` for the built-in vocabulary (same QP row for row, one call into C++ per tick).  On the native
path the rare failing tick copies the native rows into the Python formulation and runs the same fallbacks.
With the usual inputs (q and v contiguous float64 arrays of the right sizes, a finite t) the native path
also leaves the input checks of ``Controller._checked`` to the tick (it refuses a non-finite q or v, and the
Python checks then run to say which, exactly as on the Python path), and its conditioning check computes ρ in
C++, going through the Python ``conditioning`` only when ρ is below the tolerance (to name the rows).
"""

from __future__ import annotations

import time
from typing import Mapping, Sequence

import numpy as np
import pinocchio as pin

from wbc import native
from wbc.conditioning import Conditioning, DesignRanks, primary_pieces, primary_rows, ratio_index
from wbc.controller import ControlResult, Controller, Status, ignore_float_errors
from wbc.formulation import QPFormulation
from wbc.protocol import Constraint, Contact, Task, TickContext
from wbc.relaxation import relaxation_candidates, relaxed_problem
from wbc.solvers import DaqpSolver, QPSolver, SolveOutput, make_solver
from wbc.state import has_free_flyer

_FLOAT64 = np.dtype(np.float64)
_CHECKED_STATUSES = (Status.OK, Status.NONFINITE_MEASUREMENT)  # a good tick's, before the conditioning check
_NO_MEASUREMENTS: dict = {}  # what compute's fast lane hands the tick (never written to)
_clock = time.perf_counter  # seconds (one attribute lookup less per reading in the fast lane)


class CheckClock:
    """When the next conditioning check is due (``QPController.singularity_check`` sets both): after
    ``check_countdown`` more good ticks, or at every good tick while ``near_singularity`` (the last check found
    ρ below the tolerance).  On the compiled path the clock is the C++ tick's own (``NativeQP.check_clock``, the
    same two attributes), so that the fast lane counts its ticks off it without Python."""

    __slots__ = ("check_countdown", "near_singularity")

    def __init__(self):
        self.check_countdown, self.near_singularity = 0, False


class QPController(Controller):
    """Whole-body control by quadratic programming.

    Args:
        robot: a ``robots.Robot`` (its ``model`` and ``torque_limits`` are used) or a ``pinocchio.Model``.
        tasks: costs (``tasks.FrameTask``, ``tasks.PostureTask``, ``tasks.ContactForceTask``, ...).
        contacts: ``tasks.PointContact`` objects; their forces are variables of the QP.
        constraints: inequality rows (``tasks.TorqueLimits``, ``tasks.JointPositionLimits``, ...).
        solver: a back-end name (``wbc.solvers.backend_names()``, or ``"eiquadprog"``: ``wbc.native``) or a
            ``QPSolver`` object; proxsuite and eiquadprog run on either path.
        dt: control period (s), used by the limit rows and the force integrators.
        torque_limits: the limits used by the safe torque and the relaxed fallback (default: the robot's).
        regularization: ε of the cost ε‖x‖² (see ``wbc.formulation``).
        eliminate_torques: solve over [q̈; λ] and recover τ from the actuated dynamics rows (same answer,
            a smaller QP; see ``wbc.formulation``).
        path: "auto" runs the compiled tick (``wbc.native``) when every task, contact and constraint and the
            solver have a native counterpart, else the Python formulation; "python" or "native" forces one
            ("native" raises ValueError saying what has no counterpart).  ``self.path`` and every
            ``ControlResult.path`` say which runs.
    """

    name = "qp"
    #: ρ below which a tick reports ``Status.NEAR_SINGULARITY`` (instances may set their own)
    singularity_tolerance: float = 1e-2
    #: ticks between two conditioning checks while the last one found nothing (every tick while it did)
    singularity_check_period: int = 10
    #: a task's rows are primary when its weight is at least this fraction of the largest task weight
    primary_weight_ratio: float = 1e-2

    def __init__(self, robot, tasks: Sequence[Task], contacts: Sequence[Contact] = (),
                 constraints: Sequence[Constraint] = (), solver: str | QPSolver = "proxsuite", dt: float = 1e-3,
                 torque_limits=None, regularization: float = 0.0, name: str = "qp",
                 eliminate_torques: bool = False, path: str = "auto"):
        model = robot if isinstance(robot, pin.Model) else robot.model
        if torque_limits is None:  # a bare model: its effort limits on the actuated joints (not the free flyer)
            skip = 6 if has_free_flyer(model) else 0
            torque_limits = robot.torque_limits if hasattr(robot, "torque_limits") else model.effortLimit[skip:]
        super().__init__(model, torque_limits)
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"control period dt must be > 0 (s), got {dt}")
        self.name = name
        self.dt = float(dt)
        self.formulation = QPFormulation(model, tasks, contacts, constraints, regularization, eliminate_torques)
        if solver == "eiquadprog":  # a native back end, also usable by the Python path
            self.solver = native.EiquadprogSolver()
        else:
            self.solver = make_solver(solver) if isinstance(solver, str) else solver
        self._native = self._native_tick(path)
        self.last_x: np.ndarray | None = None  # the last solution, x = [q̈; τ; λ]
        self._relaxed_solver = DaqpSolver()  # cold each time (see wbc.relaxation)
        # what a relaxed solution's torques are clipped to: the tightest torque-limit rows, else the robot's
        tau_max = np.array(self.torque_limits, dtype=float)
        for con in self.formulation.constraints:
            if con.group == "torque_limits":
                tau_max = np.minimum(tau_max, con.limits)
        self._clip_limits = tau_max
        self._read_out = self.formulation.read_out  # where the result's pieces sit in x
        self._check_clock = CheckClock() if self._native is None else self._native.check_clock  # singularity_check
        self._design_ranks = DesignRanks(self.formulation)  # the primary rows' rank by design (conditioning)
        # the compiled path's own input checks (_checked) and conditioning ratio (singularity_check), unless a
        # subclass changes what they stand for
        cls = type(self)
        self._native_checks = (self._native is not None and cls._compute is QPController._compute
                               and cls._compute_native is QPController._compute_native)
        self._native_conditioning = self._native is not None and cls.conditioning is QPController.conditioning
        self._state_shapes = ((self.nq,), (self.nv,))
        # compute's fast lane: the compiled tick with the checks in C++, unless a subclass changes a step of it
        self._fast_lane = (self._native_checks and self._native_conditioning and cls.compute is QPController.compute
                           and cls._checked is QPController._checked and cls._result is QPController._result
                           and cls.singularity_check is QPController.singularity_check)
        self._run = self._native._run_record if self._fast_lane else None

    @property
    def contacts(self) -> list[Contact]:
        return self.formulation.contacts

    @property
    def tasks(self) -> list[Task]:
        return self.formulation.tasks

    def _native_tick(self, path: str) -> "native.NativeQP | None":
        """The compiled tick when ``path`` asks for it and everything has a native counterpart (see __init__);
        it runs ``self.solver``'s back end with its settings."""
        if path not in ("auto", "python", "native"):
            raise ValueError(f"path must be 'auto', 'python' or 'native', got {path!r}")
        if path == "python":
            return None
        why = native.unsupported(self.formulation, self.solver)
        if why:
            if path == "native":
                raise ValueError(f"{self.name}: no native tick: {why}")
            return None
        self.path = "native"
        return native.NativeQP(self.formulation, self.solver, self.dt)

    def reset(self) -> None:
        self.solver.reset()
        for t in self.formulation.tasks:
            t.reset()
        if self._native is not None:
            self._native.reset()
        self.last_x = None
        self._check_clock.check_countdown, self._check_clock.near_singularity = 0, False

    def recover(self) -> None:
        """The tasks forget their integrators (``Task.forget_integrators``), the solver its warm start; the
        tasks' captured state (a swing's start) and the contacts' ramps stay."""
        self.solver.reset()
        for t in self.formulation.tasks:
            t.forget_integrators()
        if self._native is not None:
            self._native.reset()  # the C++ side: a cold solver and the force integrators at zero (it captures nothing)
        self.last_x = None

    def check_feasible(self, q, v=None, t: float = 0.0) -> None:
        """Solve once at (q, v) and raise ValueError if the task set is infeasible there (a build-time check)."""
        v = np.zeros(self.nv) if v is None else v
        result = self.compute(q, v, t)
        if not result.ok:
            raise ValueError(f"{self.name}: infeasible task set at the given state: {result.status.value}: {result.message}")
        self.reset()

    def _compute(self, q: np.ndarray, v: np.ndarray, t: float, measured: Mapping[str, np.ndarray]) -> ControlResult:
        if self._native is not None:
            return self._compute_native(q, v, t, measured)
        f = self.formulation
        clean, status, message = self.clean_measurements(measured)
        t0 = _clock()
        f.update_state(q, v)
        t1 = _clock()
        f.assemble(TickContext(t=t, measured=clean, dt=self.dt))
        t2 = _clock()
        if not f.weights_ok:
            return self._invalid_weights(q, v)
        check = float(f.b_task.sum()) + float(f.b.sum())
        if check - check != 0.0:
            return self._nonfinite_reference(q, v)
        out = self.solver.solve(f.H, f.g, f.A, f.b, f.C, f.l, f.u, C_unchanged=f.constant_C)
        timings = {"update": t1 - t0, "assembly": t2 - t1, "solve": out.solve_time}
        if not out.ok:
            return self._relaxed(q, v, out, timings)
        x = f.full_solution(out.x)
        check = float(x.sum())
        if check - check != 0.0:
            return self.safe_result(q, v, Status.NONFINITE_SOLUTION, f"{self.solver.name} returned NaN/inf")
        self.last_x = x
        return self._result(x, status, message, out.iterations, timings)

    def _invalid_weights(self, q: np.ndarray, v: np.ndarray) -> ControlResult:
        bad = [t.name for t in self.formulation.tasks if not (np.isfinite(t.weight) and t.weight >= 0)]
        return self.safe_result(q, v, Status.INVALID_TASK, f"task weights must be finite and >= 0: {bad}")

    def _nonfinite_reference(self, q: np.ndarray, v: np.ndarray) -> ControlResult:
        f = self.formulation
        bad = [n for n, rows in f.task_rows.items() if not np.all(np.isfinite(f.b_task[rows]))]
        return self.safe_result(q, v, Status.NONFINITE_REFERENCE, f"non-finite target in {bad or 'contact rows'}")

    def compute(self, q, v, t: float = 0.0, measured_forces: Mapping[str, np.ndarray] | None = None) -> ControlResult:
        """``Controller.compute``; on the compiled path with the usual inputs, its fast lane: one call into C++
        checks the measured forces (a dict of finite float64 3-vectors), writes the inputs (numpy's floating-point
        errors silenced while any Python code of theirs runs: a reference's call, a conversion), checks q, v and
        t, runs the tick, and makes an OK tick's ControlResult (the fields ``_result`` gives it) unless its
        conditioning check is due, which ``_native_outcome`` then runs; the Python checks are made in C++.
        Anything else — an input the call refuses, a tick that is not OK — is handed on to the usual way from
        where the tick stopped, so that each reference is read at most once per tick."""
        run = self._run  # the fast lane's call, None off it
        if run is None:
            return Controller.compute(self, q, v, t, measured_forces)
        start = _clock()
        try:  # refuses q, v that are not contiguous float64 (TypeError)
            out = run(q, v, t, _NO_MEASUREMENTS if measured_forces is None else measured_forces, start)
        except Exception as exc:  # nothing was solved
            if not (self._usual_state(q, v) and isinstance(t, (float, int))):
                return Controller.compute(self, q, v, t, measured_forces)  # the usual checks say what is wrong
            result = self._guarded(q, v, self._raised_while_writing_inputs, q, v, t, exc)
        else:
            if out.__class__ is ControlResult:  # an OK tick, its check not due: the record made in C++
                self._last_finite_q = self._native.q_last
                self.last_x = out.qdd.base  # the fresh x whose views the record holds
                return out
            code = out  # a status code: an OK tick whose conditioning check is due, or any other
            if code == native.UNUSUAL_MEASUREMENT:  # nothing written or run: the usual checks say what it is
                return Controller.compute(self, q, v, t, measured_forces)
            if code == native.NONFINITE_STATE:  # the tick ran nothing past its inputs: the usual checks say which
                result = self._guarded(q, v, Controller._checked, self, q, v, t, None)
            else:
                self._last_finite_q = self._native.q_last
                self._native.call_time = _clock() - start
                result = self._guarded(q, v, self._native_outcome, code, q, v, Status.OK, "")
        result.timings["total"] = _clock() - start
        return result

    def _usual_state(self, q, v) -> bool:
        """q and v contiguous, aligned float64 arrays of sizes nq and nv: what the compiled tick's calls take as
        they are."""
        return (type(q) is np.ndarray and type(v) is np.ndarray and q.dtype is _FLOAT64 and v.dtype is _FLOAT64
                and (q.shape, v.shape) == self._state_shapes and q.flags.c_contiguous and v.flags.c_contiguous
                and q.flags.aligned and v.flags.aligned)

    def _raised_while_writing_inputs(self, q: np.ndarray, v: np.ndarray, t, exc: Exception) -> ControlResult:
        """A reference raised in the fast lane's call: what ``_checked`` makes of it (the state's own status when
        q or v is not finite, else INTERNAL_ERROR at q, which becomes the last finite configuration)."""
        if not (np.isfinite(q).all() and np.isfinite(v).all()):
            return Controller._checked(self, q, v, t, None)  # it returns before computing anything
        self._last_finite_q = q.copy()
        return self.safe_result(q, v, Status.INTERNAL_ERROR, f"{type(exc).__name__}: {exc}")

    def _guarded(self, q, v, step, *args) -> ControlResult:
        """``step(*args)`` as ``Controller.compute`` runs a tick: numpy's floating-point errors silenced, and any
        exception turned into the safe torque with INTERNAL_ERROR."""
        try:
            with ignore_float_errors():
                return step(*args)
        except Exception as exc:
            return self.safe_result(q, v, Status.INTERNAL_ERROR, f"{type(exc).__name__}: {exc}")

    def _checked(self, q, v, t, measured_forces) -> ControlResult:
        """On the compiled path with the usual inputs (contiguous float64 arrays q [nq] and v [nv], a finite t
        in s), the tick checks q and v itself and keeps the last finite q (``Controller._checked``'s checks,
        made in C++); any other input, or a q or v the tick refuses, goes through ``Controller._checked``."""
        n = self._native
        if not (self._native_checks and self._usual_state(q, v)):
            return super()._checked(q, v, t, measured_forces)
        time_s = float(t)
        if time_s - time_s != 0.0:  # a NaN or an inf
            return super()._checked(q, v, t, measured_forces)
        try:
            clean, status, message = self.clean_measurements(measured_forces)
            code = n.tick(q, v, time_s, clean)  # the inputs are written before the tick checks q and v
        except Exception:
            if np.isfinite(q).all() and np.isfinite(v).all():  # Controller._checked would have raised it likewise
                self._last_finite_q = q.copy()
                raise
            return super()._checked(q, v, t, measured_forces)  # it returns before computing anything
        if code == native.NONFINITE_STATE:  # the Python checks say which, and keep the last finite q
            return super()._checked(q, v, t, measured_forces)
        self._last_finite_q = n.q_last  # a view of the C++ buffer holding the last finite q (copied each tick)
        # an OK tick's x is finite (checked in C++), so is its τ: Controller._checked's check of τ holds
        return self._native_outcome(code, q, v, status, message)

    def _compute_native(self, q: np.ndarray, v: np.ndarray, t: float,
                        measured: Mapping[str, np.ndarray]) -> ControlResult:
        """The tick on the compiled path: one call into C++; its rare failures go through the Python fallbacks
        on the same rows (``wbc.native``'s ``export``)."""
        n = self._native
        clean, status, message = self.clean_measurements(measured)
        if not (q.flags.c_contiguous and v.flags.c_contiguous and q.flags.aligned and v.flags.aligned):
            q, v = np.require(q, requirements="CA"), np.require(v, requirements="CA")
        code = n.tick(q, v, t, clean)
        if code == native.NONFINITE_STATE:  # not reached: Controller._checked let only a finite state through
            return self.safe_result(q, v, Status.NONFINITE_STATE, "q or v holds NaN or inf")
        return self._native_outcome(code, q, v, status, message)

    def _native_outcome(self, code: int, q: np.ndarray, v: np.ndarray, status: Status, message: str) -> ControlResult:
        """The result of a native tick that ran (status code ``code``; ``status``, ``message``: what the measured
        forces gave): the solution, or the Python fallbacks on the exported rows."""
        n = self._native
        update, assembly, solve, iterations, inputs = n.info.tolist()
        timings = {"update": update, "assembly": assembly, "solve": solve, "inputs": inputs,
                   "native_call": n.call_time - inputs}
        if code == native.OK:
            x = n.x.copy()
            self.last_x = x
            return self._result(x, status, message, int(iterations), timings)
        n.export()
        if code == native.INVALID_WEIGHT:
            return self._invalid_weights(q, v)
        if code == native.NONFINITE_REFERENCE:
            return self._nonfinite_reference(q, v)
        if code == native.SOLVER_FAILED:
            failed = SolveOutput(None, False, n.solver_status, n.iterations, solve)
            return self._relaxed(q, v, failed, timings)
        return self.safe_result(q, v, Status.NONFINITE_SOLUTION, f"{self.solver.name} returned NaN/inf")

    def _result(self, x: np.ndarray, status: Status, message: str, iterations: int, timings: dict) -> ControlResult:
        if status in _CHECKED_STATUSES:  # the conditioning check when it is due (singularity_check)
            clock = self._check_clock
            clock.check_countdown -= 1
            if clock.near_singularity or clock.check_countdown <= 0:
                status, message = self.singularity_check(x, status, message)
        qdd, tau, forces = self._read_out  # views of x, a fresh array each tick
        # positional: tau, qdd, forces, status, message, iterations, timings, path (a keyword call costs more)
        return ControlResult(x[tau], x[qdd], {name: x[sl] for name, sl in forces} if forces else {}, status, message,
                             iterations, timings, self.path)

    def _relaxed(self, q: np.ndarray, v: np.ndarray, failed, timings: dict) -> ControlResult:
        """Steps 3 and 4 of the fallback chain (module docstring)."""
        f = self.formulation
        why = f"{self.solver.name}: {failed.status}"
        iterations, solve_time = failed.iterations, failed.solve_time
        for groups in relaxation_candidates(f.row_groups):
            p = relaxed_problem(f.H, f.g, f.A, f.b, f.C, f.l, f.u, groups)
            self._relaxed_solver.reset()
            out = self._relaxed_solver.solve(p.H, p.g, p.A, p.b, p.C, p.l, p.u)
            iterations, solve_time = iterations + max(out.iterations, 0), solve_time + out.solve_time
            if out.ok:
                break
        timings["solve"] = solve_time
        if not out.ok:
            res = self.safe_result(q, v, Status.SOLVER_FAILED, f"{why}; no relaxation of its constraints solved either")
            res.iterations, res.timings = iterations, timings
            return res
        x = f.full_solution(out.x[:p.n])
        L = f.layout
        x[L.tau] = np.clip(x[L.tau], -self._clip_limits, self._clip_limits)
        self.last_x = x
        violated = p.violations(out.x)
        if violated:
            named = ", ".join(f"{name} (by up to {s:.3g})" for name, s in violated.items())
            message = f"{why}: infeasible; relaxed {named}; torques clipped to the limits"
        else:
            message = f"{why}; solved again with {', '.join(p.slack_of)} relaxed, none of it violated"
        return self._result(x, Status.RELAXED, message, iterations, timings)

    # ------------------------------------------------------------------ near a singularity
    def conditioning(self) -> Conditioning:
        """ρ = σ_r/σ_max of the primary rows at the last assembled tick (see ``Conditioning`` and
        ``wbc.conditioning``): the active contacts' J_c and the q̈ blocks of the tasks whose weight is at least
        ``primary_weight_ratio`` of the largest task weight (tasks without q̈ columns, such as force tasks and
        torque regularisation, add nothing), r the rank they have by design.  Near a kinematic singularity these
        rows lose rank together (docs/REFERENCES.md [28]: force and motion can both be realised only away from
        it).  On the native path the last tick's rows are first copied into the Python formulation.  One SVD of
        a (rows x nv) matrix (and, the first time a set of rows is primary, the measure of its design rank)."""
        f = self.formulation
        if self._native is not None:
            self._native.export()
        pieces = primary_pieces(f, self.primary_weight_ratio)
        if not pieces:
            return Conditioning(1.0, 0.0, 0.0, (), np.zeros(f.layout.nv))
        B, owners = primary_rows(f, pieces)
        U, sv, Vt = np.linalg.svd(B, full_matrices=False)
        rank = self._design_ranks.rank(pieces)
        if sv[0] <= 0.0:
            return Conditioning(1.0, 0.0, 0.0, (), np.zeros(f.layout.nv), rank)
        i = ratio_index(sv, rank)
        rows = tuple(dict.fromkeys(o for o, u in zip(owners, U[:, i]) if abs(u) > 0.1))
        return Conditioning(float(sv[i] / sv[0]), float(sv[i]), float(sv[0]), rows, Vt[i].copy(), rank)

    def _native_ratio(self) -> float:
        """``conditioning().ratio`` computed by the compiled tick (the same rows and design rank, no copy into
        Python); the design rank of a set of rows it has not been given yet is measured here first."""
        nat = self._native
        ratio = nat.conditioning(self.primary_weight_ratio)
        if ratio < 0.0:  # the tick's sign that it has no design rank for its primary rows
            pieces = nat.primary_pieces(self.primary_weight_ratio)
            nat.set_design_rank(pieces, self._design_ranks.rank(pieces))
            ratio = nat.conditioning(self.primary_weight_ratio)
        return ratio

    def singularity_check(self, x: np.ndarray, status: Status, message: str) -> tuple[Status, str]:
        """The status and message of a good tick with solution x after the conditioning check:
        ``NEAR_SINGULARITY`` (an OK tick) or the message extended (a NONFINITE_MEASUREMENT one) when
        ρ < ``singularity_tolerance``.  A good tick runs it when it is due (``_result``): every
        ``singularity_check_period`` ticks, and every tick while the last check found ρ below the tolerance; far
        from any singularity a tick pays one check per period (one small SVD, or on the compiled path the
        eigenvalues of the rows' Gram matrix when they settle it), and nothing in between."""
        clock = self._check_clock
        clock.check_countdown = int(self.singularity_check_period)
        if self._native_conditioning:  # ρ in C++ (the same rows, the same ratio); the Python one to name the rows
            if self._native_ratio() >= self.singularity_tolerance:
                clock.near_singularity = False
                return status, message
        cond = self.conditioning()
        clock.near_singularity = bool(cond.ratio < self.singularity_tolerance)
        if not clock.near_singularity:
            return status, message
        f = self.formulation
        n_contacts = len(f.contacts)
        pieces = primary_pieces(f, self.primary_weight_ratio)
        primary_tasks = [f.tasks[p - n_contacts] for p in pieces if p >= n_contacts]
        missed = [f"{t.name} {np.linalg.norm(f.A_task[f.task_rows[t.name]] @ x - f.b_task[f.task_rows[t.name]]):.3g}"
                  for t in primary_tasks]
        text = (f"near a singularity: the primary contact and task rows nearly lose rank (σ_min/σ_max = {cond.ratio:.3g} "
                f"< {self.singularity_tolerance:g}, σ_min = {cond.sigma_min:.3g}), mostly along {' and '.join(cond.rows)}"
                + (f"; primary tasks missed by (‖A x − b‖): {', '.join(missed)}" if missed else ""))
        if status == Status.OK:
            return Status.NEAR_SINGULARITY, text
        return status, f"{message}; {text}"
