"""Making and breaking contact: a controller that hands over between a free-space controller and an
in-contact controller, on a schedule or on detection.

``ContactSwitch`` runs ``free`` until the contact is made and ``contact`` while it lasts:
  - on a schedule: contact from ``touch_time`` until ``lift_time`` (s);
  - on detection: contact from the first tick at or after ``touch_time - detect_window`` at which the
    measured normal force exceeds ``threshold`` (N), and free again at the first tick after ``lift_time``
    at which it falls below it.  Without a measurement, detection falls back to the schedule.
``phase_log`` records each switch as (time, 'contact' | 'free', reason) and ``contact_since`` the time of
the last switch into contact (a force reference can ramp from it).  Only the active controller runs; it
is reset (integrators, warm start) when it takes over.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from wbc.controller import ControlResult, Controller


class ContactSwitch(Controller):
    """See the module docstring.  ``normal`` is the contact's outward normal (WORLD) for detection."""

    def __init__(self, free: Controller, contact: Controller, touch_time: float, lift_time: float,
                 mode: str = "schedule", normal=(0.0, 0.0, 1.0), threshold: float = 1.0, contact_name: str = "tool",
                 detect_window: float = 0.5, name: str | None = None):
        if mode not in ("schedule", "detection"):
            raise ValueError(f"switch mode must be 'schedule' or 'detection', got {mode!r}")
        if not (np.isfinite(touch_time) and np.isfinite(lift_time) and 0 <= touch_time < lift_time):
            raise ValueError(f"need 0 <= touch_time < lift_time, got {touch_time}, {lift_time}")
        if not (np.isfinite(threshold) and threshold > 0):
            raise ValueError(f"detection threshold must be > 0 (N), got {threshold}")
        super().__init__(contact.model, contact.torque_limits)
        self.free, self.contact = free, contact
        self.name = name or contact.name
        self.mode = mode
        self.touch_time, self.lift_time = float(touch_time), float(lift_time)
        self.normal = np.asarray(normal, dtype=float)
        self.threshold = float(threshold)
        self.contact_name = contact_name
        self.detect_window = float(detect_window)
        self.in_contact = False
        self.contact_since = float("inf")
        self.phase_log: list[tuple[float, str, str]] = []

    @property
    def contacts(self):
        return getattr(self.contact, "contacts", [])

    def recover(self) -> None:
        """Both controllers recover (``Controller.recover``); the contact mode and its log stay."""
        self.free.recover()
        self.contact.recover()

    def reset(self) -> None:
        self.free.reset()
        self.contact.reset()
        self.in_contact = False
        self.contact_since = float("inf")
        self.phase_log = []

    def _switch(self, t: float, measured: Mapping[str, np.ndarray]) -> None:
        f = measured.get(self.contact_name)
        fn = None if f is None else float(np.asarray(f) @ self.normal)
        detect = self.mode == "detection" and fn is not None and np.isfinite(fn)
        if not self.in_contact:
            if detect and t >= self.touch_time - self.detect_window and t < self.lift_time and fn > self.threshold:
                self.in_contact = True
                self.phase_log.append((t, "contact", f"detected {fn:.2f} N"))
            elif not detect and self.touch_time <= t < self.lift_time:
                self.in_contact = True
                self.phase_log.append((t, "contact", "scheduled"))
        elif t >= self.lift_time:
            if not detect:
                self.in_contact = False
                self.phase_log.append((t, "free", "scheduled"))
            elif fn < self.threshold:
                self.in_contact = False
                self.phase_log.append((t, "free", f"detected {fn:.2f} N"))

    def _compute(self, q, v, t, measured) -> ControlResult:
        was = self.in_contact
        clean, _, _ = self.clean_measurements(measured)  # a malformed reading cannot trigger a switch
        self._switch(t, clean)
        if self.in_contact != was:
            (self.contact if self.in_contact else self.free).reset()
            if self.in_contact:
                self.contact_since = t
        return (self.contact if self.in_contact else self.free).compute(q, v, t, measured)
