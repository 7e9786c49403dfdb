"""References as functions of time, shared by the QP tasks and the closed-form laws.

A *motion reference* is a callable ``t -> (position, velocity, acceleration)`` (WORLD frame; m, m/s,
m/s² for points; for joint postures rad, rad/s, rad/s²).  A *force reference* is a callable
``t -> force`` (N).  Plain arrays are accepted wherever a reference is and mean a constant target.
"""

from __future__ import annotations

import math
from typing import Callable, Union

import numpy as np

MotionReference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]
ForceReference = Callable[[float], np.ndarray]


class ConstantReference:
    """A reference that does not depend on t: every call returns ``value`` (a tuple for a motion
    reference).  Knowing it is constant lets the compiled tick write it once instead of every tick."""

    __slots__ = ("value",)

    def __init__(self, value):
        self.value = value

    def __call__(self, t: float):
        return self.value


class SampledReference:
    """A reference known at evenly spaced instants t0 + k dt (a trajectory planned at the control rate, or a
    recorded run): ``ref(t)`` is the sample nearest to t, the first before t0 and the last after the span.

    Args:
        t0: time of the first sample (s).
        dt: spacing of the samples (s, > 0).
        tables: one array per returned part, each (n, *shape) with the same n: one table makes a force-like
            reference (``ref(t)`` is a row), three a motion reference (``ref(t)`` is (position, velocity,
            acceleration) rows, WORLD frame, as ``as_motion_reference`` expects; an orientation's position row
            is a 3 x 3 rotation matrix).

    The tables are read-only float64 copies and t0, dt, the tables cannot be reassigned: the compiled tick
    (``wbc.native``) samples the reference in C++ instead of calling it, with the same rule (the nearest
    sample, halves rounded to even as Python's ``round``).  A non-finite t raises ValueError naming t.
    """

    __slots__ = ("_t0", "_dt", "_tables", "_rows", "_last")

    def __init__(self, t0: float, dt: float, *tables):
        if not (np.isfinite(t0) and np.isfinite(dt) and dt > 0):
            raise ValueError(f"SampledReference: t0 must be finite and dt > 0 (s), got t0={t0}, dt={dt}")
        if not tables:
            raise ValueError("SampledReference: give at least one table")
        copies = []
        for i, table in enumerate(tables):
            arr = np.array(table, dtype=np.float64, order="C")
            if arr.ndim < 2 or arr.shape[0] == 0:
                raise ValueError(f"SampledReference: table {i} must be (n, ...) with n >= 1 rows, "
                                 f"got shape {arr.shape}")
            if copies and arr.shape[0] != copies[0].shape[0]:
                raise ValueError(f"SampledReference: table {i} has {arr.shape[0]} rows, "
                                 f"table 0 has {copies[0].shape[0]}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"SampledReference: table {i} holds NaN or inf")
            arr.flags.writeable = False
            copies.append(arr)
        self._t0, self._dt = float(t0), float(dt)
        self._tables = tuple(copies)
        # what each call returns, made once: a call costs one lookup
        self._rows = list(copies[0]) if len(copies) == 1 else list(zip(*copies))
        self._last = copies[0].shape[0] - 1

    @property
    def t0(self) -> float:
        """Time of the first sample (s)."""
        return self._t0

    @property
    def dt(self) -> float:
        """Spacing of the samples (s)."""
        return self._dt

    @property
    def tables(self) -> tuple[np.ndarray, ...]:
        """The read-only tables, one per returned part."""
        return self._tables

    def index(self, t: float) -> int:
        """The sample nearest to t (s), clipped to the tables."""
        if not math.isfinite(t):
            raise ValueError(f"SampledReference: t must be finite (s), got {t}")
        k = (t - self._t0) / self._dt
        return 0 if k <= 0.0 else (self._last if k >= self._last else round(k))

    def __call__(self, t: float):
        return self._rows[self.index(t)]


def constant_motion(target) -> MotionReference:
    """A motion reference that stays at ``target`` with zero velocity and acceleration."""
    p = np.array(target, dtype=float)
    zero = np.zeros_like(p)
    return ConstantReference((p, zero, zero))


def as_motion_reference(ref: Union[MotionReference, np.ndarray, list, tuple], size: int, what: str) -> MotionReference:
    """Turn ``ref`` into a motion reference and check at t = 0 that it returns finite vectors of ``size``."""
    if not callable(ref):
        ref = constant_motion(ref)
    sample = ref(0.0)
    if not (isinstance(sample, tuple) and len(sample) == 3):
        raise ValueError(f"{what}: a motion reference must return (position, velocity, acceleration)")
    for part, label in zip(sample, ("position", "velocity", "acceleration")):
        arr = np.asarray(part, dtype=float)
        if arr.shape != (size,):
            raise ValueError(f"{what}: reference {label} must have {size} entries, got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{what}: reference {label} is not finite at t=0: {arr}")
    return ref


def as_force_reference(ref: Union[ForceReference, np.ndarray, list, tuple, float], size: int, what: str) -> ForceReference:
    """Turn ``ref`` into a force reference and check at t = 0 that it returns a finite vector of ``size``."""
    if not callable(ref):
        ref = ConstantReference(np.atleast_1d(np.array(ref, dtype=float)))
    arr = np.atleast_1d(np.asarray(ref(0.0), dtype=float))
    if arr.shape != (size,):
        raise ValueError(f"{what}: force reference must have {size} entries, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what}: force reference is not finite at t=0: {arr}")
    return ref


def ramped_phase(frequency: float, ramp: float = 0.0):
    """Phase φ(t) (rad) of a periodic motion whose rate ramps from 0 to 2π f over ``ramp`` s:
    φ̇ = ω (1 − cos(π t / ramp)) / 2 for t < ramp, then ω.  Returns t -> (φ, φ̇, φ̈), C¹ in φ̇."""
    w = 2.0 * math.pi * frequency
    offset = 0.5 * w * ramp if ramp > 0.0 else 0.0
    start = max(ramp, 0.0)

    def phase(t: float):
        if ramp <= 0.0 or t >= ramp:
            return offset + w * (t - start), w, 0.0
        x = math.pi * t / ramp
        return 0.5 * w * (t - ramp / math.pi * math.sin(x)), 0.5 * w * (1.0 - math.cos(x)), 0.5 * w * math.pi / ramp * math.sin(x)

    return phase


def sine_motion(center, axis, amplitude: float, frequency: float, ramp: float = 0.0) -> MotionReference:
    """p(t) = center + amplitude sin(φ(t)) axis (m, Hz), φ from :func:`ramped_phase`, exact derivatives."""
    c = np.array(center, dtype=float)
    a = np.array(axis, dtype=float)
    a = a / np.linalg.norm(a)
    phase = ramped_phase(frequency, ramp)

    def ref(t: float):
        ph, dph, ddph = phase(t)
        s, co = math.sin(ph), math.cos(ph)
        return c + (amplitude * s) * a, (amplitude * co * dph) * a, (amplitude * (co * ddph - s * dph * dph)) * a

    return ref


def circle_motion(center, axis_u, axis_v, radius: float, frequency: float, ramp: float = 0.0) -> MotionReference:
    """p(t) = center + r (cos φ u + sin φ v) (m, Hz), φ from :func:`ramped_phase`, exact derivatives."""
    c = np.array(center, dtype=float)
    u = np.array(axis_u, dtype=float) / np.linalg.norm(axis_u)
    v = np.array(axis_v, dtype=float) / np.linalg.norm(axis_v)
    uv = np.vstack([u, v])  # rows u, v: [α, β] @ uv = α u + β v
    phase = ramped_phase(frequency, ramp)

    def ref(t: float):
        ph, dph, ddph = phase(t)
        co, s = math.cos(ph), math.sin(ph)
        # radial = co u + s v, tangent = −s u + co v
        p = c + np.array([radius * co, radius * s]) @ uv
        vel = np.array([-radius * dph * s, radius * dph * co]) @ uv
        acc = np.array([radius * (-ddph * s - dph * dph * co), radius * (ddph * co - dph * dph * s)]) @ uv
        return p, vel, acc

    return ref


def step_profile(times, values) -> ForceReference:
    """A piecewise-constant profile: ``values[i]`` from ``times[i]`` on (values[0] before times[0])."""
    times = np.asarray(times, dtype=float)
    values = [np.atleast_1d(np.asarray(v, dtype=float)) for v in values]
    if len(times) != len(values):
        raise ValueError("step_profile needs one value per switching time")

    def ref(t: float):
        i = int(np.searchsorted(times, t, side="right")) - 1
        return values[max(i, 0)]

    return ref


def smooth_step_profile(times, values, ramp: float = 0.1) -> ForceReference:
    """Like ``step_profile`` but each change is a C¹ cosine ramp of ``ramp`` seconds."""
    times = np.asarray(times, dtype=float)
    values = [np.atleast_1d(np.asarray(v, dtype=float)) for v in values]
    if len(times) != len(values):
        raise ValueError("smooth_step_profile needs one value per switching time")
    if not (np.isfinite(ramp) and ramp > 0):
        raise ValueError(f"smooth_step_profile ramp must be > 0 (s), got {ramp}")

    def ref(t: float):
        out = values[0].copy()
        for i in range(1, len(times)):
            s = np.clip((t - times[i]) / ramp, 0.0, 1.0)
            out = out + (values[i] - values[i - 1]) * 0.5 * (1 - np.cos(np.pi * s))
        return out

    return ref


def alternating_steps(low: float, high: float, period: float, duration: float) -> ForceReference:
    """low, high, low, ... switching every period / 2 seconds, from t = 0 to past ``duration``."""
    times = np.arange(0.0, duration + period, period / 2)
    return step_profile(times, [low if i % 2 == 0 else high for i in range(len(times))])
