"""Run any controller against MuJoCo in closed loop.

The controller runs at ``control_dt`` (default 1 ms, 1 kHz); between two ticks MuJoCo takes as many of
its own steps (``robot.mj_model.opt.timestep``) as fit, with the torque held (zero-order hold) and
clamped by the actuators' ``ctrlrange``.  Each tick reads q, v and the contact force of every contact
geom from MuJoCo and hands them to the controller.

Friction.  MuJoCo computes the normal contact forces (every surface is a ``condim=1`` geom).  Coulomb
friction is applied here, at every physics step, as an external force at the contact point:
F_t = −μ f_n v_t / sqrt(‖v_t‖² + v_ε²), with f_n MuJoCo's normal force, v_t the robot's sliding velocity
at the contact point and v_ε = ``SLIP_VELOCITY``.  Reason: with MuJoCo 4.0's own soft friction (condim 3,
pyramidal or elliptic cones) a tool driven along a surface hops off it: a 1 kg sphere pressed with 10 N and
velocity-servoed at 0.2 m/s on a μ = 0.5 plane has no contact 89 % of the time (std of f_n 29 N), and the
wall scenario with μ = 0.1 loses contact 69 % of the time under every controller, with or without a friction
model in the controller.  The regularised sign makes a sticking contact creep at about v_ε·F_t/(μ f_n).
This applies to ``friction="wbc"`` surfaces only: a ``friction="mujoco"`` surface (the legged robots' floor,
a condim-3 geom) has MuJoCo's own friction cone, and the loop adds nothing there (else friction would act
twice); its contact forces, friction included, are read from MuJoCo.

Floating base.  For a robot with ``floating_base`` the loop speaks pinocchio's coordinates on both sides:
``q0``/``v0``, what the controller receives and what the log holds are pinocchio's q (quaternion x, y, z, w)
and v (base linear velocity in the base frame), converted to and from MuJoCo's qpos/qvel by
:mod:`robots.floating_base`.  For a fixed base both conventions are the same and nothing is converted.

Pushes.  ``Push(start, duration, force)`` is an external force (WORLD, N) on a body (default the floating
base, else — a fixed-base arm — the body that carries the tool site) held constant over [start, start +
duration) of simulated time, through MuJoCo's ``xfrc_applied`` at the body's centre of mass: an impulse of
force x duration (N s).

Faults.  ``run(..., faults=FaultSchedule(...))`` (``wbc.simulation.faults``) injects faults into the run as
real changes to the simulated world: it runs on a copy of the robot's MuJoCo model, adds the schedule's
pushes to ``pushes``, and before each tick's reading sets every fault's effect for that tick's time (a
surface moved or removed, the actuators derated, a controller-side bound or solver cap changed).  Sensor
faults corrupt the readings on the controller's side instead (``wbc.hybrid.uncertainty.ForceSensorFaults``).
``on_tick`` is for observers (a viewer, a recorder): it runs after the step and must change nothing.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Mapping, Sequence

import mujoco
import numpy as np

from robots import floating_base
from robots.robot import Robot
from wbc.controller import Controller
from wbc.simulation.log import RunLog

if TYPE_CHECKING:  # the type only: wbc.simulation.faults imports this module
    from wbc.simulation.faults import FaultSchedule

SLIP_VELOCITY = 0.01  # m/s, regularisation of the friction force's direction


@dataclass(frozen=True)
class Push:
    """An external force ``force`` (3, WORLD, N) on MuJoCo body ``body`` (default: the robot's floating base,
    or the tool's body) over [start, start + duration) s: an impulse of force x duration (N s)."""

    start: float
    duration: float
    force: tuple[float, float, float]
    body: str | None = None

    def __post_init__(self) -> None:
        f = np.asarray(self.force, dtype=float)
        if f.shape != (3,) or not np.all(np.isfinite(f)):
            raise ValueError(f"push force must be 3 finite values (N), got {self.force}")
        if not (np.isfinite(self.start) and np.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"push needs a finite start and a duration > 0 (s), got {self.start}, {self.duration}")

    @property
    def impulse(self) -> np.ndarray:
        """force x duration (3, WORLD, N s)."""
        return np.asarray(self.force, dtype=float) * self.duration


class MujocoSimulation:
    """The MuJoCo side of the loop: state in, torques out, contact forces read off ``MjData``."""

    def __init__(self, robot: Robot, q0, v0=None, pushes: Sequence[Push] = ()):
        self.robot = robot
        self.model = robot.mj_model
        self.data = mujoco.MjData(self.model)
        self.floating_base = bool(robot.floating_base)
        self._geom_ids = {name: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, name)
                          for name in robot.contact_geoms}
        self._robot_geoms = set(self._geom_ids.values())
        self._friction = {}  # surface geom id -> mu
        for s in robot.surfaces:
            gid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, s.name)
            if s.mu > 0 and gid >= 0 and s.friction == "wbc":  # MuJoCo applies a "mujoco" surface's friction
                self._friction[gid] = s.mu
        self._tool_site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, robot.tool_frame)
        self._f6 = np.zeros(6)
        self._vel6 = np.zeros(6)
        self._zero3 = np.zeros(3)
        self._friction_force = {gid: np.zeros(3) for gid in self._robot_geoms}
        self.pushes = tuple(pushes)
        self._push_bodies = []
        for p in self.pushes:
            body = p.body or (self.model.body(self.model.jnt_bodyid[0]).name if self.floating_base
                              else self.model.body(int(self.model.site_bodyid[self._tool_site])).name)
            bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body)
            if bid < 0:
                raise ValueError(f"push on unknown body {body!r}")
            self._push_bodies.append(bid)
        self.reset(q0, v0)

    def reset(self, q0, v0=None) -> None:
        """Start at q0, v0 (pinocchio's convention for a floating base, see the module docstring)."""
        mujoco.mj_resetData(self.model, self.data)
        q0 = np.asarray(q0, dtype=float)
        v0 = np.zeros(self.model.nv) if v0 is None else np.asarray(v0, dtype=float)
        if self.floating_base:
            self.data.qpos[:] = floating_base.q_pin_to_mj(q0)
            self.data.qvel[:] = floating_base.v_pin_to_mj(q0, v0)
        else:
            self.data.qpos[:] = q0
            self.data.qvel[:] = v0
        mujoco.mj_forward(self.model, self.data)
        for f in self._friction_force.values():
            f[:] = 0.0

    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def q(self) -> np.ndarray:
        """The configuration (pinocchio's q for a floating base; MuJoCo's qpos, the same, otherwise)."""
        if self.floating_base:
            return floating_base.q_mj_to_pin(self.data.qpos)
        return self.data.qpos.copy()

    @property
    def v(self) -> np.ndarray:
        """The velocity (pinocchio's v for a floating base; MuJoCo's qvel, the same, otherwise)."""
        if self.floating_base:
            return floating_base.v_mj_to_pin(self.data.qpos, self.data.qvel)
        return self.data.qvel.copy()

    @property
    def tool_position(self) -> np.ndarray:
        return self.data.site_xpos[self._tool_site].copy()

    def contact_force(self, geom: str) -> np.ndarray:
        """Total force (WORLD, N) that the environment applies on robot geom ``geom``: MuJoCo's normal
        forces plus the Coulomb friction applied at the last physics step."""
        gid = self._geom_ids[geom]
        total = self._friction_force[gid].copy()
        d = self.data
        for i in range(d.ncon):
            con = d.contact[i]
            if con.geom1 != gid and con.geom2 != gid:
                continue
            mujoco.mj_contactForce(self.model, d, i, self._f6)
            frame = con.frame.reshape(3, 3)  # rows: normal (from geom1 to geom2), tangent 1, tangent 2
            f_world = frame.T @ self._f6[:3]  # force of geom1 on geom2
            total += f_world if con.geom2 == gid else -f_world
        return total

    def _apply_friction(self) -> None:
        """Set ``qfrc_applied`` to the Coulomb friction of every robot-surface contact (see module doc)."""
        d, m = self.data, self.model
        d.qfrc_applied[:] = 0.0
        for f in self._friction_force.values():
            f[:] = 0.0
        for i in range(d.ncon):
            con = d.contact[i]
            g1, g2 = con.geom1, con.geom2
            if g1 in self._friction and g2 in self._robot_geoms:
                surface, robot_geom = g1, g2
            elif g2 in self._friction and g1 in self._robot_geoms:
                surface, robot_geom = g2, g1
            else:
                continue
            mujoco.mj_contactForce(m, d, i, self._f6)
            f_n = self._f6[0]
            if f_n <= 0.0:
                continue
            body = m.geom_bodyid[robot_geom]
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_GEOM, robot_geom, self._vel6, 0)
            # velocity of the contact point: geom origin's linear velocity + ω × (p − geom origin)
            v = self._vel6[3:] + np.cross(self._vel6[:3], con.pos - d.geom_xpos[robot_geom])
            n = con.frame[:3]
            v_t = v - n * (n @ v)
            force = -self._friction[surface] * f_n * v_t / np.sqrt(v_t @ v_t + SLIP_VELOCITY ** 2)
            mujoco.mj_applyFT(m, d, force, self._zero3, con.pos, body, d.qfrc_applied)
            self._friction_force[robot_geom] += force

    def _apply_pushes(self) -> None:
        """Set ``xfrc_applied`` of every pushed body to the pushes active at the current time."""
        d = self.data
        t = d.time
        for bid in self._push_bodies:
            d.xfrc_applied[bid] = 0.0
        for p, bid in zip(self.pushes, self._push_bodies):
            if p.start <= t < p.start + p.duration:
                d.xfrc_applied[bid, :3] += p.force

    def step(self, tau: np.ndarray, duration: float) -> None:
        """Apply ``tau`` (N m, clamped by the actuators) for ``duration`` seconds of simulated time."""
        self.data.ctrl[:] = tau
        n = max(1, int(round(duration / self.model.opt.timestep)))
        for _ in range(n):
            if self._friction:
                self._apply_friction()
            if self.pushes:
                self._apply_pushes()
            mujoco.mj_step(self.model, self.data)


def run(controller: Controller, robot: Robot, duration: float, q0, v0=None, control_dt: float = 1e-3,
        contacts: Mapping[str, str] | None = None, references: Mapping[str, Callable[[float], np.ndarray]] | None = None,
        force_feedback: bool = True, on_tick: Callable[[int, MujocoSimulation, RunLog], None] | None = None,
        simulation: MujocoSimulation | None = None, pushes: Sequence[Push] = (),
        faults: "FaultSchedule | None" = None) -> RunLog:
    """Close the loop for ``duration`` seconds and return the log.

    Args:
        controller: any ``wbc.Controller``.
        robot: the simulated robot (may differ from the controller's model, for robustness studies).
        q0, v0: initial state (pinocchio's convention for a floating base: see the module docstring).
        control_dt: control period (s).
        contacts: maps a controller contact name to the robot's contact geom whose MuJoCo force is measured
            (default: the robot's first contact geom for every contact of the controller).
        references: signals to log each tick (name -> callable of t).
        force_feedback: hand the measured forces to the controller (False: no force sensor).
        on_tick: called after each tick with (tick index, simulation, log), e.g. by a viewer; an observer, it
            must not change the simulation (faults go through ``faults``).
        simulation: an existing ``MujocoSimulation`` to continue (q0/v0, pushes and the faults' pushes are
            then ignored, and the faults change that simulation's own model).
        pushes: external pushes (``Push``) applied during the run.
        faults: a ``wbc.simulation.faults.FaultSchedule``: bound to the simulation before the first tick and
            applied before each tick's reading (see the module docstring); the run uses a copy of
            ``robot.mj_model``, so the faults do not outlive it.

    The log's q and v are in the controller's (pinocchio's) coordinates.
    """
    if faults is not None and simulation is None:
        robot = dataclasses.replace(robot, mj_model=copy.deepcopy(robot.mj_model))
        pushes = tuple(pushes) + tuple(faults.pushes)
    sim = simulation or MujocoSimulation(robot, q0, v0, pushes)
    if faults is not None:
        faults.bind(sim)
    if contacts is None:
        names = [c.name for c in getattr(controller, "contacts", [])]
        contacts = {n: robot.contact_geoms[0] for n in names}
    n_ticks = int(round(duration / control_dt))
    log = RunLog.allocate(controller.name, n_ticks, robot.mj_model.nq, robot.mj_model.nv, robot.mj_model.nu)
    for name in contacts:
        log.measured[name] = np.zeros((n_ticks, 3))
    refs = dict(references or {})
    for name, fn in refs.items():
        log.references[name] = np.zeros((n_ticks, np.atleast_1d(fn(0.0)).size))
    try:
        _loop(controller, sim, log, n_ticks, control_dt, contacts, refs, force_feedback, on_tick, faults)
    finally:
        if faults is not None:
            faults.restore(sim)  # what the faults changed in the live controller does not outlive the run
    return log


def _loop(controller: Controller, sim: MujocoSimulation, log: RunLog, n_ticks: int, control_dt: float,
          contacts: Mapping[str, str], refs: Mapping[str, Callable[[float], np.ndarray]], force_feedback: bool,
          on_tick, faults) -> None:
    """The ticks of ``run``: read, compute, log, step."""
    for k in range(n_ticks):
        if faults is not None:
            faults.apply(sim)
        t = sim.time
        q, v = sim.q, sim.v
        measured = {name: sim.contact_force(geom) for name, geom in contacts.items()}
        result = controller.compute(q, v, t, measured if force_feedback else None)
        log.t[k], log.q[k], log.v[k], log.tool[k] = t, q, v, sim.tool_position
        log.tau[k] = result.tau
        log.status[k] = result.status.value
        log.iterations[k] = result.iterations
        log.solve_time[k] = result.timings.get("solve", 0.0)
        log.total_time[k] = result.timings.get("total", 0.0)
        for name, f in measured.items():
            log.measured[name][k] = f
        for name, f in result.forces.items():
            if name not in log.commanded:
                log.commanded[name] = np.full((n_ticks, np.size(f)), np.nan)
            log.commanded[name][k] = f
        for name, fn in refs.items():
            log.references[name][k] = np.atleast_1d(fn(t))
        sim.step(result.tau, control_dt)
        log.tau_applied[k] = sim.data.actuator_force
        if on_tick is not None:
            on_tick(k, sim, log)
