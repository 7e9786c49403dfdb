"""The compiled tick against the Python formulation for SwingFootTask: the reference computed in C++ from the
swing's parameters, the start captured at lift-off into the task's own ``capture`` array (shared with the
C++ side), held before it, and forgotten by ``reset``.  Equal as in tests/test_native.py."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robots
from tasks import CoMTask, PointContact, PostureTask, SwingFootTask, TorqueLimits, TorqueRegularization
from tests.test_native import FEET, assert_same, pair
from wbc import native

pytestmark = pytest.mark.skipif(not native.AVAILABLE, reason=f"no native tick: {native.UNAVAILABLE}")

LIFT_OFF, TOUCH_DOWN = 0.01, 0.09  # s: the test runs 40 ticks, half of the swing


@pytest.fixture(scope="module")
def solo():
    return robots.load("solo12")


def three_feet_and_a_swing(solo, mask, orientation=None, start=None):
    """Solo-12 on three feet, the front-right one swinging 1 cm ahead with a 1 cm apex (gains that keep the
    torques within Solo's 2.7 N m: saturated, the QP is degenerate and its q̈ ill-determined)."""
    def make():
        floor = solo.surface("floor")
        stance = [PointContact.on_surface(f, f, floor, mu=0.8, offset=0.016, kp=10.0, kd=5.0)
                  for f in FEET if f != "FR_FOOT"]
        data = solo.model.createData()
        pin.framesForwardKinematics(solo.model, data, solo.q0)
        foot = data.oMf[solo.model.getFrameId("FR_FOOT")].translation
        pin.centerOfMass(solo.model, data, solo.q0)
        tasks = [CoMTask(data.com[0].copy(), kp=50.0, kd=10.0),
                 SwingFootTask("FR_FOOT", LIFT_OFF, TOUCH_DOWN, foot + [0.01, 0.0, 0.0], apex_height=0.01,
                               start=start, orientation=orientation, mask=mask, kp=100.0, kd=20.0),
                 PostureTask(solo.q0, weight=1e-3), TorqueRegularization(1e-5)]
        return tasks, stance, [TorqueLimits(solo.torque_limits)]
    return make


def run_both(solo, py, nat, ticks: int) -> None:
    q, v = solo.q0.copy(), np.zeros(solo.nv)
    for k in range(ticks):
        t = 1e-3 * k
        a, b = py.compute(q, v, t), nat.compute(q, v, t)
        assert_same(a, b, f"tick {k}")
        np.testing.assert_allclose(nat.tasks[1].capture, py.tasks[1].capture, rtol=0, atol=1e-12,
                                   err_msg=f"capture, tick {k}")
        v = v + 1e-3 * a.qdd
        q = pin.integrate(solo.model, q, 1e-3 * v)


@pytest.mark.parametrize("case", ["position", "pose_captured", "pose_given", "start_given"])
@pytest.mark.parametrize("eliminate", [False, True], ids=["tau_kept", "tau_eliminated"])
def test_swing_through_lift_off_and_reset(solo, case, eliminate):
    mask = (1, 1, 1, 0, 0, 0) if case in ("position", "start_given") else (1, 1, 1, 0, 0, 1)  # a yaw row: 3 joints
    orientation = np.eye(3) if case == "pose_given" else None
    start = None
    if case == "start_given":
        data = solo.model.createData()
        pin.framesForwardKinematics(solo.model, data, solo.q0)
        start = data.oMf[solo.model.getFrameId("FR_FOOT")].translation + [0.0, 0.0, 0.005]
    py, nat = pair(solo, three_feet_and_a_swing(solo, mask, orientation, start), eliminate)
    run_both(solo, py, nat, 40)  # held before lift-off at 10 ms, captured, swinging
    swing = nat.tasks[1]
    assert swing.start is not None and swing.capture[12] == 1.0
    py.reset(), nat.reset()
    assert (swing.start is None) == (start is None) and swing.capture[13] == 0.0
    run_both(solo, py, nat, 15)  # captured afresh after the reset
