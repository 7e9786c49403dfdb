"""The QP near a kinematic singularity (docs/REFERENCES.md [28]): the planar 3R stretched against the wall
(``scenarios/singularity.py``).  Its conditioning ρ is σ_min/σ_max of the contact and motion rows, which on
the wall are ± the rows (x, z, θ_y) of the tool's task Jacobian: ρ equals σ_min(J)/σ_max(J) exactly.  Far from
the singularity every tick is OK; near it every tick is NEAR_SINGULARITY (a good tick: the QP's own,
finite, within the torque limits, and saying which rows and how far), reported within
``singularity_check_period`` ticks of getting there; when the reference leaves the workspace the QP's torques
stay within their limits while the laws' do not."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from scenarios import singularity
from wbc import QPController, Status, native
from wbc.hybrid import make_controller
from wbc.hybrid.scenario import Variant


def stretched_qp(distance: float):
    scenario = singularity.stretched_scenario(distance)
    robot, task, q0 = scenario.build(Variant(), 1.0)
    return scenario, robot, make_controller("qp", task), q0


def test_closed_form_stretch():
    """wrist_ik puts the tool d short of the reach with the last link horizontal; σ_min(J) ∝ √d."""
    _, robot, _, q0 = stretched_qp(1e-3)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q0)
    oMf = data.oMf[robot.model.getFrameId("tool")]
    np.testing.assert_allclose(oMf.translation, [3.0 - 1e-3, 0.0, 0.0], atol=1e-10)
    np.testing.assert_allclose(oMf.rotation, np.eye(3), atol=1e-10)
    s = [singularity.task_sigma_min(robot, singularity.wrist_ik(3.0 - d, 0.0)) for d in (1e-2, 1e-4)]
    assert s[0] / s[1] == pytest.approx(10.0, rel=0.02)
    assert singularity.wrist_ik(3.0 - 1e-4, 0.05) is None  # above √(4d − d²) = 0.02 m: out of reach


@pytest.mark.parametrize("distance", [0.3, 3e-3, 3e-4])
def test_conditioning_is_the_task_jacobian_s(distance):
    _, robot, qp, q0 = stretched_qp(distance)
    res = qp.compute(q0, np.zeros(3), 0.0)
    cond = qp.conditioning()
    data = robot.model.createData()
    J = pin.computeFrameJacobian(robot.model, data, q0, robot.model.getFrameId("tool"),
                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[[0, 2, 4]]
    s = np.linalg.svd(J, compute_uv=False)
    assert cond.ratio == pytest.approx(s[-1] / s[0], rel=1e-9)
    assert cond.sigma_min == pytest.approx(s[-1], rel=1e-9)
    near = s[-1] / s[0] < qp.singularity_tolerance
    assert res.status == (Status.NEAR_SINGULARITY if near else Status.OK) and res.ok
    if near:  # the lost direction is the force direction, x: mostly the contact's row
        assert "contact 'tool'" in cond.rows and "contact 'tool'" in res.message
        assert f"σ_min/σ_max = {cond.ratio:.3g}" in res.message and "missed by (‖A x − b‖): tool_motion" in res.message


@pytest.mark.parametrize("path", ["python", "native"])
def test_reported_at_the_exact_singularity(path):
    """At the exactly stretched-out pose q = 0, σ_min(J) = 0: a zero that no threshold on the singular values of
    one configuration tells from the structural zeros of the rows (the design rank does, wbc/conditioning.py;
    the check said OK there before, with ρ = 0.147).  Now NEAR_SINGULARITY with ρ = 0 on either path, the lost
    direction mostly the contact's."""
    _, robot, qp, _ = stretched_qp(3e-4)
    if path == "python":
        qp = QPController(robot, qp.tasks, qp.contacts, qp.formulation.constraints, dt=qp.dt, path="python")
    elif not native.AVAILABLE:
        pytest.skip(f"no native tick: {native.UNAVAILABLE}")
    res = qp.compute(np.zeros(3), np.zeros(3), 0.0)
    cond = qp.conditioning()
    assert qp.path == path and res.ok and res.status == Status.NEAR_SINGULARITY, res.message
    assert cond.ratio < 1e-12 and "contact 'tool'" in cond.rows and "σ_min/σ_max = " in res.message


def test_reported_within_the_check_period_and_every_tick_while_near():
    _, _, qp, q_near = stretched_qp(3e-4)
    _, _, _, q_far = stretched_qp(0.3)
    v = np.zeros(3)
    assert qp.compute(q_far, v, 0.0).status == Status.OK
    statuses = [qp.compute(q_near, v, 1e-3 * k).status for k in range(1, 2 * qp.singularity_check_period)]
    first = statuses.index(Status.NEAR_SINGULARITY)
    assert first < qp.singularity_check_period  # the check is due at most a period after the last one
    assert all(s == Status.NEAR_SINGULARITY for s in statuses[first:])  # ... and then every tick
    assert all(s == Status.OK for s in statuses[:first])
    qp.reset()
    assert qp.compute(q_far, v, 0.0).status == Status.OK  # and it clears as soon as the arm is away


def test_qp_degrades_gracefully_towards_the_stretched_arm():
    """Far: OK ticks, errors small.  Near (σ_min/σ_max ≈ 3e-3): NEAR_SINGULARITY on every tick, force and motion
    still met.  Reference out of reach (√(4d − d²) < its 2 cm sine): the QP loses the force too, but its torques
    stay finite and within the limits (an infeasible tick is RELAXED, never the safe torque) and it says
    NEAR_SINGULARITY on almost every tick (not while the bouncing arm is bent away from the stretch), while
    Raibert–Craig's torques run far beyond the limits and lose the wall."""
    out = {}
    for d in (0.3, 3e-4, 3e-5):
        scenario = singularity.stretched_scenario(d)
        for name in ("qp", "raibert_craig") if d == 3e-5 else ("qp",):
            m, log = scenario.simulate(name, Variant(), 0.8)
            out[name, d] = (m, log)
    m, log = out["qp", 0.3]
    assert set(log.status) == {"ok"} and m["force_rms_N"] < 0.01 and m["motion_rms_m"] < 1e-4
    m, log = out["qp", 3e-4]
    assert set(log.status) == {"near_singularity"} and m["failed_ticks"] == 0
    assert m["force_rms_N"] < 0.1 and m["motion_rms_m"] < 1e-3
    m, log = out["qp", 3e-5]  # out of reach: the QP cannot hold the force either (it bounces on the wall) ...
    limits = singularity.robots.load("planar_3r").torque_limits
    assert m["force_rms_N"] > singularity.FORCE_BREAK
    assert np.all(np.isfinite(log.tau)) and np.all(np.abs(log.tau) <= limits + 1e-6)  # ... but within its limits,
    assert m["torque_violation"] == 0.0 and set(log.status) <= {"ok", "near_singularity", "relaxed"}  # never the safe torque,
    assert np.mean(log.status == "near_singularity") > 0.9  # and it says so
    rc, _ = out["raibert_craig", 3e-5]
    assert rc["peak_torque_Nm"] > 10 * limits.max() and rc["contact_loss"] > 0.5


def test_script_table(tmp_path):
    path = tmp_path / "s.json"
    singularity.main(["--controller", "qp,raibert_craig", "--distances", "0.01,0.0003", "--duration", "0.7",
                      "--json", str(path)])
    data = json.loads(path.read_text())
    assert set(data) == {"geometry", "controllers", "settings", "breakdown"}
    g = data["geometry"]
    assert list(g) == ["d=0.01", "d=0.0003"] and g["d=0.01"]["sigma_min_start"] > g["d=0.0003"]["sigma_min_start"]
    qp = data["controllers"]["qp"]
    assert qp["d=0.01"]["near_singularity_ticks"] == 0 < qp["d=0.0003"]["near_singularity_ticks"]
    assert data["breakdown"]["qp"]["breaks_down_at"] is None
    rc = data["breakdown"]["raibert_craig"]
    assert rc["breaks_down_at"] == "d=0.0003" and "torque limits" in rc["why"]
