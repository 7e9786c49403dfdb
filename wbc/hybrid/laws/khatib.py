"""Khatib 1987, "A unified approach for motion and force control of robot manipulators: the operational
space formulation" (IEEE J. Robotics and Automation 3(1)).

docs/REFERENCES.md [25], §4.7; review eq. (15)-(17), operational-space dynamics Λ ÿ + μ + p = F (eq. (7)):

    Λ = (J M⁻¹ Jᵀ)⁻¹,   μ + p = Λ J M⁻¹ h − Λ J̇ v,
    F = Λ (I − S) F*_m + S F*_a + Λ S F*_s + μ + p,     τ = Jᵀ F + (I − Jᵀ J̄ᵀ) τ_post,

with F*_m = ÿ_r = a_ref + K_d ė + K_p e (unit-mass motion command), F*_a = −n λ_cmd (the force the robot
applies, reference plus PI), F*_s = −K_d ẏ the velocity damping of the force subspace, and, for
redundant arms, the dynamically consistent null space J̄ = M⁻¹JᵀΛ with τ_post = M q̈_post.

On a rigid, flat, frictionless contact at the tool with J_c v = 0 and no drift stabilisation this gives
exactly (I − S) ÿ = (I − S) ÿ_r and λ = λ_cmd: the channels decouple (``tests/test_laws_decoupling.py``).
With the friction model (``khatib_friction``) the torque adds the friction feed-forward (J_c − J_f)ᵀ λ_cmd
(``HybridLaw.friction_feedforward``): the operational force μ λ_cmd ŝ that cancels the modelled kinetic friction.
"""

from __future__ import annotations

import numpy as np

from wbc.hybrid.laws.base import HybridLaw
from wbc.hybrid.laws.projector import RANK_TOL, SingularLaw


class Khatib(HybridLaw):
    """Khatib 1987 operational-space hybrid motion/force control."""

    name = "khatib"
    selection_family = True
    controls_force = True

    def __init__(self, task, dt: float = 1e-3, **kwargs):
        super().__init__(task, dt=dt, **kwargs)
        if self.k > self.nv:
            raise ValueError(f"{self.name}: {self.k} task rows on {self.nv} joints: Λ = (J M⁻¹ Jᵀ)⁻¹ would be singular")

    def law(self, d):
        X = np.linalg.solve(d.M, np.column_stack([d.J.T, d.h]))
        MiJt, Mih = X[:, :-1], X[:, -1]
        Linv = d.J @ MiJt
        s = np.linalg.svd(Linv, compute_uv=False)
        if s[-1] <= RANK_TOL * s[0]:
            raise SingularLaw(f"J M⁻¹ Jᵀ is singular (σ = {s}): kinematic singularity")
        Lam = np.linalg.inv(Linv)  # k x k operational-space inertia (small, symmetric positive definite)
        Lam = 0.5 * (Lam + Lam.T)
        mu_p = Lam @ (d.J @ Mih) - Lam @ d.Jdv
        I_S = np.eye(self.k) - d.S
        F_m = d.ydd_r
        F_a = self.force_command_task(d)
        F_s = -self.Kd * d.ydot
        F = Lam @ (I_S @ F_m) + d.S @ F_a + Lam @ (d.S @ F_s) + mu_p
        tau = d.J.T @ F
        if self.k < self.nv:
            Jbar = MiJt @ Lam  # n x k
            tau = tau + d.M @ d.qdd_post - d.J.T @ (Jbar.T @ (d.M @ d.qdd_post))
        friction = self.friction_feedforward(d)
        if friction is not None:
            tau = tau + friction
        return tau, None, None
