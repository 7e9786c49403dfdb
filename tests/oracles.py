"""Independent oracles for the tests: constrained dynamics by a dense KKT solve, the projector by numpy's
SVD pseudo-inverse, and the identities of Aghili's and Mistry–Righetti's projected dynamics written term
by term as in docs/REFERENCES.md (never through the package's own QR factors)."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from wbc.hybrid.laws.projector import ContactProjection


def kkt(M, h, tau, Jc, b_c, Jf=None):
    """The constrained dynamics: [[M, −J_fᵀ], [J_c, 0]] [q̈; λ] = [τ − h; b_c], J_f = J_c unless given (a sliding
    contact's force Jacobian (n − μŝ)ᵀJ_lin).  Returns (q̈, λ)."""
    n = M.shape[0]
    Jc = np.atleast_2d(np.asarray(Jc, float)).reshape(-1, n)
    Jf = Jc if Jf is None else np.atleast_2d(np.asarray(Jf, float)).reshape(-1, n)
    m = Jc.shape[0]
    K = np.block([[M, -Jf.T], [Jc, np.zeros((m, m))]])
    x = np.linalg.solve(K, np.concatenate([np.asarray(tau, float) - h, np.asarray(b_c, float).reshape(m)]))
    return x[:n], x[n:]


def null_projector(Jc):
    """I − J_c⁺J_c by numpy's SVD pseudo-inverse."""
    return np.eye(Jc.shape[1]) - np.linalg.pinv(Jc) @ Jc


def aghili_inertia(M: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Aghili's M_C = M + PM − (PM)ᵀ (invertible, not symmetric: M_C − M = PM − MP is skew)."""
    PM = P @ M
    return M + PM - PM.T


def constrained_inverse_inertia(M: np.ndarray, Jc: np.ndarray) -> np.ndarray:
    """M⁻¹ − M⁻¹J_cᵀ(J_c M⁻¹ J_cᵀ)⁻¹ J_c M⁻¹, through a Cholesky factor of M (no explicit inverse)."""
    L = sla.cho_factor(M)
    Minv = sla.cho_solve(L, np.eye(M.shape[0]))
    if Jc.shape[0] == 0:
        return Minv
    MiJt = sla.cho_solve(L, Jc.T)
    A = Jc @ MiJt
    return Minv - MiJt @ np.linalg.solve(A, MiJt.T)


def aghili_forward_dynamics(M, h, tau, proj: ContactProjection):
    """Aghili 2005, review eq. (24)-(25) in this package's sign convention: (q̈, J_cᵀλ)."""
    P = proj.P
    MC = aghili_inertia(M, P)
    w = np.asarray(tau) - np.asarray(h)
    qdd = np.linalg.solve(MC, P @ w + M @ proj.c)
    Jt_lam = M @ qdd - w
    return qdd, Jt_lam


def aghili_contact_torque(M, h, tau, proj: ContactProjection) -> np.ndarray:
    """J_cᵀλ = (M M_C⁻¹ P − I)(τ − h) + M M_C⁻¹ M c, the closed form of review eq. (25) (docs/REFERENCES.md) (same value as
    ``aghili_forward_dynamics``'s second output, computed term by term)."""
    MC = aghili_inertia(M, proj.P)
    w = np.asarray(tau) - np.asarray(h)
    return M @ np.linalg.solve(MC, proj.P @ w) - w + M @ np.linalg.solve(MC, M @ proj.c)


def mistry_forward_dynamics(M, h, tau, proj: ContactProjection) -> np.ndarray:
    """q̈ from M_c q̈ + P h − c = P τ, M_c = P M + I − P (written out, not the package's ``mistry_inertia``)."""
    Mc = proj.P @ M + np.eye(M.shape[0]) - proj.P
    return np.linalg.solve(Mc, proj.P @ (np.asarray(tau) - np.asarray(h)) + proj.c)
