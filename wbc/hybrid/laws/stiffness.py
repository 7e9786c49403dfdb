"""Salisbury 1980, "Active stiffness control of a manipulator in Cartesian coordinates" (docs/REFERENCES.md [4]),
with the hybrid selection: the literal, kinematic (model-free) stiffness law ``stiffness``.

The review contrasts it with Zhang–Paul's eq. (12), τ = K(I − J⁻¹SJ)δq: Salisbury's law is τ = Jᵀ K J δq,
the Cartesian stiffness K mapped to joint space through the Jacobian *transpose*, never its inverse.  The
form implemented here (the paper's own equations were not available; this is the review's form with a
Cartesian damping added the same way and the selection of the hybrid case):

    τ = Jᵀ K_p e + Jᵀ K_d ė + (I − J⁺J) μ̄ q̈_post + Jᵀ S F,                     F = −n λ_cmd,
    K_p = (I − S) Λ̄ diag(K_p^task) (I − S),    K_d = (I − S) Λ̄ diag(K_d^task) (I − S),

  - e, ė (task coordinates, m and rad; WORLD axes): the tool's pose error and its rate (``FrameTask.errors``);
    e ≈ −J δq about a configuration held at rest, hence review eq. (12)'s "K J δq";
  - K_p (N/m on the linear rows, N m/rad on the angular rows), K_d (N s/m, N m s/rad): Cartesian stiffness and
    damping with **zero stiffness along the force direction** n (the selection S = n nᵀ of the hybrid case;
    in free space S = 0 and this is Salisbury's law as the review writes it);
  - Λ̄ (kg on the linear rows, kg m² on the angular rows): one scalar per block (``inertia``), which turns the
    task gains K^task (1/s², 1/s) into a stiffness, the role μ̄ plays for the J⁻¹ laws
    (``HybridLaw.joint_gain_inertia``).  Default: the mean diagonal of the operational-space inertia
    Λ = (J M⁻¹ Jᵀ)⁻¹ over each block at the task posture.  Block scalars commute with I − S, so K_p and K_d
    are symmetric positive semi-definite;
  - the null-space posture term (redundant arms only; (I − J⁺J) is symmetric, so it is also the torque null
    space I − Jᵀ(J⁺)ᵀ of eq. (14)) with the joint-gain inertia μ̄ of the J⁻¹ laws;
  - Jᵀ S F: the force open loop, as in Zhang–Paul and Raibert–Craig.
No gravity compensation and no feed-forward: like ``raibert_craig_kinematic`` this is the literal scheme the
kinematic-stability study runs on a horizontal arm, left out of ``--controller all`` on the contact scenarios.

Linearised about rest in free space (gravity absent or compensated, zero force reference, a constant
reference at the rest configuration):

    M δq̈ + Jᵀ K_d J δq̇ + Jᵀ K_p J δq = 0;     scalar gains (K^task = k, Λ̄ = 1):  M δq̈ + k_v G δq̇ + k_p G δq = 0,
    G = Jᵀ (I − S) J        (symmetric, PSD; rank = rank((I − S) J))

(docs/REFERENCES.md [21], [22]).  M⁻¹G is similar to M^(−1/2) G M^(−1/2): its eigenvalues σ are real and ≥ 0,
and each σ > 0 gives the mode s² + k_v σ s + k_p σ = 0, in the open left half-plane for k_p, k_v > 0.  So the
loop is stable at every configuration where (I − S)J keeps its rank; where it loses rank (a singularity
of the position-controlled directions; of J itself in free space) a σ reaches 0 and its mode's real part
−k_v σ / 2 (or the slow real root) reaches 0: marginal, not unstable.  This is [21]'s and [22]'s claim
(stable, "except in singular configurations"); ``wbc.hybrid.laws.stability`` computes the modes and
``scenarios/kinematic_stability.py`` maps them.
"""

from __future__ import annotations

import numpy as np

from wbc.hybrid.laws.base import HybridLaw, HybridQuantities
from wbc.hybrid.laws.projector import pinv
from wbc.hybrid.laws.selection import KinematicSelectionLaw


class Stiffness(KinematicSelectionLaw):
    """Salisbury's stiffness control, τ = Jᵀ K J δq, with the hybrid selection (module docstring).

    Args:
        task, dt, contacts, force_references: as every law (``wbc.hybrid.laws.base.HybridLaw``).
        inertia: Λ̄, the task-space gain inertia (kg for the linear rows, kg m² for the angular rows): a
            scalar, one value per task row (equal within the linear and within the angular rows), or None for
            the default (module docstring).  With ``inertia=1``
            and scalar task gains the Cartesian gains are exactly k_p = kp (N/m), k_v = kd (N s/m).
    """

    name = "stiffness"
    model_based = False

    def __init__(self, task, dt: float = 1e-3, contacts=None, force_references=None, inertia=None, **kwargs):
        HybridLaw.__init__(self, task, dt=dt, contacts=contacts, force_references=force_references, **kwargs)
        self.inertia = self.joint_gain_inertia(None)  # μ̄ of the null-space posture term only
        self.task_inertia = self._task_gain_inertia(inertia)

    def _task_gain_inertia(self, inertia) -> np.ndarray:
        """Λ̄ (k): ``inertia`` as given, or per block (linear, angular rows) the mean diagonal of Λ at the posture."""
        if inertia is not None:
            lam = np.broadcast_to(np.asarray(inertia, dtype=float), (self.k,)).copy()
        else:
            d = self.quantities(np.asarray(self.task.posture, float), np.zeros(self.nv), 0.0, {})
            self.reset()  # the evaluation above must not advance the force integrators
            Lam = pinv(d.J @ np.linalg.solve(d.M, d.J.T))
            diag = np.diag(Lam)
            lam = np.empty(self.k)
            for block in (self.rows6 < 3, self.rows6 >= 3):
                if block.any():
                    lam[block] = float(np.mean(diag[block]))
        for block in (self.rows6 < 3, self.rows6 >= 3):  # block scalars commute with I − S: K_p, K_d symmetric
            if block.any() and np.ptp(lam[block]) > 0:
                raise ValueError(f"{self.name}: the task-gain inertia must be one value per block (linear rows, angular "
                                 f"rows) for K = (I − S) Λ̄ K (I − S) to be symmetric; got {inertia}")
        if not (np.all(np.isfinite(lam)) and np.all(lam > 0)):
            raise ValueError(f"{self.name}: the task-gain inertias must be > 0 (kg, kg m²), got {inertia}")
        return lam

    def error_map(self, d: HybridQuantities) -> np.ndarray:
        """A = Jᵀ (I − S) Λ̄ (I − S) (n x k): the servo is A (K_p^task e + K_d^task ė), so that G = A J is the
        linearisation's Jᵀ(I − S)Λ̄(I − S)J (Jᵀ(I − S)J for Λ̄ = 1)."""
        Sp = np.eye(self.k) - d.S
        return d.J.T @ ((Sp * self.task_inertia) @ Sp)

    def null_space(self, d: HybridQuantities) -> np.ndarray | None:
        if self.k >= self.nv:
            return None
        N = np.eye(self.nv) - pinv(d.J) @ d.J
        return N @ (self.inertia * d.qdd_post)

    def law(self, d: HybridQuantities):
        tau = self.error_map(d) @ (self.Kp * d.e + self.Kd * d.edot)
        null = self.null_space(d)
        if null is not None:
            tau = tau + null
        tau = tau + d.J.T @ (d.S @ self.force_command_task(d))
        friction = self.friction_feedforward(d)  # the friction model's feed-forward (None without it)
        if friction is not None:
            tau = tau + friction
        return tau, None, None
