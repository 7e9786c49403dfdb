"""Yoshikawa 1987, "Dynamic hybrid position/force control of robot manipulators: description of hand
constraints and calculation of joint driving force" (IEEE J. Robotics and Automation 3(5)), and
Yoshikawa, Sugie & Tanaka 1988, "Dynamic hybrid position/force control of robot manipulators: controller
design and experiment" (IEEE J. Robotics and Automation 4(6)).

docs/REFERENCES.md [28], [29], §4.8; review eq. (18)-(21):  τ = τ_P + τ_F,  τ_P = M q̈_d(u₁) + h,  τ_F = Jᵀ Sᵀ u₂.

q̈_d(u₁) is the joint acceleration that gives ÿ = u₁ in the motion directions while satisfying the
contact rows:  U_mᵀ (J q̈_d + J̇v) = U_mᵀ u₁,  J_c q̈_d = b_c  (the minimum-norm solution plus the posture
command in the remaining null space for redundant arms).  Under the rigid contact the closed loop is
linear and decoupled: (I − S) ÿ = (I − S) u₁ and the force the robot applies is u₂ in the force
directions (λ = λ_cmd).  u₁ = a_ref + K_d ė + K_p e is the PD motion command; u₂ = −n λ_cmd with λ_cmd
the force reference plus the PI force feedback of the task (Yoshikawa et al. use PD on motion and PI on
force to remove the steady-state force error).  With the friction model (``yoshikawa_friction``) the torque adds
the friction feed-forward (J_c − J_f)ᵀ λ_cmd (``HybridLaw.friction_feedforward``), which makes it
M q̈_d + h − J_fᵀ λ_cmd, the friction-model ``aghili_force``'s form.
"""

from __future__ import annotations

import numpy as np

from wbc.hybrid.laws.base import HybridLaw
from wbc.hybrid.laws.projector import pinv


class Yoshikawa(HybridLaw):
    """Yoshikawa 1987/1988 dynamic hybrid control by feedback linearisation."""

    name = "yoshikawa"
    selection_family = True
    controls_force = True

    def desired_acceleration(self, d) -> np.ndarray:
        """q̈_d(u₁): motion rows and contact rows, minimum norm, posture in the null space."""
        A = np.vstack([d.Jm, d.Jc])
        b = np.concatenate([d.bm, d.b_c])
        Ap = pinv(A)
        qdd = Ap @ b
        if A.shape[0] < self.nv or np.linalg.matrix_rank(A) < self.nv:
            qdd = qdd + (np.eye(self.nv) - Ap @ A) @ d.qdd_post
        return qdd

    def law(self, d):
        qdd_d = self.desired_acceleration(d)
        u2 = self.force_command_task(d)
        tau = d.M @ qdd_d + d.h + d.J.T @ (d.S.T @ u2)
        friction = self.friction_feedforward(d)
        if friction is not None:
            tau = tau + friction
        return tau, None, None
