"""Aghili 2005, "A unified approach for inverse and direct dynamics of constrained multibody systems based
on linear projection operator: applications to control and simulation" (IEEE Trans. Robotics 21(5)).

Projected dynamics (review eq. 23-25):  P M q̈ = P(τ − h);  M_C = M + PM − (PM)ᵀ,
    q̈ = M_C⁻¹ [P(τ − h) + M C q̇],   J_cᵀλ = (M M_C⁻¹ P − I)(τ − h) + M M_C⁻¹ M C q̇
(with this package's sign, λ on the robot; ``wbc.hybrid.laws.projector``).  The reference acceleration
q̈_r = P u + C q̇ comes from ``wbc.hybrid.laws.projected``.

``AghiliProjected`` (``aghili``), the motion law without a force term:

    τ = P (M q̈_r + h).

It is the minimum-‖τ‖₂ torque that produces q̈ = q̈_r: every torque producing q̈_r is M q̈_r + h − J_cᵀμ
and P removes exactly the R(J_cᵀ) part.  The contact force is whatever the constraint supplies,
λ = (J_cᵀ)⁺ (M q̈_r + h) — at rest the share of gravity the surface carries — and a change δu of the
motion command changes it by (J_cᵀ)⁺ M P δu, which vanishes for every δu iff PM = MP (review eq. 32,
Aghili's decoupling condition).

``AghiliForce`` (``aghili_force``), with the force component and the coupling compensation:

    τ = P (M q̈_r + h) + (I − P)(M q̈_r + h) − J_cᵀ λ_cmd  =  M q̈_r + h − J_cᵀ λ_cmd,

which gives q̈ = q̈_r and λ = λ_cmd exactly; (I − P)(M q̈_r + h) is the coupling compensation.

With the friction model (``friction=True``: ``aghili_friction``, ``aghili_force_friction``; the dynamics (D_f)
of ``wbc.hybrid.laws.projector``, M q̈ + h = τ + J_fᵀλ): every torque producing q̈_r is M q̈_r + h − J_fᵀμ, so
the minimum-norm one is τ = P_f (M q̈_r + h) with λ = (J_fᵀ)⁺(M q̈_r + h), and the force law is
τ = M q̈_r + h − J_fᵀ λ_cmd (q̈_r still from P, the contact rows J_c).
"""

from __future__ import annotations

from wbc.hybrid.laws.projected import ProjectedLaw


class AghiliProjected(ProjectedLaw):
    """Aghili 2005 projected inverse dynamics, the motion law without a force term (``aghili``)."""

    name = "aghili"
    force_term = False

    def __init__(self, task, dt: float = 1e-3, **kwargs):
        self.controls_force = self.force_term
        super().__init__(task, dt=dt, **kwargs)

    def law(self, d):
        pr = d.proj_f  # P_f: what removes the constraint's reaction (P without a friction model)
        qdd_r = self.reference_acceleration(d)
        w = d.M @ qdd_r + d.h
        tau_m = pr.P @ w
        if not self.force_term:
            return tau_m, qdd_r, pr.force_from_joint(w)
        tau = tau_m + (w - pr.P @ w) - d.force_jacobian.T @ d.lam_cmd
        return tau, qdd_r, d.lam_cmd.copy()


class AghiliForce(AghiliProjected):
    """Aghili 2005 with the force component and coupling compensation (q̈ = q̈_r, λ = λ_cmd; ``aghili_force``)."""

    name = "aghili_force"
    force_term = True
