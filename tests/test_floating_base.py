"""The QP on a floating-base robot (Solo-12 from example-robot-data): S = [0 I], four foot contacts.

Not a named robot yet (legged robots are a later issue); this checks that the core takes them as the
design says: the dynamics rows with the unactuated base, the posture and limit rows on the actuated
joints only, and the static oracle — standing still, the foot forces carry the weight and the torques
are what statics predicts."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from robots.panda import example_robot_data_dir
from tasks import (ContactForceTask, ForceRegularization, FrameTask, PointContact, PostureTask, TorqueLimits,
                   TorqueRegularization)
from wbc import QPController, Status

FEET = ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")


@pytest.fixture(scope="module")
def solo():
    urdf = example_robot_data_dir() / "robots" / "solo_description" / "robots" / "solo12.urdf"
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    data = model.createData()
    q = pin.neutral(model)
    q[2] = 0.3
    legs = np.array([0.0, 0.8, -1.6] * 4)
    q[7:] = legs
    pin.framesForwardKinematics(model, data, q)
    q[2] -= min(data.oMf[model.getFrameId(f)].translation[2] for f in FEET)  # feet on z = 0
    return model, q


def standing_controller(model, q, torque_weight=1e-6):
    contacts = [PointContact(f, f, np.eye(3), mu=0.8, n_facets=8, kd=0.0) for f in FEET]
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    base = data.oMf[model.getFrameId("base_link")]
    tasks = [FrameTask("base_link", position=base.translation.copy(), orientation=base.rotation.copy(), weight=1.0),
             PostureTask(q, weight=1e-3), TorqueRegularization(torque_weight), ForceRegularization(1e-6)]
    limits = np.full(12, 2.5)
    return QPController(model, tasks, contacts, [TorqueLimits(limits)], torque_limits=limits), contacts


def test_bare_model_torque_limits_skip_the_free_flyer(solo):
    model, q = solo
    ctrl = QPController(model, [PostureTask(q)])
    assert ctrl.na == 12 and ctrl.torque_limits.shape == (12,)


def test_standing_still_balances_the_weight(solo):
    model, q = solo
    ctrl, contacts = standing_controller(model, q)
    res = ctrl.compute(q, np.zeros(model.nv))
    assert res.status == Status.OK, res.message
    assert res.tau.shape == (12,)
    assert ctrl.formulation.dynamics_residual(ctrl.last_x) < 1e-8
    # Newton: the foot forces equal m (c̈ − g), c̈ the centre of mass acceleration of the solved q̈
    mass = pin.computeTotalMass(model)
    data = model.createData()
    pin.centerOfMass(model, data, q, np.zeros(model.nv), res.qdd)
    total = sum(res.forces[f] for f in FEET)
    np.testing.assert_allclose(total, mass * (data.acom[0] - model.gravity.linear), atol=1e-8)
    np.testing.assert_allclose(total, [0.0, 0.0, mass * 9.81], atol=1e-3)  # and it stands still: c̈ ≈ 0
    np.testing.assert_allclose(res.qdd, 0.0, atol=1e-4)
    # the dynamics with the solved q̈: the base rows are carried by the feet alone, the joints by τ too
    rnea = pin.rnea(model, data, q, np.zeros(model.nv), res.qdd)
    Jt_f = sum(pin.computeFrameJacobian(model, data, q, model.getFrameId(f), pin.LOCAL_WORLD_ALIGNED)[:3].T
               @ res.forces[f] for f in FEET)
    np.testing.assert_allclose(rnea[:6], Jt_f[:6], atol=1e-8)
    np.testing.assert_allclose(rnea[6:], res.tau + Jt_f[6:], atol=1e-8)
    for f in FEET:  # inside the friction pyramid
        fx, fy, fz = res.forces[f]
        assert fz > 0 and np.hypot(fx, fy) <= 0.8 * fz + 1e-9


def test_random_motion_keeps_the_dynamics(solo, rng):
    model, q = solo
    ctrl, _ = standing_controller(model, q)
    for _ in range(3):
        v = rng.uniform(-0.5, 0.5, model.nv)
        res = ctrl.compute(q, v)
        assert res.status == Status.OK
        data = model.createData()
        rnea = pin.rnea(model, data, q, v, res.qdd)
        Jt_f = sum(pin.computeFrameJacobian(model, data, q, model.getFrameId(f), pin.LOCAL_WORLD_ALIGNED)[:3].T
                   @ res.forces[f] for f in FEET)
        np.testing.assert_allclose(rnea, np.concatenate([np.zeros(6), res.tau]) + Jt_f, atol=1e-8)


def test_a_force_task_on_a_foot(solo):
    model, q = solo
    ctrl, contacts = standing_controller(model, q)
    tasks = list(ctrl.tasks) + [ContactForceTask(contacts[0], [0.0, 0.0, 10.0], weight=10.0)]
    ctrl2 = QPController(model, tasks, contacts, [TorqueLimits(np.full(12, 2.5))], torque_limits=np.full(12, 2.5))
    res = ctrl2.compute(q, np.zeros(model.nv))
    assert res.status == Status.OK
    assert res.forces["FL_FOOT"][2] == pytest.approx(10.0, abs=0.05)
