"""Contact-force tracking: λ_c = f_ref + K_p (f_ref − f_meas) + K_i ∫ (f_ref − f_meas) dt.

``f_ref`` is the force *on the robot*, in the contact's basis (N): for a frictionless contact that is the
normal force (positive = pushing the robot away from the surface).  Without a measurement (or with
``kp = ki = 0``) the task is feed-forward: λ_c = f_ref.  The measurement is the 3-D WORLD force on the
robot that the loop reads (MuJoCo's contact force), projected onto the basis.
"""

from __future__ import annotations

import numpy as np

from wbc.protocol import Contact, Layout, Task, TickContext, check_gain, check_weight
from wbc.reference import as_force_reference
from wbc.state import RobotState


class ContactForceTask(Task):
    """Track a reference contact force, optionally with PI feedback on the measured force.

    Args:
        contact: the contact whose forces are tracked.
        reference: force on the robot in the contact basis (N), constant or a callable of t.
        kp: proportional gain on the force error (dimensionless).
        ki: integral gain (1/s); the integral is clamped to ±integral_limit (N s).
        weight: cost weight.
    """

    def __init__(self, contact: Contact, reference, kp: float = 0.0, ki: float = 0.0, weight: float = 1.0,
                 integral_limit: float = 50.0, name: str | None = None):
        self.name = name or f"force_task[{contact.name}]"
        self.contact = contact
        self.dim = contact.dim
        self.reference = as_force_reference(reference, contact.dim, self.name)
        self.kp = float(check_gain(self.name, "kp", kp)[0])
        self.ki = float(check_gain(self.name, "ki", ki)[0])
        self.weight = check_weight(self.name, weight)
        if not (np.isfinite(integral_limit) and integral_limit > 0):
            raise ValueError(f"{self.name}: integral_limit must be finite and > 0 (N s), got {integral_limit}")
        self.integral_limit = float(integral_limit)
        self.integral = np.zeros(self.dim)

    def bind(self, layout: Layout, state: RobotState) -> None:
        self._slice = layout.force_slice(self.contact.name)
        self._eye = np.eye(self.dim)
        self._nv = layout.nv

    def motion_jacobian(self, state: RobotState) -> np.ndarray:
        """Zeros: the rows are on the contact's force only."""
        return np.zeros((self.dim, self._nv))

    def reset(self) -> None:
        self.integral[:] = 0.0

    def forget_integrators(self) -> None:
        self.integral[:] = 0.0

    def commanded_force(self, tick: TickContext) -> np.ndarray:
        """The force asked of the QP this tick (N, contact basis), updating the integral."""
        ref = np.atleast_1d(np.asarray(self.reference(tick.t), dtype=float))
        if not self.contact.active:  # a broken contact forgets its integral
            self.integral[:] = 0.0
            return ref
        measured = tick.measured.get(self.contact.name)
        if measured is None or (self.kp == 0.0 and self.ki == 0.0):
            return ref
        err = ref - self.contact.basis.T @ np.asarray(measured, dtype=float)
        self.integral = np.clip(self.integral + err * tick.dt, -self.integral_limit, self.integral_limit)
        return ref + self.kp * err + self.ki * self.integral

    def fill(self, state: RobotState, tick: TickContext, A: np.ndarray, b: np.ndarray) -> None:
        A[:, self._slice] = self._eye
        b[:] = self.commanded_force(tick)
