"""Centre-of-mass task: PD + feed-forward on a reference trajectory of the robot's centre of mass.

Rows, for the selected WORLD axes (mask over x, y, z):

    J_com q̈ = c̈_ref + K_d (ċ_ref − ċ) + K_p (c_ref − c) − J̇_com v

with c, ċ the centre of mass and its velocity (WORLD, m, m/s), J_com (3 x nv) its Jacobian (ċ = J_com v)
and J̇_com v its acceleration when q̈ = 0 (``RobotState.require_com``).  A q̈ that satisfies the rows gives
ë + K_d ė + K_p e = 0 for e = c_ref − c on every selected axis.  K_p in 1/s², K_d in 1/s.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from wbc.protocol import Layout, Task, TickContext, check_gain, check_weight
from wbc.reference import as_motion_reference
from wbc.state import RobotState


class CoMTask(Task):
    """Track a centre-of-mass trajectory on the selected WORLD axes.

    Args:
        reference: motion reference of the CoM (WORLD, m): a callable t -> (c, ċ, c̈) or a constant 3-vector.
        mask: three 0/1 flags (x, y, z) of the axes to control.
        kp, kd: gains, scalars or three values (1/s², 1/s).
        weight: cost weight (>= 0).
    """

    def __init__(self, reference, mask: Sequence[int] = (1, 1, 1), kp=100.0, kd=20.0, weight: float = 1.0,
                 name: str = "com"):
        self.name = name
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != (3,):
            raise ValueError(f"{name}: mask needs three flags (x, y, z), got shape {mask.shape}")
        self.rows = np.flatnonzero(mask)
        self.dim = int(mask.sum())
        if self.dim == 0:
            raise ValueError(f"{name}: the mask selects no axis")
        self.reference = as_motion_reference(reference, 3, name)
        self.kp = self._three(check_gain(name, "kp", kp), "kp")
        self.kd = self._three(check_gain(name, "kd", kd), "kd")
        self.weight = check_weight(name, weight)
        self._e, self._de, self._a = np.zeros(3), np.zeros(3), np.zeros(3)

    def _three(self, gain: np.ndarray, label: str) -> np.ndarray:
        if gain.size not in (1, 3):
            raise ValueError(f"{self.name}: {label} needs 1 or 3 values (x, y, z), got {gain.size}")
        return np.broadcast_to(gain, (3,)).copy()

    def bind(self, layout: Layout, state: RobotState) -> None:
        state.require_com()
        self._nv = layout.nv

    def errors(self, state: RobotState, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(e, ė, a) = (c_ref − c, ċ_ref − ċ, c̈_ref) at time t (s), all three WORLD axes (m, m/s, m/s²).
        The arrays are this task's buffers, overwritten by the next call."""
        c_ref, v_ref, a_ref = self.reference(t)
        np.subtract(c_ref, state.com, out=self._e)
        np.subtract(v_ref, state.com_velocity, out=self._de)
        self._a[:] = a_ref
        return self._e, self._de, self._a

    def acceleration_command(self, state: RobotState, t: float, errors=None) -> np.ndarray:
        """The commanded CoM acceleration (3, WORLD, m/s²): c̈_ref + K_d ė + K_p e."""
        e, de, a = self.errors(state, t) if errors is None else errors
        return a + self.kd * de + self.kp * e

    def motion_jacobian(self, state: RobotState) -> np.ndarray:
        """The selected rows of the centre-of-mass Jacobian J_com (WORLD axes)."""
        return state.com_jacobian[self.rows]

    def fill(self, state: RobotState, tick: TickContext, A: np.ndarray, b: np.ndarray) -> None:
        A[:, : self._nv] = self.motion_jacobian(state)
        b[:] = (self.acceleration_command(state, tick.t) - state.com_drift)[self.rows]
