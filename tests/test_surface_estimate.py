"""The online estimate of an unknown surface's normal (``wbc.hybrid.surface_estimate``): the estimator on the
forces and velocities of a tool sliding on a tilted rough plane (Coulomb's kinetic friction written out), the
pieces that read the estimate against the same pieces built on the tilted surface, and the closed loop in MuJoCo
on a wall tilted by 20° from what the controller believes.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

import robots
import scenarios
from tasks import FrameTask, PointContact
from tests.test_laws_cases import contact_case
from wbc.hybrid import make_controller
from wbc.hybrid.scenario import Variant
from wbc.hybrid.surface_estimate import NormalEstimator, SurfaceEstimate, angle_between
from wbc.hybrid.task import selection_matrix
from wbc.protocol import Layout, TickContext
from wbc.state import RobotState

DT = 1e-3
TILT = math.radians(20.0)


def sliding_on_a_tilted_plane(mu: float, seconds: float, f_n: float = 15.0, radius: float = 0.05, hz: float = 0.5):
    """(n, [(f, v)] per tick): a plane tilted by 20° about x, a tool circling on it (radius m, hz) pressed with f_n N,
    the force on the tool f_n (n − μ ŝ), ŝ = v / sqrt(‖v‖² + v_ε²) (the simulation's kinetic friction)."""
    R = pin.exp3(np.array([TILT, 0.0, 0.0]))
    t1, t2, n = R[:, 0], R[:, 1], R[:, 2]
    w = 2 * np.pi * hz
    ticks = []
    for k in range(int(round(seconds / DT))):
        t = k * DT
        v = radius * w * (-np.sin(w * t) * t1 + np.cos(w * t) * t2)
        s = v / np.sqrt(v @ v + 0.01 ** 2)
        ticks.append((f_n * (n - mu * s), v))
    return n, ticks


def test_estimator_converges_on_a_tilted_rough_plane():
    """μ = 0.3 tilts the measured force by atan(0.3) = 16.7° from the normal; the estimate (force minus friction,
    velocity orthogonal) starts from the believed +z and is within 0.05° of the real normal from the 5th tick on,
    confident from then on; with the force cue alone too."""
    n, ticks = sliding_on_a_tilted_plane(0.3, 0.3)
    f0 = ticks[0][0]
    assert math.degrees(angle_between(f0, n)) == pytest.approx(math.degrees(math.atan(0.3)), abs=0.05)
    for beta in (1.0, 0.0):
        est = NormalEstimator([0.0, 0.0, 1.0], velocity_weight=beta)
        history = [est.update(f, v, DT) for f, v in ticks]
        assert max(math.degrees(angle_between(h[0], n)) for h in history[5:]) < 0.05
        assert min(h[1] for h in history[5:]) > 0.5 and history[-1][1] > 0.9
        assert history[0][1] < 0.5  # one tick is not enough to be confident
        raw = NormalEstimator([0.0, 0.0, 1.0], velocity_weight=0.0, slip_velocity=1e6)  # no friction removal
        for f, v in ticks:
            out = raw.update(f, v, DT)
        assert math.degrees(angle_between(out[0], n)) > 10.0  # the raw force direction is off by up to 16.7°


def test_the_velocity_cue_alone_finds_the_plane():
    """A force that says the believed +z, and velocity cues weighted 1000 times more: the sliding velocities of the
    circle span the real plane, and their null space is its normal ([63]'s idea)."""
    n, ticks = sliding_on_a_tilted_plane(0.0, 2.0)
    z = np.array([0.0, 0.0, 1.0])
    est = NormalEstimator(z, max_velocity_angle=90.0, velocity_weight=1e3)
    for f, v in ticks:
        out = est.update(15.0 * z, v, DT)
    assert math.degrees(angle_between(out[0], n)) < 0.5  # T_f = 50 ms sees a 9° arc of the 2 s circle
    assert out[1] > 0.5


def test_prior_gating_and_plane():
    est = NormalEstimator([-1.0, 0.0, 0.0], plane=(0, 2))
    n, c = est.update(np.zeros(3), np.array([0.0, 0.0, 0.2]), DT)  # free space: no information
    np.testing.assert_allclose(n, [-1.0, 0.0, 0.0])
    assert c < 0.01
    f = 10.0 * np.array([-np.cos(0.3), 0.0, np.sin(0.3)])
    bounce = 0.5 * f / np.linalg.norm(f)  # moving along the normal: a bounce is no tangential velocity
    for _ in range(100):
        n, c = est.update(f, bounce, DT)
    assert math.degrees(angle_between(n, f)) < 0.01 and c > 0.85  # the prior w₀ = 1e-4 biases it by 0.002°
    n, c = est.update(np.array([-10.0, 3.0, 0.0]), np.zeros(3), DT)  # an out-of-plane force: the estimate stays in plane
    assert n[1] == 0.0
    with pytest.raises(ValueError):
        NormalEstimator([0.0, 1.0, 0.0], plane=(0, 2))


def test_the_readers_follow_the_estimate(rng):
    """After ``set_normal``, the contact (basis, J_c, b_c), the QP's motion task (rows on the tangent axes) and the
    laws' S are those built from the tilted surface itself (each formula in its one place)."""
    task, q, v, t = contact_case("planar_3r", rng)
    estimate = SurfaceEstimate(task.surface, task.robot.plane)
    task = dataclasses.replace(task, surface_estimate=estimate)
    tilted = robots.wall(x=1.8)
    R = pin.exp3(np.array([0.0, TILT, 0.0]))
    tilted = dataclasses.replace(tilted, normal=tuple(R @ np.asarray(tilted.normal)))
    state = RobotState(task.robot.model)
    layout = Layout(nv=task.robot.nv, na=task.robot.nv)
    layout.contact_offsets["tool"], layout.contact_dims["tool"] = 0, 1
    contact, motion = task.tool_contact(), task.motion_task(axes=task.surface_rotation, mask=(1, 0, 0, 0, 1, 0),
                                                            follow_surface=True)
    reference = PointContact.on_surface("tool", task.tool_frame, tilted, plane=task.robot.plane,
                                        offset=task.robot.tool_radius, kd=task.contact_kd)
    frame = FrameTask(task.tool_frame, position=task.motion, orientation=task.orientation, mask=(1, 0, 0, 0, 1, 0),
                      axes=tilted.rotation, kp=task.gains[0], kd=task.gains[1])
    for piece in (contact, motion, reference, frame):
        piece.bind(layout, state)
    law = make_controller("khatib", task)
    estimate.set_normal(tilted.normal)
    state.update(q, v)
    rows = [np.zeros((1, task.robot.nv)), np.zeros(1)]
    rows_ref = [np.zeros((1, task.robot.nv)), np.zeros(1)]
    contact.motion_rows(state, *rows)
    reference.motion_rows(state, *rows_ref)
    np.testing.assert_allclose(contact.basis, reference.basis, atol=1e-15)
    np.testing.assert_allclose(rows[0], rows_ref[0], atol=1e-12)
    np.testing.assert_allclose(rows[1], rows_ref[1], atol=1e-12)
    tick = TickContext(t=t, measured={}, dt=DT)
    A, b = np.zeros((2, layout.nx)), np.zeros(2)
    A_ref, b_ref = np.zeros((2, layout.nx)), np.zeros(2)
    motion.fill(state, tick, A, b)
    frame.fill(state, tick, A_ref, b_ref)
    np.testing.assert_allclose(A, A_ref, atol=1e-12)
    np.testing.assert_allclose(b, b_ref, atol=1e-9)
    d = law.quantities(q, v, t, {})
    np.testing.assert_allclose(d.S, selection_matrix(tilted.normal, law.rows6), atol=1e-15)
    np.testing.assert_allclose(d.Jc, rows_ref[0], atol=1e-12)


def test_the_online_estimate_converges_on_a_tilted_wall():
    """The wall tilted by 20° about the tool's start centre, the QP believing it upright: with the estimate the
    normal the controller uses is within 1° of the real one by 0.2 s and within 0.05° at 0.7 s, and the force and
    motion errors against the real surface (0.5-0.8 s) are smaller than with the believed normal."""
    scenario = scenarios.load("wall")
    out = {}
    for estimate in (False, True):
        captured: dict = {}

        def watch(robot, controller, q0, captured=captured):
            captured["c"], captured["robot"] = controller, robot

        variant = Variant(surface_tilt_rad=TILT, surface_tilt_about_tool=True, normal_estimate=estimate,
                          force_feedback=True)
        _, log = scenario.simulate("qp", variant, 0.8, watch=watch)
        n = np.asarray(captured["robot"].surfaces[0].normal)
        assert math.degrees(angle_between(n, scenario.surface(0.0).normal)) == pytest.approx(20.0)
        after = log.t >= 0.5
        f_err = log.measured["tool"][after] @ n - log.references["force"][after, 0]
        err = (log.tool - log.references["position"])[after]
        out[estimate] = (np.sqrt(np.mean(f_err ** 2)), np.sqrt(np.mean(np.sum((err - np.outer(err @ n, n)) ** 2, 1))))
        if estimate:
            history = captured["c"].history
            angle = {round(h[0], 6): math.degrees(angle_between(h[1], n)) for h in history}
            assert max(a for t, a in angle.items() if t >= 0.2) < 1.0
            assert max(a for t, a in angle.items() if t >= 0.7) < 0.05
            assert angle[0.0] == pytest.approx(20.0, abs=0.5)  # it starts from the belief
    assert out[True][0] < 0.6 * out[False][0]
    assert out[True][1] < 0.01 * out[False][1]
