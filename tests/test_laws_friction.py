"""The laws with the QP's kinetic-friction model (``friction=True``, ``<law>_friction``) against an oracle: the
sliding contact's dynamics M q̈ + h = τ + J_fᵀλ, J_c q̈ = b_c, solved by a dense KKT system, with
J_f = (n − μ ŝ)ᵀ J_lin written out from pinocchio's frame Jacobian and velocity (the Coulomb force of a tool sliding
with velocity v_t: −μ f_n v_t / sqrt(‖v_t‖² + v_ε²)), on the planar arms against a rough wall (μ = 0.3), at random
states sliding along it (J_c v = 0).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robots
from tests.oracles import kkt
from tests.test_laws_cases import LWA, contact_case, dynamics
from wbc.hybrid import make_controller
from wbc.hybrid.laws import LAWS

MU = 0.3
ROUGH = robots.wall(x=1.8, mu=MU)
SLIP = 0.01  # m/s: tasks.PointContact's default slip_velocity, the regularisation of the sliding direction
TOL = 1e-8
N_STATES = 6
PROJECTOR = ("aghili", "aghili_force", "mistry_righetti", "mistry_righetti_force", "qr_id")
FEEDFORWARD = ("raibert_craig", "fisher_mujtaba", "khatib", "yoshikawa", "west_asada")


def close(a, b, tol=TOL):
    scale = max(1.0, np.abs(a).max(initial=0.0), np.abs(b).max(initial=0.0))
    np.testing.assert_allclose(a, b, rtol=0, atol=tol * scale)


def sliding_rows(robot, q, v, normal=ROUGH.normal, mu=MU):
    """(M, h, J_c, b_c, J_f, ŝ): pinocchio's dynamics and tool rows, J_f = (n − μ ŝ)ᵀ J_lin with
    ŝ = v_t / sqrt(‖v_t‖² + v_ε²), v_t the tool's tangential velocity."""
    M, h, Jc, Jdv = dynamics(robot, q, v, normal)
    data = robot.model.createData()
    J = pin.computeFrameJacobian(robot.model, data, q, robot.model.getFrameId(robot.tool_frame), LWA)[:3]
    n = np.asarray(normal, float)
    vel = J @ v
    v_t = vel - n * (n @ vel)
    s_hat = v_t / np.sqrt(v_t @ v_t + SLIP ** 2)
    return M, h, Jc, -Jdv, ((n - mu * s_hat) @ J).reshape(1, -1), J, s_hat


def cases(name, rng):
    for _ in range(N_STATES):
        task, q, v, t = contact_case(name, rng, surface=ROUGH)
        yield task, q, v, t


def test_friction_model_names_and_contact(rng):
    task, q, v, t = contact_case("planar_3r", rng, surface=ROUGH)
    for name in LAWS:
        law = make_controller(name, task, friction=True)
        assert law.name == f"{name}_friction" and law.friction_model
        (c,) = law.contacts
        assert c.sliding_mu == MU and c.dim == 1  # the task's sliding contact: the QP's model
        default = make_controller(name, task)
        assert default.name == name and default.contacts[0].sliding_mu == 0.0
    M, h, Jc, b_c, Jf, *_ = sliding_rows(task.robot, q, v)
    d = make_controller("khatib", task, friction=True).quantities(q, v, t, {})
    close(d.Jf, Jf)
    assert np.abs(Jf - Jc).max() > 1e-3  # the state slides: J_f differs from J_c


@pytest.mark.parametrize("name", ["planar_2r", "planar_3r"])
def test_projector_laws_against_the_sliding_dynamics(name, rng):
    """Each projector law's prediction is the KKT outcome of its torque under (D_f), and it does what the law says:
    aghili: q̈ = q̈_r with the minimum-norm torque τ ∈ N(J_f), λ = (J_fᵀ)⁺(M q̈_r + h); aghili_force: q̈ = q̈_r,
    λ = λ_cmd; qr_id = aghili; mistry_righetti: the motion rows J_m q̈ = b_m; + force term: λ = λ_cmd.  The laws
    without the model miss the force under the same dynamics."""
    for task, q, v, t in cases(name, rng):
        M, h, Jc, b_c, Jf, *_ = sliding_rows(task.robot, q, v)
        out = {}
        for law_name in PROJECTOR:
            law = make_controller(law_name, task, friction=True)
            tau, qdd, lam, d = law.evaluate(q, v, t)
            qdd_o, lam_o = kkt(M, h, tau, Jc, b_c, Jf)
            close(qdd, qdd_o)
            close(lam, lam_o)
            out[law_name] = (tau, qdd_o, lam_o, d, law)
        tau, qdd_o, lam_o, d, law = out["aghili"]
        qdd_r = law.reference_acceleration(d)
        close(qdd_o, qdd_r)
        close(Jf @ tau, np.zeros(1))  # τ ⟂ R(J_fᵀ): the minimum-norm torque
        close(lam_o, np.linalg.pinv(Jf.T) @ (M @ qdd_r + h))
        close(out["qr_id"][0], tau)
        tau, qdd_o, lam_o, d, law = out["aghili_force"]
        close(qdd_o, law.reference_acceleration(d))
        close(lam_o, d.lam_cmd)
        for law_name in ("mistry_righetti", "mistry_righetti_force"):
            tau, qdd_o, lam_o, d, law = out[law_name]
            close(d.Jm @ qdd_o, d.bm)  # J_m q̈ + J̇_m v = ÿ_r,m
        close(out["mistry_righetti_force"][2], out["mistry_righetti_force"][3].lam_cmd)
        plain = make_controller("aghili_force", task).evaluate(q, v, t)[0]
        assert abs(kkt(M, h, plain, Jc, b_c, Jf)[1][0] - out["aghili_force"][3].lam_cmd[0]) > 1e-3


@pytest.mark.parametrize("name", ["planar_2r", "planar_3r"])
def test_selection_laws_add_the_friction_force_as_a_feedforward(name, rng):
    """τ_friction − τ = μ λ_cmd J_linᵀ ŝ (the torque that cancels the kinetic friction of the commanded normal force)
    for the selection laws and West–Asada; Khatib and Yoshikawa with it decouple under (D_f): λ = λ_cmd and
    (I − S) ÿ = (I − S) ÿ_r, as they do without friction; yoshikawa_friction = aghili_force_friction."""
    for task, q, v, t in cases(name, rng):
        M, h, Jc, b_c, Jf, J, s_hat = sliding_rows(task.robot, q, v)
        for law_name in FEEDFORWARD:
            law, plain = make_controller(law_name, task, friction=True), make_controller(law_name, task)
            tau, _, _, d = law.evaluate(q, v, t)
            close(tau - plain.evaluate(q, v, t)[0], MU * d.lam_cmd[0] * (J.T @ s_hat))
        for law_name in ("khatib", "yoshikawa"):
            tau, _, _, d = make_controller(law_name, task, friction=True).evaluate(q, v, t)
            qdd_o, lam_o = kkt(M, h, tau, Jc, b_c, Jf)
            close(lam_o, d.lam_cmd)
            I_S = np.eye(d.S.shape[0]) - d.S
            close(I_S @ (d.J @ qdd_o + d.Jdv), I_S @ d.ydd_r)
        close(make_controller("yoshikawa", task, friction=True).evaluate(q, v, t)[0],
              make_controller("aghili_force", task, friction=True).evaluate(q, v, t)[0])


def test_frictionless_surface_changes_nothing(rng):
    """On a frictionless surface J_f = J_c: the friction model gives the default law's torque, to the bit."""
    task, q, v, t = contact_case("planar_3r", rng)
    for name in LAWS:
        np.testing.assert_array_equal(make_controller(name, task, friction=True).evaluate(q, v, t)[0],
                                      make_controller(name, task).evaluate(q, v, t)[0])
