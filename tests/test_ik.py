"""Inverse kinematics used to place scenarios: reaches the target, respects joint limits."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from tests.conftest import cached_robot
from wbc.ik import solve_ik


def test_panda_solution_near_a_limit_that_is_not_centred_on_zero():
    """Panda joint 6 lives in [-0.0175, 3.7525]: a solution at 3.4 rad must not be wrapped to -2.88."""
    robot = cached_robot("panda")
    q_true = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 3.4, np.pi / 4])
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q_true)
    target = data.oMf[robot.model.getFrameId("tool")]
    q = solve_ik(robot.model, "tool", target.translation, target.rotation, q_init=q_true + 0.05)
    assert robot.model.lowerPositionLimit[5] <= q[5] <= robot.model.upperPositionLimit[5]
    pin.framesForwardKinematics(robot.model, data, q)
    np.testing.assert_allclose(data.oMf[robot.model.getFrameId("tool")].translation, target.translation, atol=1e-9)


def test_planar_angles_are_brought_back_by_whole_turns():
    robot = cached_robot("planar_3r")
    q = solve_ik(robot.model, "tool", [1.78, 0.0, 0.3], np.eye(3), q_init=np.array([0.8, -2.3, 1.5]) + 40 * np.pi,
                 rows=[0, 2, 4])
    assert np.all(np.abs(q) <= np.pi)


def test_unreachable_target_says_so():
    with pytest.raises(ValueError, match="did not converge"):
        solve_ik(cached_robot("planar_2r").model, "tool", [5.0, 0.0, 0.0], q_init=np.zeros(2), iterations=50)
