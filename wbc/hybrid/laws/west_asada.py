"""West & Asada 1985, "A method for the design of hybrid position/force controllers for manipulators
constrained by contact with the environment" (ICRA).

The contact closes the kinematic chain; its Jacobian J_c gives the joint-space projectors P = I − J_c⁺J_c
onto the permissible motions and I − P onto the permissible (constraint) forces (docs/REFERENCES.md [34], §4.9; review eq. (22)).  Instead
of a task-space selection matrix, the errors are filtered in joint space:

    δq = J⁺ e,  δq̇ = J⁺ ė,  q̈_ff = J⁺ (a_ref − J̇v)              (task errors mapped to joint space)
    τ = h + M P q̈_ff + μ̄ P J⁺ (K_p e + K_d ė) + P (I − J⁺J) μ̄ q̈_post + (I − P) τ_F,   τ_F = −J_cᵀ λ_cmd,

i.e. the motion error is filtered by P and the force command by I − P ((I − P) J_cᵀ = J_cᵀ); μ̄ is the
joint-gain inertia of the kinematic laws (``wbc.hybrid.laws.selection``).  The full task error is mapped,
normal component included: the projector, not a selection matrix, removes what the contact forbids (in
the Euclidean metric of joint space).  The scheme works unchanged for several contacts or contacts away
from the tool (J_c stacks them; each needs a force reference).  With the friction model (``west_asada_friction``)
the force torque is τ_F = −J_fᵀ λ_cmd, filtered by I − P_f (it passes whole), the motion still by P.
"""

from __future__ import annotations


from wbc.hybrid.laws.projected import ProjectedLaw
from wbc.hybrid.laws.projector import pinv


class WestAsada(ProjectedLaw):
    """West–Asada 1985 hybrid control with joint-space projector filtering."""

    name = "west_asada"
    controls_force = True

    def __init__(self, task, dt: float = 1e-3, inertia=None, **kwargs):
        super().__init__(task, dt=dt, **kwargs)
        self.inertia = self.joint_gain_inertia(inertia)

    def law(self, d):
        P = d.proj.P
        Jp = pinv(d.J)
        qdd_ff = Jp @ (d.a_ref - d.Jdv)
        motion = d.M @ (P @ qdd_ff) + self.inertia * (P @ (Jp @ (self.Kp * d.e + self.Kd * d.edot)))
        if self.k < self.nv:
            tq = self.inertia * d.qdd_post
            motion = motion + P @ (tq - Jp @ (d.J @ tq))
        tau_F = -d.force_jacobian.T @ d.lam_cmd
        Pf = d.proj_f.P
        tau = d.h + motion + (tau_F - Pf @ tau_F)
        return tau, None, None
