"""Bad input: clear errors at construction; inside the loop, a safe torque and a status, never a raise."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robots
from tasks import (ContactForceTask, FramePositionTask, FrameTask, JointPositionLimits, JointVelocityLimits,
                   PointContact, PostureTask, TorqueLimits, TorqueRegularization)
from tests.conftest import cached_robot
from tests.test_qp_physics import wall_controller
from wbc import QPController, Status
from wbc.controller import SAFE_DAMPING
from wbc.hybrid import HybridTask

NORMAL = np.array([[0.0], [0.0], [1.0]])


def build(tasks, contacts=(), constraints=(), robot_name="planar_3r"):
    return QPController(cached_robot(robot_name), tasks, contacts, constraints)


def test_unknown_frame():
    with pytest.raises(ValueError, match="unknown frame 'hand'"):
        build([FramePositionTask("hand", [1.0, 0.0, 0.0])])


def test_unknown_joint():
    with pytest.raises(ValueError, match="unknown joint 'elbow'"):
        build([PostureTask(np.zeros(3), joints=["joint1", "elbow"])])


@pytest.mark.parametrize("make, message", [
    (lambda: build([PostureTask(np.zeros(5))]), "reference must have nq=3"),
    (lambda: build([FramePositionTask("tool", [1.0, 0.0])]), "must have 3 entries"),
    (lambda: build([FrameTask("tool", position=[1, 0, 0], mask=(1, 1, 1))]), "mask needs six flags"),
    (lambda: build([PostureTask(np.zeros(3))], (), [TorqueLimits([10.0, 10.0])]), "limits must have 3 entries"),
    (lambda: build([PostureTask(np.zeros(3))], [PointContact("c", "tool", np.ones((2, 1)))]), "basis must be 3 x 1"),
    (lambda: build([PostureTask(np.zeros(3), kp=[1.0, 2.0])]), "kp needs 1 or 3 values"),
])
def test_wrong_dimensions(make, message):
    with pytest.raises(ValueError, match=message):
        make()


@pytest.mark.parametrize("make, message", [
    (lambda: FramePositionTask("tool", [np.nan, 0.0, 0.0]), "not finite"),
    (lambda: PostureTask(np.array([0.0, np.inf, 0.0])), "not finite"),
    (lambda: ContactForceTask(PointContact("c", "tool", NORMAL), [np.nan]), "not finite"),
    (lambda: FrameTask("tool", orientation=np.full((3, 3), np.nan), mask=(0, 0, 0, 1, 1, 1)), "rotation"),
])
def test_non_finite_references(make, message):
    with pytest.raises(ValueError, match=message):
        build([make()])


@pytest.mark.parametrize("make, message", [
    (lambda: PostureTask(np.zeros(3), weight=-1.0), "weight must be finite and >= 0"),
    (lambda: TorqueRegularization(weight=np.nan), "weight must be finite and >= 0"),
    (lambda: FramePositionTask("tool", [1, 0, 0], kp=-5.0), "gain kp must be finite and >= 0"),
    (lambda: PostureTask(np.zeros(3), kd=-1.0), "gain kd"),
    (lambda: ContactForceTask(PointContact("c", "tool", NORMAL), [1.0], ki=-1.0), "gain ki"),
])
def test_negative_weights_and_gains(make, message):
    with pytest.raises(ValueError, match=message):
        build([make()])


def test_friction_coefficient_must_be_positive():
    basis = np.eye(3)
    for mu in (0.0, -0.3, np.nan):
        with pytest.raises(ValueError, match="friction coefficient mu must be > 0"):
            PointContact("c", "tool", basis, mu=mu)
    with pytest.raises(ValueError, match="friction mu must be finite and >= 0"):
        robots.wall(mu=-1.0)


def test_inconsistent_limits():
    with pytest.raises(ValueError, match="inconsistent limits"):
        build([PostureTask(np.zeros(3))], (), [JointPositionLimits([0.0, 0.0, 1.0], [1.0, 1.0, 0.5])])
    with pytest.raises(ValueError, match="velocity limits must be > 0"):
        build([PostureTask(np.zeros(3))], (), [JointVelocityLimits([1.0, 0.0, 1.0])])
    with pytest.raises(ValueError, match="normal-force bounds need 0 <= f_min <= f_max"):
        PointContact("c", "tool", NORMAL, f_min=10.0, f_max=5.0)
    with pytest.raises(ValueError, match="torque limits must be > 0"):
        build([PostureTask(np.zeros(3))], (), [TorqueLimits([1.0, -1.0, 1.0])])


def test_duplicate_and_unknown_contacts():
    c = PointContact("c", "tool", NORMAL)
    with pytest.raises(ValueError, match="contact names must be unique"):
        build([PostureTask(np.zeros(3))], [c, PointContact("c", "tool", NORMAL)])
    with pytest.raises(ValueError, match="unknown contact 'c'"):
        build([ContactForceTask(c, [1.0])])  # the force task's contact was not given to the controller


def test_hybrid_task_checks():
    robot = cached_robot("planar_3r", "wall")
    with pytest.raises(ValueError, match="gain kp must be finite"):
        HybridTask(robot, robot.surface("wall"), [1.78, 0, -0.6], np.eye(3), kp=-1.0)
    with pytest.raises(ValueError, match="rotation matrix"):
        HybridTask(robot, robot.surface("wall"), [1.78, 0, -0.6], np.ones((3, 3)))
    with pytest.raises(ValueError, match="control period dt must be > 0"):
        QPController(robot, [PostureTask(robot.q0)], dt=0.0)


@pytest.mark.parametrize("bad", ["nan_q", "inf_v", "short_q", "nan_t"])
def test_non_finite_state_returns_safe_torque(bad):
    robot = cached_robot("planar_3r", "wall")
    ctrl, q = wall_controller(robot)
    v = np.array([0.3, -0.2, 0.1])
    good = ctrl.compute(q, v, 0.0)  # one finite tick: the safe torque holds against gravity at this q
    assert good.status == Status.OK
    args = {"nan_q": (np.array([np.nan, 0, 0]), v, 0.0), "inf_v": (q, np.array([0, np.inf, 0]), 0.0),
            "short_q": (q[:2], v, 0.0), "nan_t": (q, v, np.nan)}[bad]
    res = ctrl.compute(*args)
    assert res.status in (Status.NONFINITE_STATE, Status.BAD_STATE_SHAPE)
    assert not res.ok and res.message
    g = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
    expected = g if bad == "inf_v" else g - SAFE_DAMPING * v  # damping only on a finite v
    np.testing.assert_allclose(res.tau, expected, atol=1e-12)
    assert np.all(np.isfinite(res.qdd) == False)  # noqa: E712 - the controller does not pretend to know q̈


def test_safe_torque_before_any_finite_state_is_zero():
    robot = cached_robot("planar_3r", "wall")
    ctrl, _ = wall_controller(robot)
    res = ctrl.compute(np.full(3, np.nan), np.zeros(3))
    assert res.status == Status.NONFINITE_STATE
    np.testing.assert_array_equal(res.tau, np.zeros(3))


def test_non_finite_reference_at_run_time_is_caught():
    robot = cached_robot("planar_3r")
    flip = {"bad": False}
    task = FramePositionTask("tool", lambda t: (np.array([np.nan if flip["bad"] else 1.0, 0, 0]),) + (np.zeros(3),) * 2,
                             mask=(1, 0, 1))
    ctrl = QPController(robot, [task, PostureTask(robot.q0)])
    assert ctrl.compute(robot.q0, np.zeros(3)).ok
    flip["bad"] = True
    res = ctrl.compute(robot.q0, np.zeros(3))
    assert res.status == Status.NONFINITE_REFERENCE and "position_task[tool]" in res.message


def test_non_finite_measurement_is_ignored_not_fatal():
    robot = cached_robot("planar_3r", "wall")
    ctrl, q = wall_controller(robot)
    res = ctrl.compute(q, np.zeros(3), 0.0, {"tool": np.array([np.nan, 0.0, 0.0])})
    assert res.status == Status.NONFINITE_MEASUREMENT and res.ok
    np.testing.assert_allclose(res.forces["tool"], [10.0], atol=1e-4)


def test_solver_failure_returns_safe_torque():
    """An infeasible tick (torque bounds that cannot meet the dynamics) is reported, not raised."""
    robot = cached_robot("planar_3r")
    ctrl = QPController(robot, [PostureTask(robot.q0, weight=1.0)], [PointContact("c", "tool", NORMAL, bilateral=True)],
                        [TorqueLimits(np.full(3, 0.5)), JointPositionLimits([-0.1] * 3, [0.1] * 3)],
                        torque_limits=np.full(3, 0.5))
    res = ctrl.compute(np.array([2.0, 0.0, 0.0]), np.array([50.0, 0.0, 0.0]))
    assert res.status == Status.SOLVER_FAILED
    assert np.all(np.abs(res.tau) <= 0.5) and np.all(np.isfinite(res.tau))
    # and the same controller recovers at the next feasible tick
    assert ctrl.compute(np.zeros(3), np.zeros(3)).status == Status.OK


def test_malformed_velocity_after_a_good_tick_does_not_raise():
    robot = cached_robot("planar_3r", "wall")
    ctrl, q = wall_controller(robot)
    assert ctrl.compute(q, np.zeros(3)).ok
    res = ctrl.compute(q, [0.0, [1.0, 2.0], 0.0])  # a ragged velocity: not even an array
    assert res.status == Status.INTERNAL_ERROR and "sequence" in res.message
    g = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
    np.testing.assert_allclose(res.tau, g, atol=1e-12)  # gravity compensation, no damping on a bad v


def test_safe_torque_uses_the_current_configuration_when_only_v_is_bad():
    robot = cached_robot("planar_3r", "wall")
    ctrl, q = wall_controller(robot)
    ctrl.compute(q, np.zeros(3))
    q2 = q + np.array([0.5, -0.4, 0.3])
    res = ctrl.compute(q2, np.array([np.inf, 0.0, 0.0]))
    assert res.status == Status.NONFINITE_STATE
    np.testing.assert_allclose(res.tau, pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q2),
                               atol=1e-12)


@pytest.mark.parametrize("weight", [-1.0, np.nan, np.inf])
def test_task_weight_changed_at_run_time_is_checked(weight):
    robot = cached_robot("planar_3r", "wall")
    ctrl, q = wall_controller(robot)
    ctrl.tasks[1].weight = weight
    res = ctrl.compute(q, np.zeros(3))
    assert res.status == Status.INVALID_TASK and "frame_task[tool]" in res.message


def test_malformed_measurements_are_ignored():
    robot = cached_robot("planar_3r", "wall")
    ctrl, q = wall_controller(robot)
    for bad in ([1.0, 2.0], "abc", None, [np.nan, 0.0, 0.0]):
        res = ctrl.compute(q, np.zeros(3), 0.0, {"tool": bad})
        assert res.status == Status.NONFINITE_MEASUREMENT and res.ok


def test_a_failing_solve_is_bounded_in_iterations():
    """A badly scaled problem (posture weight 1e-9 against a 6-D frame task on the Panda) is reported as
    solver_failed after a bounded number of iterations, not after tens of thousands."""
    robot = cached_robot("panda")
    task = FrameTask("tool", position=lambda t: (np.array([0.4, 0.1, 0.5]), np.array([0.1, 0, 0]), np.zeros(3)),
                     orientation=np.eye(3), mask=(1, 0, 1, 0, 1, 1), kp=[10, 20, 30, 40, 50, 60], weight=1.0)
    ctrl = QPController(robot, [task, PostureTask(robot.q0, weight=1e-9)], [], [TorqueLimits(robot.torque_limits * 1e3)])
    rng = np.random.default_rng(1)
    res = ctrl.compute(robot.q0 + rng.uniform(-0.3, 0.3, 7), rng.uniform(-1, 1, 7))
    assert res.status == Status.SOLVER_FAILED
    assert 0 < res.iterations <= 2 * 300 * 20  # at most two capped attempts (warm, then cold)
