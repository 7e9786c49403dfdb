"""Mistry & Righetti 2011, "Operational space control of constrained and underactuated systems" (RSS).

docs/REFERENCES.md [39], §4.11; review eq. (26), with M_c = P M + I − P (so that M_c q̈ + P h − C q̇ = P τ) and Λ_c = (J M_c⁻¹ P Jᵀ)⁻¹:

    Λ_c ÿ + Λ_c (J M_c⁻¹ (P h − C q̇) − J̇ q̇) = F.

Λ_c is invertible only for task rows compatible with the constraint (J M_c⁻¹P has rank ≤ n − m), so the
law uses the motion rows J_m = U_mᵀ J (the free directions of the task):

    F = Λ_c (ÿ_r,m − J̇_m v) + Λ_c J_m M_c⁻¹ (P h − c),    τ = J_mᵀ F + (I − J_mᵀ J̄_cᵀ) τ₀,
    J̄_c = M_c⁻¹ P J_mᵀ Λ_c,

which gives J_m q̈ + J̇_m v = ÿ_r,m exactly (c = J_c⁺ b_c = C q̇ for a rigid contact).  The null-space
torque τ₀ leaves the task acceleration unchanged.

``mistry_righetti`` is the 2011 law as published: τ₀ = M q̈_post, a posture torque.  It fixes only P τ;
its constraint-space part (I − P) J_mᵀ F is whatever the task rows make it, so the contact force is not
controlled and may be a *pull*, which a unilateral contact cannot give: at the wall scenario's start
posture (planar_3r, ``scenarios/wall.py``), at rest, it commands λ = −0.59 N on the robot, and in closed
loop it loses the wall (``tests/test_laws_closed_loop.py``); with a wall through the tool at random
configurations of the planar arms it commands a pull at about half of them.

``mistry_righetti_force`` is this project's labelled addition, not in the paper: a force term that sets
the contact force to λ_cmd,

    τ = τ_MR − J_cᵀ (λ_cmd − λ_a),

where λ_a is the contact force τ_MR alone produces: a torque along J_cᵀ passes the null-space projector
unchanged ((I − J_mᵀJ̄_cᵀ) J_cᵀ = J_cᵀ since P J_cᵀ = 0) and shifts λ by exactly its coefficient.

With the friction model (``mistry_righetti_friction``, ``mistry_righetti_force_friction``): the constrained
dynamics are (D_f') of ``wbc.hybrid.laws.projector``, M_cf q̈ = P_f (τ − h) + J_f⁺ b_c with M_cf = P_f M + J_f⁺ J_c,
so the law is the same with P → P_f where it multiplies τ or h, M_c → M_cf and c → J_f⁺ b_c:

    N_f = M_cf⁻¹ P_f,   Λ_c = (J_m N_f J_mᵀ)⁻¹,   F = Λ_c b_m + Λ_c J_m M_cf⁻¹ (P_f h − J_f⁺ b_c),
    τ = J_mᵀ F + (I − J_mᵀ J̄ᵀ) τ₀,   J̄ᵀ = Λ_c J_m N_f

(N_f is not symmetric, so J̄ᵀ is written out), which still gives J_m q̈ + J̇_m v = ÿ_r,m; the force term is
τ_MR − J_fᵀ(λ_cmd − λ_a) (a torque along J_fᵀ leaves q̈ unchanged, since P_f J_fᵀ = 0).
"""

from __future__ import annotations

import numpy as np

from wbc.hybrid.laws.base import HybridLaw
from wbc.hybrid.laws.projector import RANK_TOL, ContactProjection, SingularLaw, mistry_inertia


def mistry_righetti_torque(M: np.ndarray, h: np.ndarray, proj: ContactProjection, Jm: np.ndarray, bm: np.ndarray,
                           tau0: np.ndarray, proj_f: ContactProjection | None = None, Jc: np.ndarray | None = None,
                           b_c: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(τ, q̈): τ = J_mᵀ F + (I − J_mᵀ J̄_cᵀ) τ₀ (n joint torques) and the q̈ it produces under the constraint,
    M_c q̈ = P (τ − h) + c (see the module docstring).  With ``proj_f`` (the projection of the force Jacobian J_f,
    not ``proj`` itself) and the contact rows ``Jc``, ``b_c``: the friction model's M_cf q̈ = P_f (τ − h) + J_f⁺ b_c."""
    friction = proj_f is not None and proj_f is not proj
    if friction:
        Pf, coupling, offset = proj_f.P, proj_f.joint_from_rows(Jc), proj_f.joint_from_rows(b_c)
    else:
        Pf, coupling, offset = proj.P, None, proj.c
    Mc = mistry_inertia(M, Pf, coupling)
    N = np.linalg.solve(Mc, Pf)  # M_c⁻¹ P, the constrained inverse inertia (symmetric); M_cf⁻¹ P_f with friction
    Lc_inv = Jm @ N @ Jm.T
    s = np.linalg.svd(Lc_inv, compute_uv=False)
    if s.size and s[-1] <= RANK_TOL * max(s[0], 1e-300):
        raise SingularLaw(f"J_m M_c⁻¹ P J_mᵀ is singular (σ = {s})")
    Lc = np.linalg.inv(Lc_inv)
    if not friction:
        Lc = 0.5 * (Lc + Lc.T)
    F = Lc @ bm + Lc @ (Jm @ np.linalg.solve(Mc, Pf @ h - offset))
    Jbar_T = (N @ Jm.T @ Lc).T if not friction else Lc @ Jm @ N  # k_m x n: J̄ᵀ = Λ_c J_m N
    tau = Jm.T @ F + tau0 - Jm.T @ (Jbar_T @ tau0)
    qdd = np.linalg.solve(Mc, Pf @ (tau - h) + offset)
    return tau, qdd


class MistryRighetti(HybridLaw):
    """Mistry–Righetti 2011 operational-space control with projected dynamics, as published (no force term)."""

    name = "mistry_righetti"
    requires_contact = True
    force_term = False

    def __init__(self, task, dt: float = 1e-3, **kwargs):
        self.controls_force = self.force_term
        super().__init__(task, dt=dt, **kwargs)
        k_m = self.Um.shape[1]
        if k_m > self.nv - self.m:
            raise ValueError(f"{self.name}: {k_m} motion rows but only {self.nv - self.m} joint directions left by the "
                             "contact: Λ_c = (J M_c⁻¹ P Jᵀ)⁻¹ would be singular")

    def law(self, d):
        prf = d.proj_f
        tau, qdd = mistry_righetti_torque(d.M, d.h, d.proj, d.Jm, d.bm, d.M @ d.qdd_post, prf, d.Jc, d.b_c)
        lam = prf.force_from_joint(d.M @ qdd + d.h - tau)
        if self.force_term:
            tau = tau - d.force_jacobian.T @ (d.lam_cmd - lam)
            lam = d.lam_cmd.copy()
        return tau, qdd, lam


class MistryRighettiForce(MistryRighetti):
    """Mistry–Righetti 2011 with this project's force term: the contact force set to λ_cmd."""

    name = "mistry_righetti_force"
    force_term = True
