"""A fault monitor around any controller: it judges the force readings and the contacts from what it can see
(q, v, the readings, the controller's own expected forces), keeps the controller away from readings it cannot
trust, holds the arm when a contact it presses on is gone, keeps every torque within the limits, and says why.

    monitored = FaultMonitor(controller, watch=[task.tool_contact()], sensor_range_N=200.0)
    result = monitored.compute(q, v, t, measured_forces)

The fallback chain, end to end (a tick goes down it only as far as it must; the next tick starts at the top):

  sensor       the readings as measured (``wbc.hybrid.uncertainty.ForceSensorFaults`` makes them fail on purpose)
  monitor 1    a reading it cannot trust is withheld from the controller (step 1 below): NONFINITE_MEASUREMENT
  monitor 2    a pressed contact that is gone: the controller is not called, the monitor holds (step 2): CONTACT_LOST
  controller   ``wbc.Controller.compute``: a bad state, reference or task weight, or any exception, gives the
               safe torque (gravity compensation at the last finite configuration, minus ``SAFE_DAMPING`` v,
               clipped to the limits) and a status saying which; a NaN or malformed reading is ignored
               (NONFINITE_MEASUREMENT); a closed-form law with a singular matrix: the safe torque, LAW_FAILED
  QP           (``wbc.qp_controller``) the QP warm-started; failing, the same QP cold; failing (an infeasible
               set — the relaxation then names the constraint group — or the solver's iteration limit), the QP
               with one constraint group at a time relaxed through penalised slacks, force bounds first, then
               joint limits, torque limits, contact rows, then all (``wbc.relaxation``): RELAXED, τ clipped to
               the limits, the message naming the group and by how much; failing that, the safe torque:
               SOLVER_FAILED; a good tick near a kinematic singularity: NEAR_SINGULARITY
  monitor 3    the torque clipped to the limits in force (a derated drive's included); a joint at its limit for
               ``SATURATED_TICKS`` ticks: TORQUE_SATURATED; when a degraded episode (a status that is not a good
               one, or saturation) ends, the controller is reset, so that what its integrators wound up while
               it could not act does not kick it afterwards

Each tick of the monitor, in this order:

1. **Readings** (every measured contact): a reading is *ignored* — the controller computes the tick without it,
   as with no force sensor — when it is
     - saturated: a component at ±``sensor_range_N`` N (the sensor's rated range, if given);
     - stuck: bit-identical for ``STUCK_TICKS`` ticks while not all zero, or all zero for ``STUCK_TICKS`` ticks
       while the controller expects to press on that contact (``watch`` only) and the tool is on its surface
       (a MuJoCo reading of a real contact changes every tick; a clipped output that stays at its rail too);
     - implausible (``watch`` only, the tool on its surface and pressing): its normal component differs from
       the force the controller expected the tick before by more than ``OFFSET_N`` N for ``OFFSET_TICKS``
       consecutive ticks (a bias, a dead sensor), or by more than ``NOISE_N`` N RMS over the last
       ``WINDOW_TICKS`` ticks (noise); it is trusted again once the last ``WINDOW_TICKS`` residuals are within
       half of both bounds.  A model error shows the same way: the bounds are for a model as good as the
       scenarios' nominal one.
   A non-finite reading is handed on: the controller ignores it itself (``Status.NONFINITE_MEASUREMENT``).
   Any ignored reading makes the tick's status ``NONFINITE_MEASUREMENT`` (a good tick: "a bad force reading
   was ignored"), its message naming the contact and why.
2. **Contacts** (``watch``: contact objects with ``name``, ``frame``, ``surface`` (the believed one),
   ``offset`` (m) and ``normal``, e.g. ``HybridTask.tool_contact()``; fixed-base robots only): the contact is
   *lost* when, for ``LOSS_TICKS`` consecutive ticks, the controller expects to press (its last expected
   normal force ≥ ``EXPECT_N`` N), the reading shows no force (its normal component, trusted or not, is below
   ``LOSS_N`` N, or there is no finite reading), and the contact frame is more than ``DEPTH_M`` m from the
   believed surface (past it: the surface moved away or vanished; off it: pushed away).  The monitor then
   **holds**: status ``CONTACT_LOST``, torque τ = g(q) + M(q) K_d (v_d − v) + J_cᵀ(−``PROBE_N`` n) with
   v_d = clip((K_p / K_d)(q_c − q), ±``HOLD_SPEED``), clipped to the limits — gravity compensation, a stiff
   joint-space hold that goes back to q_c, the last configuration at which the contact carried a force, no
   faster than ``HOLD_SPEED`` rad/s (no impact on the way back), and a gentle probe towards the surface.
   The wrapped controller is not called while the monitor holds (its integrators do not wind up).  When a
   finite reading shows a normal force ≥ ``RESUME_N`` N for ``RESUME_TICKS`` ticks (the surface is back), the
   wrapped controller takes over again.
3. **Torques**: the wrapped controller's torque is clipped to the current limits (``torque_limits``, N m, which
   ``set_torque_limits`` changes, e.g. for a derated drive, also in the wrapped controllers and their QP
   torque-limit rows); when some joint stays at its limit for ``SATURATED_TICKS`` ticks the tick's status is
   ``TORQUE_SATURATED`` (a degraded tick, like ``RELAXED``: the torque is the controller's, the tasks are
   missed), its message naming the joints.  A torque limit below what gravity needs does not make the QP's set
   infeasible (q̈ is free: the arm sags), so this is how such a limit is named.

Status of a tick: ``CONTACT_LOST`` while holding; else the wrapped controller's own status if it is not a good
one (``RELAXED``, ``SOLVER_FAILED``, ...: more specific); else ``TORQUE_SATURATED``; else
``NONFINITE_MEASUREMENT`` if a reading was ignored; else the wrapped controller's.  ``CONTACT_LOST`` and
``TORQUE_SATURATED`` are ``MonitorStatus`` members: ``wbc.controller.Status`` has no member for them yet
(their ``value`` is what a ``RunLog`` records, and neither is a good status).  What it cannot see: a push on
a floating base (no disturbance observer), a biased or noisy reading smaller than its bounds, and a fault of
a contact it does not watch beyond a stuck or saturated reading.
"""

from __future__ import annotations

import enum
from collections import deque
from typing import Iterator, Mapping, Sequence

import numpy as np
import pinocchio as pin

from wbc.controller import ControlResult, Controller, Status
from wbc.state import has_free_flyer

STUCK_TICKS = 20  # identical readings in a row that make a reading stuck
OFFSET_N, OFFSET_TICKS = 3.0, 20  # N, ticks: a persistent disagreement with the expected normal force
NOISE_N, WINDOW_TICKS = 3.0, 50  # N RMS over ticks: a noisy reading
EXPECT_N = 1.0  # N: the controller expects to press when its expected normal force is at least this
LOSS_N, LOSS_TICKS = 0.5, 5  # N, ticks: no force
DEPTH_M = 0.002  # m: the contact frame this far from the believed surface (either side) is off it
RESUME_N, RESUME_TICKS = 0.5, 5  # N, ticks: the contact is back
PROBE_N = 1.0  # N: the hold's push towards the surface
HOLD_KP, HOLD_KD = 1600.0, 80.0  # 1/s², 1/s: the hold's joint-space stiffness and damping (ω = 40 rad/s, ζ = 1)
HOLD_SPEED = 0.3  # rad/s: the hold goes back to q_c no faster than this, joint by joint (no impact on the way)
SATURATED_TICKS = 20  # ticks at a torque limit that make a tick TORQUE_SATURATED


class MonitorStatus(str, enum.Enum):
    """The monitor's own verdicts (not good statuses): the hold after a lost contact, and torques stuck at their
    limits.  Stand-ins until ``wbc.controller.Status`` has members of the same values."""

    CONTACT_LOST = "contact_lost"  # a pressed contact is gone: holding q_c with gravity compensation (see module doc)
    TORQUE_SATURATED = "torque_saturated"  # the controller's torque, some joint at its limit for SATURATED_TICKS ticks


def controllers_within(controller: Controller) -> Iterator[Controller]:
    """``controller`` and every controller it wraps (the ``inner`` of a wrapper, the ``free`` and ``contact``
    controllers of a ``wbc.switching.ContactSwitch``), depth first."""
    yield controller
    for attribute in ("inner", "free", "contact"):
        child = controller.__dict__.get(attribute)
        if isinstance(child, Controller):
            yield from controllers_within(child)


class FaultMonitor(Controller):
    """See the module docstring.

    Args:
        controller: the controller to monitor (any ``wbc.Controller``).
        watch: the contacts whose loss it detects and whose readings it checks against the controller's
            expected force (see the module docstring); fixed-base robots only.
        sensor_range_N: the force sensor's rated range (N per component), or None (no saturation check).
        torque_limits: the limits it clips to (N m; default: the controller's).
    """

    def __init__(self, controller: Controller, watch: Sequence = (), sensor_range_N: float | None = None,
                 torque_limits=None):
        super().__init__(controller.model, controller.torque_limits if torque_limits is None else torque_limits)
        self.inner = controller
        self.name, self.path = controller.name, controller.path
        self.watch = tuple(watch)
        if self.watch and has_free_flyer(self.model):
            raise ValueError("FaultMonitor: watching contacts needs a fixed-base robot (its hold is a joint-space "
                             "hold; a floating base cannot hold itself up that way)")
        for c in self.watch:
            missing = [a for a in ("name", "frame", "surface", "offset", "normal") if not hasattr(c, a)]
            if missing or c.surface is None:
                raise ValueError(f"FaultMonitor: watched contact {getattr(c, 'name', c)!r} needs a surface, a "
                                 f"frame, an offset and a normal (missing: {missing or ['surface']})")
        if sensor_range_N is not None and not (np.isfinite(sensor_range_N) and sensor_range_N > 0):
            raise ValueError(f"sensor range must be finite and > 0 (N), got {sensor_range_N}")
        self.sensor_range_N = None if sensor_range_N is None else float(sensor_range_N)
        self._data = self.model.createData()
        self._frames = {c.name: self.model.getFrameId(c.frame) for c in self.watch}
        for c in self.watch:
            if self._frames[c.name] >= self.model.nframes:
                raise ValueError(f"FaultMonitor: unknown frame {c.frame!r} of contact {c.name!r}")
        self.reset_state()

    @property
    def contacts(self):
        """The wrapped controller's contacts (``run`` measures their forces by default)."""
        return getattr(self.inner, "contacts", [])

    # ------------------------------------------------------------------ state
    def reset_state(self) -> None:
        """Forget every judgement (called by ``reset``)."""
        self._last: dict[str, np.ndarray] = {}
        self._same: dict[str, int] = {}
        self._offset_run: dict[str, int] = {}
        self._residuals: dict[str, deque] = {c.name: deque(maxlen=WINDOW_TICKS) for c in self.watch}
        self._implausible: dict[str, bool] = {}
        self._unjudged: dict[str, int] = {}
        self._expected: dict[str, float] = {}
        self._loss_run: dict[str, int] = {c.name: 0 for c in self.watch}
        self._q_contact: np.ndarray | None = None
        self._holding: tuple[str, str] | None = None  # (contact, why) while the monitor holds
        self._q_hold: np.ndarray | None = None
        self._resume_run = 0
        self._saturated_run = 0
        self._degraded = False  # the last tick was degraded (the wrapped controller's status not good, or saturated)

    def reset(self) -> None:
        self.inner.reset()
        self.reset_state()

    def set_torque_limits(self, limits) -> None:
        """New torque limits (N m, one per actuated joint, > 0): what this monitor clips to, and the limits of
        every controller it wraps (``torque_limits``, what their safe torques are clipped to) and of their QP
        torque-limit rows (a ``QPController``'s ``tasks.TorqueLimits``, replaced so that the compiled tick sees
        them too)."""
        limits = np.asarray(limits, dtype=float)
        if limits.shape != (self.na,) or not np.all(np.isfinite(limits)) or not np.all(limits > 0):
            raise ValueError(f"torque limits must be {self.na} finite values > 0 (N m), got {limits}")
        self.torque_limits = limits.copy()
        for ctrl in controllers_within(self.inner):
            ctrl.torque_limits = limits.copy()
            formulation = ctrl.__dict__.get("formulation")
            for con in getattr(formulation, "constraints", ()):
                if getattr(con, "group", None) == "torque_limits":
                    con.limits = limits.copy()

    # ------------------------------------------------------------------ one tick
    def _compute(self, q: np.ndarray, v: np.ndarray, t: float, measured: Mapping[str, np.ndarray]) -> ControlResult:
        geometry = self._geometry(q) if self.watch else {}
        readings, notes = self._screen(measured, geometry)
        self._track_contacts(q, measured, geometry)
        if self._holding is not None:
            return self._hold(q, v, measured)
        result = self.inner.compute(q, v, t, readings)
        self._expect(result)
        return self._finish(result, notes)

    def _geometry(self, q: np.ndarray) -> dict[str, tuple[float, np.ndarray]]:
        """Per watched contact: (gap to the believed surface (m, frame distance minus offset), frame position)."""
        pin.framesForwardKinematics(self.model, self._data, q)
        out = {}
        for c in self.watch:
            p = self._data.oMf[self._frames[c.name]].translation.copy()
            out[c.name] = (c.surface.signed_distance(p) - c.offset, p)
        return out

    def _screen(self, measured: Mapping[str, np.ndarray], geometry) -> tuple[dict, list[str]]:
        """The readings the controller may use, and why the others were ignored (step 1 of the module doc)."""
        readings, notes = {}, []
        normals = {c.name: np.asarray(c.normal, dtype=float) for c in self.watch}
        for name, value in (measured or {}).items():
            try:
                f = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                readings[name] = value  # malformed: the controller reports it
                continue
            if f.shape != (3,) or not np.all(np.isfinite(f)):
                readings[name] = value
                self._same[name] = 0
                continue
            last = self._last.get(name)
            self._same[name] = self._same.get(name, 0) + 1 if last is not None and np.array_equal(f, last) else 0
            self._last[name] = f.copy()
            on_surface = name in geometry and abs(geometry[name][0]) <= DEPTH_M
            pressing = self._expected.get(name, 0.0) >= EXPECT_N
            why = None
            if self.sensor_range_N is not None and np.max(np.abs(f)) >= self.sensor_range_N * (1.0 - 1e-9):
                why = f"saturated at the sensor's range ±{self.sensor_range_N:g} N"
            elif self._same[name] + 1 >= STUCK_TICKS and (np.any(f != 0.0) or (pressing and on_surface)):
                why = (f"stuck at {np.round(f, 3).tolist()} N for {self._same[name] + 1} ticks (a frozen, dead or "
                       "clipped output)")
            if name in normals:
                why = why or self._plausibility(name, f @ normals[name], pressing and on_surface)
            if why is None:
                readings[name] = f
            else:
                notes.append(f"measured force of {name!r} ignored: {why}")
        return readings, notes

    def _plausibility(self, name: str, f_n: float, judged: bool) -> str | None:
        """Why the normal reading ``f_n`` (N) cannot be trusted against the expected force, or None."""
        window = self._residuals[name]
        if not judged:  # off the surface or not pressing: nothing to compare; a long pause forgets the judgement
            self._offset_run[name] = 0
            self._unjudged[name] = self._unjudged.get(name, 0) + 1
            if self._unjudged[name] >= WINDOW_TICKS:
                window.clear()
                self._implausible[name] = False
            return None
        self._unjudged[name] = 0
        r = f_n - self._expected[name]
        window.append(r)
        self._offset_run[name] = self._offset_run.get(name, 0) + 1 if abs(r) > OFFSET_N else 0
        values = np.asarray(window)
        mean, rms = float(values.mean()), float(np.sqrt(np.mean((values - values.mean()) ** 2)))
        if self._implausible.get(name):
            if len(window) == WINDOW_TICKS and abs(mean) < OFFSET_N / 2 and rms < NOISE_N / 2:
                self._implausible[name] = False
        elif self._offset_run[name] >= OFFSET_TICKS or (len(window) == WINDOW_TICKS and rms > NOISE_N):
            self._implausible[name] = True
        if not self._implausible[name]:
            return None
        return (f"its normal force disagrees with the {self._expected[name]:.3g} N the controller expects (by "
                f"{r:+.3g} N now; mean {mean:+.3g} N, {rms:.3g} N RMS over {len(window)} ticks): a biased, noisy "
                "or dead sensor, or an unmodelled force")

    def _track_contacts(self, q: np.ndarray, measured: Mapping[str, np.ndarray], geometry) -> None:
        """Step 2 of the module docstring: the last configuration in contact, contact loss and the resume.  The
        force evidence is the finite reading as measured, trusted or not (a reading ignored as implausible
        still shows whether something touches); a missing or non-finite reading shows nothing."""
        for c in self.watch:
            gap = geometry[c.name][0]
            f_n = self._raw_normal(measured, c)
            if self._holding is not None:
                if self._holding[0] == c.name:
                    self._resume_run = self._resume_run + 1 if f_n is not None and f_n >= RESUME_N else 0
                    if self._resume_run >= RESUME_TICKS:
                        self._holding, self._resume_run = None, 0
                        self._loss_run[c.name] = 0
                        self._saturated_run = 0
                continue
            if f_n is not None and f_n >= LOSS_N and abs(gap) <= DEPTH_M:
                self._q_contact = q.copy()
            pressing = self._expected.get(c.name, 0.0) >= EXPECT_N
            lost = pressing and (f_n is None or f_n < LOSS_N) and abs(gap) > DEPTH_M
            self._loss_run[c.name] = self._loss_run[c.name] + 1 if lost else 0
            if self._loss_run[c.name] >= LOSS_TICKS:
                where = ("past the surface: it moved away or is gone" if gap < 0 else "off the surface: pushed away")
                self._holding = (c.name, f"the contact frame {abs(gap) * 1e3:.1f} mm {where}")
                self._q_hold = (self._q_contact if self._q_contact is not None else q).copy()
                self._resume_run = 0

    @staticmethod
    def _raw_normal(measured: Mapping[str, np.ndarray], contact) -> float | None:
        """The measured normal force (N) of ``contact`` if its reading is a finite 3-vector, else None."""
        try:
            f = np.asarray((measured or {}).get(contact.name), dtype=float)
        except (TypeError, ValueError):
            return None
        if f.shape != (3,) or not np.all(np.isfinite(f)):
            return None
        return float(f @ np.asarray(contact.normal, dtype=float))

    def _expect(self, result: ControlResult) -> None:
        """Remember the normal force (N) the controller expects on each watched contact (the last component of
        its force in the contact basis, whose last column is the outward normal)."""
        for c in self.watch:
            f = result.forces.get(c.name)
            value = float(np.asarray(f, dtype=float).reshape(-1)[-1]) if f is not None and np.size(f) else 0.0
            self._expected[c.name] = value if np.isfinite(value) else 0.0

    def _hold(self, q: np.ndarray, v: np.ndarray, measured: Mapping[str, np.ndarray]) -> ControlResult:
        """The CONTACT_LOST tick: gravity compensation, the joint-space hold of q_c and the probe (module doc)."""
        m, d = self.model, self._data
        name, why = self._holding
        c = next(c for c in self.watch if c.name == name)
        M = pin.crba(m, d, q)
        M = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(m, d, q)
        J = pin.computeFrameJacobian(m, d, q, self._frames[name], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        v_des = np.clip((HOLD_KP / HOLD_KD) * (self._q_hold - q), -HOLD_SPEED, HOLD_SPEED)
        tau = g + M @ (HOLD_KD * (v_des - v)) - J.T @ (PROBE_N * np.asarray(c.normal, float))
        tau = np.clip(tau, -self.torque_limits, self.torque_limits)
        f_n = self._raw_normal(measured, c)
        shown = "no usable reading" if f_n is None else f"a measured normal force of {f_n:.3g} N"
        message = (f"contact {name!r} lost ({why}; {shown} while the controller expected "
                   f"{self._expected.get(name, 0.0):.3g} N): holding the last configuration in contact with gravity "
                   f"compensation, probing with {PROBE_N:g} N; the controller resumes once {RESUME_N:g} N is measured")
        return ControlResult(tau=tau, qdd=np.full(self.nv, np.nan), status=MonitorStatus.CONTACT_LOST,
                             message=message, path=self.path)

    def _finish(self, result: ControlResult, notes: list[str]) -> ControlResult:
        """Step 3 (clip, saturation) and the tick's status (module docstring)."""
        limits = self.torque_limits
        tau = np.asarray(result.tau, dtype=float)
        clipped = np.clip(tau, -limits, limits)
        at_limit = np.abs(clipped) >= limits * (1.0 - 1e-9)
        self._saturated_run = self._saturated_run + 1 if np.any(at_limit) else 0
        status, message = result.status, result.message
        good = result.ok
        degraded = not good or self._saturated_run >= SATURATED_TICKS
        if self._degraded and not degraded:  # the episode is over: forget what wound up during it
            self.inner.recover()
            note = "the controller was reset after a degraded episode (its integrators wound up while it could not act)"
            message = "; ".join(x for x in (message, note) if x)
        self._degraded = degraded
        if good and self._saturated_run >= SATURATED_TICKS:
            joints = ", ".join(str(i) for i in np.flatnonzero(at_limit))
            text = (f"torques at their limits on joint{'s' if np.sum(at_limit) > 1 else ''} {joints} for "
                    f"{self._saturated_run} ticks (limits {np.round(limits[at_limit], 3).tolist()} N m): the tasks "
                    f"are missed")
            status, message = MonitorStatus.TORQUE_SATURATED, "; ".join(x for x in (text, message, *notes) if x)
        elif notes:
            if good and status == Status.OK:
                status = Status.NONFINITE_MEASUREMENT
            message = "; ".join(x for x in (message, *notes) if x)
        return ControlResult(tau=clipped, qdd=result.qdd, forces=result.forces, status=status, message=message,
                             iterations=result.iterations, timings=result.timings, path=result.path)
