"""The fault campaign: every scenario, every fault, every controller that can run it, in closed loop.

Each run starts nominal and meets one fault early (from ``FAULT_START`` s of the scenario for
``FAULT_DURATION`` s), then runs on so that recovery can be seen.  Faults are real changes to the simulated
world (``wbc.simulation.faults``: a surface moved or removed, the drives derated, a push through MuJoCo's
``xfrc_applied``, a force bound or the solver's iteration cap changed) or to the force sensor's readings
(``wbc.hybrid.uncertainty.ForceSensorFaults``).  Every controller runs behind the same ``wbc.monitor.
FaultMonitor`` (which watches the tool contact on the arms) with its force sensor in the loop (the PI force
feedback of ``wbc.hybrid.scenario``), and behind a counter of exceptions escaping ``compute`` (counted, never
fatal: a run that raises anyway is reported with its error).

Faults (arms: wall, wipe, make_break; legged: quadruped, humanoid — a push and a sensor dropout):
  surface_vanish     the surface stops colliding for the window
  surface_retreat    the surface jumps 3 cm away, and back at the end
  sensor_dropout     the force readings are NaN (no reading)
  sensor_stuck       the readings freeze at their value at the start of the window
  sensor_zero        the readings are zero (a dead sensor)
  sensor_saturation  the readings clip at half the task's force (the sensor's output stage fails; its rated
                     range, which the monitor knows, is SENSOR_RANGE_N)
  sensor_noise       5 N of white noise on each component
  sensor_bias        5 N of bias along the surface normal
  push               an impulse on the tool's body pulling it off the surface (50 N for 0.1 s), on a floating
                     base a lateral push on the base
  torque_derating    every drive derated to 10 % of its limit (below what gravity needs), in MuJoCo and in the
                     controller's limits
  force_demand       the drives derated to 10 % and the contact made to press at least 6 x the task's force:
                     a normal force the torques cannot give (an infeasible set)
  iteration_limit    the QP's solver capped at one iteration (a computing budget cut; QP only)
  singular           the wall of ``scenarios/singularity.py`` recedes slowly to the edge of the arm's reach (the
                     arm stretched against it) and comes back (wall only)

Outcome of a run, from its log (t1: the end of the fault; the bounds: ``F_TOL`` N and ``M_TOL`` m above the same
controller's largest error after t1 in the fault-free run of the same scenario):
  recovered   from some tick t_r ≥ t1 to the end (at least ``MIN_TAIL`` s), every status is a good one (ok,
              nonfinite_measurement, near_singularity) and the normal-force error and the motion error (legged:
              the CoM error) stay within their bounds; ``recovery_s`` = t_r − t1;
  diverged    the log shows a blow-up: a non-finite torque or state, a floating base that fell (below 0.6 x
              its start height or tilted past 45°), a joint faster than ``V_BLOW`` rad/s, or a contact force above
              ``F_BLOW`` N (a legged robot: or ``F_BLOW_WEIGHTS`` times its weight, if more);
  held_safe   neither, and the controller said so: some tick from the start of the fault on had a status that is
              not a good one, and every torque it commanded was finite and within the limits;
  unrecovered neither, and it never said anything (every status good): a silent failure.

    python scenarios/faults.py                                  # the QP, every fault, every scenario
    python scenarios/faults.py --controller all --fault all --json faults.json
    python scenarios/faults.py --scenario wall --fault surface_vanish,push --controller qp,khatib
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable

import matplotlib
import numpy as np
import pinocchio as pin

from robots import floating_base
from robots.robot import Robot
from scenarios import load as load_scenario
from scenarios import humanoid, make_break, quadruped, singularity
from scenarios.cli.flags import (PLOT_SUFFIXES, add_controller_flags, add_output_flags, add_solver_flag, duration,
                                 name_list, output_file, parse, script_parser, selected_controllers)
from scenarios.cli.output import format_table, per_controller_path, progress, write_json
from wbc.controller import GOOD_STATUSES, ControlResult, Controller, ControllerWrapper, Status
from wbc.hybrid import CONTROLLER_NAMES, TOOL_CONTACT, make_controller
from wbc.hybrid.scenario import ContactScenario, Variant
from wbc.hybrid.uncertainty import ForceSensorFaults, SensorFault
from wbc.legged.scenario import FALL_HEIGHT, FALL_TILT_DEG, LeggedScenario
from wbc.monitor import FaultMonitor
from wbc.simulation.faults import (AdjustableProxsuiteSolver, FaultEvent, FaultSchedule, ForceDemand, IterationLimit,
                                   SurfaceRemoval, SurfaceShift, TorqueDerating)
from wbc.simulation.log import RunLog
from wbc.simulation.mujoco_loop import Push, run
from wbc.switching import ContactSwitch

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (after the backend is chosen)

ARM_SCENARIOS = ("wall", "wipe", "make_break")
LEGGED_SCENARIOS = ("quadruped", "humanoid")
SCENARIOS = ARM_SCENARIOS + LEGGED_SCENARIOS
ARM_FAULTS = ("surface_vanish", "surface_retreat", "sensor_dropout", "sensor_stuck", "sensor_zero", "sensor_saturation",
              "sensor_noise", "sensor_bias", "push", "torque_derating", "force_demand", "iteration_limit", "singular")
LEGGED_FAULTS = ("push", "sensor_dropout")
OUTCOMES = ("recovered", "held_safe", "diverged", "unrecovered")

FAULT_DURATION = 0.3  # s
#: per scenario: (start of the fault (s), default run length (s), the task's force in the fault window (N))
TIMING = {"wall": (0.8, 2.0, 5.0), "wipe": (0.8, 2.0, 15.0), "make_break": (1.6, 2.8, 10.0),
          "quadruped": (1.0, 2.5, 0.0), "humanoid": (1.0, 2.5, 0.0)}
SINGULAR_START_D = 0.02  # m: the stretched wall's tool reference at z = 0 this far inside the reach ...
SINGULAR_FAULT_D = 0.0003  # m: ... and, up the wall, the wrist this far short of links 1-2 stretched
SINGULAR_RAMP, SINGULAR_HOLD = 0.25, 0.2  # s: up over the first, held, back down over the first
SURFACE_RETREAT_M = 0.03  # m
NOISE_N, BIAS_N = 5.0, 5.0  # N
SENSOR_RANGE_N = 200.0  # N per component: the arms' force sensor's rated range (the monitor knows it)
ARM_PUSH_N, PUSH_DURATION = 50.0, 0.1  # N, s: on the tool's body, along the surface's outward normal
LEGGED_PUSH_N = {"quadruped": 25.0, "humanoid": 200.0}  # N for PUSH_DURATION s, +y on the base
DERATING = 0.1  # of every torque limit
DEMAND_FACTOR = 6.0  # x the task's force: the minimum normal force of force_demand
F_TOL, M_TOL = 1.0, 0.002  # N, m: above the fault-free run's errors
COM_TOL = 0.005  # m
MIN_TAIL = 0.2  # s of good ticks at the end of a recovered run
V_BLOW, F_BLOW, F_BLOW_WEIGHTS = 50.0, 500.0, 5.0  # rad/s; N, or that many times a floating base's weight
COLUMNS = ("outcome", "recovery_s", "detected_s", "peak_force_N", "peak_torque_Nm", "exceptions", "statuses")

#: why a fault does not apply to a controller or a scenario (None: it does)
NOT_APPLICABLE: dict[str, Callable[[str, str], str | None]] = {
    "iteration_limit": lambda scenario, name: None if name == "qp" else
    "a closed-form law solves no QP: it has no iteration limit",
    "force_demand": lambda scenario, name: None if name == "qp" else
    "a closed-form law has no contact force bounds to raise (it computes the contact force in closed form)",
    "singular": lambda scenario, name: None if scenario == "wall" else
    "the stretched arm of scenarios/singularity.py is the planar 3R against the wall",
}


class CampaignGuard(ControllerWrapper):
    """The outermost layer of a campaign run: ``controller``'s ``compute`` guarded once more — an exception that
    escapes it is counted (``exceptions``, ``first_exception``) and the tick gets the safe torque
    (``Status.INTERNAL_ERROR``), so that the campaign goes on (``wbc.Controller.compute`` never raises: the
    count should stay 0) — and, per status other than ok seen from ``since`` s on, the message of its first
    tick (``messages``: a ``RunLog`` keeps the statuses, not the messages)."""

    def __init__(self, controller: Controller, since: float):
        super().__init__(controller)
        self.since = float(since)
        self.exceptions, self.first_exception = 0, ""
        self.messages: dict[str, str] = {}

    @property
    def contacts(self):
        return getattr(self.inner, "contacts", [])

    def compute(self, q, v, t: float = 0.0, measured_forces=None) -> ControlResult:
        try:
            result = self.inner.compute(q, v, t, measured_forces)
        except Exception as exc:  # noqa: BLE001 - counted, the campaign goes on
            self.exceptions += 1
            self.first_exception = self.first_exception or f"{type(exc).__name__}: {exc}"
            q = np.asarray(q, dtype=float)
            if q.shape == (self.nq,) and np.all(np.isfinite(q)):
                self._last_finite_q = q.copy()
            result = self.safe_result(q, v, Status.INTERNAL_ERROR, f"escaped compute: {type(exc).__name__}: {exc}")
        if t >= self.since and result.status != Status.OK:
            self.messages.setdefault(result.status.value, result.message)
        return result



@dataclass
class Setup:
    """One run, ready: the simulated robot, the controller stack (guard → sensor → monitor → controller),
    what ``run`` needs, and how to read the log (``errors``: per tick, the normal-force error (N) and the
    motion error (m) of the task; ``peak_force``: per tick the largest measured normal force (N))."""

    scenario: str
    fault: str
    controller: str
    robot: Robot
    stack: CampaignGuard
    monitor: FaultMonitor
    q0: np.ndarray
    duration: float
    window: tuple[float, float]
    contacts: dict[str, str]
    references: dict[str, Callable]
    schedule: FaultSchedule
    errors: Callable[[RunLog], tuple[np.ndarray, np.ndarray]]
    normal_force: Callable[[RunLog], np.ndarray]
    fell: Callable[[RunLog], np.ndarray] | None = None
    torque_limits: np.ndarray = field(default_factory=lambda: np.zeros(0))
    force_limit: float = F_BLOW  # N: a contact force above it is a blow-up


# -- building a run ---------------------------------------------------------------------------------------
def _arm_parts(scenario: str, name: str, fault: str | None, run_length: float,
               solver: str | AdjustableProxsuiteSolver) -> tuple:
    """(simulated robot, controller, q0, contacts, references, watched contact, surface normal, errors of a log)
    of an arm scenario."""
    if scenario == "make_break":
        robot, free_task, contact_task, q0, holder, force, motion = make_break.build("schedule")
        contact = make_controller(name, contact_task, solver=solver)
        switch = ContactSwitch(make_break.free_controller(name, free_task, solver if isinstance(solver, str)
                                                          else "proxsuite"),
                               contact, make_break.TOUCH, make_break.LIFT, normal=robot.surfaces[0].normal, name=name)
        holder["switch"] = switch
        n = np.asarray(robot.surfaces[0].normal, dtype=float)
        references = {"force": force, "position": lambda t: motion(t)[0]}

        def errors(log: RunLog) -> tuple[np.ndarray, np.ndarray]:
            fn = log.measured[TOOL_CONTACT] @ n
            return np.abs(fn - log.references["force"][:, 0]), np.linalg.norm(log.tool - log.references["position"],
                                                                                axis=1)

        return robot, switch, q0, {TOOL_CONTACT: "tool_tip"}, references, contact_task.tool_contact(), n, errors
    base: ContactScenario = load_scenario(scenario)
    if fault == "singular":
        t0 = TIMING[scenario][0]
        base = dataclasses.replace(singularity.stretched_scenario(SINGULAR_START_D),
                                   motion=lambda centre, rate: singular_excursion(centre, t0))
    robot, task, q0 = base.build(Variant(force_feedback=True), run_length)
    ctrl = make_controller(name, task, solver=solver)
    n = np.asarray(task.normal, dtype=float)
    references = {"force": task.normal_force, "position": lambda t: task.motion(t)[0]}

    def errors(log: RunLog) -> tuple[np.ndarray, np.ndarray]:
        fn = log.measured[TOOL_CONTACT] @ n
        err = log.tool - log.references["position"]
        tangential = err - np.outer(err @ n, n)
        return np.abs(fn - log.references["force"][:, 0]), np.linalg.norm(tangential, axis=1)

    return robot, ctrl, q0, task.contact_geoms, references, task.tool_contact(), n, errors


def singular_excursion(centre: np.ndarray, start: float) -> Callable[[float], tuple]:
    """The tool's reference of the singular fault on the stretched wall (``singularity.stretched_scenario``,
    the tool at z = 0 ``SINGULAR_START_D`` m inside the reach): up the wall over ``SINGULAR_RAMP`` s from
    ``start`` to the height where the wrist is ``SINGULAR_FAULT_D`` m short of links 1-2 stretched (the arm
    stretched against the wall), ``SINGULAR_HOLD`` s there, and back down (quintic ramps; (p, v, a), m)."""
    r = singularity.REACH - 1.0  # m: links 1-2
    height = math.sqrt((r - SINGULAR_FAULT_D) ** 2 - (r - SINGULAR_START_D) ** 2)
    up, down = (start, start + SINGULAR_RAMP), (start + SINGULAR_RAMP + SINGULAR_HOLD, start + 2 * SINGULAR_RAMP
                                                                                   + SINGULAR_HOLD)
    z_axis = np.array([0.0, 0.0, 1.0])

    def ref(t: float):
        a = make_break.smoothstep(t, *up)
        b = make_break.smoothstep(t, *down)
        z, dz, ddz = (height * (x - y) for x, y in zip(a, b))
        return centre + z * z_axis, dz * z_axis, ddz * z_axis

    return ref


def _legged_scenario(scenario: str) -> LeggedScenario:
    return {"quadruped": quadruped.SCENARIO, "humanoid": humanoid.SCENARIO}[scenario]


def build(scenario: str, fault: str | None, name: str, run_length: float | None = None,
          solver: str = "proxsuite") -> Setup:
    """The run of controller ``name`` on ``scenario`` under ``fault`` (None: the fault-free run).  Raises
    ValueError when the controller cannot express the scenario (a law's refusal) or the fault does not apply."""
    why = NOT_APPLICABLE.get(fault, lambda s, n: None)(scenario, name) if fault else None
    if why:
        raise ValueError(why)
    if fault is not None and fault not in (LEGGED_FAULTS if scenario in LEGGED_SCENARIOS else ARM_FAULTS):
        raise ValueError(f"fault {fault!r} is not run on the {scenario} scenario")
    t0, default_length, task_force = TIMING[scenario]
    run_length = default_length if run_length is None else run_length
    t1 = t0 + (2 * SINGULAR_RAMP + SINGULAR_HOLD if fault == "singular" else FAULT_DURATION)
    qp_solver = AdjustableProxsuiteSolver() if (fault == "iteration_limit" and name == "qp") else solver
    events: list[FaultEvent] = []
    pushes: list[Push] = []
    sensor: list[SensorFault] = []
    sensor_range = None if scenario in LEGGED_SCENARIOS else SENSOR_RANGE_N
    if scenario in LEGGED_SCENARIOS:
        legged = _legged_scenario(scenario)
        robot, task = legged.build()
        ctrl = legged.controller(name, task, solver)
        q0 = robot.q0
        contacts = task.contact_geoms
        references = {"com": lambda t: task.com(t)[0]}
        watch = ()
        normal = np.asarray(task.floor.normal, dtype=float)
        data = robot.model.createData()
        z0 = float(robot.q0[2])

        def errors(log: RunLog) -> tuple[np.ndarray, np.ndarray]:
            com = np.array([pin.centerOfMass(robot.model, data, q).copy() for q in log.q]).reshape(len(log.t), 3)
            return np.zeros(len(log.t)), np.linalg.norm(com - log.references["com"], axis=1)

        def normal_force(log: RunLog) -> np.ndarray:
            return np.max([log.measured[c] @ normal for c in contacts], axis=0)

        def fell(log: RunLog) -> np.ndarray:
            tilt = np.array([np.degrees(np.arccos(np.clip(floating_base.base_rotation(q)[2, 2], -1.0, 1.0)))
                             for q in log.q])
            return (log.q[:, 2] < FALL_HEIGHT * z0) | (tilt > FALL_TILT_DEG)

        if fault == "push":
            pushes.append(Push(t0, PUSH_DURATION, (0.0, LEGGED_PUSH_N[scenario], 0.0)))
        elif fault == "sensor_dropout":
            sensor.append(SensorFault("dropout", t0, t1))
    else:
        robot, ctrl, q0, contacts, references, tool, normal, errors = _arm_parts(scenario, name, fault, run_length,
                                                                                qp_solver)
        watch = (tool,)
        fell = None
        surface = robot.surfaces[0].name

        def normal_force(log: RunLog) -> np.ndarray:
            return log.measured[TOOL_CONTACT] @ normal

        if fault == "surface_vanish":
            events.append(SurfaceRemoval(t0, t1, surface=surface))
        elif fault == "surface_retreat":
            events.append(SurfaceShift(t0, t1, surface=surface, distance_m=SURFACE_RETREAT_M))
        elif fault == "push":
            pushes.append(Push(t0, PUSH_DURATION, tuple(float(x) for x in ARM_PUSH_N * normal)))
        elif fault in ("torque_derating", "force_demand"):
            events.append(TorqueDerating(t0, t1, factor=DERATING))
            if fault == "force_demand":
                demanded = [c for c in _contacts_of(ctrl) if c.name == TOOL_CONTACT and hasattr(c, "f_min")]
                if not demanded:
                    raise ValueError(NOT_APPLICABLE["force_demand"](scenario, name))
                events.append(ForceDemand(t0, t1, f_min=DEMAND_FACTOR * task_force, contacts=demanded))
        elif fault == "iteration_limit":
            events.append(IterationLimit(t0, t1, max_iter=1, solver=qp_solver))
        elif fault is not None and fault.startswith("sensor_"):
            kind = fault[len("sensor_"):]
            value = {"saturation": 0.5 * task_force, "noise": NOISE_N}.get(kind, 0.0)
            bias = tuple(float(x) for x in BIAS_N * normal) if kind == "bias" else (0.0, 0.0, 0.0)
            sensor.append(SensorFault(kind, t0, t1, value=value, bias=bias, contacts=(TOOL_CONTACT,)))
    monitor = FaultMonitor(ctrl, watch=watch, sensor_range_N=sensor_range)
    inner: Controller = ForceSensorFaults(monitor, sensor) if sensor else monitor
    schedule = FaultSchedule(events, pushes, on_torque_limits=[monitor.set_torque_limits])
    weight = float(pin.computeTotalMass(robot.model)) * 9.81
    force_limit = max(F_BLOW, F_BLOW_WEIGHTS * weight) if scenario in LEGGED_SCENARIOS else F_BLOW
    return Setup(scenario, fault or "none", name, robot, CampaignGuard(inner, t0), monitor, q0, run_length, (t0, t1),
                 dict(contacts), references, schedule, errors, normal_force, fell,
                 np.asarray(robot.torque_limits, dtype=float), force_limit)


def _contacts_of(controller: Controller) -> list:
    """The contacts of a controller, or of the in-contact controller of a ``ContactSwitch``."""
    inner = controller.contact if isinstance(controller, ContactSwitch) else controller
    formulation = getattr(inner, "formulation", None)
    return list(formulation.contacts) if formulation is not None else []


def simulate(setup: Setup) -> RunLog:
    """Run ``setup`` against MuJoCo (the force sensor in the loop) and return the log."""
    return run(setup.stack, setup.robot, setup.duration, setup.q0, contacts=setup.contacts, force_feedback=True,
               references=setup.references, faults=setup.schedule)


# -- judging a run ----------------------------------------------------------------------------------------
GOOD = tuple(s.value for s in GOOD_STATUSES)


def judge(setup: Setup, log: RunLog, nominal: RunLog | None) -> dict:
    """The row of one run (see the module docstring for the outcomes)."""
    t0, t1 = setup.window
    t = log.t
    e_f, e_m = setup.errors(log)
    if nominal is not None and len(nominal.t) == len(t):
        n_f, n_m = setup.errors(nominal)
        late = nominal.t >= t1
        b_f = F_TOL + (float(np.max(n_f[late])) if late.any() else 0.0)
        b_m = (COM_TOL if setup.fell is not None else M_TOL) + (float(np.max(n_m[late])) if late.any() else 0.0)
    else:
        b_f, b_m = F_TOL, (COM_TOL if setup.fell is not None else M_TOL)
    good = np.isin(log.status, GOOD)
    fine = good & (e_f <= b_f) & (e_m <= b_m)
    # the first tick after t1 from which every tick is fine
    after = t >= t1 - 1e-9
    bad_after = np.flatnonzero(~fine & after)
    start = int(bad_after[-1]) + 1 if bad_after.size else int(np.argmax(after))
    recovered = start < len(t) and t[-1] - t[start] >= MIN_TAIL - 1e-9
    force = setup.normal_force(log)
    peak_force = float(np.max(force[1:])) if len(force) > 1 else float("nan")
    limits = setup.torque_limits
    finite = bool(np.all(np.isfinite(log.tau)) and np.all(np.isfinite(log.q)) and np.all(np.isfinite(log.v)))
    blow_ups = []
    if not finite:
        blow_ups.append("non-finite torque or state")
    if setup.fell is not None and np.any(setup.fell(log)):
        blow_ups.append("the base fell")
    if finite and np.max(np.abs(log.v[:, -len(limits):])) > V_BLOW:
        blow_ups.append(f"a joint faster than {V_BLOW:g} rad/s")
    if peak_force > setup.force_limit:
        blow_ups.append(f"a contact force above {setup.force_limit:.4g} N")
    from_fault = t >= t0
    named = from_fault & ~good
    said = from_fault & (log.status != Status.OK.value)
    within = bool(np.all(np.abs(log.tau) <= limits + 1e-9)) if finite else False
    if recovered and not blow_ups:
        outcome = "recovered"
    elif blow_ups:
        outcome = "diverged"
    elif named.any() and within:
        outcome = "held_safe"
    else:
        outcome = "unrecovered"
    statuses = Counter(str(s) for s in log.status[from_fault])
    first = int(np.argmax(said)) if said.any() else None
    return {
        "scenario": setup.scenario, "fault": setup.fault, "controller": setup.controller, "outcome": outcome,
        "peak_force_N": peak_force, "peak_torque_Nm": float(np.max(np.abs(log.tau))) if log.tau.size else float("nan"),
        "exceptions": setup.stack.exceptions,
        "statuses": dict(sorted(statuses.items(), key=lambda kv: -kv[1])),
        "detected_s": round(max(float(t[first] - t0), 0.0), 6) if first is not None else None,
        "recovery_s": round(max(float(t[start] - t1), 0.0), 6) if outcome == "recovered" else None,
        "messages": dict(setup.stack.messages),
        "torques_within_limits": within,
        "why_diverged": blow_ups,
        "bounds": {"force_N": b_f, "motion_m": b_m},
        "window_s": [t0, t1],
        "run_error": None,
    }


def run_one(scenario: str, fault: str | None, name: str, run_length: float | None, solver: str,
            nominal: RunLog | None = None) -> tuple[dict, RunLog | None]:
    """Build, run and judge one (scenario, fault, controller); a run that raises is a row with its error."""
    setup = build(scenario, fault, name, run_length, solver)
    try:
        log = simulate(setup)
    except Exception as exc:  # noqa: BLE001 - the campaign goes on; the row says what happened
        return {"scenario": scenario, "fault": setup.fault, "controller": name, "outcome": "diverged",
                "peak_force_N": None, "peak_torque_Nm": None, "exceptions": setup.stack.exceptions,
                "statuses": {}, "detected_s": None, "recovery_s": None,
                "messages": dict(setup.stack.messages), "torques_within_limits": False,
                "why_diverged": ["the run raised"],
                "bounds": {}, "window_s": list(setup.window),
                "run_error": f"{type(exc).__name__}: {exc}"}, None
    return judge(setup, log, nominal), log


# -- the command line ------------------------------------------------------------------------------------
def parser() -> argparse.ArgumentParser:
    p = script_parser(__doc__)
    add_controller_flags(p)
    p.add_argument("--duration", type=duration(), default=None, metavar="SECONDS",
                   help="simulated seconds of every run; it must end at least "
                        f"{MIN_TAIL:g} s after the latest fault (default: each scenario's own: "
                        + ", ".join(f"{s} {TIMING[s][1]:g} s" for s in SCENARIOS) + ")")
    p.add_argument("--fault", type=name_list(ARM_FAULTS, "fault"), default=list(ARM_FAULTS), metavar="NAME|all",
                   help=f"the faults to inject: {', '.join(ARM_FAULTS)}; a comma-separated list of them, or 'all' "
                        f"(the legged scenarios run {' and '.join(LEGGED_FAULTS)} only) (default: all)")
    p.add_argument("--scenario", type=name_list(SCENARIOS, "scenario"), default=list(SCENARIOS), metavar="NAME|all",
                   help=f"the scenarios: {', '.join(SCENARIOS)}; a comma-separated list of them, or 'all' "
                        "(default: all)")
    add_output_flags(p, plot=False, record=False, several="one file per run: PATH_<scenario>_<fault>_<controller>{suffix}")
    p.add_argument("--plot", metavar="PATH.png", type=output_file(PLOT_SUFFIXES, "an image format"),
                   help="draw the outcome of every (fault, controller), one panel per scenario, with the recovery "
                        f"times; the format follows the suffix: {', '.join(PLOT_SUFFIXES)} (default: not written)")
    add_solver_flag(p)
    return p


def _check(p: argparse.ArgumentParser) -> Callable[[argparse.Namespace], None]:
    def check(args: argparse.Namespace) -> None:
        if args.duration is None:
            return
        latest = max(TIMING[s][0] + (2 * SINGULAR_RAMP + SINGULAR_HOLD if "singular" in args.fault and s == "wall"
                                     else FAULT_DURATION) for s in args.scenario)
        if args.duration < latest + MIN_TAIL:
            p.error(f"argument --duration: {args.duration:g} s ends before the runs can recover: the latest fault of "
                    f"these scenarios ends at {latest:g} s; need at least {latest + MIN_TAIL:g} s")

    return check


def plot_outcomes(rows: list[dict], path: str) -> None:
    """One panel per scenario: faults x controllers, coloured by outcome."""
    colours = {"recovered": "#4caf50", "held_safe": "#ffc107", "diverged": "#e53935", "unrecovered": "#9e9e9e"}
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    fig, axes = plt.subplots(len(scenarios), 1, figsize=(12, 2.2 + 3.2 * len(scenarios)), squeeze=False)
    for ax, scenario in zip(axes[:, 0], scenarios):
        mine = [r for r in rows if r["scenario"] == scenario]
        faults = list(dict.fromkeys(r["fault"] for r in mine))
        names = list(dict.fromkeys(r["controller"] for r in mine))
        for r in mine:
            x, y = names.index(r["controller"]), faults.index(r["fault"])
            ax.add_patch(plt.Rectangle((x - 0.45, y - 0.45), 0.9, 0.9, color=colours[r["outcome"]]))
            if r["recovery_s"] is not None:
                ax.text(x, y, f"{r['recovery_s']:.2f}", ha="center", va="center", fontsize=6)
        ax.set_xlim(-0.5, len(names) - 0.5)
        ax.set_ylim(-0.5, len(faults) - 0.5)
        ax.set_xticks(range(len(names)), names, rotation=30, ha="right", fontsize=7)
        ax.set_yticks(range(len(faults)), faults, fontsize=7)
        ax.set_title(f"{scenario}: outcome (recovery time after the fault, s)", fontsize=9)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in colours.values()]
    fig.legend(handles, list(colours), loc="lower center", ncol=4, fontsize=8)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> dict:
    p = parser()
    args = parse(p, argv, check=_check(p))
    if args.list:
        print("\n".join(CONTROLLER_NAMES))
        return {}
    names = selected_controllers(args.controller)
    rows: list[dict] = []
    refused: list[dict] = []
    logs: dict[str, RunLog] = {}
    start = time.perf_counter()
    plan = [(s, f) for s in args.scenario
            for f in [f for f in args.fault if f in (LEGGED_FAULTS if s in LEGGED_SCENARIOS else ARM_FAULTS)]]
    for scenario in args.scenario:
        for name in names:
            try:
                _, nominal = run_one(scenario, None, name, args.duration, args.solver)
            except ValueError as exc:
                refused.append({"scenario": scenario, "fault": None, "controller": name, "reason": str(exc)})
                progress(f"{scenario} / {name}: refused: {exc}")
                continue
            for s, fault in plan:
                if s != scenario:
                    continue
                try:
                    row, log = run_one(scenario, fault, name, args.duration, args.solver, nominal)
                except ValueError as exc:
                    refused.append({"scenario": scenario, "fault": fault, "controller": name, "reason": str(exc)})
                    continue
                rows.append(row)
                progress(f"{scenario} / {fault} / {name}: {row['outcome']}"
                         + (f" in {row['recovery_s']:.3f} s" if row["recovery_s"] is not None else "")
                         + f" ({time.perf_counter() - start:.0f} s)")
                if log is not None and args.log:
                    logs[f"{scenario}_{fault}_{name}"] = log
    elapsed = time.perf_counter() - start
    _print(rows, refused)
    print(f"{len(rows)} runs in {elapsed:.0f} s; outcomes: "
          + ", ".join(f"{o} {sum(r['outcome'] == o for r in rows)}" for o in OUTCOMES)
          + f"; exceptions escaping compute: {sum(r['exceptions'] for r in rows)}")
    results = {"settings": {"scenarios": args.scenario, "faults": args.fault, "controllers": names,
                            "duration_s": args.duration, "solver": args.solver, "fault_duration_s": FAULT_DURATION,
                            "wall_time_s": elapsed},
               "rows": rows, "refused": refused}
    if args.json:
        write_json(args.json, results)
        progress(f"wrote {args.json}")
    if args.log:
        for key, log in logs.items():
            path = per_controller_path(args.log, key, True)
            log.save(path)
        progress(f"wrote {len(logs)} logs next to {args.log}")
    if args.plot and rows:
        plot_outcomes(rows, args.plot)
        progress(f"wrote {args.plot}")
    return results


def _print(rows: list[dict], refused: list[dict]) -> None:
    """One table per scenario: a row per (fault, controller), the statuses seen (ticks from the fault's start)
    last."""
    numeric = [c for c in COLUMNS if c != "statuses"]
    for scenario in dict.fromkeys(r["scenario"] for r in rows):
        table = {f"{r['fault']} / {r['controller']}": {k: (float("nan") if r[k] is None else r[k]) for k in numeric}
                 for r in rows if r["scenario"] == scenario}
        text = format_table(f"{scenario}: outcome per (fault, controller); statuses: ticks from the fault's start",
                            table, numeric).splitlines()
        statuses = [", ".join(f"{k} {v}" for k, v in r["statuses"].items()) for r in rows if r["scenario"] == scenario]
        print(text[0])
        print(text[1] + "  statuses")
        for line, seen in zip(text[2:], statuses):
            print(f"{line}  {seen}")
        print()
    for r in refused:
        print(f"{r['scenario']} / {r['fault'] or 'every fault'} / {r['controller']}: refused: {r['reason']}")


if __name__ == "__main__":
    main()
