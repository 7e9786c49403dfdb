"""Frame pose, position and orientation tasks: PD + feed-forward on a reference trajectory.

Rows, for the selected axes of the task axes R (columns: task axes in WORLD; identity by default):

    linear:   Rᵀ J_lin q̈ = Rᵀ (a_ref + K_d (v_ref − v) + K_p (p_ref − p) − J̇_lin v)
    angular:  Rᵀ J_ang q̈ = Rᵀ (ω̇_ref + K_d (ω_ref − ω) + K_p log(R_ref R_fᵀ) − J̇_ang v)

with p, v the frame origin's position and velocity and R_f, ω its orientation and angular velocity,
all in WORLD axes (pinocchio's LOCAL_WORLD_ALIGNED).  Units: m, m/s, m/s², rad, rad/s, rad/s²;
K_p in 1/s², K_d in 1/s.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
import pinocchio as pin

from wbc.protocol import Layout, Task, TickContext, check_gain, check_weight
from wbc.reference import ConstantReference, as_motion_reference
from wbc.state import RobotState

OrientationReference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


def _as_orientation_reference(ref, what: str) -> OrientationReference:
    if ref is None:
        return None
    if not callable(ref):
        R = np.array(ref, dtype=float)
        if R.shape != (3, 3) or not np.all(np.isfinite(R)) or not np.allclose(R.T @ R, np.eye(3), atol=1e-6):
            raise ValueError(f"{what}: orientation reference must be a finite 3x3 rotation matrix")
        zero = np.zeros(3)
        ref = ConstantReference((R, zero, zero))
    R0, w0, dw0 = ref(0.0)
    if np.shape(R0) != (3, 3) or np.shape(w0) != (3,) or np.shape(dw0) != (3,):
        raise ValueError(f"{what}: orientation reference must return (3x3 rotation, ω (3), ω̇ (3))")
    if not (np.all(np.isfinite(R0)) and np.all(np.isfinite(w0)) and np.all(np.isfinite(dw0))):
        raise ValueError(f"{what}: orientation reference is not finite at t=0")
    return ref


class FrameTask(Task):
    """Track a frame's pose on the selected axes.

    Args:
        frame: pinocchio frame name.
        position: motion reference for the frame origin (WORLD, m) or a constant 3-vector; required when a
            linear axis is selected, ignored (may be None) otherwise.
        orientation: 3x3 rotation (WORLD) or a callable t -> (R, ω, ω̇); None if no angular axis is used.
        mask: six 0/1 flags (x, y, z, rx, ry, rz) of the task axes to control.
        axes: 3x3 rotation whose columns are the task axes in WORLD (for masks in a tilted frame).
        kp, kd: gains, scalars or six values (1/s², 1/s).
        weight: cost weight (>= 0).
    """

    def __init__(self, frame: str, position=None, orientation=None, mask: Sequence[int] = (1, 1, 1, 1, 1, 1),
                 axes=None, kp=100.0, kd=20.0, weight: float = 1.0, name: str | None = None):
        self.name = name or f"frame_task[{frame}]"
        self.frame = frame
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != (6,):
            raise ValueError(f"{self.name}: mask needs six flags (x, y, z, rx, ry, rz), got {mask.shape}")
        self.mask = mask
        self.rows = np.flatnonzero(mask)
        self.dim = int(mask.sum())
        if self.dim == 0:
            raise ValueError(f"{self.name}: the mask selects no axis")
        self.axes = np.eye(3) if axes is None else np.array(axes, dtype=float)
        if self.axes.shape != (3, 3) or not np.allclose(self.axes.T @ self.axes, np.eye(3), atol=1e-9):
            raise ValueError(f"{self.name}: axes must be a 3x3 rotation matrix")
        self.kp = self._six(check_gain(self.name, "kp", kp), "kp")
        self.kd = self._six(check_gain(self.name, "kd", kd), "kd")
        self.weight = check_weight(self.name, weight)
        if mask[:3].any():
            if position is None:
                raise ValueError(f"{self.name}: a linear axis is selected but no position reference is given")
            self.position = as_motion_reference(position, 3, self.name)
        else:
            self.position = None
        if mask[3:].any():
            if orientation is None:
                raise ValueError(f"{self.name}: an angular axis is selected but no orientation reference is given")
        self.orientation = _as_orientation_reference(orientation, self.name)
        self._index = -1

    def _six(self, gain: np.ndarray, label: str) -> np.ndarray:
        """A gain per task axis (x, y, z, rx, ry, rz) from 1 or 6 values."""
        if gain.size not in (1, 6):
            raise ValueError(f"{self.name}: {label} needs 1 or 6 values (x, y, z, rx, ry, rz), got {gain.size}")
        return np.broadcast_to(gain, (6,)).copy()

    def bind(self, layout: Layout, state: RobotState) -> None:
        self._index = state.register_frame(self.frame)
        self._nv = layout.nv
        self._world_axes = bool(np.array_equal(self.axes, np.eye(3)))  # then Rᵀ is skipped
        self._R6T = np.kron(np.eye(2), self.axes.T)  # blockdiag(Rᵀ, Rᵀ)
        self._e6, self._de6, self._a6 = np.zeros(6), np.zeros(6), np.zeros(6)  # a half without reference stays 0
        self._cmd6, self._rhs6 = np.zeros(6), np.zeros(6)

    def errors(self, state: RobotState, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The tracking error e, its rate ė and the reference acceleration a at time t (s), six each
        (linear, angular), in the task axes R:

            e = (Rᵀ (p_ref − p), Rᵀ log(R_ref R_fᵀ)),  ė = (Rᵀ (v_ref − v), Rᵀ (ω_ref − ω)),  a = (Rᵀ a_ref, Rᵀ ω̇_ref)

        (m, rad; m/s, rad/s; m/s², rad/s²).  The half without a reference (no position or no orientation)
        is zero.  The arrays are this task's own buffers, overwritten by the next call."""
        k = self._index
        vel = state.velocity[k]
        placement = state.placement[k]
        e, de, a = self._e6, self._de6, self._a6
        if self.position is not None:
            p_ref, v_ref, a_ref = self.position(t)
            np.subtract(p_ref, placement.translation, out=e[:3])
            np.subtract(v_ref, vel[:3], out=de[:3])
            a[:3] = a_ref
        if self.orientation is not None:
            R_ref, w_ref, dw_ref = self.orientation(t)
            e[3:] = pin.log3(np.asarray(R_ref) @ placement.rotation.T)
            np.subtract(w_ref, vel[3:], out=de[3:])
            a[3:] = dw_ref
        if not self._world_axes:
            for x in (e, de, a):
                x[:] = self._R6T @ x
        return e, de, a

    def acceleration_command(self, state: RobotState, t: float, errors=None) -> np.ndarray:
        """The commanded frame acceleration in the task axes (six: linear, angular), feed-forward + PD per
        axis: a + K_d ė + K_p e, from ``errors`` = (e, ė, a) if given, else from ``errors(state, t)``.  The
        array is this task's own buffer, overwritten by the next call."""
        e, de, a = self.errors(state, t) if errors is None else errors
        cmd = self._cmd6
        np.multiply(self.kd, de, out=cmd)
        cmd += a
        cmd += self.kp * e
        return cmd

    def motion_jacobian(self, state: RobotState) -> np.ndarray:
        """The masked rows of blockdiag(Rᵀ, Rᵀ) J (R the task axes, J the frame's LOCAL_WORLD_ALIGNED Jacobian)."""
        J = state.J[self._index]
        return J[self.rows] if self._world_axes else (self._R6T @ J)[self.rows]

    def fill(self, state: RobotState, tick: TickContext, A: np.ndarray, b: np.ndarray) -> None:
        k = self._index
        # both halves of the 6-row Jacobian and of the drift in the task axes; keep the masked rows
        A[:, : self._nv] = self.motion_jacobian(state)
        drift = state.drift[k] if self._world_axes else self._R6T @ state.drift[k]
        rhs = self._rhs6
        np.subtract(self.acceleration_command(state, tick.t), drift, out=rhs)
        b[:] = rhs[self.rows]


class FramePositionTask(FrameTask):
    """Track a frame origin's position on the axes ``mask`` (three flags x, y, z of the task axes);
    ``kp``, ``kd`` are scalars or three values."""

    def __init__(self, frame: str, position, mask: Sequence[int] = (1, 1, 1), axes=None, kp=100.0, kd=20.0,
                 weight: float = 1.0, name: str | None = None):
        mask = tuple(mask)
        if len(mask) != 3:
            raise ValueError(f"position task on {frame!r}: mask needs three flags (x, y, z), got {mask}")
        name = name or f"position_task[{frame}]"
        super().__init__(frame, position=position, mask=mask + (0, 0, 0), axes=axes, kp=_pad(name, "kp", kp, True),
                         kd=_pad(name, "kd", kd, True), weight=weight, name=name)


class FrameOrientationTask(FrameTask):
    """Track a frame's orientation on the axes ``mask`` (three flags rx, ry, rz of the task axes);
    ``kp``, ``kd`` are scalars or three values."""

    def __init__(self, frame: str, orientation, mask: Sequence[int] = (1, 1, 1), axes=None, kp=100.0, kd=20.0,
                 weight: float = 1.0, name: str | None = None):
        mask = tuple(mask)
        if len(mask) != 3:
            raise ValueError(f"orientation task on {frame!r}: mask needs three flags (rx, ry, rz), got {mask}")
        name = name or f"orientation_task[{frame}]"
        super().__init__(frame, orientation=orientation, mask=(0, 0, 0) + mask, axes=axes,
                         kp=_pad(name, "kp", kp, False), kd=_pad(name, "kd", kd, False), weight=weight, name=name)


def _pad(name: str, label: str, gain, linear: bool):
    """Three per-axis gains of a position (linear) or orientation task as the six of a FrameTask, zeros on
    the other half; checked first (``check_gain``), so that an error names the values given."""
    g = check_gain(name, label, gain)
    if g.size != 3:
        return gain  # a scalar (or a wrong size, which FrameTask reports)
    return np.concatenate([g, np.zeros(3)]) if linear else np.concatenate([np.zeros(3), g])
