"""The native eiquadprog back end (``wbc.native.EiquadprogSolver``, native/src/solvers.cpp): each solve first
tries the last solve's active set through one KKT solve and keeps it only when it is optimal; equality rows
that eiquadprog refuses as dependent go to proxsuite.  Oracles: a fresh solver (eiquadprog from scratch) on the
same QP, the KKT conditions themselves, proxsuite's solution."""

from __future__ import annotations

import numpy as np
import pytest

from tasks import ForceRegularization, FrameTask, PointContact, PostureTask, TorqueLimits, TorqueRegularization
from tests.conftest import cached_robot
from tests.test_native import panda_pose
from tests.test_solvers import reference_qp
from wbc import QPController, native

pytestmark = pytest.mark.skipif(not native.AVAILABLE, reason=native.UNAVAILABLE)


def fresh(H, g, A, b, C, l, u):
    """The solution eiquadprog finds from scratch (a new solver, no active set to try)."""
    out = native.EiquadprogSolver().solve(H, g, A, b, C, l, u)
    assert out.ok and out.iterations > 0, out.status
    return out.x


def kkt_violation(x, H, g, A, b, C, l, u) -> float:
    """The largest violation of the primal conditions (A x = b, l ≤ C x ≤ u)."""
    c = C @ x
    return float(max(np.abs(A @ x - b).max(initial=0.0), np.max(l - c, initial=0.0), np.max(c - u, initial=0.0)))


def test_the_same_qp_twice_is_solved_on_the_active_set():
    qp = reference_qp()
    s = native.EiquadprogSolver()
    first = s.solve(*qp)
    second = s.solve(*qp)
    assert first.ok and second.ok
    assert first.iterations > 0 and second.iterations == 0  # the second one: one KKT solve, no iteration
    np.testing.assert_allclose(second.x, first.x, rtol=0, atol=1e-12)


def test_a_new_active_constraint_falls_back_to_the_full_solve():
    H, g, A, b, C, l, u = reference_qp()
    s = native.EiquadprogSolver()
    x0 = s.solve(H, g, A, b, C, l, u).x
    c = C @ x0
    inactive = [i for i in range(len(c)) if np.isfinite(u[i]) and c[i] < u[i] - 1e-3]
    assert inactive
    i = inactive[0]
    u2 = u.copy()
    u2[i] = c[i] - 0.05  # the old optimum now violates row i: the guess must be refused
    out = s.solve(H, g, A, b, C, l, u2)
    assert out.ok and out.iterations > 0
    np.testing.assert_allclose(out.x, fresh(H, g, A, b, C, l, u2), rtol=0, atol=1e-10)
    assert abs(C[i] @ out.x - u2[i]) < 1e-9  # row i is active at the new optimum


def test_a_guess_whose_multiplier_turns_negative_is_refused():
    H, g, A, b, C, l, u = reference_qp()
    s = native.EiquadprogSolver()
    x0 = s.solve(H, g, A, b, C, l, u).x
    c = C @ x0
    active = [i for i in range(len(c)) if abs(c[i] - u[i]) < 1e-9 or abs(c[i] - l[i]) < 1e-9]
    assert active
    i = active[0]
    # pull the unconstrained minimiser far to the feasible side of row i: it stops being active
    sign = -1.0 if abs(c[i] - u[i]) < 1e-9 else 1.0
    g2 = g - 50.0 * sign * H @ np.linalg.lstsq(H, C[i], rcond=None)[0]
    out = s.solve(H, g2, A, b, C, l, u)
    assert out.ok
    np.testing.assert_allclose(out.x, fresh(H, g2, A, b, C, l, u), rtol=0, atol=1e-9)


def test_a_drifting_sequence_matches_fresh_solves_on_either_route():
    """200 ticks of a QP whose cost and bounds drift (as a controller's do): every solution equals the one from
    scratch, and both routes (the active set kept, and the full solve when it changed) are taken."""
    rng = np.random.default_rng(3)
    H, g, A, b, C, l, u = reference_qp()
    s = native.EiquadprogSolver()
    kept = solved = 0
    for k in range(200):
        gk = g + 0.8 * np.sin(0.05 * k + np.arange(g.size))
        uk = u + 0.05 * rng.normal(size=u.size) * np.isfinite(u)
        out = s.solve(H, gk, A, b, C, l, uk)
        assert out.ok, out.status
        np.testing.assert_allclose(out.x, fresh(H, gk, A, b, C, l, uk), rtol=0, atol=1e-9)
        assert kkt_violation(out.x, H, gk, A, b, C, l, uk) < 1e-9
        kept += out.iterations == 0
        solved += out.iterations > 0
    assert kept > 20 and solved > 20, (kept, solved)


def test_reset_forgets_the_active_set():
    qp = reference_qp()
    s = native.EiquadprogSolver()
    s.solve(*qp)
    s.reset()
    assert s.solve(*qp).iterations > 0


def test_dependent_held_rows_fall_back_to_eiquadprog():
    """A repeated equality row: the KKT solve refuses it (a singular Schur complement) and eiquadprog solves
    from scratch, with the outcome of a fresh solver."""
    H, g, A, b, C, l, u = reference_qp()
    A2, b2 = np.vstack([A, A[:1]]), np.concatenate([b, b[:1]])
    s = native.EiquadprogSolver()
    assert s.solve(H, g, A, b, C, l, u).ok
    out = s.solve(H, g, A2, b2, C, l, u)
    ref = native.EiquadprogSolver().solve(H, g, A2, b2, C, l, u)
    assert out.iterations > 0 and (out.ok, out.status) == (ref.ok, ref.status)
    if ref.ok:
        np.testing.assert_allclose(out.x, ref.x, rtol=0, atol=1e-12)


def test_dependent_equalities_eiquadprog_refuses_are_solved_by_proxsuite():
    """Equality rows of which one is the sum of two others (exactly, in floating point): eiquadprog refuses them
    as redundant; the back end then solves the same QP with proxsuite, and says so in its status."""
    H = np.diag([2.0, 3.0, 4.0, 5.0])
    g = np.array([1.0, -1.0, 0.5, 0.0])
    A = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0]])
    b = np.array([1.0, 2.0, 3.0])
    C, l, u = np.array([[0.0, 0.0, 1.0, 1.0]]), np.array([-np.inf]), np.array([-1.0])
    out = native.EiquadprogSolver().solve(H, g, A, b, C, l, u)
    assert out.ok and out.status.startswith("EIQUADPROG_FAST_REDUNDANT_EQUALITIES, then proxsuite"), out.status
    # oracle: the independent rows alone give the same optimum (the third row is implied)
    ref = fresh(H, g, A[:2], b[:2], C, l, u)
    np.testing.assert_allclose(out.x, ref, rtol=0, atol=1e-8)
    assert kkt_violation(out.x, H, g, A, b, C, l, u) < 1e-8


def test_two_point_contacts_on_one_tool_solve_on_either_path():
    """A controller whose contact rows are dependent (two point contacts at the same frame, the case of several
    corners of one rigid sole): with eiquadprog it solves (through proxsuite) and agrees with proxsuite's own."""
    panda = cached_robot("panda", "table")
    table = panda.surface("table")

    def make():
        contacts = [PointContact.on_surface(name, panda.tool_frame, table, mu=0.5, offset=panda.tool_radius)
                    for name in ("a", "b")]
        tasks = [FrameTask(panda.tool_frame, orientation=panda_pose(panda).rotation, mask=(0, 0, 0, 1, 1, 1)),
                 PostureTask(panda.q0, weight=1e-3),
                 TorqueRegularization(1e-6), ForceRegularization(1e-4)]
        return tasks, contacts, [TorqueLimits(panda.torque_limits)]

    q, v = panda.q0, np.zeros(panda.nv)
    reference = QPController(panda, *make(), path="python").compute(q, v)
    assert reference.ok, reference.message
    for path in ("python", "native"):
        for eliminate in (False, True):
            ctrl = QPController(panda, *make(), path=path, solver="eiquadprog", eliminate_torques=eliminate)
            for _ in range(3):  # the next ticks solve the same way (no stale active set)
                res = ctrl.compute(q, v)
                assert res.ok, (path, eliminate, res.message)
                np.testing.assert_allclose(res.tau, reference.tau, rtol=1e-6, atol=1e-6)
                if path == "native":  # the rows really are the ones eiquadprog refuses
                    assert ctrl._native.solver_status.startswith("EIQUADPROG_FAST_REDUNDANT_EQUALITIES, then")
