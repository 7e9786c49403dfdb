"""Cases shared by the tests of the closed-form laws (``wbc.hybrid.laws``), and the registry/interface tests.

The oracles here are independent of ``wbc.hybrid.laws``: M, h, J_c and J̇_c v come straight from pinocchio,
the constrained dynamics from one dense KKT solve.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robots
import wbc
from robots.planar import build_planar
from tasks import PointContact
from tests.conftest import cached_robot
from tests.oracles import kkt, null_projector
from wbc import Status
from wbc.hybrid import COMPARED_NAMES, CONTROLLER_NAMES, ExtraContact, HybridTask, make_controller
from wbc.hybrid.laws import KINEMATIC_LAWS, LAWS, PROJECTOR_LAWS, SELECTION_LAWS
from wbc.reference import sine_motion

WALL = robots.wall(x=1.8)
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
LAW_NAMES = tuple(LAWS)
FORCE_LAWS = ("raibert_craig", "fisher_mujtaba", "khatib", "yoshikawa", "west_asada", "aghili_force",
              "mistry_righetti_force")
MODEL_BASED_FORCE_LAWS = ("khatib", "yoshikawa", "aghili_force", "mistry_righetti_force")


def arm(name: str):
    return cached_robot(name, "wall")


def tool_pose(robot, q):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    f = data.oMf[robot.model.getFrameId(robot.tool_frame)]
    return f.translation.copy(), f.rotation.copy()


def dynamics(robot, q, v, normal=WALL.normal, frame=None):
    """(M, h, J_c, J̇_c v) from pinocchio, for the frictionless contact of ``frame`` (default: tool) along
    ``normal``; J_c = nᵀ J_lin (1 x n)."""
    model = robot.model
    data = model.createData()
    fid = model.getFrameId(frame or robot.tool_frame)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(model, data, q, v)
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    J = pin.computeFrameJacobian(model, data, q, fid, LWA)
    acc = pin.getFrameClassicalAcceleration(model, data, fid, LWA).linear
    n = np.asarray(normal, float)
    return M, h, (n @ J[:3]).reshape(1, -1), np.array([n @ acc])


def random_configuration(robot, rng, min_sin: float = 0.25):
    """A random q in ±π away from the arm's singularities (|sin q_i| ≥ min_sin for the elbow joints)."""
    while True:
        q = rng.uniform(-np.pi, np.pi, robot.nv)
        if np.all(np.abs(np.sin(q[1:])) >= min_sin):
            return q


def contact_case(name: str, rng, force: float = 10.0, speed: float = 0.5, offset: float = 0.01, t: float = 0.3,
                 surface=WALL, q=None, **task_kw):
    """(task, q, v, t): a random configuration, a motion reference (a sine about the tool position plus a
    small offset), the current tool orientation plus a small error, posture = q, and a random velocity that
    satisfies the contact (J_c v = 0)."""
    robot = arm(name)
    q = random_configuration(robot, rng) if q is None else np.asarray(q, float)
    p, R = tool_pose(robot, q)
    centre = p + offset * rng.normal(size=3) * np.array([1.0, 0.0, 1.0])
    tangent = np.cross([0.0, 1.0, 0.0], surface.normal)
    R_ref = pin.exp3(np.array([0.0, 0.02 * rng.normal(), 0.0])) @ R
    task = HybridTask(robot, surface, sine_motion(centre, tangent, 0.05, 0.5), R_ref, force, posture=q.copy(),
                          **task_kw)
    M, h, Jc, _ = dynamics(robot, q, np.zeros(robot.nv), surface.normal)
    v = null_projector(Jc) @ rng.normal(size=robot.nv) * speed
    return task, q, v, t


# --------------------------------------------------------------------------------------------------------
def test_registry_names_and_types():
    assert LAW_NAMES == ("raibert_craig", "fisher_mujtaba", "khatib", "yoshikawa", "west_asada", "aghili",
                         "aghili_force", "mistry_righetti", "mistry_righetti_force", "qr_id",
                         "raibert_craig_kinematic", "fisher_mujtaba_kinematic", "stiffness")
    assert CONTROLLER_NAMES == ("qp",) + LAW_NAMES
    assert COMPARED_NAMES == tuple(n for n in CONTROLLER_NAMES if n not in KINEMATIC_LAWS)
    assert set(SELECTION_LAWS) | set(PROJECTOR_LAWS) == set(LAW_NAMES)
    assert not set(SELECTION_LAWS) & set(PROJECTOR_LAWS)
    task, q, v, t = contact_case("planar_3r", np.random.default_rng(0))
    for name in CONTROLLER_NAMES:
        c = make_controller(name, task)
        assert isinstance(c, wbc.Controller)
        assert c.name == name
    assert isinstance(make_controller("qp", task), wbc.QPController)
    with pytest.raises(ValueError, match="unknown controller"):
        make_controller("hogan", task)


@pytest.mark.parametrize("robot_name", ["planar_2r", "planar_3r"])
def test_result_record(robot_name, rng):
    task, q, v, t = contact_case(robot_name, rng)
    M, h, Jc, Jdv = dynamics(arm(robot_name), q, v)
    for name in LAW_NAMES:
        r = make_controller(name, task).compute(q, v, t, {"tool": np.array([10.0, 0.0, 0.0])})
        assert r.status == Status.OK, (name, r.message)
        assert r.tau.shape == (task.robot.nv,) and np.all(np.isfinite(r.tau))
        assert set(r.forces) == {"tool"} and r.forces["tool"].shape == (1,)
        assert r.iterations == 0 and {"update", "assembly", "solve", "total"} <= set(r.timings)
        qdd, lam = kkt(M, h, r.tau, Jc, -Jdv)  # the prediction is the rigid-contact outcome of τ
        np.testing.assert_allclose(r.qdd, qdd, atol=1e-9 * max(1.0, np.abs(qdd).max()))
        np.testing.assert_allclose(r.forces["tool"], lam, atol=1e-9 * max(1.0, np.abs(lam).max()))


def test_planar_2r_drops_the_rotation_row():
    task, q, v, t = contact_case("planar_2r", np.random.default_rng(1))
    law = make_controller("khatib", task)
    assert law.dropped_rotation and law.k == 2 and list(law.rows6) == [0, 2]
    task3, *_ = contact_case("planar_3r", np.random.default_rng(1))
    law3 = make_controller("khatib", task3)
    assert not law3.dropped_rotation and law3.k == 3
    n = np.array([WALL.normal[0], WALL.normal[2], 0.0])  # the wall normal in (x, z, θ_y)
    np.testing.assert_allclose(law3.S @ n, n)  # S selects the normal ...
    np.testing.assert_allclose(law3.S @ np.array([0.0, 1.0, 0.0]), 0.0)  # ... and nothing of the tangent
    np.testing.assert_allclose(law3.S @ np.array([0.0, 0.0, 1.0]), 0.0)  # ... or of the rotation
    np.testing.assert_allclose(law3.S @ law3.S, law3.S)


def test_refusals():
    rng = np.random.default_rng(2)
    task, q, v, t = contact_case("planar_3r", rng)
    robot = task.robot
    # Raibert–Craig needs a square J: a planar 4R has a 3 x 4 task Jacobian
    arm4 = build_planar("planar_4r", (0.7,) * 4, (1.0,) * 4, (0.3, 0.5, 0.5, 0.5), surfaces=(WALL,))
    p4, R4 = tool_pose(arm4, arm4.q0)
    task4 = HybridTask(arm4, WALL, p4, R4, 5.0)
    for name in ("raibert_craig", "raibert_craig_kinematic"):
        with pytest.raises(ValueError, match="square"):
            make_controller(name, task4)
    for name in LAW_NAMES:
        if not name.startswith("raibert_craig"):
            assert make_controller(name, task4).compute(arm4.q0, np.zeros(4)).ok  # the others handle the redundant arm
    # selection-matrix laws: a contact away from the end effector, or two contacts
    elbow = PointContact.on_surface("elbow", "link3", WALL, plane=robot.plane)
    for name in SELECTION_LAWS:
        with pytest.raises(ValueError, match="end effector"):
            make_controller(name, task, contacts=[elbow])
        with pytest.raises(ValueError, match="2 contacts"):
            make_controller(name, task, contacts=[task.tool_contact(), elbow], force_references={"elbow": 1.0})
    # projector laws accept both (those that command forces need a reference for the extra contact)
    for name in PROJECTOR_LAWS:
        law = make_controller(name, task, contacts=[elbow], force_references={"elbow": 1.0})
        assert [c.name for c in law.contacts] == ["elbow"] and law.compute(q, np.zeros(3), t).ok, name
        if name.startswith("mistry_righetti"):  # two tangential task rows, one joint direction left: Λ_c singular
            with pytest.raises(ValueError, match="singular"):
                make_controller(name, task, contacts=[task.tool_contact(), elbow], force_references={"elbow": 1.0})
        else:
            law = make_controller(name, task, contacts=[task.tool_contact(), elbow], force_references={"elbow": 1.0})
            assert [c.name for c in law.contacts] == ["tool", "elbow"] and law.compute(q, np.zeros(3), t).ok, name
    for name in ("west_asada", "aghili_force", "mistry_righetti_force"):
        with pytest.raises(ValueError, match="no force reference"):
            make_controller(name, task, contacts=[elbow])
    # projector laws need a contact
    p, R = tool_pose(robot, q)
    free = HybridTask(robot, None, p, R)
    for name in PROJECTOR_LAWS:
        with pytest.raises(ValueError, match="needs a\\s+contact"):
            make_controller(name, free)
    for name in SELECTION_LAWS:  # S = 0 in free space: pure motion control
        c = make_controller(name, free)
        assert c.compute(q, np.zeros(3)).ok and not np.any(c.S)
    # a surface normal out of the motion plane of a planar arm
    tilted = robots.scene.Surface("tilted", (1.8, 0.0, 0.0), (-1.0, 0.3, 0.0))
    bad = HybridTask(robot, tilted, p, R)
    for name in LAW_NAMES:
        with pytest.raises(ValueError, match="motion plane"):
            make_controller(name, bad)


def test_status_paths():
    rng = np.random.default_rng(3)
    task, q, v, t = contact_case("planar_3r", rng)
    law = make_controller("aghili_force", task)
    assert law.compute(q * np.nan, v, t).status == Status.NONFINITE_STATE
    assert law.compute(q[:2], v, t).status == Status.BAD_STATE_SHAPE
    r = law.compute(q, v, t, {"tool": np.array([np.nan, 0, 0])})
    assert r.status == Status.NONFINITE_MEASUREMENT and r.ok
    bad = HybridTask(task.robot, WALL, lambda s: (np.full(3, np.nan if s > 0.1 else 0.0), np.zeros(3), np.zeros(3)),
                         task.orientation, 5.0)
    kb = make_controller("khatib", bad)
    r = kb.compute(q, v, 0.5)
    assert r.status == Status.NONFINITE_REFERENCE
    np.testing.assert_allclose(r.tau, kb.safe_torque(v))  # the documented fallback
    # Raibert–Craig at the stretched-out 2R: J is singular, the law reports it and falls back
    task2, *_ = contact_case("planar_2r", rng)
    rc = make_controller("raibert_craig", task2)
    r = rc.compute(np.array([0.3, 0.0]), np.zeros(2), 0.0)
    assert r.status == Status.LAW_FAILED and "singular" in r.message
    np.testing.assert_allclose(r.tau, rc.safe_torque(np.zeros(2)))


def test_force_pi_integrator():
    rng = np.random.default_rng(4)
    task, q, v, t = contact_case("planar_3r", rng, force=10.0, force_kp=0.5, force_ki=20.0)
    law = make_controller("aghili_force", task, dt=1e-3)
    n = np.asarray(WALL.normal)
    integral = 0.0
    for k, measured in enumerate([7.0, 8.0, 12.0]):
        r = law.compute(q, v, t, {"tool": measured * n + np.array([0.0, 0.0, 3.0])})  # tangential part ignored
        integral += (10.0 - measured) * 1e-3
        assert r.forces["tool"][0] == pytest.approx(10.0 + 0.5 * (10.0 - measured) + 20.0 * integral, abs=1e-12)
    law.reset()
    r = law.compute(q, v, t, {"tool": 10.0 * n})
    assert r.forces["tool"][0] == pytest.approx(10.0, abs=1e-12)
    r = law.compute(q, v, t)  # no measurement: feed-forward
    assert r.forces["tool"][0] == pytest.approx(10.0, abs=1e-12)


def test_kinematic_laws_joint_gain_inertia():
    task, q, v, t = contact_case("planar_3r", np.random.default_rng(5))
    M = pin.crba(task.robot.model, task.robot.model.createData(), task.posture)
    for name in ("raibert_craig", "fisher_mujtaba", "west_asada"):
        law = make_controller(name, task)
        np.testing.assert_allclose(law.inertia, np.full(3, np.mean(np.diag(M))))  # the cap does not bind here
        np.testing.assert_allclose(make_controller(name, task, inertia=2.0).inertia, np.full(3, 2.0))
        np.testing.assert_allclose(make_controller(name, task, inertia=[1.0, 2.0, 3.0]).inertia, [1.0, 2.0, 3.0])
        with pytest.raises(ValueError, match="inertia"):
            make_controller(name, task, inertia=-1.0)
    task.kd = task.kd_rot = 1000.0  # now the lightest joint's sampled damping limit binds
    law = make_controller("fisher_mujtaba", task)
    np.testing.assert_allclose(law.inertia, np.full(3, np.min(np.diag(M)) / (1000.0 * 1e-3)))


def test_extra_contacts_of_the_task():
    """``HybridTask.extra_contacts`` (contacts away from the tool) are modelled by the projector laws,
    with their force references, and refused by the selection-matrix laws."""
    rng = np.random.default_rng(6)
    task, q, v, t = contact_case("planar_3r", rng, force=12.0)
    floor = robots.scene.Surface("floor", (0.0, 0.0, -5.0), (0.0, 0.0, 1.0))
    task.extra_contacts = (ExtraContact(name="elbow", frame="link3", geom="rod3", surface=floor, radius=0.0,
                                        normal_force=lambda s: np.array([7.0])),)
    for name in SELECTION_LAWS:
        with pytest.raises(ValueError, match="2 contacts"):
            make_controller(name, task)
    law = make_controller("aghili_force", task)
    assert [c.name for c in law.contacts] == ["tool", "elbow"]
    tau, qdd, lam, d = law.evaluate(q, v, t)
    M, h, _, _ = dynamics(task.robot, q, v)
    qdd_o, lam_o = kkt(M, h, tau, d.Jc, d.b_c)
    np.testing.assert_allclose(lam_o, [12.0, 7.0], atol=1e-9 * 100)
    r = make_controller("qr_id", task).compute(q, v, t)
    assert r.ok and set(r.forces) == {"tool", "elbow"}


def test_stiffness_law_is_a_cartesian_spring_with_no_stiffness_along_the_normal():
    """Salisbury's law (docs/REFERENCES.md [4]) at rest with a constant position error e: τ = Jᵀ K_p e + Jᵀ S F,
    K_p = (I − S) Λ̄ k_p (I − S) — the normal component of e produces no torque, F = −n λ_d is the open-loop force —
    and Λ̄ defaults to the block means of diag((J M⁻¹ Jᵀ)⁻¹) at the posture (kg; kg m²)."""
    robot = arm("planar_2r")
    q = np.array([-0.5, 1.2])
    p, R = tool_pose(robot, q)
    _, _, Jc, _ = dynamics(robot, q, np.zeros(2))
    J = pin.computeFrameJacobian(robot.model, robot.model.createData(), q, robot.model.getFrameId("tool"), LWA)[[0, 2]]
    M = pin.crba(robot.model, robot.model.createData(), q)
    M = np.triu(M) + np.triu(M, 1).T
    lam_bar = np.mean(np.diag(np.linalg.inv(J @ np.linalg.solve(M, J.T))))
    e = np.array([0.03, 0.0, -0.02])  # along the wall normal (x) and along the wall (z)
    for surface, force in ((WALL, 7.0), (None, 0.0)):
        task = HybridTask(robot, surface, p + e, R, force, kp=50.0, kd=10.0, posture=q)
        law = make_controller("stiffness", task)
        assert law.task_inertia == pytest.approx(np.full(2, lam_bar), rel=1e-12)
        tau, *_ = law.evaluate(q, np.zeros(2), 0.0)
        keep = np.array([0.0, 1.0]) if surface is not None else np.ones(2)  # (I − S) in (x, z)
        expected = J.T @ (keep * lam_bar * 50.0 * e[[0, 2]])
        if surface is not None:
            expected = expected - Jc[0] * force  # Jᵀ S F = −J_cᵀ λ_d
        np.testing.assert_allclose(tau, expected, atol=1e-10)
    task = HybridTask(robot, WALL, p, R, 5.0, posture=q)
    with pytest.raises(ValueError, match="one value per block"):
        make_controller("stiffness", task, inertia=[1.0, 2.0])
    with pytest.raises(ValueError, match="> 0"):
        make_controller("stiffness", task, inertia=-1.0)
