"""The native eiquadprog back end (``wbc.native.EiquadprogSolver``, native/src/solvers.cpp): each solve first
tries the last solve's active set through one KKT solve and keeps it only when it is optimal.  Oracle: a fresh
solver (eiquadprog from scratch) on the same QP, and the KKT conditions themselves."""

from __future__ import annotations

import numpy as np
import pytest

from wbc import native
from tests.test_solvers import reference_qp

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
