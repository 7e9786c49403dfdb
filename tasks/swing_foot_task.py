"""Swing-foot task: move a foot from where it lifts off to where it touches down, along a smooth arc.

The foot frame's position reference (WORLD, m), for lift-off time t₀, touch-down time t₁, T = t₁ − t₀,
x = (t − t₀) / T clipped to [0, 1], start p₀ and target p₁:

    p(t) = p₀ + (p₁ − p₀) s(x) + h b(x) ẑ

with s the minimum-jerk profile 10x³ − 15x⁴ + 6x⁵ and b(x) = 64 x³(1 − x)³ the apex bump (b(½) = 1, so the
foot passes h metres above the straight line at mid-swing); ṗ and p̈ are the exact derivatives (÷ T, ÷ T²).
Both profiles have zero velocity and acceleration at x = 0 and 1: the reference starts and ends at rest,
with no step in the commanded acceleration at lift-off or touch-down (``tasks.profiles``).  Before t₀ the
reference is p₀, after t₁ it is p₁.

The rows are FrameTask's (``tasks.frame_task``) on the selected axes (default: position only, for a point
foot; all six for a sole, whose orientation reference is then held):

    J q̈ = p̈_ref + K_d (ṗ_ref − ṗ) + K_p (p_ref − p) − J̇ v    (and the angular rows with log(R_ref R_fᵀ))

With ``start=None`` the foot's pose at the first tick at or after t₀ becomes p₀ (and the held orientation
when none is given), so the swing starts exactly where the stance left the foot; until then the reference
is the foot's current pose (zero error, velocity damped).  ``reset`` forgets the captured start.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from tasks.frame_task import FrameTask
from tasks.profiles import apex_bump, minimum_jerk
from wbc.protocol import check_vector
from wbc.state import RobotState


class SwingFootTask(FrameTask):
    """A foot's swing from lift-off to touch-down (see the module docstring).

    Args:
        frame: the foot frame (the sphere centre of a point foot, the sole frame of a flat foot).
        lift_off, touch_down: times t₀ < t₁ (s).
        target: p₁, the frame's WORLD position at touch-down (m).
        apex_height: h (m), the lift above the straight line at mid-swing (>= 0).
        start: p₀ (WORLD, m), or None to take the foot's position at lift-off.
        orientation: 3x3 rotation (WORLD) held on the angular axes, or None to hold the orientation at lift-off.
        mask: six 0/1 flags (x, y, z, rx, ry, rz) in WORLD axes.
        kp, kd, weight: as ``FrameTask`` (1/s², 1/s).
    """

    def __init__(self, frame: str, lift_off: float, touch_down: float, target, apex_height: float = 0.05,
                 start=None, orientation=None, mask: Sequence[int] = (1, 1, 1, 0, 0, 0), kp=400.0, kd=40.0,
                 weight: float = 1.0, name: str | None = None):
        name = name or f"swing_foot[{frame}]"
        if not (np.isfinite(lift_off) and np.isfinite(touch_down) and touch_down > lift_off):
            raise ValueError(f"{name}: need finite lift_off < touch_down (s), got {lift_off}, {touch_down}")
        if not (np.isfinite(apex_height) and apex_height >= 0):
            raise ValueError(f"{name}: apex_height must be finite and >= 0 (m), got {apex_height}")
        self.lift_off, self.touch_down = float(lift_off), float(touch_down)
        self.apex_height = float(apex_height)
        self.target = check_vector(name, "target", target, 3)
        if not np.all(np.isfinite(self.target)):
            raise ValueError(f"{name}: target must be finite")
        self._start_given = start is not None
        #: the captured swing start: p₀ (3, WORLD, m), R₀ (9, row-major), has p₀, has R₀ (0 or 1); one array, so
        #: that the compiled tick (``wbc.native``) can share it (it captures into this array then)
        self.capture = np.zeros(14)
        if start is not None:
            p0 = check_vector(name, "start", start, 3)
            if not np.all(np.isfinite(p0)):
                raise ValueError(f"{name}: start must be finite")
            self.capture[:3], self.capture[12] = p0, 1.0
        self._R_given = None if orientation is None else np.array(orientation, dtype=float)
        self._hold_p = self.capture[:3].copy()
        self._hold_R = np.eye(3)
        self._zero = np.zeros(3)
        angular = bool(np.any(np.asarray(mask, dtype=bool)[3:])) if np.shape(mask) == (6,) else False
        super().__init__(frame, position=self.trajectory, orientation=self._orientation if angular else None,
                         mask=mask, kp=kp, kd=kd, weight=weight, name=name)
        if self._R_given is not None and angular:  # FrameTask checked the callable; check the matrix too
            R = self._R_given
            if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-6):
                raise ValueError(f"{name}: orientation must be a 3x3 rotation matrix")

    # ---------------------------------------------------------------- the reference
    @property
    def start(self) -> np.ndarray | None:
        """p₀ (WORLD, m): given, or captured at lift-off; None before the capture."""
        return self.capture[:3].copy() if self.capture[12] else None

    @property
    def _p0(self) -> np.ndarray | None:
        return self.capture[:3] if self.capture[12] else None

    @property
    def _R0(self) -> np.ndarray | None:
        return self.capture[3:12].reshape(3, 3) if self.capture[13] else None

    def trajectory(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p, ṗ, p̈) of the reference at time t (s), WORLD (m, m/s, m/s²); the held pose before a capture."""
        if self._p0 is None:
            return self._hold_p, self._zero, self._zero
        T = self.touch_down - self.lift_off
        x = (t - self.lift_off) / T
        s, ds, dds = minimum_jerk(x)
        b, db, ddb = apex_bump(x)
        d = self.target - self._p0
        p = self._p0 + d * s
        v = d * (ds / T)
        a = d * (dds / (T * T))
        p[2] += self.apex_height * b
        v[2] += self.apex_height * db / T
        a[2] += self.apex_height * ddb / (T * T)
        return p, v, a

    def _orientation(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        R = self._R_given if self._R_given is not None else (self._R0 if self._R0 is not None else self._hold_R)
        return R, self._zero, self._zero

    def swinging(self, t: float) -> bool:
        """True for lift_off <= t < touch_down."""
        return self.lift_off <= t < self.touch_down

    # ---------------------------------------------------------------- per tick
    def errors(self, state: RobotState, t: float):
        """FrameTask's (e, ė, a), after capturing the start at the first tick at or after lift-off."""
        placement = state.placement[self._index]
        if t >= self.lift_off:
            if not self.capture[12]:
                self.capture[:3], self.capture[12] = placement.translation, 1.0
            if not self.capture[13]:
                self.capture[3:12], self.capture[13] = placement.rotation.reshape(9), 1.0
        else:
            if self._p0 is None:
                self._hold_p = placement.translation.copy()
            self._hold_R = placement.rotation.copy()
        return super().errors(state, t)

    def reset(self) -> None:
        if not self._start_given:
            self.capture[12] = 0.0
        self.capture[13] = 0.0
