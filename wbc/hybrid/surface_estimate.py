"""An unknown constraint surface: its normal estimated online from the measured force and motion, and fed to
the controllers that need it.

Hybrid control needs the contact's geometry: the selection matrix S = n nᵀ, the contact Jacobian
J_c = nᵀ J_lin, the tangent axes the motion is controlled on.  When the real surface is tilted from what the
controller believes, every one of them is wrong.  Yoshikawa & Sudou 1993 (docs/REFERENCES.md [30]; review §2.2:
"estimated geometrically using Δy and ΔF, which need a force sensor on the end effector") estimate the
constraint online; review §4.1 also cites [63] (the null space of the velocities during contact).  Their
papers' own equations were not available; the estimator below is this project's, built on their two
observations: on a surface, (a) the contact force minus its friction is along the normal, (b) the contact
point's velocity is orthogonal to it.

**The estimator** (``NormalEstimator``; WORLD frame).  Each control tick k, from the measured force on the
robot f_k (N), the contact point's velocity v_k (m/s) and the previous estimate n̂ = n̂_{k−1}:

    u_k = v_k / ‖v_k‖,   s_k = ‖v_k‖² / (‖v_k‖² + v_ε²)                       (sliding share, 0 at rest)
    t_k = 1 if |u_kᵀ n̂| ≤ sin θ_max else 0             (the point slides along the surface, within θ_max of the
                                                         estimated tangent plane; a bounce moves along the normal)
    f̃_k = f_k − t_k s_k (f_kᵀ u_k) u_k,   f̂_k = f̃_k / ‖f̃_k‖                     (force minus kinetic friction)

Kinetic friction is −μ f_n ŝ with ŝ along the sliding velocity, and a sliding contact point moves tangentially
(v ⟂ n): removing f's component along u_k removes the friction exactly, without knowing μ, and leaves f_n n.
The two observations are residuals of a candidate unit normal n, each weighted by how much it says
(dimensionless weights in [0, 1]):

    force cue     ‖(I − f̂_k f̂_kᵀ) n‖²,   a_k = ‖f̃_k‖² / (‖f̃_k‖² + f_ε²)                 (none without a force)
    motion cue    (u_kᵀ n)²,              b_k = β t_k s_k g_k,  g_k = ‖f_k‖² / (‖f_k‖² + f_ε²)
                                                                   (a velocity says something only in contact)

Their exponentially weighted average is a quadratic form, updated recursively (a recursive total least squares
with forgetting factor γ = exp(−T / T_f), T the control period, T_f the forgetting time; the average does not
depend on T):

    A_k = γ A_{k−1} + (1 − γ) [a_k (I − f̂_k f̂_kᵀ) + b_k u_k u_kᵀ],        A_0 = 0,
    n̂_k = argmin_{‖n‖ = 1}  nᵀ (A_k + w₀ (I − n₀ n₀ᵀ)) n

(n₀ the believed normal, w₀ a weak prior that only decides while the data say nothing; for a planar robot
n is restricted to its motion plane).  The minimiser is the eigenvector of the smallest eigenvalue σ₁ of that
3 x 3 (planar: 2 x 2) matrix, signed to point like the previous estimate (out of the surface).  Its
*confidence* is

    c_k = (σ₂ − σ₁) / (σ₂ + σ_ref)                                        in [0, 1)

(σ₂ the next eigenvalue, σ_ref = 0.1): near 1 when the cues agree and are recent (σ₁ ≈ 0, σ₂ ≈ 1), near 0 when
they conflict (σ₁ ≈ σ₂) or when only the prior speaks (σ₂ = w₀ ≪ σ_ref).  After contact is made with consistent
cues, c reaches 1/2 once σ₂ = σ_ref, i.e. after T_f ln(1/(1 − σ_ref)) ≈ 0.1 T_f.  The belief the controllers read
(``SurfaceEstimate``) takes the estimate on every tick whose confidence is at least ``min_confidence``, and keeps
its last value otherwise (after the contact is lost, the surface is where it was last felt).

Defaults: T_f = 0.05 s, β = 1, f_ε = 1 N, v_ε = 0.005 m/s, θ_max = 30°, w₀ = 1e-4, min_confidence = 0.5.  On the
wall tilted by 20° the estimate converges to within 1° of the real normal (``tests/test_surface_estimate.py``).

**Feeding it to the controllers** (each formula stays where it was).  ``SurfaceEstimate`` is the one object
every consumer reads: ``HybridTask.surface_estimate``.  ``TrackedPointContact`` is a ``PointContact`` whose
basis is recomputed from the estimate's rotation by ``PointContact.surface_basis`` (the formula of
``on_surface``) whenever the estimate changes, so its ``motion_rows`` (J_c = Bᵀ J_lin), ``force_jacobian`` and
the force tasks' projection of the measured force follow it, for the QP and for the laws alike;
``TrackedFrameTask`` is a ``FrameTask`` whose task axes follow the estimate's rotation (the QP's motion task
on the surface's tangent axes); the laws recompute S, U_m and n from it (``HybridLaw``).  ``SurfaceEstimation``
wraps a controller built from such a task and runs the estimator each tick before the wrapped controller.
Neither tracked class has a compiled counterpart (``wbc.native`` matches exact classes), so a QP with them
runs its Python tick.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Mapping

import numpy as np
import pinocchio as pin

from tasks import FrameTask, PointContact
from wbc.controller import ControlResult, Controller, ControllerWrapper

if TYPE_CHECKING:  # the type only: importing ``robots`` would load MuJoCo
    from robots.scene import Surface

FORGETTING_TIME_S = 0.05
VELOCITY_WEIGHT = 1.0
FORCE_SCALE_N = 1.0
SLIP_VELOCITY = 0.005  # m/s
MAX_VELOCITY_ANGLE_DEG = 30.0  # θ_max: a velocity farther than this from the estimated tangent plane is no cue
PRIOR_WEIGHT = 1e-4
REFERENCE_INFORMATION = 0.1
MIN_CONFIDENCE = 0.5


def plane_basis(plane: tuple[int, int] | None) -> np.ndarray:
    """The WORLD axes a normal may use (3 x 2 for a planar robot's motion plane, else I₃)."""
    if plane is None:
        return np.eye(3)
    return np.eye(3)[:, list(plane)]


def angle_between(a, b) -> float:
    """The angle (rad) between two WORLD directions."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    c = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))
    return math.acos(max(-1.0, min(1.0, c)))


class SurfaceEstimate:
    """The controllers' live belief of a surface's orientation: ``normal`` (3, WORLD, outward, unit) and
    ``rotation`` (3 x 3, columns t1, t2, n, by ``Surface.rotation``'s formula), starting at ``surface``'s and
    changed by ``set_normal``; ``version`` counts the changes (readers recompute what they derive from it when
    it moves).  ``plane``: a planar robot's WORLD axes (the normal stays in that plane)."""

    def __init__(self, surface: Surface, plane: tuple[int, int] | None = None):
        self.prior = surface
        self.plane = None if plane is None else tuple(plane)
        self._B = plane_basis(self.plane)
        self.version = -1  # bumped by every change of the normal (the readers re-sync on a new version)
        self.reset()

    def reset(self) -> None:
        """Back to the believed surface."""
        self.normal = np.asarray(self.prior.normal, dtype=float).copy()
        self.rotation = self.prior.rotation
        self.confidence = 0.0
        self.version += 1

    @property
    def surface(self) -> Surface:
        """The believed surface turned to the current normal (same point, tangent hint and friction)."""
        return dataclasses.replace(self.prior, normal=tuple(float(x) for x in self.normal))

    def set_normal(self, normal, confidence: float = 1.0) -> None:
        """Take ``normal`` (WORLD; projected on the plane of a planar robot, normalised) as the surface's."""
        n = self._B @ (self._B.T @ np.asarray(normal, dtype=float))
        norm = float(np.linalg.norm(n))
        if not (np.isfinite(norm) and norm > 1e-12):
            raise ValueError(f"surface estimate: need a finite non-zero normal, got {normal}")
        self.normal = n / norm
        self.rotation = self.surface.rotation
        self.confidence = float(confidence)
        self.version += 1


class NormalEstimator:
    """The recursive estimator of the module docstring: ``update(f, v, dt)`` -> (n̂, confidence).

    Args:
        prior: the believed outward normal n₀ (WORLD).
        plane: a planar robot's WORLD axes (the estimate stays in that plane), or None.
        forgetting_time: T_f (s); velocity_weight: β (-); force_scale: f_ε (N); slip_velocity: v_ε (m/s);
        max_velocity_angle: θ_max (deg); prior_weight: w₀ (-).
    """

    def __init__(self, prior, plane: tuple[int, int] | None = None, forgetting_time: float = FORGETTING_TIME_S,
                 velocity_weight: float = VELOCITY_WEIGHT, force_scale: float = FORCE_SCALE_N,
                 slip_velocity: float = SLIP_VELOCITY, max_velocity_angle: float = MAX_VELOCITY_ANGLE_DEG,
                 prior_weight: float = PRIOR_WEIGHT):
        for label, value in (("forgetting_time", forgetting_time), ("force_scale", force_scale),
                             ("slip_velocity", slip_velocity)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"normal estimator: {label} must be finite and > 0, got {value}")
        for label, value in (("velocity_weight", velocity_weight), ("prior_weight", prior_weight)):
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"normal estimator: {label} must be finite and >= 0, got {value}")
        if not (np.isfinite(max_velocity_angle) and 0 < max_velocity_angle <= 90):
            raise ValueError(f"normal estimator: max_velocity_angle must be in (0, 90] deg, got {max_velocity_angle}")
        self.sin2_max = math.sin(math.radians(max_velocity_angle)) ** 2
        n0 = np.asarray(prior, dtype=float)
        self.B = plane_basis(plane)
        n0 = self.B @ (self.B.T @ n0)
        if not np.linalg.norm(n0) > 1e-12:
            raise ValueError(f"normal estimator: the prior normal {prior} is not in the robot's plane")
        self.n0 = n0 / np.linalg.norm(n0)
        self.forgetting_time, self.velocity_weight = float(forgetting_time), float(velocity_weight)
        self.force_scale, self.slip_velocity, self.prior_weight = float(force_scale), float(slip_velocity), float(prior_weight)
        self.reset()

    def reset(self) -> None:
        self.A = np.zeros((3, 3))
        self.normal = self.n0.copy()
        self.confidence = 0.0

    def cues(self, force, velocity) -> tuple[np.ndarray, float, np.ndarray, float]:
        """(f̂, a, u, b): the unit force direction minus friction and its weight, the unit velocity and its
        weight, given the current estimate (module docstring)."""
        f = np.asarray(force, dtype=float)
        v = np.asarray(velocity, dtype=float)
        speed2 = float(v @ v)
        u = v / math.sqrt(speed2) if speed2 > 0 else np.zeros(3)
        sliding = speed2 / (speed2 + self.slip_velocity ** 2)
        if float(u @ self.normal) ** 2 > self.sin2_max:  # not along the surface (a bounce): no velocity cue
            sliding = 0.0
        f_t = f - sliding * float(f @ u) * u
        mag2 = float(f_t @ f_t)
        f_hat = f_t / math.sqrt(mag2) if mag2 > 0 else np.zeros(3)
        a = mag2 / (mag2 + self.force_scale ** 2)
        g = float(f @ f) / (float(f @ f) + self.force_scale ** 2)
        return f_hat, a, u, self.velocity_weight * sliding * g

    def update(self, force, velocity, dt: float) -> tuple[np.ndarray, float]:
        """One tick: the measured force on the robot (3, WORLD, N), the contact point's velocity (3, WORLD,
        m/s), the control period (s).  Returns (n̂, confidence)."""
        f_hat, a, u, b = self.cues(force, velocity)
        gamma = math.exp(-float(dt) / self.forgetting_time)
        self.A *= gamma
        if a > 0:
            self.A += (1.0 - gamma) * a * (np.eye(3) - np.outer(f_hat, f_hat))
        if b > 0:
            self.A += (1.0 - gamma) * b * np.outer(u, u)
        return self.solve()

    def solve(self) -> tuple[np.ndarray, float]:
        """(n̂, confidence) of the current information (the eigen-decomposition of the module docstring)."""
        B = self.B
        Q = B.T @ (self.A + self.prior_weight * (np.eye(3) - np.outer(self.n0, self.n0))) @ B
        w, V = np.linalg.eigh(0.5 * (Q + Q.T))
        n = B @ V[:, 0]
        if n @ self.normal < 0:
            n = -n
        self.normal = n / np.linalg.norm(n)
        sigma1, sigma2 = float(max(w[0], 0.0)), float(w[1])
        self.confidence = max(0.0, (sigma2 - sigma1) / (sigma2 + REFERENCE_INFORMATION))
        return self.normal.copy(), self.confidence


# -- the pieces that read the estimate ---------------------------------------------------------------------
class TrackedPointContact(PointContact):
    """A ``PointContact`` whose force basis follows a ``SurfaceEstimate``: ``PointContact.surface_basis`` of the
    estimate's rotation, recomputed whenever the estimate changes (so J_c, the force Jacobian and the force
    tasks' projection of the measurement follow it).  Build it as a ``PointContact`` (``on_surface``), then
    ``follow(estimate, mu, plane, sliding)`` with the arguments its basis was made with."""

    _estimate: SurfaceEstimate | None = None

    def follow(self, estimate: SurfaceEstimate, mu: float, plane: tuple[int, int] | None,
               sliding: bool) -> "TrackedPointContact":
        self._estimate, self._basis_args, self._version = estimate, (float(mu), plane, bool(sliding)), None
        self._sync()
        return self

    @property
    def basis(self) -> np.ndarray:
        self._sync()
        return self._basis

    @basis.setter
    def basis(self, value: np.ndarray) -> None:
        self._basis = value

    def _sync(self) -> None:
        est = self._estimate
        if est is None or est.version == self._version:
            return
        mu, plane, sliding = self._basis_args
        B = PointContact.surface_basis(est.rotation, mu, plane, sliding)
        self._basis[:] = B
        self._BT[:] = B.T
        self.surface = est.surface  # the gap and the monitor's geometry follow the estimate too
        self._version = est.version

    def motion_rows(self, state, Jc: np.ndarray, rhs: np.ndarray) -> None:
        self._sync()
        super().motion_rows(state, Jc, rhs)


class TrackedFrameTask(FrameTask):
    """A ``FrameTask`` whose task axes are a ``SurfaceEstimate``'s rotation (columns t1, t2, n), updated
    whenever the estimate changes; the mask keeps selecting the same columns."""

    _estimate: SurfaceEstimate | None = None

    def follow(self, estimate: SurfaceEstimate) -> "TrackedFrameTask":
        self._estimate, self._version = estimate, None
        return self

    def bind(self, layout, state) -> None:
        super().bind(layout, state)
        self._version = None

    def _sync(self) -> None:
        est = self._estimate
        if est is None or est.version == self._version or not hasattr(self, "_R6T"):
            return
        self.axes = np.array(est.rotation, dtype=float)
        self._R6T = np.kron(np.eye(2), self.axes.T)
        self._world_axes = bool(np.array_equal(self.axes, np.eye(3)))
        self._version = est.version

    def errors(self, state, t: float):
        self._sync()
        return super().errors(state, t)

    def fill(self, state, tick, A: np.ndarray, b: np.ndarray) -> None:
        self._sync()
        super().fill(state, tick, A, b)


# -- the estimator in the loop -------------------------------------------------------------------------------
class SurfaceEstimation(ControllerWrapper):
    """``controller`` (built from a ``HybridTask`` with a ``surface_estimate``) with the online normal estimate:
    each tick, before the wrapped controller, the estimator takes the measured force of contact ``contact``
    (default: the tool's) and the velocity of the contact point, v_tool + ω × (−r n̂) (the tool frame's
    LOCAL_WORLD_ALIGNED velocity at the tick's (q, v) on the controller's model, r the tool radius), and the
    task's ``SurfaceEstimate`` takes its estimate when confident (``min_confidence``).  Without a measurement
    nothing is updated (the estimate needs the force sensor).  ``history`` holds per tick (t, n̂ used, raw
    estimate, confidence).  ``estimator_options`` go to ``NormalEstimator``.  Everything else is the wrapped
    controller's."""

    def __init__(self, controller: Controller, task, dt: float = 1e-3, contact: str = "tool",
                 min_confidence: float = MIN_CONFIDENCE, **estimator_options):
        if task.surface_estimate is None:
            raise ValueError("surface estimation: the controller's task has no surface_estimate to update")
        if not (0.0 <= min_confidence < 1.0):
            raise ValueError(f"surface estimation: min_confidence must be in [0, 1), got {min_confidence}")
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"surface estimation: control period dt must be > 0 (s), got {dt}")
        super().__init__(controller)
        self.estimate = task.surface_estimate
        self.estimator = NormalEstimator(self.estimate.prior.normal, self.estimate.plane, **estimator_options)
        self.dt, self.contact, self.min_confidence = float(dt), contact, float(min_confidence)
        self.radius = float(task.robot.tool_radius)
        self._data = controller.model.createData()
        self._frame = controller.model.getFrameId(task.tool_frame)
        self.history: list[tuple[float, np.ndarray, np.ndarray, float]] = []
        self.failed_updates = 0  # ticks whose estimator update raised (malformed readings): the belief was kept

    def contact_velocity(self, q, v) -> np.ndarray:
        """The contact point's velocity (3, WORLD, m/s) at (q, v): v_tool + ω × (−r n̂)."""
        model, data = self.model, self._data
        pin.forwardKinematics(model, data, np.asarray(q, float), np.asarray(v, float))
        twist = pin.getFrameVelocity(model, data, self._frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return twist.linear + np.cross(twist.angular, -self.radius * self.estimate.normal)

    def observe(self, q, v, t: float, measured: Mapping[str, np.ndarray] | None) -> None:
        """Run the estimator on this tick's measurement (if any, and finite) and update the estimate."""
        f = None if not measured else measured.get(self.contact)
        if f is None:
            return
        f = np.asarray(f, dtype=float)
        q, v = np.asarray(q, float), np.asarray(v, float)
        if f.shape != (3,) or not (np.all(np.isfinite(f)) and np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            return
        n, c = self.estimator.update(f, self.contact_velocity(q, v), self.dt)
        if c >= self.min_confidence:
            self.estimate.set_normal(n, c)
        self.history.append((float(t), self.estimate.normal.copy(), n, c))

    def compute(self, q, v, t: float = 0.0, measured_forces=None) -> ControlResult:
        try:
            self.observe(q, v, t, measured_forces)
        except Exception:  # the estimate never stops the loop: the wrapped controller runs on the last belief
            self.failed_updates += 1
        return self.inner.compute(q, v, t, measured_forces)

    def reset(self) -> None:
        self.inner.reset()
        self.estimator.reset()
        self.estimate.reset()
        self.history.clear()
        self.failed_updates = 0
