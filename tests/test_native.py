"""The compiled tick (``wbc.native``) against the Python formulation: the same τ, q̈ and λ.

Every built-in task, contact and constraint, alone (with small regularisations that make the QP strictly
convex) and combined; fixed base (planar_3r, Panda) and floating base (Solo-12: free flyer, four feet);
τ kept and τ eliminated; random states, and a short closed loop (warm starts, the force integrator fed
with measurements).  Equal means to 1e-9 relative (and 1e-9 absolute near zero): both paths build the same
rows (pinocchio's numbers are bit-identical; the cost products differ by rounding, ~1e-16) and run
proxsuite with the same settings from the same starts.  Then the never-raise paths (NaN state, NaN
reference, a negative weight, an infeasible set) give the same statuses and messages, and ``path="auto"``
keeps a Python-written task on the Python path.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robots
from tasks import (AccelerationRegularization, ContactForceTask, ForceRegularization, FrameOrientationTask,
                   FramePositionTask, FrameTask, JointPositionLimits, JointVelocityLimits, PointContact, PostureTask,
                   TorqueLimits, TorqueRegularization)
from tests.conftest import cached_robot
from wbc import QPController, Status, native
from wbc.protocol import Layout, Task, TickContext
from wbc.reference import circle_motion, sine_motion, smooth_step_profile
from wbc.solvers import DaqpSolver, ProxsuiteSolver
from wbc.state import RobotState

pytestmark = pytest.mark.skipif(not native.AVAILABLE, reason=f"no native tick: {native.UNAVAILABLE}")

RTOL = ATOL = 1e-9
FEET = ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")


def assert_same(python, compiled, what: str = "") -> None:
    """Same status, message, τ, q̈ and λ (module docstring)."""
    assert compiled.path == "native" and python.path == "python"
    assert compiled.status == python.status, (what, python.message, compiled.message)
    assert compiled.message == python.message, what
    np.testing.assert_allclose(compiled.tau, python.tau, rtol=RTOL, atol=ATOL, err_msg=f"tau {what}")
    np.testing.assert_allclose(compiled.qdd, python.qdd, rtol=RTOL, atol=ATOL, err_msg=f"qdd {what}")
    assert compiled.forces.keys() == python.forces.keys()
    for name in python.forces:
        np.testing.assert_allclose(compiled.forces[name], python.forces[name], rtol=RTOL, atol=ATOL,
                                   err_msg=f"force {name} {what}")


def pair(robot, make, eliminate_torques: bool = False, **kwargs) -> tuple[QPController, QPController]:
    """The same problem on both paths; ``make()`` returns fresh (tasks, contacts, constraints)."""
    ctrls = []
    for path in ("python", "native"):
        tasks, contacts, constraints = make()
        ctrls.append(QPController(robot, tasks, contacts, constraints, path=path,
                                  eliminate_torques=eliminate_torques, **kwargs))
    assert ctrls[0].path == "python" and ctrls[1].path == "native"
    return ctrls[0], ctrls[1]


def random_state(robot, rng, spread: float = 0.4, speed: float = 0.5):
    """A configuration near q0 (pinocchio's integrate: a floating base stays on its manifold) and a velocity."""
    q = pin.integrate(robot.model, robot.q0, rng.uniform(-spread, spread, robot.nv))
    return q, rng.uniform(-speed, speed, robot.nv)


def compare_random(robot, make, rng, n: int = 8, eliminate_torques: bool = False, measured=None, spread: float = 0.4,
                   **kwargs) -> None:
    """Both paths on ``n`` random states (``spread``: rad about q0), each from a cold start (the warm start is
    the closed loop's)."""
    py, nat = pair(robot, make, eliminate_torques, **kwargs)
    for k in range(n):
        q, v = random_state(robot, rng, spread)
        py.reset()
        nat.reset()
        m = measured(k) if measured else None
        assert_same(py.compute(q, v, 0.01 * k, m), nat.compute(q, v, 0.01 * k, m), f"state {k}")


def regularised(tasks=(), contacts=(), constraints=()):
    """``tasks`` plus small regularisations on every block (a strictly convex QP with any one piece)."""
    return ([*tasks, AccelerationRegularization(1e-4), TorqueRegularization(1e-5), ForceRegularization(1e-5)],
            list(contacts), list(constraints))


# ------------------------------------------------------------------------------------------------ the pieces

def near_stretched(robot, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """The Panda nearly straight (joint 4 at −eps rad, the others at eps), at rest: a direction of a full pose
    task's rows nearly lost (exactly at eps = 0)."""
    q = np.full(robot.nq, eps)
    q[3] = -eps
    return q, np.zeros(robot.nv)


def panda_pose(robot, frame=None):
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, robot.q0)
    return data.oMf[model.getFrameId(frame or robot.tool_frame)]


def frame_tasks(robot):
    """Every form of the frame task: full pose with moving references, masks, tilted task axes, per-axis gains."""
    M = panda_pose(robot)
    p0, R0 = M.translation.copy(), M.rotation.copy()
    axes = pin.exp3(np.array([0.2, -0.3, 0.4]))

    def orientation(t):
        w = np.array([0.3, -0.2, 0.1])
        return R0 @ pin.exp3(w * t), R0 @ w, np.zeros(3)

    circle = circle_motion(p0, [1, 0, 0], [0, 1, 0], 0.05, 0.5)
    return {
        "pose": lambda: FrameTask(robot.tool_frame, position=circle, orientation=orientation, kp=400.0, kd=40.0),
        "masked_tilted": lambda: FrameTask(robot.tool_frame, position=p0, orientation=R0, mask=(1, 0, 1, 0, 1, 1),
                                           axes=axes, kp=[100, 200, 300, 50, 60, 70], kd=[20, 25, 30, 10, 11, 12]),
        "position": lambda: FramePositionTask(robot.tool_frame, sine_motion(p0, [0, 0, 1], 0.03, 1.0),
                                              mask=(1, 1, 0), axes=axes, kp=[300, 200, 100], kd=30.0, weight=2.0),
        "orientation": lambda: FrameOrientationTask(robot.tool_frame, orientation, mask=(0, 1, 1), kp=80.0, kd=15.0),
    }


def posture_tasks(robot):
    names = [robot.model.names[j] for j in range(1, robot.model.njoints)]
    moving = lambda t: (robot.q0 + 0.1 * np.sin(t), np.full(robot.nv, 0.1 * np.cos(t)),  # noqa: E731
                        np.full(robot.nv, -0.1 * np.sin(t)))
    return {
        "all": lambda: PostureTask(robot.q0, kp=25.0, weight=1e-2),
        "subset": lambda: PostureTask(moving, kp=[10.0, 20.0, 30.0], kd=[1.0, 2.0, 3.0], weight=0.1,
                                      joints=[names[1], names[3], names[4]], name="posture_subset"),
    }


def contacts_of(robot):
    """PointContact in all its kinds, on the Panda's tool against a table (gap, drift gains)."""
    table = robot.surface("table")
    tool, r = robot.tool_frame, robot.tool_radius
    tilted = pin.exp3(np.array([0.1, 0.2, 0.3]))
    return {
        "frictionless": lambda: PointContact.on_surface("c", tool, table, mu=0.0, offset=r, kp=100.0, kd=20.0),
        "planar": lambda: PointContact.on_surface("c", tool, table, plane=(0, 2), mu=0.4, offset=r, kp=50.0),
        "pyramid4": lambda: PointContact.on_surface("c", tool, table, mu=0.5, offset=r, f_min=1.0, f_max=80.0),
        "pyramid7": lambda: PointContact("c", tool, tilted, mu=0.7, n_facets=7, kd=5.0),
        "bilateral": lambda: PointContact("c", tool, np.eye(3), bilateral=True, kd=3.0),
        "sliding": lambda: PointContact.on_surface("c", tool, table, offset=r, sliding=True, mu=0.3, kp=30.0,
                                                   slip_velocity=0.02),
        "broken": lambda: PointContact.on_surface("c", tool, table, mu=0.5, offset=r, active=False),
    }


@pytest.fixture(scope="module")
def panda():
    return cached_robot("panda", "table")


@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
@pytest.mark.parametrize("which", ["pose", "masked_tilted", "position", "orientation"])
def test_frame_tasks_alone(panda, which, eliminate, rng):
    make = frame_tasks(panda)[which]
    compare_random(panda, lambda: regularised([make()]), rng, eliminate_torques=eliminate)


@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
@pytest.mark.parametrize("which", ["all", "subset"])
def test_posture_tasks_alone(panda, which, eliminate, rng):
    make = posture_tasks(panda)[which]
    compare_random(panda, lambda: regularised([make()]), rng, eliminate_torques=eliminate)


@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
@pytest.mark.parametrize("which", ["torque", "force", "acceleration"])
def test_regularisations_alone(panda, which, eliminate, rng):
    cls = {"torque": TorqueRegularization, "force": ForceRegularization, "acceleration": AccelerationRegularization}
    contact = contacts_of(panda)["pyramid4"]

    def make():
        c = contact()
        return [cls[which](1e-3, name="alone"), PostureTask(panda.q0, weight=1e-3), ForceRegularization(1e-6)], [c], []

    compare_random(panda, make, rng, eliminate_torques=eliminate)


@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
@pytest.mark.parametrize("kind", ["frictionless", "planar", "pyramid4", "pyramid7", "bilateral", "sliding", "broken"])
def test_point_contacts_alone(panda, kind, eliminate, rng):
    make = contacts_of(panda)[kind]
    compare_random(panda, lambda: regularised(contacts=[make()]), rng, eliminate_torques=eliminate)


@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
def test_contact_force_task_pi_and_clamp(panda, eliminate, rng):
    """The PI on the measured force, its clamp (a small integral limit) and a broken contact forgetting it."""
    def make():
        c = PointContact.on_surface("c", panda.tool_frame, panda.surface("table"), mu=0.5, offset=panda.tool_radius)
        force = ContactForceTask(c, smooth_step_profile([0.0, 0.05], [[0, 0, 5.0], [1.0, -1.0, 20.0]], ramp=0.04),
                                 kp=0.5, ki=30.0, integral_limit=0.02)
        return regularised([force], [c])

    py, nat = pair(panda, make, eliminate)
    q, v = random_state(panda, rng)
    for k in range(40):  # the same state, measurements that make the integral grow into its clamp
        measured = {"c": np.array([0.3 * np.sin(k), -0.2, 3.0 + 0.1 * k])}
        if k == 30:
            py.contacts[0].active = nat.contacts[0].active = False
        assert_same(py.compute(q, v, 0.005 * k, measured), nat.compute(q, v, 0.005 * k, measured), f"tick {k}")
        np.testing.assert_allclose(nat.tasks[0].integral, py.tasks[0].integral, rtol=RTOL, atol=ATOL)
    assert np.all(nat.tasks[0].integral == 0.0)  # forgotten while broken
    nat.reset()
    assert np.all(nat.tasks[0].integral == 0.0)


@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
@pytest.mark.parametrize("which", ["torque", "position", "velocity"])
def test_limits_alone(panda, which, eliminate, rng):
    """Each limit with a demanding posture task, so that its rows bind."""
    far = panda.q0 + 1.5

    def make():
        limit = {"torque": lambda: TorqueLimits(0.3 * panda.torque_limits),
                 "position": lambda: JointPositionLimits(panda.model.lowerPositionLimit,
                                                         panda.model.upperPositionLimit, braking=5.0),
                 "velocity": lambda: JointVelocityLimits(np.full(panda.na, 0.4))}[which]()
        return regularised([PostureTask(far, kp=400.0, weight=1.0)], constraints=[limit])

    compare_random(panda, make, rng, eliminate_torques=eliminate)


def panda_everything(panda, contact_kind: str = "pyramid4"):
    def make():
        c = contacts_of(panda)[contact_kind]()
        tasks = [frame_tasks(panda)["masked_tilted"](), posture_tasks(panda)["subset"](), posture_tasks(panda)["all"](),
                 ContactForceTask(c, [0.5, -0.5, 15.0], kp=0.2, ki=5.0) if c.dim == 3 else ContactForceTask(c, 15.0),
                 TorqueRegularization(1e-6), ForceRegularization(1e-6), AccelerationRegularization(1e-6)]
        constraints = [TorqueLimits(panda.torque_limits),
                       JointPositionLimits(panda.model.lowerPositionLimit, panda.model.upperPositionLimit),
                       JointVelocityLimits(np.full(panda.na, 2.0))]
        return tasks, [c], constraints
    return make


@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
@pytest.mark.parametrize("kind", ["frictionless", "pyramid4", "sliding"])
def test_panda_everything_combined(panda, kind, eliminate, rng):
    compare_random(panda, panda_everything(panda, kind), rng, eliminate_torques=eliminate,
                   measured=lambda k: {"c": np.array([0.1, 0.2, 10.0 + k])})


@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
def test_planar_3r_combined(eliminate, rng):
    robot = cached_robot("planar_3r", "wall")
    wall = robot.surface("wall")

    def make():
        c = PointContact.on_surface("tool", robot.tool_frame, wall, plane=(0, 2), mu=0.3, offset=robot.tool_radius,
                                    kp=100.0, kd=20.0)
        p0 = panda_pose(robot).translation.copy()
        tasks = [FramePositionTask(robot.tool_frame, p0, mask=(0, 0, 1), kp=200.0, kd=30.0),
                 ContactForceTask(c, [0.0, 10.0], kp=0.1, ki=2.0), PostureTask(robot.q0, weight=1e-3),
                 TorqueRegularization(1e-5), ForceRegularization(1e-6)]
        return tasks, [c], [TorqueLimits(robot.torque_limits)]

    compare_random(robot, make, rng, eliminate_torques=eliminate,
                   measured=lambda k: {"tool": np.array([-8.0 - k, 0.0, 0.5])})


@pytest.fixture(scope="module")
def solo():
    return robots.load("solo12")


def solo_standing(solo):
    def make():
        contacts = [PointContact.on_surface(f, f, solo.surface("floor"), mu=0.8, offset=0.016, kp=10.0, kd=5.0)
                    for f in FEET]
        M = panda_pose(solo, solo.base_frame)
        tasks = [FrameTask(solo.base_frame, position=M.translation.copy(), orientation=M.rotation.copy(), kp=100.0,
                           kd=20.0), PostureTask(solo.q0, weight=1e-3), TorqueRegularization(1e-5),
                 ForceRegularization(1e-6), ContactForceTask(contacts[0], [0.0, 0.0, 6.0], weight=1e-3)]
        constraints = [TorqueLimits(solo.torque_limits),
                       JointPositionLimits(solo.model.lowerPositionLimit[7:], solo.model.upperPositionLimit[7:])]
        return tasks, contacts, constraints
    return make


@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
def test_solo12_floating_base(solo, eliminate, rng):
    compare_random(solo, solo_standing(solo), rng, n=6, eliminate_torques=eliminate)


@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
def test_solo12_one_foot_broken(solo, eliminate, rng):
    def make():
        tasks, contacts, constraints = solo_standing(solo)()
        contacts[1].active = False
        return tasks, contacts, constraints
    compare_random(solo, make, rng, n=4, eliminate_torques=eliminate)


# ------------------------------------------------------------------------------------------------ closed loop

def closed_loop(robot, make, ticks: int, eliminate: bool, dt: float = 1e-3, contact: str | None = None):
    """Both paths tick after tick on one trajectory (integrated from the Python path's q̈), warm-started;
    the contact's measured force is the last solution's plus a bias, which the force integrator sees."""
    py, nat = pair(robot, make, eliminate, dt=dt)
    q, v = robot.q0.copy(), np.zeros(robot.nv)
    measured = None
    for k in range(ticks):
        t = k * dt
        a, b = py.compute(q, v, t, measured), nat.compute(q, v, t, measured)
        assert_same(a, b, f"tick {k}")
        assert b.ok
        if contact:
            measured = {contact: py.contacts[0].basis @ a.forces[contact] + np.array([0.0, 0.0, -0.5])}
        v = v + dt * a.qdd
        q = pin.integrate(robot.model, q, dt * v)
    return py, nat


@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
def test_closed_loop_panda(panda, eliminate):
    py, nat = closed_loop(panda, panda_everything(panda, "pyramid4"), 150, eliminate, contact="c")
    np.testing.assert_allclose(nat.tasks[3].integral, py.tasks[3].integral, rtol=RTOL, atol=ATOL)
    assert np.abs(nat.tasks[3].integral).max() > 0  # the integrator ran
    # the Python formulation holds the native M, h, J_f: its dynamics residual is the native solution's
    assert nat.formulation.dynamics_residual(nat.last_x) < 1e-8


@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
def test_closed_loop_solo12(solo, eliminate):
    closed_loop(solo, solo_standing(solo), 60, eliminate)


# ------------------------------------------------------------------------------------------------ never raise

def test_nonfinite_state_and_reference(panda):
    bad_from = 0.02

    def make():
        p0 = panda_pose(panda).translation.copy()

        def reference(t):
            p = p0 if t < bad_from else np.full(3, np.nan)
            return p, np.zeros(3), np.zeros(3)
        return regularised([FramePositionTask(panda.tool_frame, reference), PostureTask(panda.q0)])

    py, nat = pair(panda, make)
    q, v = panda.q0, np.zeros(panda.nv)
    assert_same(py.compute(q, v, 0.0), nat.compute(q, v, 0.0))
    a, b = py.compute(q, v, 0.03), nat.compute(q, v, 0.03)
    assert b.status == Status.NONFINITE_REFERENCE
    assert_same(a, b)
    nan_q = q.copy()
    nan_q[2] = np.nan
    a, b = py.compute(nan_q, v, 0.0), nat.compute(nan_q, v, 0.0)
    assert b.status == Status.NONFINITE_STATE
    assert_same(a, b)
    a, b = py.compute(q, v, float("nan")), nat.compute(q, v, float("nan"))
    assert_same(a, b)
    assert_same(py.compute(q, v, 0.0), nat.compute(q, v, 0.0))  # and back


def test_invalid_weight_at_run_time(panda):
    py, nat = pair(panda, lambda: regularised([PostureTask(panda.q0)]))
    q, v = panda.q0, np.zeros(panda.nv)
    for ctrl in (py, nat):
        ctrl.tasks[0].weight = -1.0
    a, b = py.compute(q, v), nat.compute(q, v)
    assert b.status == Status.INVALID_TASK
    assert_same(a, b)
    for ctrl in (py, nat):
        ctrl.tasks[0].weight = 1.0
    assert_same(py.compute(q, v), nat.compute(q, v))


@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
def test_infeasible_set_relaxes_the_same(panda, eliminate):
    """Torque limits below gravity and joint velocity limits that pin q̈ near zero: no solution; both paths
    relax the same groups (the Python fallback on the native rows) and recover when it goes away."""
    def make():
        return regularised([PostureTask(panda.q0)],
                           constraints=[TorqueLimits(np.full(panda.na, 0.5)), JointVelocityLimits(np.full(panda.na, 1e-4))])

    py, nat = pair(panda, make, eliminate)
    q, v = panda.q0.copy(), np.zeros(panda.nv)
    a, b = py.compute(q, v), nat.compute(q, v)
    assert b.status == Status.RELAXED, b.message
    assert_same(a, b)


def test_nonfinite_measurement_is_ignored_the_same(panda):
    py, nat = pair(panda, panda_everything(panda))
    q, v = panda.q0, np.zeros(panda.nv)
    bad = {"c": np.array([np.nan, 0.0, 1.0])}
    a, b = py.compute(q, v, 0.0, bad), nat.compute(q, v, 0.0, bad)
    assert b.status == Status.NONFINITE_MEASUREMENT
    assert_same(a, b)


# ------------------------------------------------------------------------------------------------ path choice

class HoldFirstJoint(Task):
    """A task written in Python: q̈_0 = 0."""

    def __init__(self):
        self.name, self.weight, self.dim = "hold_first_joint", 1.0, 1

    def bind(self, layout: Layout, state: RobotState) -> None:
        pass

    def fill(self, state: RobotState, tick: TickContext, A: np.ndarray, b: np.ndarray) -> None:
        A[0, 0] = 1.0
        b[0] = 0.0


class LoudFrameTask(FrameTask):
    """A user's subclass of a built-in task: it may change anything, so it runs in Python."""


def test_auto_picks_python_for_python_pieces(panda):
    base = [PostureTask(panda.q0), TorqueRegularization(1e-6)]
    assert QPController(panda, base).path == "native"
    assert QPController(panda, base, path="python").path == "python"
    ctrl = QPController(panda, [*base, HoldFirstJoint()])
    assert ctrl.path == "python"
    res = ctrl.compute(panda.q0, np.zeros(panda.nv))
    assert res.ok and res.path == "python"
    p0 = panda_pose(panda).translation.copy()
    assert QPController(panda, [*base, LoudFrameTask(panda.tool_frame, position=p0, mask=(1, 1, 1, 0, 0, 0))]).path \
        == "python"
    assert QPController(panda, base, solver=DaqpSolver()).path == "python"
    assert QPController(panda, base, solver="osqp").path == "python"
    with pytest.raises(ValueError, match="hold_first_joint"):
        QPController(panda, [*base, HoldFirstJoint()], path="native")
    with pytest.raises(ValueError, match="path"):
        QPController(panda, base, path="fast")


# ------------------------------------------------------------------------------------------------ eiquadprog

@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
def test_eiquadprog_both_paths_and_against_proxsuite(panda, eliminate, rng):
    make = panda_everything(panda, "pyramid4")
    compare_random(panda, make, rng, n=5, eliminate_torques=eliminate, solver="eiquadprog")
    prox = QPController(panda, *make(), eliminate_torques=eliminate, path="native")
    eiq = QPController(panda, *make(), eliminate_torques=eliminate, path="native", solver="eiquadprog")
    for _ in range(5):
        q, v = random_state(panda, rng)
        a, b = prox.compute(q, v), eiq.compute(q, v)
        assert a.ok and b.ok
        np.testing.assert_allclose(b.tau, a.tau, rtol=1e-6, atol=1e-6)


def test_parameters_changed_at_run_time_are_seen(panda, rng):
    """What the Python pieces read each tick: a contact's force bounds and gains, a replaced gain array, the
    limits, a weight, the active flag: both paths see each change on the same tick."""
    py, nat = pair(panda, panda_everything(panda, "pyramid4"), True)
    q, v = random_state(panda, rng)
    changes = [
        lambda c: setattr(c.contacts[0], "f_min", 12.0),
        lambda c: setattr(c.contacts[0], "kd", 3.0),
        lambda c: setattr(c.tasks[0], "kp", 2.0 * c.tasks[0].kp),
        lambda c: setattr(c.tasks[1], "kd", np.array([5.0, 6.0, 7.0])),
        lambda c: setattr(c.tasks[3], "ki", 0.0),
        lambda c: setattr(c.formulation.constraints[0], "limits", 0.5 * c.formulation.constraints[0].limits),
        lambda c: setattr(c.formulation.constraints[1], "braking", 3.0),
        lambda c: setattr(c.tasks[2], "weight", 0.5),
        lambda c: setattr(c.contacts[0], "active", False),
    ]
    measured = {"c": np.array([0.0, 0.0, 9.0])}
    for k, change in enumerate(changes):
        change(py)
        change(nat)
        assert_same(py.compute(q, v, 0.001 * k, measured), nat.compute(q, v, 0.001 * k, measured), f"change {k}")


def test_proxsuite_settings_are_the_python_solvers(panda, rng):
    """A ProxsuiteSolver with its own settings runs natively with them: capped at one outer iteration, both
    paths fail the same solve and relax it the same way; with a looser tolerance both agree again."""
    for settings, status in ((dict(max_iter=1), Status.RELAXED), (dict(eps_abs=1e-6, eps_gap=1e-4), Status.OK)):
        py, nat = (QPController(panda, *panda_everything(panda)(), solver=ProxsuiteSolver(**settings), path=path)
                   for path in ("python", "native"))
        q, v = random_state(panda, rng)
        a, b = py.compute(q, v), nat.compute(q, v)
        assert b.status == status, b.message
        assert_same(a, b)


# ------------------------------------------------------------------------------------------------ the tick's own checks

def test_state_checks_made_by_the_tick_match_the_python_ones(panda):
    """On the compiled path the tick checks q and v (and keeps the last finite q) itself: every non-finite or
    unusual input gives the status, message and safe torque of the Python path, in sequence (the safe torque
    compensates gravity at the last finite q either path saw)."""
    py, nat = pair(panda, panda_everything(panda))
    q0, v0 = panda.q0.copy(), np.zeros(panda.nv)
    q1 = q0 + 0.1

    def with_nan(x, i, value=np.nan):
        x = x.copy()
        x[i] = value
        return x

    def unaligned(x):  # float64 at an odd address: neither read in place nor exported as a buffer by numpy
        out = np.frombuffer(bytearray(8 * x.size + 1), dtype=np.float64, offset=1, count=x.size)
        out[:] = x
        assert not out.flags.aligned
        return out

    def read_only(x):
        x = x.copy()
        x.flags.writeable = False
        return x

    good = {"c": np.array([0.1, 0.2, 10.0])}
    cases = [
        (q1, v0, 0.0, good),                        # a good tick at q1 ...
        (with_nan(q0, 2), v0, 0.001, good),         # ... then NaN in q: the safe torque at q1
        (with_nan(q0, 0, np.inf), v0, 0.002, None),
        (q0, with_nan(v0, 3), 0.003, good),         # v not finite: q0 becomes the last finite q
        (q1, with_nan(v0, 1, -np.inf), 0.004, None),
        (q1, v0, float("nan"), good),                # t not finite
        (q0, v0, float("inf"), None),
        (q1, v0, 0.005, {"c": np.array([np.nan, 0.0, 1.0])}),   # measurements ignored, tick solved
        (q1, v0, 0.006, {"c": np.array([0.0, np.inf, 1.0])}),
        (q1, v0, 0.007, {"c": [1.0, 2.0]}),
        (q1, v0, 0.008, {"c": "force"}),
        (q1, v0, 0.009, {"elsewhere": np.array([0.0, 0.0, 1.0]), "c": np.array([0.0, 0.0, 5.0])}),
        (q1[::-1].copy()[::-1], v0, 0.010, good),    # a reversed view: not contiguous
        (q1.astype(np.float32), v0, 0.011, good),   # float32: converted
        (list(q1), list(v0), 0.012, good),           # lists
        (q1[:-1], v0, 0.013, good),                  # wrong size
        (q1, v0, np.float64(0.014), good),
        (q1, v0, 0, good),
        (unaligned(q1), unaligned(v0 + 0.1), 0.015, good),              # unaligned float64
        (q1.astype(">f8"), (v0 + 0.2).astype(">f8"), 0.016, good),    # the other byte order
        (read_only(q1), read_only(v0), 0.017, {"c": read_only(good["c"])}),
        (q1, v0, 0.018, {"c": unaligned(good["c"] + 1.0)}),
        (q1, v0, 0.019, {"c": (good["c"] + 2.0).astype(">f8")}),
    ]
    for k, (q, v, t, m) in enumerate(cases):
        a, b = py.compute(q, v, t, m), nat.compute(q, v, t, m)
        assert a.status == b.status, (k, a.message, b.message)
        assert a.message == b.message, k
        np.testing.assert_allclose(b.tau, a.tau, rtol=RTOL, atol=ATOL, err_msg=f"case {k}")
        if b.ok:
            assert {"update", "assembly", "solve", "inputs", "native_call", "total"} <= set(b.timings), k
    assert_same(py.compute(q1, v0, 0.02, good), nat.compute(q1, v0, 0.02, good))  # and back


def test_bad_time_type_and_raising_reference_match(panda):
    """A t that is not a number, and a reference that raises: INTERNAL_ERROR on both paths, same message, the
    safe torque at the current q (both paths keep it before the exception)."""
    def make():
        def reference(t):
            if t > 0.5:
                raise RuntimeError("no reference after 0.5 s")
            return panda_pose(panda).translation, np.zeros(3), np.zeros(3)
        return regularised([FramePositionTask(panda.tool_frame, reference), PostureTask(panda.q0)])

    py, nat = pair(panda, make)
    q, v = panda.q0 + 0.2, np.zeros(panda.nv)
    assert_same(py.compute(panda.q0, v, 0.0), nat.compute(panda.q0, v, 0.0))
    for t in (None, "soon", 1.0):
        a, b = py.compute(q, v, t), nat.compute(q, v, t)
        assert b.status == Status.INTERNAL_ERROR, b.message
        assert a.message == b.message
        np.testing.assert_allclose(b.tau, a.tau, rtol=RTOL, atol=ATOL)
    nan_q = q.copy()
    nan_q[0] = np.nan
    a, b = py.compute(nan_q, v, 1.0), nat.compute(nan_q, v, 1.0)  # the state is checked before any reference
    assert a.status == b.status == Status.NONFINITE_STATE
    np.testing.assert_allclose(b.tau, a.tau, rtol=RTOL, atol=ATOL)


def test_each_reference_is_read_once_per_tick_on_every_kind_of_tick(panda):
    """compute's fast lane (the compiled path) reads each reference once per tick, as the Python path does,
    whatever the tick turns out to be: a good one, a non-finite q or t, a reference that raises, a q the call
    refuses (not contiguous, a list, the wrong size), a measured force (a usual one, a list, a NaN); and gives the
    same results.  (The lane hands a refused or failed tick on from where it stopped: nothing is read twice.)"""
    def make(calls):
        def reference(t):
            calls.append(t)
            if 0.045 < t < 0.055:
                raise RuntimeError("no reference at 0.05 s")
            return panda_pose(panda).translation, np.zeros(3), np.zeros(3)
        return lambda: regularised([FramePositionTask(panda.tool_frame, reference), PostureTask(panda.q0)])

    calls_py, calls_nat = [], []
    py = pair(panda, make(calls_py))[0]
    nat = pair(panda, make(calls_nat))[1]
    assert nat._fast_lane
    q, v = panda.q0 + 0.1, np.zeros(panda.nv)
    nan_q = q.copy()
    nan_q[1] = np.nan
    ticks = [(q, v, 0.01, None), (nan_q, v, 0.02, None), (q, v, float("nan"), None), (q, v, 0.05, None),
             (q[::-1].copy()[::-1], v, 0.06, None), (list(q), list(v), 0.07, None), (q[:-1], v, 0.08, None),
             (q, v, 0.09, {"nowhere": np.zeros(3)}), (q, v, 0.091, {"nowhere": [0.0, 0.0, 1.0]}),
             (q, v, 0.092, {"nowhere": np.array([np.nan, 0.0, 1.0])}), (q, v, 0.10, None)]
    for k, (qk, vk, t, m) in enumerate(ticks):
        before_py, before_nat = len(calls_py), len(calls_nat)
        a, b = py.compute(qk, vk, t, m), nat.compute(qk, vk, t, m)
        assert_same(a, b, f"tick {k}")
        # at most once; the compiled tick writes its inputs before it checks q and v (the Python path checks first)
        assert len(calls_py) - before_py <= len(calls_nat) - before_nat <= 1, (k, calls_py, calls_nat)


def test_no_numpy_warning_escapes_the_native_tick(panda):
    """A reference computing inf and NaN with numpy (1/0, 0/0) inside the tick: no warning escapes, the tick
    reports NONFINITE_REFERENCE on both paths."""
    import warnings

    def make():
        def reference(t):
            scale = np.float64(1.0) / np.float64(t - 0.01)  # t = 0.01 s: division by zero in numpy, then 0 * inf
            return panda_pose(panda).translation * (1.0 + np.float64(0.0) * scale), np.zeros(3), np.zeros(3)
        return regularised([FramePositionTask(panda.tool_frame, reference)])

    py, nat = pair(panda, make)
    before = np.geterr()
    with warnings.catch_warnings(record=True) as caught:  # recorded, not raised: a raised warning would be
        warnings.simplefilter("always")                    # caught and retried on the other path, unseen
        a, b = py.compute(panda.q0, np.zeros(panda.nv), 0.01), nat.compute(panda.q0, np.zeros(panda.nv), 0.01)
    assert not caught, [str(w.message) for w in caught]
    assert b.status == Status.NONFINITE_REFERENCE
    assert_same(a, b)
    assert np.geterr() == before  # and numpy's error state is what it was


def test_scalar_parameters_written_when_they_change(panda, rng):
    """The per-tick scalars are written only when the object changes: a new float (also -0.0 after 0.0), a
    numpy float, a 0-d array changed in place (written every tick) are all seen on the same tick."""
    py, nat = pair(panda, panda_everything(panda, "pyramid4"), True)
    q, v = random_state(panda, rng)
    measured = {"c": np.array([0.0, 0.0, 9.0])}
    bound = np.array(11.0)
    changes = [
        lambda c: None,
        lambda c: setattr(c.contacts[0], "f_min", np.float64(12.0)),
        lambda c: setattr(c.contacts[0], "f_min", bound.copy()),
        lambda c: c.contacts[0].f_min.__setitem__((), 13.0),  # in place
        lambda c: setattr(c.contacts[0], "f_min", 1),
        lambda c: setattr(c.tasks[3], "ki", 0.0),
        lambda c: setattr(c.tasks[3], "ki", -0.0),
        lambda c: setattr(c.tasks[2], "weight", np.float64(0.25)),
        lambda c: setattr(c.tasks[2], "weight", float("nan")),
        lambda c: setattr(c.tasks[2], "weight", 0.5),
    ]
    for k, change in enumerate(changes):
        change(py)
        change(nat)
        assert_same(py.compute(q, v, 0.001 * k, measured), nat.compute(q, v, 0.001 * k, measured), f"change {k}")


@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
def test_native_conditioning_ratio_is_the_python_one(panda, eliminate, rng):
    """The conditioning ratio the compiled tick computes (its check every ``singularity_check_period`` ticks) is
    ``QPController.conditioning``'s, on random states, with and without the contact active, and at the
    stretched-out singular pose."""
    _, nat = pair(panda, panda_everything(panda, "pyramid4"), eliminate)
    states = [random_state(panda, rng) for _ in range(6)] + [(np.zeros(panda.nq), np.zeros(panda.nv))]
    for k, (q, v) in enumerate(states):
        nat.contacts[0].active = k % 3 != 2
        nat.compute(q, v, 0.001 * k, {"c": np.array([0.0, 0.0, 9.0])})
        ratio = nat._native_ratio()
        assert ratio == pytest.approx(nat.conditioning().ratio, rel=1e-9, abs=1e-12), k


def test_native_conditioning_with_rows_dependent_by_design(panda, rng):
    """A contact and a frame task on the same tool point (three rows the same by design: structural zeros that
    the rows' design rank leaves out, wbc/conditioning.py): the compiled tick's ratio is still
    ``QPController.conditioning``'s on 50 checks (random states, five nearly stretched out, with a pose task ρ
    down to 1e-6, then the exactly stretched-out pose and 1e-6, 1e-7 and 1e-5 rad from it), the Gram matrix
    deciding exactly the checks with ρ ≥ 1e-3 and the SVD the others; at the exact singularity of the pose rows ρ
    is 0 (their zero σ is a lost direction, not a structural zero); the same agreement on the free arm."""
    def dependent():  # the posture's weight is below primary_weight_ratio: B is the six rows of rank three
        c = contacts_of(panda)["pyramid4"]()
        return regularised([FramePositionTask(panda.tool_frame, panda_pose(panda).translation, weight=1.0),
                            PostureTask(panda.q0, weight=1e-3)], [c])

    def dependent_pose():  # nine rows of rank six; near the stretched-out pose one of the six nearly lost
        c = contacts_of(panda)["pyramid4"]()
        return regularised([frame_tasks(panda)["pose"](), PostureTask(panda.q0, weight=1e-3)], [c])

    def free():
        return regularised([FramePositionTask(panda.tool_frame, panda_pose(panda).translation, weight=1.0),
                            PostureTask(panda.q0, weight=0.5)])

    states = [random_state(panda, rng) for _ in range(40)]
    states[20:20] = [near_stretched(panda, eps) for eps in (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)]  # ρ from about 1e-2 down
    states += [near_stretched(panda, eps) for eps in (0.0, 0.0, 1e-6, 1e-7, 1e-5)]
    ratios_of = {}
    for make in (dependent, dependent_pose, free):
        _, nat = pair(panda, make, True)
        ratios = ratios_of.setdefault(make.__name__, [])
        for k, (q, v) in enumerate(states):
            nat.compute(q, v, 0.001 * k)
            ratio = nat._native_ratio()
            assert ratio == pytest.approx(nat.conditioning().ratio, rel=1e-9, abs=1e-12), (make.__name__, k)
            assert nat._native._tick.conditioning_method == (1 if ratio >= 1e-3 else 2), (make.__name__, k, ratio)
            ratios.append(ratio)
        assert nat.conditioning().design_rank == {"dependent": 3, "dependent_pose": 6, "free": 7}[make.__name__]
        assert sum(r >= 1e-3 for r in ratios) >= 40, ratios  # the random states: the Gram matrix settles them
    pose = ratios_of["dependent_pose"]  # exactly stretched out (twice), 1e-6 and 1e-7 rad from it, then 1e-5
    assert max(pose[-5:-3]) < 1e-12 and max(pose[-3:-1]) < 1e-6 < pose[-1] < 1e-4, pose[-5:]


def test_reference_values_of_every_form_are_written_as_numpy_would(panda, rng):
    """The compiled tick reads the references itself, copying a C-contiguous float64 array of the right shape
    and leaving any other value to numpy's assignment: lists, a list instead of a tuple, float32, a strided
    view, a scalar broadcast, too few parts and a flattened rotation (INTERNAL_ERROR on both paths), a
    ConstantReference replaced at run time."""
    from wbc.reference import ConstantReference

    p0 = panda_pose(panda).translation.copy()
    R0 = panda_pose(panda).rotation.copy()
    table = np.repeat(p0[None, :], 3, axis=0).T.copy()  # columns: a strided view of each
    forms = [
        lambda t: (p0 + 0.01, np.zeros(3), np.zeros(3)),
        lambda t: [list(p0 - 0.01), [0.0, 0.1, 0.0], np.zeros(3)],
        lambda t: (p0.astype(np.float32), np.zeros(3, dtype=np.float32), np.zeros(3)),
        lambda t: (table[:, 1], table[:, 2] * 0.0, np.zeros(3)),
        lambda t: (p0, 0.05, 0.0),
        lambda t: (p0, np.zeros(3)),  # too short: "not enough values to unpack" on both paths
        ConstantReference((p0 + 0.02, np.zeros(3), np.zeros(3))),
        ConstantReference((p0 - 0.02, np.zeros(3), np.zeros(3))),
    ]
    orientations = [
        lambda t: (R0, np.zeros(3), np.zeros(3)),
        lambda t: (np.asfortranarray(R0), np.zeros(3), np.zeros(3)),
        lambda t: (R0.ravel(), np.zeros(3), np.zeros(3)),  # (9,) into (3, 3): numpy refuses
    ]

    def make():
        return regularised([FrameTask(panda.tool_frame, p0, R0), PostureTask(panda.q0)])

    py, nat = pair(panda, make)
    q, v = random_state(panda, rng)
    settings = [("position", form) for form in forms] + [("orientation", form) for form in orientations]
    for k, (attr, form) in enumerate(settings):
        for ctrl in (py, nat):
            setattr(ctrl.tasks[0], attr, form)
        a, b = py.compute(q, v, 0.001 * k), nat.compute(q, v, 0.001 * k)
        if a.status == Status.INTERNAL_ERROR:  # the Python path's own error: the native one raises too
            assert b.status == Status.INTERNAL_ERROR, (k, b.message)
            np.testing.assert_allclose(b.tau, a.tau, rtol=RTOL, atol=ATOL)
            if "unpack" in a.message:
                assert a.message == b.message
        else:
            assert_same(a, b, f"{attr} form {k}")
    assert py.compute(q, v, 0.1).status == Status.INTERNAL_ERROR  # the refused rotation stays refused


def test_a_controller_in_a_reference_cycle_is_freed(panda):
    """The compiled tick holds the pieces it reads; a reference that holds its own controller makes a cycle
    through the tick, which the garbage collector frees (the tick shows it what it holds)."""
    import gc
    import weakref

    p0 = panda_pose(panda).translation.copy()

    class Reference:
        controller = None

        def __call__(self, t):
            return p0, np.zeros(3), np.zeros(3)

    reference = Reference()
    tasks, contacts, constraints = regularised([FramePositionTask(panda.tool_frame, reference), PostureTask(panda.q0)])
    ctrl = QPController(panda, tasks, contacts, constraints, path="native")
    reference.controller = ctrl  # ctrl -> tick -> task -> reference -> ctrl
    assert ctrl.compute(panda.q0, np.zeros(panda.nv), 0.0).ok
    alive = weakref.ref(ctrl._native)
    del ctrl, tasks, contacts, constraints, reference
    gc.collect()
    assert alive() is None


def test_sampled_references_are_sampled_in_cpp_by_pythons_rule(panda, rng):
    """``SampledReference`` position, orientation and force references: the compiled tick samples them itself
    (their ``__call__`` patched to raise does not change its ticks) with the Python rule — the nearest sample,
    halves to even, clipped before t0 and after the span — and gives the Python path's τ, q̈, λ at every t; a
    non-finite t gives the same status on both paths."""
    from wbc.reference import SampledReference

    p0, R0 = panda_pose(panda).translation.copy(), panda_pose(panda).rotation.copy()
    n, dt, t0 = 4, 0.5, 0.25  # samples at 0.25, 0.75, 1.25, 1.75 s; t = 0.5 s is (t - t0) / dt = 0.5: sample 0
    offsets = rng.normal(scale=0.02, size=(n, 3))
    angles = rng.normal(scale=0.1, size=(n, 3))
    position = SampledReference(t0, dt, p0 + offsets, rng.normal(size=(n, 3)), rng.normal(size=(n, 3)))
    orientation = SampledReference(t0, dt, [R0 @ pin.exp3(w) for w in angles], rng.normal(size=(n, 3)),
                                   np.zeros((n, 3)))
    force = SampledReference(t0, dt, [[0.0, 0.0, f] for f in (5.0, 10.0, 15.0, 20.0)])

    def make():
        c = contacts_of(panda)["pyramid4"]()
        return regularised([FrameTask(panda.tool_frame, position, orientation), PostureTask(panda.q0),
                            ContactForceTask(c, force)], [c], [TorqueLimits(panda.torque_limits)])

    py, nat = pair(panda, make)
    q, v = random_state(panda, rng)
    times = [-3.0, 0.0, 0.25, 0.5, 0.74, 1.0, 1.5, 1.75, 2.0, 9.0]  # (t - t0) / dt = 0.5, 1.5, 2.5 at 0.5, 1, 1.5 s
    assert [position.index(t) for t in times] == [0, 0, 0, 0, 1, 2, 2, 3, 3, 3]
    measured = {"c": np.array([0.0, 0.0, 9.0])}
    expected = [py.compute(q, v, t, measured) for t in times]

    def refuse(self, t):
        raise AssertionError("called from the compiled tick")

    call = SampledReference.__call__
    SampledReference.__call__ = refuse
    try:
        got = [nat.compute(q, v, t, measured) for t in times]
    finally:
        SampledReference.__call__ = call
    for t, a, b in zip(times, expected, got):
        assert b.status == Status.OK, (t, b.message)
        assert_same(a, b, f"t = {t}")
    a, b = py.compute(q, v, float("nan"), measured), nat.compute(q, v, float("nan"), measured)
    assert a.status == b.status and a.status != Status.OK, (a.message, b.message)


def test_references_swapped_between_sampled_constant_and_callable(panda, rng):
    """A reference replaced at run time by another kind and back (sampled A, sampled B, a constant C, A again,
    C again, a subclass of SampledReference, a plain callable): the tick writes what each one gives, never a
    value left from another (the Python path's τ at every tick)."""
    from wbc.reference import ConstantReference, SampledReference

    class Shifted(SampledReference):  # a subclass is called, not sampled
        __slots__ = ()

        def __call__(self, t):
            p, vel, acc = super().__call__(t)
            return p + 0.01, vel, acc

    p0 = panda_pose(panda).translation.copy()
    zeros = np.zeros((3, 3))
    a = SampledReference(0.0, 0.001, p0 + rng.normal(scale=0.02, size=(3, 3)), zeros, zeros)
    b = SampledReference(0.0, 0.001, p0 + rng.normal(scale=0.02, size=(3, 3)), zeros, zeros)
    c = ConstantReference((p0 - 0.03, np.zeros(3), np.zeros(3)))
    d = Shifted(0.0, 0.001, p0 + rng.normal(scale=0.02, size=(3, 3)), zeros, zeros)
    plain = lambda t: (p0 + 0.02, np.zeros(3), np.zeros(3))  # noqa: E731

    def make():
        return regularised([FramePositionTask(panda.tool_frame, p0), PostureTask(panda.q0)])

    py, nat = pair(panda, make)
    q, v = random_state(panda, rng)
    for k, ref in enumerate([a, b, c, a, c, d, plain, a, a]):
        for ctrl in (py, nat):
            ctrl.tasks[0].position = ref
        t = 0.001 * (k % 3)
        assert_same(py.compute(q, v, t), nat.compute(q, v, t), f"swap {k}")


def test_fast_lane_record_is_the_python_paths_and_checks_on_the_same_ticks(panda, rng):
    """The ControlResult of an OK tick of compute's fast lane is made in C++ (``run_record``): the same fields
    as the Python path's record (field by field, ``dataclasses.fields``), its τ, q̈ and forces fresh views of
    one new x (``last_x``, writable, not the tick's buffer), its timings the same keys.  The conditioning check
    runs on the same ticks on both paths (every ``singularity_check_period`` good ticks, every tick while
    near the singular stretched-out pose, then every period again), and a NEAR_SINGULARITY tick says the same."""
    import dataclasses

    from wbc import ControlResult

    def make():  # a full pose task: near the stretched-out pose its rows nearly lose rank
        c = contacts_of(panda)["pyramid4"]()
        return regularised([frame_tasks(panda)["pose"](), PostureTask(panda.q0, weight=1e-3),
                            ContactForceTask(c, [0.5, -0.5, 15.0], kp=0.2, ki=5.0)], [c],
                           [TorqueLimits(panda.torque_limits)])

    py, nat = pair(panda, make, True)
    assert nat._fast_lane
    checks = {"python": [], "native": []}
    for ctrl in (py, nat):
        def counted(*args, _ctrl=ctrl, _original=type(ctrl).singularity_check):
            checks[_ctrl.path].append(k)
            return _original(_ctrl, *args)
        ctrl.singularity_check = counted  # the instance's own: the fast lane (decided from the class) stays
    states = [random_state(panda, rng) for _ in range(10)] + [near_stretched(panda, 1e-3)] * 4  # ρ ≈ 7e-4
    states += [random_state(panda, rng) for _ in range(16)]
    previous, statuses = None, []
    for k, (q, v) in enumerate(states):
        m = {"c": np.array([0.1, 0.2, 10.0])}
        a, b = py.compute(q, v, 0.001 * k, m), nat.compute(q, v, 0.001 * k, m)
        assert_same(a, b, f"tick {k}")
        assert type(b) is ControlResult
        for field in dataclasses.fields(ControlResult):
            x, y = getattr(a, field.name), getattr(b, field.name)
            if field.name in ("tau", "qdd"):
                assert type(y) is np.ndarray and y.dtype == np.float64 and y.shape == x.shape
            elif field.name == "forces":
                assert type(y) is dict and all(type(f) is np.ndarray and f.shape == (3,) for f in y.values())
            elif field.name == "timings":
                assert type(y) is dict and list(y) == ["update", "assembly", "solve", "inputs", "native_call", "total"]
                assert all(type(s) is float and 0.0 <= s < 1.0 for s in y.values()) and y["total"] >= y["native_call"]
            elif field.name != "path":
                assert y == x and type(y) is type(x), (field.name, x, y)
        if b.status == Status.OK:
            assert b.qdd.base is b.tau.base is b.forces["c"].base is nat.last_x
            assert nat.last_x is not nat._native.x and b.tau.flags.writeable
            assert previous is None or previous.tau.base is not b.tau.base
        previous = b
        statuses.append(b.status)
    assert checks["python"] == checks["native"] == [0, 10, 11, 12, 13, 14, 24], checks
    assert statuses[10:14] == [Status.NEAR_SINGULARITY] * 4 and set(statuses[:10] + statuses[14:]) == {Status.OK}
