"""The interface every controller shares (the QP and the closed-form laws), and its result record.

A controller is built once (all checks that can be made then are made then, and raise ``ValueError``
naming the problem) and then called once per tick:

    result = controller.compute(q, v, t, measured_forces)

It never raises, warns or prints inside ``compute`` (numpy's floating-point warnings are silenced for the
tick).  When it cannot produce a trustworthy torque (non-finite state or reference, failed solve,
non-finite solution) it returns the *safe torque* and a status saying why.

Safe torque (documented fallback): gravity compensation at the last finite configuration, plus joint
damping ``-SAFE_DAMPING * v`` when v is finite, clipped to the torque limits; zeros if no finite
configuration was ever seen.  It holds the arm against gravity and bleeds off its velocity.
"""

from __future__ import annotations

import enum
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
import pinocchio as pin

from wbc.state import has_free_flyer

SAFE_DAMPING = 2.0  # N m s / rad, the damping of the safe torque


class _IgnoreFloatErrors:
    """``np.errstate(all="ignore")`` for one tick at a tenth of its cost: numpy 2 keeps its floating-point error
    state in a context variable, which this sets to an "ignore everything" state made once (made again when the
    state around it changes, e.g. after ``np.seterr`` or ``np.setbufsize``) and resets on exit."""

    __slots__ = ("_token",)
    _cache: tuple = (None, None)  # (the state around, the "ignore" state made from it)

    def __enter__(self) -> None:
        self._token = _IgnoreFloatErrors.silence()

    def __exit__(self, *exc) -> bool:
        _ERR_STATE.reset(self._token)
        return False

    @staticmethod
    def silence():
        """Enter the "ignore" state without a context manager object; returns the token that
        ``restore_float_errors`` takes (for a hot path that has its own try/finally)."""
        around = _ERR_STATE.get()
        cached, ignore = _IgnoreFloatErrors._cache
        if around is not cached:
            ignore = _make_err_state(all="ignore")
            _IgnoreFloatErrors._cache = (around, ignore)
        return _ERR_STATE.set(ignore)


try:  # numpy's own error state (numpy >= 2), else np.errstate itself
    from numpy._core._ufunc_config import _extobj_contextvar as _ERR_STATE, _make_extobj as _make_err_state

    with _IgnoreFloatErrors():
        if np.geterr() != {"divide": "ignore", "over": "ignore", "under": "ignore", "invalid": "ignore"}:
            raise ImportError("numpy's error state is not where it was")
    ignore_float_errors = _IgnoreFloatErrors
    silence_float_errors = _IgnoreFloatErrors.silence
    restore_float_errors = _ERR_STATE.reset
except (ImportError, AttributeError, TypeError):
    def ignore_float_errors() -> np.errstate:
        """``np.errstate(all="ignore")``."""
        return np.errstate(all="ignore")

    def silence_float_errors():
        """``ignore_float_errors()`` entered; returns what ``restore_float_errors`` takes."""
        context = np.errstate(all="ignore")
        context.__enter__()
        return context

    def restore_float_errors(context) -> None:
        context.__exit__(None, None, None)


class Status(str, enum.Enum):
    """Why a tick's torque is what it is."""

    OK = "ok"
    NONFINITE_STATE = "nonfinite_state"  # q or v had a NaN or inf; safe torque returned
    BAD_STATE_SHAPE = "bad_state_shape"  # q or v had the wrong size; safe torque returned
    NONFINITE_REFERENCE = "nonfinite_reference"  # a task reference was NaN or inf; safe torque returned
    NONFINITE_MEASUREMENT = "nonfinite_measurement"  # a measured force was NaN/inf or malformed; ignored, tick solved without it
    INVALID_TASK = "invalid_task"  # a task weight changed to a negative or non-finite value; safe torque returned
    NEAR_SINGULARITY = "near_singularity"  # a good tick, the QP's own solution, but its contact and task rows nearly
    #                                        lose rank (a kinematic singularity): the message says which and how far
    RELAXED = "relaxed"  # the QP was infeasible: solved with the constraint groups the message names relaxed, τ clipped
    SOLVER_FAILED = "solver_failed"  # the QP solver did not converge, not even relaxed; safe torque returned
    NONFINITE_SOLUTION = "nonfinite_solution"  # the solver returned NaN/inf; safe torque returned
    LAW_FAILED = "law_failed"  # a closed-form law hit a singular matrix; safe torque returned
    INTERNAL_ERROR = "internal_error"  # any other exception, caught; safe torque returned


#: the statuses of a good tick (``ControlResult.ok``): the torque is the controller's own result
GOOD_STATUSES = (Status.OK, Status.NONFINITE_MEASUREMENT, Status.NEAR_SINGULARITY)


@dataclass
class ControlResult:
    """What one tick produced.

    Attributes:
        tau: joint torques to apply (na, N m).
        qdd: joint accelerations the controller expects (nv, rad/s²), NaN where it does not model them.
        forces: per contact name, the contact force it expects, in the contact's basis (N).
        status: see ``Status``; OK, NONFINITE_MEASUREMENT and NEAR_SINGULARITY are good ticks (``ok``: the
            torque is the controller's own; the last two carry a warning in ``message``), RELAXED a degraded one
            (the QP with the named constraint groups relaxed, τ clipped to the limits), anything else means
            ``tau`` is the safe torque.
        message: human-readable detail of the status.
        iterations: solver iterations (0 for closed-form laws, -1 if the back end does not say).
        timings: seconds spent in 'update' (pinocchio), 'assembly' (rows), 'solve' (QP), 'total'.
        path: which implementation ran the controller: "python", or "native" for a ``QPController`` on the
            compiled tick (``wbc.native``).
    """

    tau: np.ndarray
    qdd: np.ndarray
    forces: dict[str, np.ndarray] = field(default_factory=dict)
    status: Status = Status.OK
    message: str = ""
    iterations: int = 0
    timings: dict[str, float] = field(default_factory=dict)
    path: str = "python"

    @property
    def ok(self) -> bool:
        return self.status in GOOD_STATUSES


class Controller(ABC):
    """Base class: input checks, the safe torque, and the never-raise wrapper around ``_compute``."""

    name: str = "controller"
    path: str = "python"  # which implementation runs the ticks (ControlResult.path)

    def __init__(self, model: pin.Model, torque_limits: np.ndarray):
        self.model = model
        self.nq, self.nv = model.nq, model.nv
        self.na = self.nv - 6 if has_free_flyer(model) else self.nv
        limits = np.asarray(torque_limits, dtype=float)
        if limits.shape != (self.na,) or not np.all(limits > 0):
            raise ValueError(f"torque_limits must be {self.na} positive values (N m), got {limits}")
        self.torque_limits = limits
        self._gravity_data = model.createData()
        self._last_finite_q: np.ndarray | None = None

    def compute(self, q, v, t: float = 0.0, measured_forces: Mapping[str, np.ndarray] | None = None) -> ControlResult:
        """Torques for state (q [nq], v [nv]) at time t (s); ``measured_forces`` maps a contact name to the
        measured force on the robot (3-vector, WORLD frame, N).  Never raises."""
        start = time.perf_counter()
        try:
            with ignore_float_errors():  # a tick prints nothing: non-finite input is reported by status
                result = self._checked(q, v, t, measured_forces)
        except Exception as exc:  # the loop must survive anything: report it, return the safe torque
            result = self.safe_result(q, v, Status.INTERNAL_ERROR, f"{type(exc).__name__}: {exc}")
        result.timings["total"] = time.perf_counter() - start
        return result

    def _checked(self, q, v, t, measured_forces) -> ControlResult:
        """The input checks (one finiteness test on the usual path), then ``_compute``."""
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        if q.shape != (self.nq,) or v.shape != (self.nv,):
            if q.shape == (self.nq,) and np.all(np.isfinite(q)):
                self._last_finite_q = q.copy()
            return self.safe_result(q, v, Status.BAD_STATE_SHAPE,
                                    f"expected q of size {self.nq} and v of size {self.nv}, got {q.shape}, {v.shape}")
        total = float(q.sum()) + float(v.sum()) + float(t)
        if total - total != 0.0:  # a NaN or an inf somewhere (or an overflow): find which
            if np.all(np.isfinite(q)):
                self._last_finite_q = q.copy()  # the safe torque compensates gravity here
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
                return self.safe_result(q, v, Status.NONFINITE_STATE, "q or v holds NaN or inf")
            if not np.isfinite(t):
                return self.safe_result(q, v, Status.NONFINITE_STATE, f"time t={t} is not finite")
        else:
            self._last_finite_q = q.copy()
        result = self._compute(q, v, float(t), measured_forces or {})
        if result.ok:
            s = float(result.tau.sum())
            if s - s != 0.0:
                return self.safe_result(q, v, Status.NONFINITE_SOLUTION, "the torque held NaN or inf")
        return result

    @abstractmethod
    def _compute(self, q: np.ndarray, v: np.ndarray, t: float, measured: Mapping[str, np.ndarray]) -> ControlResult:
        """The controller's own law, on a finite state."""

    def reset(self) -> None:
        """Forget integrators and warm starts (call between runs)."""

    def recover(self) -> None:
        """Forget what the controller wound up while it could not act (force integrators, warm starts), but keep
        its plan of the run (a contact mode, a swing's start, a force ramp): what ``wbc.monitor.FaultMonitor``
        calls when a degraded episode ends.  Default: ``reset`` (a controller whose state is all integrators)."""
        self.reset()

    def safe_torque(self, v: np.ndarray | None = None) -> np.ndarray:
        """The documented fallback torque (see the module docstring)."""
        if self._last_finite_q is None:
            return np.zeros(self.na)
        g = pin.computeGeneralizedGravity(self.model, self._gravity_data, self._last_finite_q)
        tau = g[self.nv - self.na:].copy()
        if isinstance(v, np.ndarray) and v.dtype.kind == "f" and v.shape == (self.nv,) and np.all(np.isfinite(v)):
            tau -= SAFE_DAMPING * v[self.nv - self.na:]  # damping only on a velocity that is a real one
        return np.clip(tau, -self.torque_limits, self.torque_limits)

    @staticmethod
    def clean_measurements(measured: Mapping[str, np.ndarray]) -> tuple[dict, Status, str]:
        """Keep the finite 3-vector measurements; report any other as NONFINITE_MEASUREMENT (ignored)."""
        if not measured:
            return {}, Status.OK, ""
        status, message, clean = Status.OK, "", {}
        for key, value in measured.items():
            try:
                arr = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                arr = None
            if arr is not None and arr.shape == (3,):
                a, b, c = arr.tolist()
                s = a + b + c
                if s - s == 0.0:
                    clean[key] = arr
                    continue
            status, message = Status.NONFINITE_MEASUREMENT, f"measured force of {key!r} ignored: {value!r}"
        return clean, status, message

    def safe_result(self, q, v, status: Status, message: str) -> ControlResult:
        return ControlResult(tau=self.safe_torque(v), qdd=np.full(self.nv, np.nan), status=status, message=message,
                             path=self.path)


class ControllerWrapper(Controller):
    """A controller in front of another, ``inner``: it changes what the inner one is handed (a sensor model, a
    delay, an estimate) or counts what comes out, and is otherwise the inner one — its name, path, model, limits
    and any other attribute (``contacts``, ``task``, ...).  ``compute`` hands whole ticks on (the inner controller
    keeps the never-raise contract; a subclass overriding it must not raise either); ``reset`` and ``recover``
    pass through, so that a wrapped controller recovers as itself."""

    def __init__(self, controller: Controller):
        super().__init__(controller.model, controller.torque_limits)
        self.inner = controller
        self.name, self.path = controller.name, controller.path

    def __getattr__(self, name: str):  # only for what this object does not have itself
        if name == "inner":  # not set yet (during construction): no recursion
            raise AttributeError(name)
        return getattr(self.inner, name)

    def compute(self, q, v, t: float = 0.0, measured_forces: Mapping[str, np.ndarray] | None = None) -> ControlResult:
        return self.inner.compute(q, v, t, measured_forces)

    def _compute(self, q, v, t, measured) -> ControlResult:  # ``compute`` hands whole ticks on: kept for the ABC
        return self.compute(q, v, t, measured)

    def reset(self) -> None:
        self.inner.reset()

    def recover(self) -> None:
        self.inner.recover()
