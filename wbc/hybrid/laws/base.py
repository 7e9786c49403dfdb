"""``HybridLaw``: what every closed-form hybrid motion/force law shares.

A law is built from a ``wbc.hybrid.HybridTask`` (the same description the QP is built from) and is a
``wbc.Controller``: ``compute(q, v, t, measured)`` returns a ``ControlResult`` with
  - ``tau``: the law's torque (N m), not clipped (the actuators clamp it);
  - ``qdd``: the joint acceleration the law predicts under its (rigid) contact model; laws that do not
    set it get the constrained forward dynamics of their torque (free dynamics without a contact);
  - ``forces``: per contact, the force on the robot the law expects, in the contact basis (N); the tool
    contact is frictionless, basis [n], so ``forces["tool"] = [λ_n]``.

Each tick the base class computes, from one ``RobotState`` pass (M, h, frame Jacobians and drifts), the
``HybridQuantities`` every law reads.  The commands come from the same task objects the QP puts in its
cost (``HybridTask.motion_task``, ``force_task``, ``posture_task``, the contacts' ``motion_rows``), so each
formula is written once, in ``tasks/``:

  task coordinates y: rows ``task.task_rows`` of the LOCAL_WORLD_ALIGNED tool Jacobian, (x, z, θ_y) for a
      planar arm, the full 6-D pose in 3-D.  When the robot has fewer joints than task rows (the planar 2R:
      3 rows, 2 joints) the angular rows are dropped and y = (x, z): the laws then control the tool
      position only (``dropped_rotation`` is True).
  J (k x n), J̇v (k): task Jacobian and drift, ẏ = J v, ÿ = J q̈ + J̇ v.
  S (k x k): the selection matrix n nᵀ on the linear rows (force-controlled direction, the surface
      normal n; ``wbc.hybrid.task.selection_matrix``); I − S = U_m U_mᵀ with U_m an orthonormal basis of
      the motion directions.
  e, ė, a_ref (k): tracking error (position, then orientation log error), its rate and the reference
      acceleration, from the tool's ``FrameTask`` in WORLD axes (``FrameTask.errors``); the motion command
      ÿ_r = a_ref + K_d ė + K_p e (``FrameTask.acceleration_command``, K = kp / kp_rot per row).  Only its
      free part (I − S) ÿ_r is used; the motion rows are J_m = U_mᵀ J, b_m = U_mᵀ (ÿ_r − J̇v).
  J_c (m x n), b_c (m): the stacked contact rows J_c q̈ = b_c of the contacts, b_c = a* − J̇_c v: the
      contacts' own ``motion_rows``, exactly the QP's contact rows (a* = −contact_kd J_c v; 0 for a rigid
      contact at rest on the surface).
  λ_cmd (m): per contact, the force reference on the robot plus the PI term of its ``ContactForceTask``
      (``commanded_force``): K_p^f (λ_d − λ_meas) + K_i^f ∫(λ_d − λ_meas) dt when ``task.force_kp`` or
      ``force_ki`` > 0 and a measurement of that contact is given (the measured WORLD force on the robot,
      projected on the contact basis); the integral is clamped to ±``integral_limit``.
  q̈_post (n): the ``PostureTask`` command K_p^q (q_post ⊖ q) − 2 √K_p^q v, for the null space of
      redundant arms.

Sign conventions (docs/REFERENCES.md, "Conventions"): λ is the force of the environment on the robot;
M q̈ + h = τ + J_cᵀ λ.  In task coordinates the force the robot applies on the surface is F = −n λ_n.

The friction model (``friction=True``, the controller name gets ``_friction``: e.g. ``khatib_friction``).  By
default the tool contact is frictionless (basis [n]): kinetic friction is a disturbance to the laws, while the
QP models it.  With ``friction=True`` the laws model it as the QP does, from the same object: the tool
contact is the task's sliding ``PointContact`` (μ of the believed surface), whose ``force_jacobian`` is the
force Jacobian J_f = (n − μ ŝ)ᵀ J_lin (ŝ the smoothed direction of the tool's tangential velocity; J_f = J_c
on a frictionless surface).  The dynamics become

    M q̈ + h = τ + J_fᵀ λ,        J_c q̈ = b_c                                              (D_f)

and ``HybridQuantities`` carries J_f (``Jf``) and its projection P_f = I − J_f⁺J_f (``proj_f``, the same object
as ``proj`` without friction).  The projector family uses P_f wherever P acted on torques (the constraint's
reaction now lies in R(J_fᵀ)), and P (from J_c) where it acts on accelerations (``wbc.hybrid.laws.projector``
and each law's docstring); the selection family adds the friction force as a feed-forward, the joint torque
(J_c − J_f)ᵀ λ_cmd = μ λ_cmd J_linᵀ ŝ that cancels the friction the commanded normal force brings
(``HybridLaw.friction_feedforward``).  The predicted outcome (``qdd``, ``forces``) solves (D_f).

An estimated surface.  With a ``HybridTask.surface_estimate`` (``wbc.hybrid.surface_estimate``) the normal
n, S, U_m and the contacts' bases are re-derived from the estimate whenever it changes (``set_normal``).

Refusals (``ValueError`` at construction, naming the reason): floating-base models; a planar robot with a
surface normal out of its plane; laws of the projector family without a contact (P = I − J_c⁺J_c needs
one); laws of the selection-matrix family with a contact that is not the tool's frictionless normal
contact, or with more than one contact (S lives in the tool's task frame); force-controlling laws with a
contact that has no force reference.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import pinocchio as pin

from tasks import ContactForceTask
from wbc.controller import ControlResult, Controller, Status
from wbc.hybrid.laws.projector import ContactProjection, SingularLaw, constrained_forward_dynamics, contact_projection
from wbc.hybrid.task import TOOL_CONTACT, HybridTask, normal_only, selection_matrix
from wbc.protocol import Layout, TickContext
from wbc.reference import as_force_reference
from wbc.state import RobotState


@dataclass
class HybridQuantities:
    """Everything a law reads in one tick (see the module docstring for the symbols)."""

    t: float
    q: np.ndarray
    v: np.ndarray
    M: np.ndarray
    h: np.ndarray
    J: np.ndarray  # k x n
    Jdv: np.ndarray  # k
    ydot: np.ndarray  # k
    e: np.ndarray  # k
    edot: np.ndarray  # k
    a_ref: np.ndarray  # k
    ydd_r: np.ndarray  # k, a_ref + K_d ė + K_p e
    S: np.ndarray  # k x k
    Um: np.ndarray  # k x k_m
    n_task: np.ndarray  # k, the surface normal in task coordinates (zeros in free space)
    Jc: np.ndarray  # m x n
    b_c: np.ndarray  # m
    lam_cmd: np.ndarray  # m
    qdd_post: np.ndarray  # n
    Jf: np.ndarray | None = None  # m x n, the contacts' force Jacobians (None or Jc itself: J_f = J_c)
    _proj: ContactProjection | None = None
    _proj_f: ContactProjection | None = None

    @property
    def Jm(self) -> np.ndarray:
        """Motion rows U_mᵀ J."""
        return self.Um.T @ self.J

    @property
    def bm(self) -> np.ndarray:
        """Right-hand side of the motion rows: U_mᵀ (ÿ_r − J̇v)."""
        return self.Um.T @ (self.ydd_r - self.Jdv)

    @property
    def proj(self) -> ContactProjection:
        """The contact projection (P, J_c⁺, c = J_c⁺ b_c, QR of J_cᵀ), computed on first use."""
        if self._proj is None:
            self._proj = contact_projection(self.Jc, self.b_c)
        return self._proj

    @property
    def force_jacobian(self) -> np.ndarray:
        """J_f (m x n): the map of λ into the dynamics, M q̈ + h = τ + J_fᵀλ (J_c without a friction model)."""
        return self.Jc if self.Jf is None else self.Jf

    @property
    def proj_f(self) -> ContactProjection:
        """The projection of J_f (P_f = I − J_f⁺J_f, QR of J_fᵀ; its ``c`` is unused): ``proj`` itself when
        J_f = J_c."""
        if self.Jf is None or self.Jf is self.Jc:
            return self.proj
        if self._proj_f is None:
            self._proj_f = contact_projection(self.Jf)
        return self._proj_f


class HybridLaw(Controller):
    """Base class of the closed-form laws (see the module docstring).

    Args:
        task: the hybrid task.
        dt: control period (s), for the force integrator.
        contacts: the contacts the law models (``tasks.PointContact``); default: the task's tool contact on
            its surface and its extra contacts, modelled frictionless (basis [n]; friction is a
            disturbance to every law here), or none in free space.  ``contacts=()`` with a surface gives a
            selection-matrix law that uses the surface only to define S (a virtual constraint, e.g. the
            kinematic-stability study).
        force_references: force references (contact basis, N) for contacts other than the tool's (default:
            the ``normal_force`` of the task's ``extra_contacts``).
        integral_limit: clamp of the force integral (N s).
        friction: model the kinetic friction of the task's surfaces as the QP does (see the module docstring;
            the name gets ``_friction``); ignored when ``contacts`` are given.
    """

    name = "hybrid_law"
    requires_contact = False  # projector family: True
    selection_family = False  # selection-matrix family: True
    controls_force = False  # the law applies a commanded contact force

    def __init__(self, task: HybridTask, dt: float = 1e-3, contacts: Sequence | None = None,
                 force_references: Mapping | None = None, integral_limit: float = 50.0, friction: bool = False):
        self.friction_model = bool(friction) and contacts is None
        if self.friction_model:
            self.name = f"{type(self).name}_friction"
        if not isinstance(task, HybridTask):
            raise ValueError(f"{self.name}: expected a wbc.hybrid.HybridTask, got {type(task).__name__}")
        robot = task.robot
        super().__init__(robot.model, robot.torque_limits)
        if self.na != self.nv:
            raise ValueError(f"{self.name}: the closed-form laws are written for fixed-base arms (nv = na)")
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"{self.name}: control period dt must be > 0 (s), got {dt}")
        self.task, self.robot, self.dt = task, robot, float(dt)
        self.integral_limit = float(integral_limit)
        self.state = RobotState(robot.model)

        rows6 = np.asarray(task.task_rows)
        self.dropped_rotation = False
        if task.planar and len(rows6) > self.nv:
            rows6 = rows6[rows6 < 3]
            self.dropped_rotation = True
        self.rows6 = rows6
        self.k = len(rows6)
        n = task.contact_normal
        if task.surface is not None and task.planar:
            out = 3 - sum(robot.plane)
            if abs(n[out]) > 1e-9:
                raise ValueError(f"{self.name}: the surface normal {n} leaves the motion plane of planar robot "
                                 f"{robot.name!r}; a planar law cannot express that contact")
        self.set_normal(n)
        estimate = task.surface_estimate
        self._normal_version = None if estimate is None else estimate.version
        gains_p, gains_d = task.gains
        self.Kp, self.Kd = gains_p[rows6], gains_d[rows6]

        refs_in = dict(force_references or {})
        if contacts is None:
            if self.friction_model:  # the QP's friction model: sliding contacts with kinetic friction
                contacts = [] if task.surface is None else [task.tool_contact(sliding=True)]
                contacts += task.extra_point_contacts(sliding=True)
            else:
                contacts = [] if task.surface is None else [task.tool_contact(frictionless=True)]
                contacts += task.extra_point_contacts(frictionless=True)
            for c in task.extra_contacts:
                refs_in.setdefault(c.name, c.normal_force)
        self.contacts = list(contacts)
        names = [c.name for c in self.contacts]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.name}: contact names must be unique, got {names}")
        layout = Layout(nv=self.nv, na=self.na)
        offset = 0
        for c in self.contacts:
            layout.contact_offsets[c.name], layout.contact_dims[c.name] = offset, c.dim
            offset += c.dim
        self.m = layout.n_forces
        if self.requires_contact and not self.contacts:
            raise ValueError(f"{self.name}: this law is built on the contact projector P = I − J_c⁺J_c and needs a "
                             "contact; it cannot express free-space motion (give the task a surface)")
        if self.m > self.nv:
            raise ValueError(f"{self.name}: {self.m} contact rows on {self.nv} joints over-constrain the arm")
        if self.selection_family:
            self._check_selection_contacts()

        # the task objects whose formulas the law shares with the QP
        self.motion = task.motion_task()
        self.posture = task.posture_task()
        self.force_tasks = [self._force_task(c, refs_in) for c in self.contacts]
        for piece in [*self.contacts, self.motion, self.posture, *self.force_tasks]:
            piece.bind(layout, self.state)
        self._tool = self.state.register_frame(task.tool_frame)
        self._Jc = np.zeros((self.m, self.nv))
        self._b_c = np.zeros(self.m)
        sliding = any(getattr(c, "sliding_mu", 0.0) > 0 for c in self.contacts)  # J_f = J_c without friction
        self._Jf = np.zeros((self.m, self.nv)) if self.friction_model and sliding else None

    def set_normal(self, normal) -> None:
        """Derive the task-coordinate quantities of the surface normal ``normal`` (WORLD): n in task
        coordinates, S = n nᵀ (``selection_matrix``) and U_m, an orthonormal basis of the motion directions
        (I − S = U_m U_mᵀ).  Called at construction, and each tick the task's surface estimate has moved."""
        n = np.asarray(normal, dtype=float)
        self.n_task = np.concatenate([n, np.zeros(3)])[self.rows6]
        self.S = selection_matrix(n, self.rows6)
        w, V = np.linalg.eigh(np.eye(self.k) - self.S)
        self.Um = V[:, w > 0.5]

    # ------------------------------------------------------------------ construction helpers
    def _force_task(self, c, refs_in: Mapping) -> ContactForceTask:
        """The ``ContactForceTask`` whose commanded force (reference + PI) is this law's λ_cmd for ``c``."""
        if c.name in refs_in:
            reference = as_force_reference(refs_in[c.name], c.dim, f"{self.name}: force of {c.name!r}")
        elif c.name == TOOL_CONTACT and self.task.surface is not None:
            reference = normal_only(self.task.normal_force, c.dim)
        elif self.controls_force:
            raise ValueError(f"{self.name}: contact {c.name!r} has no force reference; this law commands every "
                             "contact force, pass force_references={name: reference}")
        else:
            zeros = np.zeros(c.dim)
            reference = lambda t: zeros  # noqa: E731
        return ContactForceTask(c, reference, kp=self.task.force_kp, ki=self.task.force_ki,
                                integral_limit=self.integral_limit)

    def _check_selection_contacts(self) -> None:
        if self.task.surface is None and self.contacts:
            raise ValueError(f"{self.name}: a selection-matrix law needs the task's surface to define S")
        if len(self.contacts) > 1:
            raise ValueError(f"{self.name}: the selection matrix S describes one contact at the end effector; it "
                             f"cannot express {len(self.contacts)} contacts ({[c.name for c in self.contacts]})")
        for c in self.contacts:
            if c.frame != self.task.tool_frame:
                raise ValueError(f"{self.name}: contact {c.name!r} is at frame {c.frame!r}, not at the tool frame "
                                 f"{self.task.tool_frame!r}; the selection matrix cannot express a contact away from "
                                 "the end effector")
            if c.dim != 1 or not np.allclose(c.basis[:, 0], self.task.contact_normal, atol=1e-9):
                raise ValueError(f"{self.name}: contact {c.name!r} must be the frictionless normal contact of the task "
                                 "surface (basis [n]); S selects the normal direction only")

    def joint_gain_inertia(self, inertia=None) -> np.ndarray:
        """The inertia μ̄ (kg m², as n equal values unless given per joint) that turns the task-space gains of
        the kinematic laws (Raibert–Craig, Fisher–Mujtaba, West–Asada) into joint-space torque gains
        μ̄ K (N m/rad): ``inertia`` if given (scalar or one value per joint), else a scalar — the scalar
        gains of An & Hollerbach 1987, for which Fisher–Mujtaba's form is stable — equal to the mean
        diagonal of M at the task posture, capped at m_min / (K_d dt) (m_min the smallest diagonal entry)
        so that the damping of the lightest joint stays within what the sampled loop supports.  (On the
        Panda, per-joint gains diag(M) K make the Fisher–Mujtaba loop diverge, and the uncapped mean makes
        the wrist chatter; the cap binds there, not on the planar arms.)"""
        if inertia is None:
            data = self.model.createData()
            m = np.diag(pin.crba(self.model, data, np.asarray(self.task.posture, float))).copy()
            kd = float(np.max(self.Kd)) if self.Kd.size else 0.0
            scalar = float(np.mean(m))
            if kd > 0:
                scalar = min(scalar, float(np.min(m)) / (kd * self.dt))
            mu = np.full(self.nv, scalar)
        else:
            mu = np.broadcast_to(np.asarray(inertia, dtype=float), (self.nv,)).copy()
        if not (np.all(np.isfinite(mu)) and np.all(mu > 0)):
            raise ValueError(f"{self.name}: the joint-gain inertias must be > 0 (kg m²), got {inertia}")
        return mu

    def reset(self) -> None:
        for f in self.force_tasks:
            f.reset()

    # ------------------------------------------------------------------ per tick
    def quantities(self, q: np.ndarray, v: np.ndarray, t: float, measured: Mapping[str, np.ndarray]) -> HybridQuantities:
        """Update the state at (q, v) and compute the tick's quantities (advances the force integrators)."""
        self.state.update(q, v)
        return self._quantities_from_state(t, measured)

    def _quantities_from_state(self, t: float, measured: Mapping[str, np.ndarray]) -> HybridQuantities:
        estimate = self.task.surface_estimate
        if estimate is not None and estimate.version != self._normal_version:
            self.set_normal(estimate.normal)
            self._normal_version = estimate.version
        st, k = self.state, self._tool
        rows = self.rows6
        J = st.J[k][rows].copy()
        Jdv = st.drift[k][rows].copy()
        ydot = st.velocity[k][rows].copy()
        errors = self.motion.errors(st, t)
        ydd_r = self.motion.acceleration_command(st, t, errors)[rows]
        e, edot, a_ref = (x[rows].copy() for x in errors)
        Jc, b_c = self._Jc, self._b_c
        o = 0
        for c in self.contacts:
            c.motion_rows(st, Jc[o:o + c.dim], b_c[o:o + c.dim])
            if self._Jf is not None:
                self._Jf[o:o + c.dim] = c.force_jacobian(st, Jc[o:o + c.dim])
            o += c.dim
        tick = TickContext(t=t, measured=measured, dt=self.dt)
        lam_cmd = np.concatenate([f.commanded_force(tick) for f in self.force_tasks]) if self.m else np.zeros(0)
        qdd_post = self.posture.acceleration_command(st, t)
        return HybridQuantities(t=t, q=st.q.copy(), v=st.v.copy(), M=st.M.copy(), h=st.h.copy(), J=J, Jdv=Jdv,
                                ydot=ydot, e=e, edot=edot, a_ref=a_ref, ydd_r=ydd_r, S=self.S, Um=self.Um,
                                n_task=self.n_task, Jc=Jc.copy(), b_c=b_c.copy(), lam_cmd=lam_cmd, qdd_post=qdd_post,
                                Jf=None if self._Jf is None else self._Jf.copy())

    def force_command_task(self, d: HybridQuantities) -> np.ndarray:
        """F (k): the force the robot is to apply on the surface in task coordinates, −n λ_cmd (S laws)."""
        if not self.contacts:
            return np.zeros(self.k)
        return -self.n_task * d.lam_cmd[0]

    def friction_feedforward(self, d: HybridQuantities) -> np.ndarray | None:
        """The selection family's friction feed-forward (n joint torques), (J_c − J_f)ᵀ λ_cmd = μ λ_cmd J_linᵀ ŝ:
        the torque that cancels the kinetic friction −μ λ_cmd ŝ of the commanded normal force (the sliding
        contact's model); None without the friction model."""
        if d.Jf is None:
            return None
        return (d.Jc - d.Jf).T @ d.lam_cmd

    def law(self, d: HybridQuantities):
        """The law proper: returns (τ, q̈ or None, λ or None)."""
        raise NotImplementedError

    def _outcome(self, d: HybridQuantities):
        """(τ, q̈, λ): the law, with q̈ and λ it leaves open from the constrained forward dynamics."""
        tau, qdd, lam = self.law(d)
        if qdd is None or lam is None:
            qdd_p, lam_p = constrained_forward_dynamics(d.M, d.h, tau, d.Jc, d.b_c, d.Jf)
            qdd = qdd_p if qdd is None else qdd
            lam = lam_p if lam is None else lam
        return np.asarray(tau, dtype=float), np.asarray(qdd, dtype=float), np.asarray(lam, dtype=float)

    def _compute(self, q: np.ndarray, v: np.ndarray, t: float, measured: Mapping[str, np.ndarray]) -> ControlResult:
        clean, status, message = self.clean_measurements(measured)
        t0 = time.perf_counter()
        self.state.update(q, v)
        t1 = time.perf_counter()
        d = self._quantities_from_state(t, clean)
        t2 = time.perf_counter()
        if not (np.all(np.isfinite(d.ydd_r)) and np.all(np.isfinite(d.lam_cmd)) and np.all(np.isfinite(d.qdd_post))):
            return self.safe_result(q, v, Status.NONFINITE_REFERENCE, "a motion, force or posture reference is not finite")
        try:
            tau, qdd, lam = self._outcome(d)
        except (np.linalg.LinAlgError, SingularLaw) as exc:
            return self.safe_result(q, v, Status.LAW_FAILED, f"{type(exc).__name__}: {exc}")
        t3 = time.perf_counter()
        forces, o = {}, 0
        for c in self.contacts:
            forces[c.name] = lam[o:o + c.dim].copy()
            o += c.dim
        return ControlResult(tau=tau, qdd=qdd, forces=forces, status=status, message=message, iterations=0,
                             timings={"update": t1 - t0, "assembly": t2 - t1, "solve": t3 - t2})

    def evaluate(self, q, v, t: float = 0.0, measured: Mapping[str, np.ndarray] | None = None):
        """(τ, q̈, λ, HybridQuantities) at one state without the never-raise wrapper (for tests and analysis)."""
        d = self.quantities(np.asarray(q, float), np.asarray(v, float), float(t), measured or {})
        return (*self._outcome(d), d)
