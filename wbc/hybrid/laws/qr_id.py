"""QR-decomposition inverse dynamics: Mistry, Buchli & Schaal 2010, "Inverse dynamics control of floating
base systems using orthogonal decomposition" (ICRA), and Righetti, Buchli, Mistry & Schaal 2011 (ICRA),
"Inverse dynamics control of floating-base robots with external constraints: a unified view"
(docs/REFERENCES.md [M10], [R11], §4.13).

J_cᵀ = Q [R; 0], Q = [Q_c Q_u] orthogonal, R (m x m) upper triangular.  Premultiplying the dynamics
M q̈ + h = Sᵀτ + J_cᵀλ by Qᵀ splits it into

    Q_cᵀ (M q̈ + h) = Q_cᵀ Sᵀ τ + R λ,       Q_uᵀ (M q̈ + h) = Q_uᵀ Sᵀ τ,

so the second block eliminates λ.  The minimum-norm torque that realises a constraint-consistent q̈_d
(the reference acceleration of ``wbc.hybrid.laws.projected``) is

    τ = (Q_uᵀ Sᵀ)⁺ Q_uᵀ (M q̈_d + h),      λ = R⁻¹ Q_cᵀ (M q̈_d + h − Sᵀ τ).

For a fixed base (S = I) (Q_uᵀ)⁺ = Q_u, Q_u Q_uᵀ = P and this is Aghili's P(M q̈_d + h); computed here
through the QR factors, independently of ``wbc.hybrid.laws.aghili``.  With the friction model (``qr_id_friction``)
the QR is that of J_fᵀ (the dynamics M q̈ + h = Sᵀτ + J_fᵀλ of ``wbc.hybrid.laws.projector``), q̈_d still meeting
the contact rows J_c.
"""

from __future__ import annotations

import numpy as np

from wbc.hybrid.laws.projected import ProjectedLaw
from wbc.hybrid.laws.projector import ContactProjection, pinv


def qr_torque(proj: ContactProjection, w: np.ndarray, Sa: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(τ, λ) = ((Q_uᵀ S_aᵀ)⁺ Q_uᵀ w, R⁻¹ Q_cᵀ (w − S_aᵀ τ)) for w = M q̈_d + h and the actuation selection
    S_a (na x n: I for a fixed base, [0 I] for a floating base)."""
    tau = pinv(proj.Qu.T @ Sa.T) @ (proj.Qu.T @ w)
    lam = np.linalg.solve(proj.R, proj.Qc.T @ (w - Sa.T @ tau))  # R upper triangular
    return tau, lam


class QRInverseDynamics(ProjectedLaw):
    """Orthogonal-decomposition (QR) inverse dynamics: minimum-norm torque, λ eliminated."""

    name = "qr_id"

    def law(self, d):
        qdd_d = self.reference_acceleration(d)
        tau, lam = qr_torque(d.proj_f, d.M @ qdd_d + d.h, np.eye(self.nv))  # S_a = I: fixed base; QR of J_fᵀ
        return tau, qdd_d, lam
