"""The linear algebra the projector laws share: P, C q̇, M_C, M_c, and the constrained dynamics.

Conventions (see ``wbc.laws``): n joints, m contact rows, J_c (m x n) the stacked contact Jacobian of full
row rank, λ (m) the contact force *on the robot*.  Constrained dynamics:

    M q̈ + h = τ + J_cᵀ λ,        J_c q̈ = b_c                                               (D)

with b_c = a* − J̇_c v the contact rows' right-hand side (a* = 0 for a rigid contact without drift
stabilisation, then b_c = −J̇_c v).  From the QR decomposition J_cᵀ = Q [R; 0] = Q_c R (Q = [Q_c Q_u]
orthogonal, R m x m upper triangular):

    J_c⁺ = Q_c R⁻ᵀ,   (J_cᵀ)⁺ = R⁻¹ Q_cᵀ,   P = I − J_c⁺ J_c = Q_u Q_uᵀ                          (22)

(P symmetric, idempotent, P J_cᵀ = 0: the projector onto the permissible motions N(J_c)), and

    c = J_c⁺ b_c,   so that every q̈ satisfying the contact rows has (I − P) q̈ = c;

for b_c = −J̇_c v this is Aghili's C q̇ with C = −J_c⁺ J̇_c.  Everything here is written with c instead
of C q̇ so that the laws keep the same contact rows (drift stabilisation included) as the QP.

Aghili 2005 (review eq. 23-25):   P M q̈ = P(τ − h),  M_C = M + PM − (PM)ᵀ,
    q̈ = M_C⁻¹ [P(τ − h) + M c],   J_cᵀλ = (M M_C⁻¹ P − I)(τ − h) + M M_C⁻¹ M c.
Mistry–Righetti 2011 (review eq. 26):  M_c = P M + I − P,  M_c q̈ + P h − c = P τ.
Both give the constrained inverse inertia  M_C⁻¹P = M_c⁻¹P = M⁻¹ − M⁻¹J_cᵀ(J_c M⁻¹ J_cᵀ)⁻¹J_c M⁻¹.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

RANK_TOL = 1e-10  # relative tolerance on singular values / diag(R) below which a matrix counts as singular


class SingularLaw(np.linalg.LinAlgError):
    """A closed-form law met a singular (or rank-deficient) matrix it must invert."""


@dataclass
class ContactProjection:
    """J_c, its QR decomposition and what follows from it (see the module docstring)."""

    Jc: np.ndarray  # m x n
    Qc: np.ndarray  # n x m, orthonormal basis of R(J_cᵀ)
    Qu: np.ndarray  # n x (n − m), orthonormal basis of N(J_c)
    R: np.ndarray  # m x m upper triangular, J_cᵀ = Q_c R
    P: np.ndarray  # n x n, Q_u Q_uᵀ
    c: np.ndarray  # n, J_c⁺ b_c

    @property
    def m(self) -> int:
        return self.Jc.shape[0]

    @property
    def n(self) -> int:
        return self.Jc.shape[1]

    def pinv(self) -> np.ndarray:
        """J_c⁺ = Q_c R⁻ᵀ (n x m)."""
        return np.linalg.solve(self.R, self.Qc.T).T

    def force_from_joint(self, w: np.ndarray) -> np.ndarray:
        """(J_cᵀ)⁺ w = R⁻¹ Q_cᵀ w: the λ with J_cᵀλ = (I − P) w."""
        return np.linalg.solve(self.R, self.Qc.T @ w)


def contact_projection(Jc: np.ndarray, b_c: np.ndarray | None = None) -> ContactProjection:
    """Decompose J_c (m x n, full row rank) once; raises ``SingularLaw`` if its rank is below m."""
    Jc = np.atleast_2d(np.asarray(Jc, dtype=float))
    m, n = Jc.shape
    if m == 0:
        return ContactProjection(Jc, np.zeros((n, 0)), np.eye(n), np.zeros((0, 0)), np.eye(n), np.zeros(n))
    if m > n:
        raise SingularLaw(f"{m} contact rows on {n} joints: J_c cannot have full row rank")
    Q, Rfull = np.linalg.qr(Jc.T, mode="complete")
    R = Rfull[:m]
    d = np.abs(np.diag(R))
    if d.min() <= RANK_TOL * max(1.0, d.max()):
        raise SingularLaw(f"the contact Jacobian is rank deficient (|diag R| = {d})")
    Qc, Qu = Q[:, :m], Q[:, m:]
    P = Qu @ Qu.T
    c = np.zeros(n) if b_c is None else Qc @ np.linalg.solve(R.T, np.asarray(b_c, float))
    return ContactProjection(Jc, Qc, Qu, R, P, c)


def projector(Jc: np.ndarray) -> np.ndarray:
    """P = I − J_c⁺ J_c (review eq. 22)."""
    return contact_projection(Jc).P


def aghili_inertia(M: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Aghili's M_C = M + PM − (PM)ᵀ (invertible, not symmetric: M_C − M = PM − MP is skew)."""
    PM = P @ M
    return M + PM - PM.T


def mistry_inertia(M: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Mistry–Righetti's M_c = P M + I − P."""
    return P @ M + np.eye(M.shape[0]) - P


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
    """J_cᵀλ = (M M_C⁻¹ P − I)(τ − h) + M M_C⁻¹ M c, the closed form of FORMULAS.md (same value as
    ``aghili_forward_dynamics``'s second output, computed term by term)."""
    MC = aghili_inertia(M, proj.P)
    w = np.asarray(tau) - np.asarray(h)
    return M @ np.linalg.solve(MC, proj.P @ w) - w + M @ np.linalg.solve(MC, M @ proj.c)


def mistry_forward_dynamics(M, h, tau, proj: ContactProjection) -> np.ndarray:
    """q̈ from M_c q̈ + P h − c = P τ."""
    Mc = mistry_inertia(M, proj.P)
    return np.linalg.solve(Mc, proj.P @ (np.asarray(tau) - np.asarray(h)) + proj.c)


def kkt_forward_dynamics(M, h, tau, Jc, b_c):
    """Direct solve of (D): [[M, −J_cᵀ], [J_c, 0]] [q̈; λ] = [τ − h; b_c].  Returns (q̈, λ)."""
    n = M.shape[0]
    Jc = np.atleast_2d(np.asarray(Jc, float)).reshape(-1, n)
    m = Jc.shape[0]
    K = np.zeros((n + m, n + m))
    K[:n, :n] = M
    K[:n, n:] = -Jc.T
    K[n:, :n] = Jc
    rhs = np.concatenate([np.asarray(tau, float) - h, np.asarray(b_c, float).reshape(m)])
    x = np.linalg.solve(K, rhs)
    return x[:n], x[n:]


def constrained_forward_dynamics(M, h, tau, Jc, b_c):
    """(q̈, λ) of (D) through the Schur complement of M (what the laws use to predict the outcome of a
    torque): one solve with M for [τ − h, J_cᵀ], one with J_c M⁻¹ J_cᵀ."""
    n = M.shape[0]
    w = np.asarray(tau, float) - h
    Jc = np.atleast_2d(np.asarray(Jc, float)).reshape(-1, n)
    X = np.linalg.solve(M, np.column_stack([w, Jc.T]))
    qdd_free, MiJt = X[:, 0], X[:, 1:]
    if Jc.shape[0] == 0:
        return qdd_free, np.zeros(0)
    lam = np.linalg.solve(Jc @ MiJt, np.asarray(b_c, float) - Jc @ qdd_free)
    return qdd_free + MiJt @ lam, lam


def pinv(A: np.ndarray, rtol: float = RANK_TOL) -> np.ndarray:
    """Moore–Penrose pseudo-inverse by SVD, dropping singular values below rtol · σ_max (exact at full rank)."""
    A = np.atleast_2d(A)
    if A.size == 0:
        return np.zeros((A.shape[1], A.shape[0]))
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    keep = s > rtol * max(s[0], 1e-300)
    return (Vt[keep].T / s[keep]) @ U[:, keep].T


def full_row_rank_pinv(A: np.ndarray, what: str, rtol: float = RANK_TOL) -> np.ndarray:
    """A⁺ = Aᵀ(AAᵀ)⁻¹ for a full-row-rank A; raises ``SingularLaw`` naming ``what`` otherwise."""
    A = np.atleast_2d(A)
    if A.shape[0] == 0:
        return np.zeros((A.shape[1], 0))
    s = np.linalg.svd(A, compute_uv=False)
    if A.shape[0] > A.shape[1] or s[-1] <= rtol * max(s[0], 1.0):
        raise SingularLaw(f"{what} is rank deficient (singular values {s})")
    return np.linalg.solve(A @ A.T, A).T
