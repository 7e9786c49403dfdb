"""The projector-family laws on a floating base, with the stance contacts as the constraint.

Each tick, from one ``RobotState`` pass and the ``LeggedTask``'s own task objects (their ``fill`` rows, so
each formula is the one the QP uses):

  J_c, b_c   the rows J_c q̈ = b_c of the *engaged* contacts (``motion_rows``; a sole's six independent rows,
             ``motion_dim``), updated for the tick's time (``RampedContact.update``): a foot leaves J_c at
             its release and comes back at its touch-down — the laws cannot ramp a force, so the contact set
             simply changes;
  J_m, b_m   the motion rows: the CoM task (3), the base orientation (3) and the swing task of every released
             foot (3 for a sphere, 6 for a sole), each task's rows J q̈ = b from its ``fill``;
  q̈_post     the ``PostureTask`` command on the joints (0 on the base), moved in what is left of N(J_c);
  S = [0 I]  the actuation: the six base dofs have no motor.

P, c, the QR factors (``wbc.hybrid.laws.projector.contact_projection``) and the constraint-consistent reference
acceleration q̈_r = c + (J_m P)⁺(b_m − J_m c) + P[I − (J_m P)⁺J_m P] q̈_post (``wbc.hybrid.laws.projected``) are
shared with the fixed-base laws; then, with w = M q̈_r + h:

  ``qr_id``            τ = (Q_uᵀ Sᵀ)⁺ Q_uᵀ w  (``wbc.hybrid.laws.qr_id.qr_torque`` with S = [0 I]): the minimum-norm
                       joint torque that realises q̈_r when Q_uᵀ Sᵀ has full row rank (it does when the stance
                       contacts' base block has rank 6: three feet, or one sole); λ = R⁻¹Q_cᵀ(w − Sᵀτ).
  ``mistry_righetti``  τ = (P Sᵀ)⁺ P τ_MR, τ_MR the fixed-base law's joint-space torque J_mᵀF + (I − J_mᵀJ̄_cᵀ)τ₀
                       (``mistry_righetti_torque``, τ₀ = M q̈_post): the projected dynamics
                       M_c q̈ + P h − c = P Sᵀ τ only see P Sᵀ τ, and this is the τ with P Sᵀ τ = P τ_MR
                       (Mistry & Righetti 2011's underactuated case).
  ``aghili``           τ = S P w, Aghili 2005's P(M q̈_r + h) with its six base entries dropped.  Aghili's law
                       assumes every dof is actuated; on a floating base P w has base entries no motor can
                       produce (``base_residual``, N and N m), so the robot receives another torque than the
                       law's.  The law that keeps P Sᵀ τ = P w instead is τ = (P Sᵀ)⁺ P w, which equals
                       (Q_uᵀSᵀ)⁺Q_uᵀ w (P = Q_uQ_uᵀ, Q_u orthonormal): that is ``qr_id``.

The forces a law expects are reported per contact in the contact's own layout (``ControlResult.forces``):
a sphere's three components; for a sole, its six-row λ read as the wrench (B λ_f, B λ_τ) at the sole origin and
spread on the four corners by the minimum-norm G⁺ (``SurfaceContact.wrench_matrix``), so that a centre of
pressure outside the sole shows as a pulling corner; zeros for a released foot.  None of these laws bounds a
force: a pull, a force outside the cone or a step at a contact change is what they command.
"""

from __future__ import annotations

import time
from typing import Mapping

import numpy as np

from tasks import RampedContact, SurfaceContact
from wbc.controller import ControlResult, Controller, Status
from wbc.hybrid.laws.mistry_righetti import mistry_righetti_torque
from wbc.hybrid.laws.projected import reference_acceleration
from wbc.hybrid.laws.projector import ContactProjection, SingularLaw, contact_projection, pinv
from wbc.hybrid.laws.qr_id import qr_torque
from wbc.legged.task import LeggedTask
from wbc.protocol import Layout, TickContext
from wbc.state import RobotState


class LeggedLaw(Controller):
    """Base of the floating-base projector laws (see the module docstring); ``law`` is the law proper."""

    name = "legged_law"

    def __init__(self, task: LeggedTask, dt: float = 1e-3):
        if not isinstance(task, LeggedTask):
            raise ValueError(f"{self.name}: expected a wbc.legged.LeggedTask, got {type(task).__name__}")
        robot = task.robot
        super().__init__(robot.model, robot.torque_limits)
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"{self.name}: control period dt must be > 0 (s), got {dt}")
        self.task, self.robot, self.dt = task, robot, float(dt)
        self.state = RobotState(robot.model)
        self.contacts: list[RampedContact] = task.contacts()
        layout = Layout(nv=self.nv, na=self.na)
        offset = 0
        for c in self.contacts:
            layout.contact_offsets[c.name], layout.contact_dims[c.name] = offset, c.dim
            offset += c.dim
        self.layout = layout
        self.com = task.com_task()
        self.base = task.base_task()
        self.swings = task.swing_tasks()
        self.posture = task.posture_task()
        self._swings_of = {c.name: [s for s, step in zip(self.swings, sorted(task.steps, key=lambda s: s.start))
                                    if step.foot == c.name] for c in self.contacts}
        for piece in [*self.contacts, self.com, self.base, *self.swings, self.posture]:
            piece.bind(layout, self.state)
        self.S = np.zeros((self.na, self.nv))
        self.S[:, self.nv - self.na:] = np.eye(self.na)
        self.base_residual = 0.0  # ‖(P w)_base‖ of the last tick (aghili)

    def reset(self) -> None:
        for s in self.swings:
            s.reset()
        for c in self.contacts:
            c.reset()

    def recover(self) -> None:
        """Nothing is integrated here: the swings' starts and the contacts' ramps stay (``Controller.recover``)."""

    # ---------------------------------------------------------------- per tick
    def _released_swing(self, contact: RampedContact, t: float):
        """The swing task that moves a released foot at time t (the latest whose lift-off has passed)."""
        current = None
        for s in self._swings_of[contact.name]:
            if s.lift_off <= t:
                current = s
        return current

    def _rows(self, t: float):
        """(active contacts, J_c, b_c, J_m, b_m, q̈_post) at time t, the state updated."""
        st, nv = self.state, self.nv
        nx = self.layout.nx
        tick = TickContext(t=t, measured={}, dt=self.dt)
        for c in self.contacts:
            c.update(t)
        active = [c for c in self.contacts if c.active]
        Jc_blocks, bc_blocks = [], []
        for c in active:
            J, r = np.zeros((c.dim, nv)), np.zeros(c.dim)
            c.motion_rows(st, J, r)
            Jc_blocks.append(J[:c.motion_dim])
            bc_blocks.append(r[:c.motion_dim])
        motion = [self.com, self.base]
        motion += [s for c in self.contacts if not c.active for s in [self._released_swing(c, t)] if s is not None]
        Jm_blocks, bm_blocks = [], []
        for task in motion:
            A, b = np.zeros((task.dim, nx)), np.zeros(task.dim)
            task.fill(st, tick, A, b)
            Jm_blocks.append(A[:, :nv])
            bm_blocks.append(b)
        qdd_post = np.zeros(nv)
        qdd_post[self.posture.dofs] = self.posture.acceleration_command(st, t)
        Jc = np.vstack(Jc_blocks) if Jc_blocks else np.zeros((0, nv))
        bc = np.concatenate(bc_blocks) if bc_blocks else np.zeros(0)
        return active, Jc, bc, np.vstack(Jm_blocks), np.concatenate(bm_blocks), qdd_post

    def law(self, proj: ContactProjection, Jm, bm, qdd_post):
        """(τ (na), q̈ the law expects (nv), λ the law expects on the stacked contact rows)."""
        raise NotImplementedError

    def _forces(self, active: list, lam: np.ndarray) -> dict[str, np.ndarray]:
        """Each contact's expected force in its own layout (see the module docstring)."""
        forces, o = {}, 0
        for c in self.contacts:
            forces[c.name] = np.zeros(c.dim)
        for c in active:
            part = lam[o:o + c.motion_dim]
            o += c.motion_dim
            inner = c.contact
            if isinstance(inner, SurfaceContact):
                B = inner.axes
                wrench = np.concatenate([B @ part[:3], B @ part[3:6]])
                forces[c.name] = pinv(inner.wrench_matrix(inner.sole_rotation(self.state))) @ wrench
            else:
                forces[c.name] = part.copy()
        return forces

    def _compute(self, q: np.ndarray, v: np.ndarray, t: float, measured: Mapping[str, np.ndarray]) -> ControlResult:
        _, status, message = self.clean_measurements(measured)
        t0 = time.perf_counter()
        self.state.update(q, v)
        t1 = time.perf_counter()
        active, Jc, bc, Jm, bm, qdd_post = self._rows(t)
        t2 = time.perf_counter()
        if not (np.all(np.isfinite(bm)) and np.all(np.isfinite(qdd_post))):
            return self.safe_result(q, v, Status.NONFINITE_REFERENCE, "a task reference is not finite")
        try:
            proj = contact_projection(Jc, bc)
            tau, qdd, lam = self.law(proj, Jm, bm, qdd_post)
        except (np.linalg.LinAlgError, SingularLaw) as exc:
            return self.safe_result(q, v, Status.LAW_FAILED, f"{type(exc).__name__}: {exc}")
        t3 = time.perf_counter()
        return ControlResult(tau=np.asarray(tau, dtype=float), qdd=np.asarray(qdd, dtype=float),
                             forces=self._forces(active, lam), status=status, message=message, iterations=0,
                             timings={"update": t1 - t0, "assembly": t2 - t1, "solve": t3 - t2})


class LeggedQRInverseDynamics(LeggedLaw):
    """QR inverse dynamics with S = [0 I] (``qr_id``)."""

    name = "qr_id"

    def law(self, proj, Jm, bm, qdd_post):
        st = self.state
        qdd = reference_acceleration(proj, Jm, bm, qdd_post)
        tau, lam = qr_torque(proj, st.M @ qdd + st.h, self.S)
        return tau, qdd, lam


class LeggedMistryRighetti(LeggedLaw):
    """Mistry–Righetti 2011 with the underactuated projection τ = (P Sᵀ)⁺ P τ_MR (``mistry_righetti``)."""

    name = "mistry_righetti"

    def law(self, proj, Jm, bm, qdd_post):
        st = self.state
        k_m, free = Jm.shape[0], self.nv - proj.Jc.shape[0]
        if k_m > free:
            raise SingularLaw(f"{k_m} motion rows but only {free} joint directions left by the contacts")
        tau_full, qdd = mistry_righetti_torque(st.M, st.h, proj, Jm, bm, st.M @ qdd_post)
        P = proj.P
        tau = pinv(P @ self.S.T) @ (P @ tau_full)  # P Sᵀ τ = P τ_MR: the same q̈ under the constraint
        lam = proj.force_from_joint(st.M @ qdd + st.h - self.S.T @ tau)
        return tau, qdd, lam


class LeggedAghili(LeggedLaw):
    """Aghili 2005's τ = P(M q̈_r + h) with the base entries dropped (``aghili``; see the module docstring)."""

    name = "aghili"

    def law(self, proj, Jm, bm, qdd_post):
        st = self.state
        qdd_r = reference_acceleration(proj, Jm, bm, qdd_post)
        w = st.M @ qdd_r + st.h
        tau_full = proj.P @ w
        self.base_residual = float(np.linalg.norm(tau_full[:self.nv - self.na]))
        return tau_full[self.nv - self.na:], qdd_r, proj.force_from_joint(w)


#: the floating-base laws by the name ``--controller`` takes
LEGGED_LAWS: dict[str, type[LeggedLaw]] = {"aghili": LeggedAghili, "mistry_righetti": LeggedMistryRighetti,
                                            "qr_id": LeggedQRInverseDynamics}
