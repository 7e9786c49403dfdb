"""Centroidal momentum task: the robot's linear and/or angular momentum about its centre of mass.

With h_g = A_g v the centroidal momentum (6: linear m ċ in N s, then angular about the CoM in N m s, WORLD
axes), A_g the centroidal momentum matrix and Ȧ_g v its rate when q̈ = 0 (``RobotState.require_centroidal``),
the rows on the selected components are

    A_g q̈ = ḣ_ref + K_d (h_ref − h_g) − Ȧ_g v

a first-order law: a q̈ that satisfies them gives ė + K_d e = 0 for e = h_ref − h_g (the momentum has no
"position" to feed back; for the CoM position use ``CoMTask``).  The usual use is the angular part with
h_ref = 0 (damp the whole-body spin, mask (0, 0, 0, 1, 1, 1), the default).  K_d in 1/s.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from wbc.protocol import Layout, Task, TickContext, check_gain, check_weight
from wbc.state import RobotState

MomentumReference = Callable[[float], tuple[np.ndarray, np.ndarray]]


def _as_momentum_reference(ref, what: str) -> MomentumReference:
    if ref is None:
        ref = np.zeros(6)
    if not callable(ref):
        h = np.array(ref, dtype=float)
        if h.shape != (6,):
            raise ValueError(f"{what}: a constant momentum reference needs 6 entries (linear N s, angular N m s)")
        zero = np.zeros(6)
        ref = lambda t: (h, zero)  # noqa: E731
    sample = ref(0.0)
    if not (isinstance(sample, tuple) and len(sample) == 2):
        raise ValueError(f"{what}: a momentum reference must return (h_ref (6), ḣ_ref (6))")
    for part, label in zip(sample, ("h_ref", "ḣ_ref")):
        arr = np.asarray(part, dtype=float)
        if arr.shape != (6,) or not np.all(np.isfinite(arr)):
            raise ValueError(f"{what}: {label} must be 6 finite values at t=0, got {arr}")
    return ref


class CentroidalMomentumTask(Task):
    """Track a centroidal momentum reference on the selected components.

    Args:
        reference: constant h_ref (6: linear N s, angular N m s, WORLD) or a callable t -> (h_ref, ḣ_ref);
            None means zero momentum.
        mask: six 0/1 flags (linear x, y, z, angular x, y, z); default the angular momentum only.
        kd: gain on the momentum error (1/s), a scalar or six values.
        weight: cost weight (>= 0).
    """

    def __init__(self, reference=None, mask: Sequence[int] = (0, 0, 0, 1, 1, 1), kd=10.0, weight: float = 1.0,
                 name: str = "centroidal_momentum"):
        self.name = name
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != (6,):
            raise ValueError(f"{name}: mask needs six flags (linear x, y, z, angular x, y, z), got {mask.shape}")
        self.rows = np.flatnonzero(mask)
        self.dim = int(mask.sum())
        if self.dim == 0:
            raise ValueError(f"{name}: the mask selects no component")
        self.reference = _as_momentum_reference(reference, name)
        kd = check_gain(name, "kd", kd)
        if kd.size not in (1, 6):
            raise ValueError(f"{name}: kd needs 1 or 6 values, got {kd.size}")
        self.kd = np.broadcast_to(kd, (6,)).copy()
        self.weight = check_weight(name, weight)
        self._e, self._a = np.zeros(6), np.zeros(6)

    def bind(self, layout: Layout, state: RobotState) -> None:
        state.require_centroidal()
        self._nv = layout.nv

    def errors(self, state: RobotState, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(e, ḣ_ref) = (h_ref − h_g, the reference rate) at time t (s), six each (N s, N m s; N, N m).
        The arrays are this task's buffers, overwritten by the next call."""
        h_ref, dh_ref = self.reference(t)
        np.subtract(h_ref, state.centroidal_momentum, out=self._e)
        self._a[:] = dh_ref
        return self._e, self._a

    def momentum_rate_command(self, state: RobotState, t: float) -> np.ndarray:
        """The commanded ḣ_g (6, N and N m, WORLD): ḣ_ref + K_d (h_ref − h_g)."""
        e, dh_ref = self.errors(state, t)
        return dh_ref + self.kd * e

    def motion_jacobian(self, state: RobotState) -> np.ndarray:
        """The selected rows of the centroidal momentum matrix A_g."""
        return state.centroidal_matrix[self.rows]

    def fill(self, state: RobotState, tick: TickContext, A: np.ndarray, b: np.ndarray) -> None:
        A[:, : self._nv] = self.motion_jacobian(state)
        b[:] = (self.momentum_rate_command(state, tick.t) - state.centroidal_drift)[self.rows]
