"""Faults injected into a closed-loop run: a schedule of real changes to the simulated world (and to the few
controller-side quantities a fault changes), applied between control ticks by ``wbc.simulation.run``.

``run(..., faults=FaultSchedule([...]))`` copies the simulated robot's MuJoCo model (the schedule's changes
stay in that run), adds the schedule's pushes to the run's, binds every event to the simulation, and before
each tick's reading calls ``FaultSchedule.apply(sim)``, which sets every event's effect for the simulated
time of that tick (an event is active over [start, end) s; outside it the nominal value is restored).  The
sensor faults are not here: they corrupt the readings, between MuJoCo and the controller
(``wbc.hybrid.uncertainty.ForceSensorFaults``).

World events (MuJoCo's model):
  ``SurfaceShift``   the surface geom moves ``distance_m`` metres away along −n (its outward normal), through
                     ``model.geom_pos``, in a step or over ``ramp_s`` seconds, and back at ``end`` (the same
                     way): "the surface moves away mid-run", or, slowly, a wall the tool follows to the edge of
                     the arm's reach ("the arm stretched against the wall");
  ``SurfaceRemoval`` the surface geom stops colliding (``geom_contype = geom_conaffinity = 0``) and is drawn
                     faint: "the surface vanishes";
  ``TorqueDerating`` the actuators' ``ctrlrange`` is scaled by ``factor`` (a drive derated, e.g. below what
                     gravity needs); the controllers that must know are told through ``on_torque_limits``
                     callbacks (the drive reports its new limit);
  ``Push``           (``wbc.simulation.mujoco_loop.Push``) an external force through ``xfrc_applied`` on a body —
                     the floating base, or for a fixed-base arm the tool's body by default — given in the
                     schedule's ``pushes`` and applied at every physics step of its window.
Controller-side events (real parameters of the running controller, changed between ticks):
  ``ForceDemand``    the normal-force lower bound ``f_min`` (N) of some contacts raised: a task that demands a
                     normal force the torques cannot give (an infeasible set: the QP relaxes the contact's force
                     bounds and says so);
  ``IterationLimit`` the QP solver's iteration cap cut to ``max_iter`` (a computing budget cut): every solve
                     stops at its limit and the QP's fallback chain answers (``wbc.qp_controller``).  It needs an
                     ``AdjustableProxsuiteSolver``: the compiled tick copies its solver settings when it is built,
                     so a cap that changes at run time needs the Python path, which this solver class selects.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import mujoco
import numpy as np

from wbc.simulation.mujoco_loop import MujocoSimulation, Push
from wbc.solvers import ProxsuiteSolver

FAINT_ALPHA = 0.15  # how a removed surface is drawn (alpha of its rgba)


def _window(start: float, end: float) -> None:
    if not (math.isfinite(start) and start >= 0 and end > start):
        raise ValueError(f"a fault needs 0 <= start < end (s; end may be inf), got {start}, {end}")


@dataclass
class FaultEvent:
    """One fault over [start, end) s of simulated time.  Subclasses set ``name`` and implement ``bind`` (resolve
    names, remember the nominal values) and ``apply`` (set the effect for time t, or restore the nominal)."""

    start: float
    end: float

    name = "fault"

    def __post_init__(self) -> None:
        _window(self.start, self.end)

    def active(self, t: float) -> bool:
        return self.start <= t < self.end

    def bind(self, sim: MujocoSimulation) -> None:
        """Called once, before the first tick."""

    def apply(self, sim: MujocoSimulation, t: float) -> None:
        """Set this event's effect for simulated time ``t`` (s)."""

    def restore(self, sim: MujocoSimulation) -> None:
        """Put the nominal values back (a time before every window: ``apply`` restores them)."""
        self.apply(sim, -math.inf)


def _surface_geom(sim: MujocoSimulation, surface: str) -> int:
    gid = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_GEOM, surface)
    if gid < 0:
        names = [s.name for s in sim.robot.surfaces]
        raise ValueError(f"unknown surface geom {surface!r}; the robot's surfaces: {names}")
    return gid


@dataclass
class SurfaceShift(FaultEvent):
    """Surface ``surface`` moves ``distance_m`` m along −n (away from the robot; negative: towards it) at
    ``start`` and back at ``end``, each in a step (``ramp_s`` = 0) or linearly over ``ramp_s`` s."""

    surface: str = "wall"
    distance_m: float = 0.03
    ramp_s: float = 0.0

    name = "surface_shift"

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (math.isfinite(self.distance_m) and math.isfinite(self.ramp_s) and self.ramp_s >= 0):
            raise ValueError(f"surface shift needs a finite distance (m) and a ramp >= 0 (s), got "
                             f"{self.distance_m}, {self.ramp_s}")

    def bind(self, sim: MujocoSimulation) -> None:
        self._gid = _surface_geom(sim, self.surface)
        self._pos0 = sim.model.geom_pos[self._gid].copy()
        self._normal = np.asarray(sim.robot.surface(self.surface).normal, dtype=float)

    def offset(self, t: float) -> float:
        """How far (m) the surface is from its nominal place at time t."""
        if self.ramp_s == 0.0:
            return self.distance_m if self.active(t) else 0.0
        out = min(max((t - self.start) / self.ramp_s, 0.0), 1.0)
        back = min(max((t - self.end) / self.ramp_s, 0.0), 1.0) if math.isfinite(self.end) else 0.0
        return self.distance_m * (out - back)

    def apply(self, sim: MujocoSimulation, t: float) -> None:
        sim.model.geom_pos[self._gid] = self._pos0 - self.offset(t) * self._normal


@dataclass
class SurfaceRemoval(FaultEvent):
    """Surface ``surface`` stops colliding over the window (drawn faint), and collides again after it."""

    surface: str = "wall"

    name = "surface_removal"

    def bind(self, sim: MujocoSimulation) -> None:
        self._gid = _surface_geom(sim, self.surface)
        m = sim.model
        self._nominal = (int(m.geom_contype[self._gid]), int(m.geom_conaffinity[self._gid]),
                         float(m.geom_rgba[self._gid, 3]))

    def apply(self, sim: MujocoSimulation, t: float) -> None:
        m, g = sim.model, self._gid
        contype, conaffinity, alpha = self._nominal
        if self.active(t):
            m.geom_contype[g] = m.geom_conaffinity[g] = 0
            m.geom_rgba[g, 3] = FAINT_ALPHA
        else:
            m.geom_contype[g], m.geom_conaffinity[g], m.geom_rgba[g, 3] = contype, conaffinity, alpha


@dataclass
class TorqueDerating(FaultEvent):
    """Every actuator's ``ctrlrange`` scaled by ``factor`` (0 < factor <= 1) over the window.  ``limits(t,
    nominal)`` gives the limits at t; the schedule tells its ``on_torque_limits`` callbacks when they change."""

    factor: float = 0.1

    name = "torque_derating"

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (math.isfinite(self.factor) and 0 < self.factor <= 1):
            raise ValueError(f"torque derating factor must be in (0, 1], got {self.factor}")

    def bind(self, sim: MujocoSimulation) -> None:
        self._range0 = sim.model.actuator_ctrlrange.copy()

    def scale(self, t: float) -> float:
        return self.factor if self.active(t) else 1.0

    def apply(self, sim: MujocoSimulation, t: float) -> None:
        sim.model.actuator_ctrlrange[:] = self._range0 * self.scale(t)


@dataclass
class ForceDemand(FaultEvent):
    """The normal-force lower bound ``f_min`` (N) of ``contacts`` (objects with an ``f_min`` attribute, e.g.
    ``tasks.PointContact``: the controller's own) raised to ``f_min`` over the window, restored after it."""

    f_min: float = 300.0
    contacts: Sequence = ()

    name = "force_demand"

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (math.isfinite(self.f_min) and self.f_min >= 0):
            raise ValueError(f"f_min must be finite and >= 0 (N), got {self.f_min}")
        if not self.contacts:
            raise ValueError("a force demand needs the contacts whose f_min it raises")

    def bind(self, sim: MujocoSimulation) -> None:
        self._nominal = [float(c.f_min) for c in self.contacts]

    def apply(self, sim: MujocoSimulation, t: float) -> None:
        on = self.active(t)
        for c, f0 in zip(self.contacts, self._nominal):
            c.f_min = max(self.f_min, f0) if on else f0


class AdjustableProxsuiteSolver(ProxsuiteSolver):
    """``ProxsuiteSolver`` whose iteration cap may change while a controller runs (``set_max_iter``).  Being a
    subclass, a ``QPController`` built on it runs the Python path (the compiled tick copies its solver's
    settings once, at build time; see ``wbc.native``); the solves are proxsuite's, with the same settings."""

    def set_max_iter(self, max_iter: int) -> None:
        """Cap the outer iterations at ``max_iter`` from the next solve on (the workspace is rebuilt)."""
        max_iter = int(max_iter)
        if max_iter < 1:
            raise ValueError(f"max_iter must be >= 1, got {max_iter}")
        if max_iter != self.max_iter:
            self.max_iter = max_iter
            self.reset()  # the next solve builds its QP object with the new cap (from a cold start)


@dataclass
class IterationLimit(FaultEvent):
    """The QP solver ``solver`` capped at ``max_iter`` outer iterations over the window, its nominal cap after."""

    max_iter: int = 1
    solver: AdjustableProxsuiteSolver | None = None

    name = "iteration_limit"

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.solver, AdjustableProxsuiteSolver):
            raise ValueError("an iteration limit needs the controller's AdjustableProxsuiteSolver (the compiled "
                             "tick's solver settings cannot change at run time)")
        if int(self.max_iter) < 1:
            raise ValueError(f"max_iter must be >= 1, got {self.max_iter}")

    def bind(self, sim: MujocoSimulation) -> None:
        self._nominal = int(self.solver.max_iter)

    def apply(self, sim: MujocoSimulation, t: float) -> None:
        self.solver.set_max_iter(self.max_iter if self.active(t) else self._nominal)


@dataclass
class FaultSchedule:
    """The faults of one run: ``events`` (``FaultEvent``; at most one ``TorqueDerating``) and ``pushes``
    (``Push``), and the callbacks told the actuator limits (N m, one per actuator: the upper ends of the
    symmetric ``ctrlrange``) whenever a ``TorqueDerating`` changes them."""

    events: Sequence[FaultEvent] = ()
    pushes: Sequence[Push] = ()
    on_torque_limits: list[Callable[[np.ndarray], None]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.events, self.pushes = tuple(self.events), tuple(self.pushes)
        if sum(isinstance(e, TorqueDerating) for e in self.events) > 1:
            raise ValueError("a schedule holds at most one TorqueDerating (give one factor per window)")
        self._limits0: np.ndarray | None = None
        self._scale = 1.0

    @property
    def window(self) -> tuple[float, float]:
        """(first start, last end) over the events and pushes (s); (inf, -inf) for an empty schedule."""
        spans = [(e.start, e.end) for e in self.events] + [(p.start, p.start + p.duration) for p in self.pushes]
        if not spans:
            return math.inf, -math.inf
        return min(s for s, _ in spans), max(e for _, e in spans)

    def active(self, t: float) -> list[str]:
        """The names of the faults active at time t (s)."""
        names = [e.name for e in self.events if e.active(t)]
        return names + ["push" for p in self.pushes if p.start <= t < p.start + p.duration]

    def bind(self, sim: MujocoSimulation) -> None:
        """Resolve every event on ``sim`` (called by ``run`` before the first tick)."""
        for e in self.events:
            e.bind(sim)
        self._limits0 = sim.model.actuator_ctrlrange[:, 1].copy()
        self._scale = 1.0

    def restore(self, sim: MujocoSimulation) -> None:
        """Undo every event (called by ``run`` when the loop ends, however it ends): the MuJoCo model is the run's
        copy, but a force bound, a solver cap and the torque limits told to ``on_torque_limits`` belong to the
        live controller, which outlives the run."""
        for e in self.events:
            e.restore(sim)
        if self._scale != 1.0 and self._limits0 is not None:
            self._scale = 1.0
            for callback in self.on_torque_limits:
                callback(self._limits0.copy())

    def apply(self, sim: MujocoSimulation) -> None:
        """Set every event's effect for the simulation's current time (called by ``run`` before each tick)."""
        t = sim.time
        scale = 1.0
        for e in self.events:
            e.apply(sim, t)
            if isinstance(e, TorqueDerating):
                scale = e.scale(t)
        if scale != self._scale:
            self._scale = scale
            limits = self._limits0 * scale
            for callback in self.on_torque_limits:
                callback(limits.copy())
