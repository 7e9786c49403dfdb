"""The benchmark cases: one robot, one QP controller, and a state trajectory recorded in closed loop.

Each case builds a live ``QPController`` through the library's ordinary API, runs a closed loop against
MuJoCo (``wbc.simulation.run``) to record the states it visits, and turns the controller into a spec
(``benchmarks.spec``: the pieces as data, every reference tabulated at the recorded ticks).  The benchmarks
then replay the recorded states *open loop* through fresh controllers built from that spec, in this process,
in another checkout of wbc, or in a peer library, so that every run solves the same problems.  ``prepare``
checks that the spec rebuilds the live controller: the same τ on the first ticks, to 1e-9 N m.

The cases (``CASES``):

  planar_wall     planar 3R, the wall scenario's QP (``scenarios/wall.py``: a 1-D frictionless contact, a
                  normal-force task stepping 5/15 N, the tool sliding on a sine, joint-limit braking);
  panda_contact   the Panda of issue 11 with a contact: frame task on the tool (6 axes, kp 400, kd 40), posture
                  1e-3, torque regularisation 1e-6, torque limits, one unilateral 3-D point contact (4-facet
                  pyramid, μ 0.3) on a table with a 15 N normal-force task (weight 1); the tool centre holds its
                  place on the table while its orientation sways ±0.15 rad about x at 0.5 Hz;
  panda_free      the same without the contact: the tool follows a 5 cm circle at 0.5 Hz in free space;
  solo12_com      Solo-12 standing on its four feet (3-D point contacts, μ 0.8): centre-of-mass task, base
                  orientation, posture, torque and force regularisations 1e-5, torque limits; states of the quadruped
                  scenario (``scenarios/quadruped.py``: the CoM circles, then shifts);
  talos_com       Talos standing on its two soles (``SurfaceContact``: a force and a pyramid per corner), the
                  same tasks; states of the humanoid scenario (``scenarios/humanoid.py``: the CoM sways);
  solo12_base     Solo-12 with the vocabulary of wbc at the session's start (884ef99): a base ``FrameTask``
                  (6 axes, following the CoM reference's offsets) instead of the CoM and base tasks;
  talos_corners   Talos standing on its 8 sole corners as point contacts with the base ``FrameTask``: the
                  issue's 94-variable problem, also in the old vocabulary.  Its states are the humanoid
                  scenario's configurations with **zero velocities**: the contact rows of several points of one
                  rigid sole (J_i q̈ = −J̇_i v − K_d v_i, classical accelerations) are inconsistent as soon as
                  the sole rotates (the centripetal terms ω×(ω×r_i) are not a rigid motion's), and every back
                  end reports the QP infeasible from the second tick of the moving trajectory on.

The legged cases carry the legged study's torque regularisation (1e-5, ``wbc.legged.build_legged_qp``):
without it the full formulation (τ kept) leaves τ to the dynamics rows alone and proxsuite's τ on Talos
drifts 6e-6 N m from the eliminated formulation's (5.9e-8 with it).  TSID 1.9's Python cannot pose a
torque cost, so ``benchmarks/peers_compare.py`` checks the torques of wbc and TSID on the same case without
it (and times the case as it is, saying so).  States are cached under
``out/bench/states/`` keyed by the case, the tick count and a hash of the sources that make them.
"""

from __future__ import annotations

import hashlib
import json
import pickle
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

import robots
import scenarios
import tasks as tasks_module
from scenarios.humanoid import SCENARIO as HUMANOID
from scenarios.quadruped import SCENARIO as QUADRUPED
from tasks import (AccelerationRegularization, CoMTask, ContactForceTask, ForceRegularization, FrameTask,
                   JointPositionLimits, PointContact, PostureTask, SurfaceContact, TorqueLimits, TorqueRegularization)
from wbc import QPController
from wbc.hybrid import build_qp
from wbc.ik import solve_ik
from wbc.legged.scenario import LeggedScenario
from wbc.reference import ConstantReference, circle_motion
from wbc.simulation import run

from report import has_path_option
from spec import build_controller, dumps, piece, table

ROOT = Path(__file__).resolve().parents[1]
STATES_CACHE = ROOT / "out" / "bench" / "states"
DT = 1e-3  # s, the control period of every case
SPEC_CHECK_TICKS = 20
SPEC_CHECK_TOL = 1e-9  # N m


@dataclass
class CaseInfo:
    """What a case is (``CASES``): its robot, a one-line description, whether it needs only the pieces wbc had
    at the session's start (``old_vocabulary``), and the peers that can pose its problem."""

    name: str
    robot: str
    description: str
    old_vocabulary: bool
    peers: tuple[str, ...] = ()


CASES: dict[str, CaseInfo] = {c.name: c for c in (
    CaseInfo("planar_wall", "planar_3r", "wall scenario's QP (1-D contact, force task, joint-limit braking)", True),
    CaseInfo("panda_contact", "panda", "frame task + posture + torque reg. + limits, one 3-D point contact, 15 N",
             True, ("placo", "tsid")),
    CaseInfo("panda_free", "panda", "frame task + posture + torque reg. + limits, free space", True, ("placo", "tsid")),
    CaseInfo("solo12_com", "solo12", "CoM + base orientation + posture + torque and force reg. + limits, 4 point feet", False, ("tsid",)),
    CaseInfo("talos_com", "talos", "CoM + base orientation + posture + torque and force reg. + limits, 2 soles (4 corners each)", False,
             ("tsid",)),
    CaseInfo("solo12_base", "solo12", "base frame task + posture + torque and force reg. + limits, 4 point feet (old vocabulary)", True),
    CaseInfo("talos_corners", "talos", "base frame task + posture + torque and force reg. + limits, 8 corner point contacts, at rest", True),
)}


@dataclass
class States:
    """A recorded trajectory: times (s), configurations, velocities, and the measured contact forces (WORLD,
    N) per contact name of the case's controller."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    measured: dict[str, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.t)

    def head(self, n: int) -> States:
        return States(self.t[:n], self.q[:n], self.v[:n], {k: v[:n] for k, v in self.measured.items()})

    def measurement(self, k: int) -> dict[str, np.ndarray] | None:
        return {name: f[k] for name, f in self.measured.items()} or None


@dataclass
class Prepared:
    """A case ready to replay: the robot, the spec and its tables, the states, and how to build controllers."""

    info: CaseInfo
    robot: robots.Robot
    spec: dict
    tables: dict[str, np.ndarray]
    states: States

    @property
    def name(self) -> str:
        return self.info.name

    def controller(self, solver: str = "proxsuite", **options) -> QPController:
        """A fresh controller of the spec (``options``: ``eliminate_torques``, ``path``; the pure-Python path
        unless ``path`` says otherwise)."""
        if has_path_option():
            options.setdefault("path", "python")
        return build_controller(self.spec, self.tables, float(self.states.t[0]), self.robot.model,
                                self.robot.torque_limits, tasks_module, QPController, solver=solver, **options)


# ---------------------------------------------------------------------------------------------- the cases
@dataclass
class _Live:
    """A case's live controller, the robot it runs on, and how to record its states."""

    robot: robots.Robot
    controller: QPController
    record: Callable[[int], States]


def _panda_contact() -> _Live:
    """issue 11's Panda with a contact (see the module docstring)."""
    table_surface = robots.table(height=0.3, mu=0.3)
    robot = robots.load("panda", surfaces=(table_surface,))
    down = np.diag([1.0, -1.0, -1.0])  # the tool's z axis pointing down
    p = np.array([0.5, 0.0, 0.3 + robot.tool_radius])
    q0 = solve_ik(robot.model, "tool", p, down, q_init=robot.q0)
    amplitude, frequency = 0.15, 0.5  # rad, Hz: the sway about WORLD x, through the tool centre
    w = 2 * np.pi * frequency
    ex = np.array([1.0, 0.0, 0.0])

    def sway(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        theta = amplitude * np.sin(w * t)
        return (pin.exp3(theta * ex) @ down, amplitude * w * np.cos(w * t) * ex,
                -amplitude * w * w * np.sin(w * t) * ex)

    contact = PointContact.on_surface("tool", "tool", table_surface, offset=robot.tool_radius, n_facets=4)
    pieces = [ContactForceTask(contact, [0.0, 0.0, 15.0], weight=1.0),
              FrameTask("tool", position=p, orientation=sway, kp=400, kd=40),
              PostureTask(q0, weight=1e-3), TorqueRegularization(1e-6)]
    ctrl = QPController(robot, pieces, [contact], [TorqueLimits(robot.torque_limits)], name="panda_contact")

    def record(ticks: int) -> States:
        log = run(_fresh(ctrl), robot, ticks * DT, q0, contacts={"tool": "tool_tip"})
        return States(log.t, log.q, log.v, {"tool": log.measured["tool"]})

    return _Live(robot, ctrl, record)


def _panda_free() -> _Live:
    """issue 11's Panda in free space."""
    robot = robots.load("panda")
    down = np.diag([1.0, -1.0, -1.0])
    p = np.array([0.45, 0.0, 0.45])
    q0 = solve_ik(robot.model, "tool", p, down, q_init=robot.q0)
    radius = 0.05
    circle = circle_motion(p - radius * np.array([1.0, 0.0, 0.0]), [1, 0, 0], [0, 1, 0], radius, 0.5, ramp=0.5)
    pieces = [FrameTask("tool", position=circle, orientation=down, kp=400, kd=40),
              PostureTask(q0, weight=1e-3), TorqueRegularization(1e-6)]
    ctrl = QPController(robot, pieces, [], [TorqueLimits(robot.torque_limits)], name="panda_free")

    def record(ticks: int) -> States:
        log = run(_fresh(ctrl), robot, ticks * DT, q0, contacts={})
        return States(log.t, log.q, log.v, {})

    return _Live(robot, ctrl, record)


def _planar_wall() -> _Live:
    """The wall scenario's QP and its closed loop."""
    scenario = scenarios.load("wall")
    _, task, _ = scenario.build()
    ctrl = build_qp(task)
    ctrl.name = "planar_wall"

    def record(ticks: int) -> States:
        sim_robot_, task_, q0_ = scenario.build()
        log = run(build_qp(task_), sim_robot_, ticks * DT, q0_, contacts=task_.contact_geoms)
        return States(log.t, log.q, log.v, {"tool": log.measured["tool"]})

    return _Live(task.robot, ctrl, record)


def _legged_record(scenario: LeggedScenario) -> Callable[[int], States]:
    """States of the scenario run by its own QP controller (``LeggedScenario.simulate``)."""

    def record(ticks: int) -> States:
        _, log = scenario.simulate("qp", duration=ticks * DT)
        return States(log.t, log.q, log.v, dict(log.measured))

    return record


def _legged_com(scenario: LeggedScenario, name: str) -> _Live:
    """Standing on every foot (the un-ramped contacts of the scenario's task) with its CoM reference."""
    robot, task = scenario.build()
    contacts = [task.foot_contact(foot) for foot in robot.feet]
    pieces = [task.com_task(10.0), task.base_task(10.0), task.posture_task(1e-2), TorqueRegularization(1e-5),
              ForceRegularization(1e-5)]
    ctrl = QPController(robot, pieces, contacts, [TorqueLimits(robot.torque_limits)], name=name)
    return _Live(robot, ctrl, _legged_record(scenario))


def _legged_base(scenario: LeggedScenario, name: str, corners: bool) -> _Live:
    """The old vocabulary: a base FrameTask moved by the CoM reference's offsets, and point contacts (the feet,
    or every sole corner)."""
    robot, task = scenario.build()
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, task.q0)
    base = data.oMf[robot.model.getFrameId(robot.base_frame)]
    p0, R0 = base.translation.copy(), base.rotation.copy()
    c0 = pin.centerOfMass(robot.model, robot.model.createData(), task.q0).copy()

    def base_reference(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        c, dc, ddc = task.com(t)
        return p0 + (np.asarray(c) - c0), np.asarray(dc), np.asarray(ddc)

    if corners:
        floor = task.floor
        contacts = [PointContact(corner, corner, floor.rotation, mu=task.mu, n_facets=4, kd=task.contact_kd)
                    for foot in robot.feet for corner in foot.corners]
    else:
        contacts = [task.foot_contact(foot) for foot in robot.feet]
    pieces = [FrameTask(robot.base_frame, position=base_reference, orientation=R0, kp=task.kp_base, kd=task.kd_base,
                        weight=10.0, name="base"),
              task.posture_task(1e-2), TorqueRegularization(1e-5), ForceRegularization(1e-5)]
    ctrl = QPController(robot, pieces, contacts, [TorqueLimits(robot.torque_limits)], name=name)
    return _Live(robot, ctrl, _legged_record(scenario))


_BUILDERS: dict[str, Callable[[], _Live]] = {
    "planar_wall": _planar_wall,
    "panda_contact": _panda_contact,
    "panda_free": _panda_free,
    "solo12_com": lambda: _legged_com(QUADRUPED, "solo12_com"),
    "talos_com": lambda: _legged_com(HUMANOID, "talos_com"),
    "solo12_base": lambda: _legged_base(QUADRUPED, "solo12_base", corners=False),
    "talos_corners": lambda: _legged_base(HUMANOID, "talos_corners", corners=True),
}
#: cases that share one recorded trajectory (the same scenario run)
_RECORDING = {"solo12_com": "quadruped", "solo12_base": "quadruped", "talos_com": "humanoid",
              "talos_corners": "humanoid"}


def _at_rest(states: States) -> States:
    """The same configurations with zero velocities (see talos_corners in the module docstring)."""
    return States(states.t, states.q, np.zeros_like(states.v), states.measured)


#: what a case changes in its recorded trajectory
_STATE_TRANSFORM: dict[str, Callable[[States], States]] = {"talos_corners": _at_rest}


def _fresh(ctrl: QPController) -> QPController:
    """The controller, reset (cold solver, integrators at zero)."""
    ctrl.reset()
    return ctrl


# ---------------------------------------------------------------------------------------------- the spec
def spec_of(ctrl: QPController, times: np.ndarray) -> tuple[dict, dict[str, np.ndarray]]:
    """The spec of a live (bound) controller and its reference tables at ``times`` (see ``benchmarks.spec``).

    Raises ValueError for a piece this module cannot describe (a ramped contact, a contact position term)."""
    tables: dict[str, np.ndarray] = {}

    def tabulate(name: str, ref: Callable, triple: bool) -> dict:
        rows = [ref(float(t)) for t in times]
        if triple:
            for i, part in enumerate(("value", "velocity", "acceleration")):
                tables[f"{name}/{part}"] = np.array([np.asarray(r[i], dtype=float) for r in rows])
        else:
            tables[f"{name}/value"] = np.array([np.atleast_1d(np.asarray(r, dtype=float)) for r in rows])
        return table(name)

    f = ctrl.formulation
    contacts = []
    for c in f.contacts:
        if isinstance(c, SurfaceContact):
            if c.kp:
                raise ValueError(f"contact {c.name!r}: a position term (kp > 0) needs the surface, not described")
            contacts.append(piece("SurfaceContact", name=c.name, frame=c.frame, corners=c.corners, axes=c.axes, mu=c.mu,
                                  n_facets=c.n_facets, f_min=c.f_min, f_max=c.f_max, kp=0.0, kd=c.kd, active=c.active))
        elif type(c) is PointContact:
            if c.kp:
                raise ValueError(f"contact {c.name!r}: a position term (kp > 0) needs the surface, not described")
            contacts.append(piece("PointContact", name=c.name, frame=c.frame, basis=c.basis, mu=c.mu,
                                  n_facets=c.n_facets, f_min=c.f_min, f_max=c.f_max, bilateral=c.bilateral,
                                  offset=c.offset, kp=0.0, kd=c.kd, active=c.active, sliding_mu=c.sliding_mu,
                                  slip_velocity=c.slip_velocity))
        else:
            raise ValueError(f"contact {c.name!r}: a {type(c).__name__} is not described by benchmarks.spec")
    pieces = []
    for t in f.tasks:
        if isinstance(t, FrameTask):  # FramePositionTask, FrameOrientationTask, BaseOrientationTask included
            args = dict(frame=t.frame, mask=t.mask.astype(int), axes=t.axes, kp=t.kp, kd=t.kd, weight=t.weight,
                        name=t.name)
            if t.position is not None:
                args["position"] = tabulate(f"{t.name}/position", t.position, True)
            if t.orientation is not None:
                args["orientation"] = tabulate(f"{t.name}/orientation", t.orientation, True)
            pieces.append(piece("FrameTask", **args))
        elif isinstance(t, PostureTask):
            ref = t.reference  # a fixed target goes as its configuration (what PlaCo's joints task takes)
            fixed = isinstance(ref, ConstantReference) and not (np.any(ref.value[1]) or np.any(ref.value[2]))
            reference = ref.value[0] if fixed else tabulate(f"{t.name}/reference", ref, True)
            pieces.append(piece("PostureTask", reference=reference, kp=t.kp, kd=t.kd, weight=t.weight,
                                joints=t.joints, name=t.name))
        elif isinstance(t, ContactForceTask):
            pieces.append(piece("ContactForceTask", contact={"contact": t.contact.name},
                                reference=tabulate(f"{t.name}/reference", t.reference, False), kp=t.kp, ki=t.ki,
                                weight=t.weight, integral_limit=t.integral_limit, name=t.name))
        elif isinstance(t, CoMTask):
            mask = np.zeros(3, dtype=int)
            mask[t.rows] = 1
            pieces.append(piece("CoMTask", reference=tabulate(f"{t.name}/reference", t.reference, True), mask=mask,
                                kp=t.kp, kd=t.kd, weight=t.weight, name=t.name))
        elif isinstance(t, (TorqueRegularization, ForceRegularization, AccelerationRegularization)):
            pieces.append(piece(type(t).__name__, weight=t.weight, name=t.name))
        else:
            raise ValueError(f"task {t.name!r}: a {type(t).__name__} is not described by benchmarks.spec")
    constraints = []
    for con in f.constraints:
        if isinstance(con, TorqueLimits):
            constraints.append(piece("TorqueLimits", limits=con.limits, name=con.name))
        elif isinstance(con, JointPositionLimits):
            constraints.append(piece("JointPositionLimits", lower=con.q_min, upper=con.q_max, braking=con.braking,
                                     name=con.name))
        else:
            raise ValueError(f"constraint {con.name!r}: a {type(con).__name__} is not described by benchmarks.spec")
    spec = {"name": ctrl.name, "dt": ctrl.dt, "regularization": f.regularization, "tasks": pieces,
            "contacts": contacts, "constraints": constraints}
    return spec, tables


# ---------------------------------------------------------------------------------------------- preparing
def source_fingerprint() -> str:
    """A hash of the sources a recorded trajectory depends on (the engine, the vocabulary, the robots, the
    scenarios and this module)."""
    h = hashlib.sha1()
    for folder in ("wbc", "tasks", "robots", "scenarios"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            h.update(str(path.relative_to(ROOT)).encode())
            h.update(path.read_bytes())
    h.update(Path(__file__).read_bytes())
    return h.hexdigest()[:12]


def _load_states(path: Path) -> States:
    """A cached trajectory."""
    z = np.load(path)
    return States(z["t"], z["q"], z["v"], {k.split(":", 1)[1]: z[k] for k in z.files if k.startswith("measured:")})


def _save_states(path: Path, states: States) -> None:
    """Cache a trajectory (written to a temporary file, then renamed)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile(dir=path.parent, suffix=".npz", delete=False) as f:
        np.savez(f, t=states.t, q=states.q, v=states.v, **{f"measured:{k}": v for k, v in states.measured.items()})
    Path(f.name).replace(path)


def prepare(name: str, ticks: int, cache: Path | None = STATES_CACHE) -> Prepared:
    """Case ``name`` with ``ticks`` recorded states (from the cache when it has them), its spec, and the check
    that the spec rebuilds the live controller (RuntimeError otherwise)."""
    if name not in CASES:
        raise ValueError(f"unknown case {name!r}; known: {', '.join(CASES)}")
    live = _BUILDERS[name]()
    recording = _RECORDING.get(name, name)
    path = None if cache is None else cache / f"{recording}-{ticks}-{source_fingerprint()}.npz"
    if path is not None and path.is_file():
        states = _load_states(path)
    else:
        states = live.record(ticks)
        if path is not None:
            _save_states(path, states)
    states = _STATE_TRANSFORM.get(name, lambda s: s)(states)
    contact_names = {c.name for c in live.controller.contacts}
    states.measured = {k: v for k, v in states.measured.items() if k in contact_names}
    spec, tables = spec_of(live.controller, states.t)
    prepared = Prepared(CASES[name], live.robot, spec, tables, states)
    _check_spec(prepared, live.controller)
    return prepared


def _check_spec(prepared: Prepared, live: QPController) -> None:
    """RuntimeError unless the spec's controller gives the live one's τ on the first ticks (SPEC_CHECK_TOL)."""
    rebuilt = prepared.controller()
    live.reset()
    s = prepared.states
    worst = 0.0
    for k in range(min(SPEC_CHECK_TICKS, len(s))):
        a = live.compute(s.q[k], s.v[k], s.t[k], s.measurement(k))
        b = rebuilt.compute(s.q[k], s.v[k], s.t[k], s.measurement(k))
        if not (a.ok and b.ok):
            raise RuntimeError(f"case {prepared.name}: tick {k} failed ({a.status.value}, {b.status.value})")
        worst = max(worst, float(np.abs(a.tau - b.tau).max()))
    live.reset()
    if worst > SPEC_CHECK_TOL:
        raise RuntimeError(f"case {prepared.name}: the spec does not rebuild the controller (|Δτ| {worst:.2e} N m)")


def robot_description(robot: robots.Robot) -> dict:
    """How a peer rebuilds the robot's pinocchio model from its URDF text: free flyer or not, the joints locked
    at neutral (the model lacks them), the frames added on top of the URDF's (name, parent joint, placement),
    and the torque limits; ``urdf`` is None for a robot not built from a URDF.  ``prepare``'s model is the reference; the peers check M and h against it."""
    model = robot.model
    floating = bool(robot.floating_base)
    base = {"name": robot.name, "floating_base": floating, "nq": model.nq, "nv": model.nv,
            "torque_limits": np.asarray(robot.torque_limits).tolist(),
            "joint_names": [model.names[j] for j in range(2 if floating else 1, model.njoints)]}
    try:
        full = pin.buildModelFromXML(robot.source, pin.JointModelFreeFlyer()) if floating else \
            pin.buildModelFromXML(robot.source)
    except ValueError:  # not a URDF (the planar arms are built in code): no peer can rebuild it
        return {**base, "urdf": None, "locked_joints": [], "frames": []}
    locked = [n for n in full.names[1:] if not model.existJointName(n)]
    frames = []
    full_frames = {f.name for f in full.frames}
    for f in model.frames:
        if f.name not in full_frames:
            frames.append({"name": f.name, "joint": model.names[f.parentJoint],
                           "translation": f.placement.translation.tolist(),
                           "rotation": f.placement.rotation.tolist()})
    return {**base, "urdf": robot.source, "locked_joints": locked, "frames": frames}


def dynamics_at(robot: robots.Robot, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(M, h) of the robot's model at (q, v): what a peer's rebuilt model must reproduce."""
    data = robot.model.createData()
    M = pin.crba(robot.model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    return M, pin.nonLinearEffects(robot.model, data, q, v).copy()


def write_case_file(path: Path, prepared: Prepared, ticks: int | None = None, spec: dict | None = None) -> Path:
    """One file with everything a separate process needs to replay the case (``benchmarks/tick_worker.py``,
    the peers): the spec (JSON; ``spec`` replaces the case's), its tables, the first ``ticks`` states and the
    measured forces, the pickled pinocchio model and torque limits (for wbc), the robot's description and its
    M and h at the first state (for the peers, which rebuild the model from the URDF and check it)."""
    s = prepared.states if ticks is None else prepared.states.head(ticks)
    n = len(s)
    M0, h0 = dynamics_at(prepared.robot, s.q[0], s.v[0])
    arrays = {"spec": np.array(dumps(spec if spec is not None else prepared.spec)),
              "robot": np.array(json.dumps(robot_description(prepared.robot))),
              "model": np.frombuffer(pickle.dumps(prepared.robot.model), dtype=np.uint8),
              "torque_limits": np.asarray(prepared.robot.torque_limits, dtype=float),
              "t": s.t, "q": s.q, "v": s.v, "check:M0": M0, "check:h0": h0}
    arrays.update({f"measured:{k}": v for k, v in s.measured.items()})
    arrays.update({f"table:{k}": v[:n] for k, v in prepared.tables.items()})
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, **arrays)
    return path


__all__ = ["CASES", "CaseInfo", "Prepared", "States", "dynamics_at", "prepare",
           "robot_description", "spec_of", "write_case_file"]
