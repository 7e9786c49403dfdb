"""A force sensor that reports late: the controller gets, at each tick, the reading of ``ticks`` ticks ago.

The review's section 2.1 cites Yabuta 1992 (docs/REFERENCES.md [27]) for stability conditions of hybrid
control "in the presence of friction, phase lag and discrete control"; ``scenarios/sampling.py`` measures the
stability of every controller against the control period, this delay and the surface stiffness.

Model (a transport delay on a sampled signal).  A synchronous digital loop samples the force sensor with the
state, once per control tick of period T.  A reading measured at tick i that reaches the controller δ
seconds later is first used at the first tick at or after i T + δ, i.e. at tick i + k with

    k = ceil(δ / T)                                                           (``delay_ticks``)

so the controller's measurement at tick j is the reading of tick j − k (a delay of k T ≥ δ: a delay is never
rounded down to none).  Before k readings exist, the line holds the first one (the reading at the initial
state), as a delay line whose history starts at the initial value.  Only the force readings are delayed; q
and v reach the controller at once.  A tick without measurements (no force sensor in the loop) hands on
none and leaves the line as it is.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Mapping

import numpy as np

from wbc.controller import ControlResult, Controller, ControllerWrapper

Readings = Mapping[str, np.ndarray] | None


def delay_ticks(delay_s: float, control_dt: float) -> int:
    """k = ceil(δ / T): the whole control ticks a reading δ seconds late waits (see the module docstring).
    ``delay_s`` >= 0 (s), ``control_dt`` > 0 (s); a δ within 1e-9 T of a whole number of ticks counts as it."""
    if not (math.isfinite(delay_s) and delay_s >= 0):
        raise ValueError(f"force-measurement delay must be finite and >= 0 (s), got {delay_s}")
    if not (math.isfinite(control_dt) and control_dt > 0):
        raise ValueError(f"control period must be finite and > 0 (s), got {control_dt}")
    return max(0, math.ceil(delay_s / control_dt - 1e-9))


def _copy(reading):
    """A copy of one reading (a float array), or the reading itself if it is not numeric (the wrapped
    controller reports such a reading as it would undelayed)."""
    try:
        return np.array(reading, dtype=float, copy=True)
    except (TypeError, ValueError):
        return reading


class MeasurementDelay(ControllerWrapper):
    """``controller`` behind a force sensor ``ticks`` control ticks late (see the module docstring).

    Args:
        controller: any ``wbc.Controller``.
        ticks: k >= 0, the delay in control ticks (``delay_ticks(δ, T)`` from seconds).

    Everything else (name, model, contacts, task, the never-raise contract) is the wrapped controller's;
    ``reset`` empties the line.
    """

    def __init__(self, controller: Controller, ticks: int):
        if int(ticks) != ticks or ticks < 0:
            raise ValueError(f"measurement delay must be a whole number of ticks >= 0, got {ticks}")
        super().__init__(controller)
        self.ticks = int(ticks)
        self._line: deque = deque(maxlen=self.ticks + 1)

    def delayed(self, measured: Readings) -> Readings:
        """Push this tick's readings and return those of ``ticks`` ticks ago (the first ones until the line is
        full); None (no sensor) passes as None.  The readings are copied: the loop may reuse its arrays."""
        if measured is None:
            return None
        self._line.append({k: _copy(f) for k, f in measured.items()})
        return self._line[0]

    def compute(self, q, v, t: float = 0.0, measured_forces: Readings = None) -> ControlResult:
        try:
            readings = self.delayed(measured_forces)
        except Exception:  # malformed readings (not a mapping): handed on as they are, the controller reports them
            readings = measured_forces
        return self.inner.compute(q, v, t, readings)

    def reset(self) -> None:
        self.inner.reset()
        self._line.clear()
