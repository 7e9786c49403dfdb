"""The linear algebra the projector laws share: P, c = C q̇, M_c, the constrained dynamics, a pseudo-inverse.

Conventions (see ``wbc.hybrid.laws``): n joints, m contact rows, J_c (m x n) the stacked contact Jacobian of full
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

Mistry–Righetti 2011 (docs/REFERENCES.md [39], review eq. (26)):  M_c = P M + I − P,  M_c q̈ + P h − c = P τ.

With kinetic friction (the laws' ``friction=True``, ``wbc.hybrid.laws.base``) the contact force enters the
dynamics through the force Jacobian J_f = (n − μ ŝ)ᵀ J_lin instead of J_c:

    M q̈ + h = τ + J_fᵀ λ,        J_c q̈ = b_c                                               (D_f)

The reaction then lies in R(J_fᵀ), so the projector that removes it is P_f = I − J_f⁺ J_f (the
``ContactProjection`` of J_f), while the permissible accelerations are still those of J_c (P, c).  Premultiplying
(D_f) by P_f and adding J_f⁺ times the contact rows (J_f⁺ is injective, its range R(J_fᵀ) complements P_f's):

    M_cf q̈ = P_f (τ − h) + J_f⁺ b_c,        M_cf = P_f M + J_f⁺ J_c                         (D_f')

which is Mistry–Righetti's form when J_f = J_c (J_c⁺J_c = I − P, J_c⁺b_c = c).  M_cf is invertible iff
J_c M⁻¹ J_fᵀ is (the condition for (D_f) to have one solution).
Aghili's projected dynamics (review eq. (23)-(25)) and the identities that link the two forms are written
out in docs/REFERENCES.md; ``tests/oracles.py`` implements them as independent test oracles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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

    def force_from_joint(self, w: np.ndarray) -> np.ndarray:
        """(J_cᵀ)⁺ w = R⁻¹ Q_cᵀ w: the λ with J_cᵀλ = (I − P) w."""
        return np.linalg.solve(self.R, self.Qc.T @ w)

    def joint_from_rows(self, b: np.ndarray) -> np.ndarray:
        """J_c⁺ b = Q_c R⁻ᵀ b (b: m, or m x k): the minimum-norm solution of J_c x = b."""
        return self.Qc @ np.linalg.solve(self.R.T, np.asarray(b, dtype=float))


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


def mistry_inertia(M: np.ndarray, P: np.ndarray, coupling: np.ndarray | None = None) -> np.ndarray:
    """Mistry–Righetti's M_c = P M + I − P; with ``coupling`` = J_f⁺ J_c (kinetic friction, (D_f')) and P = P_f,
    M_cf = P_f M + J_f⁺ J_c."""
    if coupling is None:
        return P @ M + np.eye(M.shape[0]) - P
    return P @ M + coupling


def constrained_forward_dynamics(M, h, tau, Jc, b_c, Jf=None):
    """(q̈, λ) of (D) — or of (D_f) with the force Jacobian ``Jf`` (m x n) — through the Schur complement of M
    (what the laws use to predict the outcome of a torque): one solve with M for [τ − h, J_fᵀ], one with
    J_c M⁻¹ J_fᵀ (J_f = J_c by default)."""
    n = M.shape[0]
    w = np.asarray(tau, float) - h
    Jc = np.atleast_2d(np.asarray(Jc, float)).reshape(-1, n)
    Jf = Jc if Jf is None else np.atleast_2d(np.asarray(Jf, float)).reshape(-1, n)
    X = np.linalg.solve(M, np.column_stack([w, Jf.T]))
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


def decoupling_defect(M: np.ndarray, Jc: np.ndarray) -> float:
    """How far a configuration is from Aghili's perfect-decoupling condition (docs/REFERENCES.md [37], review
    eq. (32): ∀ w ∈ N(J_c): M w ∈ N(J_c)): the dimensionless

        δ = ‖(I − P) M P‖₂ / ‖M‖₂  =  ‖P M − M P‖₂ / ‖M‖₂,        P = I − J_c⁺J_c,

    M (n x n, kg m² / kg) the joint-space inertia, J_c (m x n, full row rank) the stacked contact Jacobian.

    Why this one.  For the P law without force term (``aghili``: τ = P(M q̈_r + h)) a change δu of the motion
    command changes the constraint torque by J_cᵀδλ = (I − P) M P δu: (I − P) M P is exactly the operator by
    which motion leaks into the contact, and δ is its gain relative to the inertia's, so
    ‖J_cᵀ δλ‖ ≤ δ ‖M‖ ‖P δu‖.  (The force itself is δλ = (J_cᵀ)⁺(I − P) M P δu: the contact's lever ‖(J_cᵀ)⁺‖ then
    turns that torque into newtons.)

    Zero iff eq. (32).  (32) says M N(J_c) ⊆ N(J_c), i.e. (I − P) M P = 0.  Since M is symmetric, X = (I − P) M P
    maps N(J_c) into its orthogonal complement and Xᵀ = P M (I − P) back, and P M − M P = Xᵀ − X (the P M P terms
    cancel): a block anti-diagonal matrix whose 2-norm is ‖X‖₂.  So δ = 0 ⇔ (32) ⇔ P M = M P ⇔ Aghili's
    M_C = M + PM − (PM)ᵀ equals M (review eq. (24)).

    Invariant to: the unit of mass (M → cM); the contact's parametrisation (J_c → A J_c for any invertible A:
    row scaling, another force basis; P depends on N(J_c) only); orthogonal changes of joint coordinates
    (M → QᵀMQ, J_c → J_c Q).  Not invariant to a non-orthogonal change of joint coordinates (say, a joint
    measured in other units) — neither is eq. (32) itself, nor P: both use joint space's Euclidean metric.

    The alternative, the largest principal angle between M N(J_c) and N(J_c) (``decoupling_angle``), is also zero
    iff (32) and bounds δ (δ ≤ sin θ_max), but it measures only the direction in which M turns the permissible
    motions, not how much of the inertia does it; ``scenarios/aghili_condition.py`` reports both and the
    correlation of each with the force leakage measured in MuJoCo.
    """
    M = np.asarray(M, dtype=float)
    pr = contact_projection(Jc)
    X = pr.Qc.T @ M @ pr.Qu  # (I − P) M P in the bases [Q_c Q_u]: the same 2-norm
    return float(np.linalg.norm(X, 2) / np.linalg.norm(M, 2)) if X.size else 0.0


def decoupling_angle(M: np.ndarray, Jc: np.ndarray) -> float:
    """The largest principal angle (rad, in [0, π/2]) between M N(J_c) and N(J_c): zero iff Aghili's condition
    (docs/REFERENCES.md [37], review eq. (32)) holds; see ``decoupling_defect``.  sin θ_max = ‖Q_cᵀ Q_M‖₂ with
    Q_M an orthonormal basis of M N(J_c)."""
    M = np.asarray(M, dtype=float)
    pr = contact_projection(Jc)
    if pr.Qc.shape[1] == 0 or pr.Qu.shape[1] == 0:
        return 0.0
    QM, _ = np.linalg.qr(M @ pr.Qu)
    s = np.linalg.norm(pr.Qc.T @ QM, 2)
    return float(np.arcsin(min(1.0, s)))
