"""The kinematic selection-matrix laws' common form (Raibert–Craig 1981, Fisher–Mujtaba 1991).

Both map the task-space motion error into joint space through an *error map* A (n x k) that keeps only
the motion directions (I − S), servo the result with joint-space PD gains, and add the force through
Jᵀ S (docs/REFERENCES.md [19], [23]; review eq. (11), (13)-(14)).  Two variants:

  literal, kinematic (``model_based=False``; ``raibert_craig_kinematic``, ``fisher_mujtaba_kinematic``):
      the model-free scheme of the papers and the review,
          τ = μ̄ A (K_p e + K_d ė) + τ_null + Jᵀ S F,                      F = −n λ_cmd;
  model-based (``model_based=True``, the default; ``raibert_craig``, ``fisher_mujtaba``): the same plus
      gravity/Coriolis compensation and an acceleration feed-forward, which a robot in a gravity field needs
      to track anything:
          τ = h + M A (a_ref − J̇v) + μ̄ A (K_p e + K_d ė) + τ_null + Jᵀ S F.

  - μ̄ A (K_p e + K_d ė): the position loop, with joint-space gains μ̄ K_p (N m/rad) and μ̄ K_d; μ̄ (kg m²)
    is a scalar inertia by default (``inertia``; see ``HybridLaw.joint_gain_inertia``), so that with
    scalar task gains the joint gains are the scalars k_p = μ̄ kp, k_v = μ̄ kd of An & Hollerbach 1987;
  - h: gravity, Coriolis and centrifugal compensation; M A (a_ref − J̇v): the acceleration feed-forward,
    zero at rest with a constant reference (so it does not enter the An–Hollerbach linearisation);
  - F (task coordinates): the force the robot applies on the surface, the reference plus the PI term.

With the friction model (``raibert_craig_friction``, ``fisher_mujtaba_friction``): + (J_c − J_f)ᵀ λ_cmd, the
friction feed-forward of ``HybridLaw.friction_feedforward``.

Linearised about rest in free space (without gravity, or with it compensated; zero force reference) both
variants give

    M δq̈ + k_v G δq̇ + k_p G δq = 0,      G = A J

(docs/REFERENCES.md [21], [22]).  See ``wbc.hybrid.laws.stability`` for the analysis.
"""

from __future__ import annotations

import numpy as np

from wbc.hybrid.laws.base import HybridLaw, HybridQuantities


class KinematicSelectionLaw(HybridLaw):
    """Base of the kinematic S laws: subclasses give ``error_map(d)`` (A, n x k) and ``null_space(d)``;
    ``model_based`` adds h and the acceleration feed-forward (see the module docstring)."""

    selection_family = True
    controls_force = True
    model_based = True

    def __init__(self, task, dt: float = 1e-3, contacts=None, force_references=None, inertia=None, **kwargs):
        super().__init__(task, dt=dt, contacts=contacts, force_references=force_references, **kwargs)
        self.inertia = self.joint_gain_inertia(inertia)

    def error_map(self, d: HybridQuantities) -> np.ndarray:
        raise NotImplementedError

    def null_space(self, d: HybridQuantities) -> np.ndarray | None:
        """Joint-space torque added for redundant arms (None: none)."""
        return None

    def law(self, d: HybridQuantities):
        A = self.error_map(d)
        servo = self.inertia * (A @ (self.Kp * d.e + self.Kd * d.edot))
        tau = d.h + servo + d.M @ (A @ (d.a_ref - d.Jdv)) if self.model_based else servo
        null = self.null_space(d)
        if null is not None:
            tau = tau + null
        tau = tau + d.J.T @ (d.S @ self.force_command_task(d))
        friction = self.friction_feedforward(d)
        if friction is not None:
            tau = tau + friction
        return tau, None, None
