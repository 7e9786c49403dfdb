"""Regularisation costs: weight · ‖τ‖² (N m) and weight · ‖λ‖² (N), and weight · ‖q̈‖² (rad/s²)."""

from __future__ import annotations

import numpy as np

from wbc.protocol import Layout, Task, TickContext, check_weight
from wbc.state import RobotState


class _BlockRegularization(Task):
    block = "tau"

    def __init__(self, weight: float = 1e-4, name: str | None = None):
        self.name = name or f"{self.block}_regularization"
        self.weight = check_weight(self.name, weight)
        self.dim = 0

    def bind(self, layout: Layout, state: RobotState) -> None:
        self._slice = getattr(layout, self.block)
        self.dim = self._slice.stop - self._slice.start
        self._eye = np.eye(self.dim)
        self._nv = layout.nv

    def motion_jacobian(self, state: RobotState) -> np.ndarray:
        """I on q̈ for the acceleration regularisation; zeros (no q̈ columns) for the torque and force ones."""
        return np.eye(self._nv) if self.block == "qdd" else np.zeros((self.dim, self._nv))

    def fill(self, state: RobotState, tick: TickContext, A: np.ndarray, b: np.ndarray) -> None:
        s = self._slice
        A[:, s] = self._eye
        b[:] = 0.0


class TorqueRegularization(_BlockRegularization):
    """Penalise joint torques: weight · ‖τ‖²."""

    block = "tau"


class ForceRegularization(_BlockRegularization):
    """Penalise all contact forces: weight · ‖λ‖²."""

    block = "forces"


class AccelerationRegularization(_BlockRegularization):
    """Penalise joint accelerations: weight · ‖q̈‖²."""

    block = "qdd"
