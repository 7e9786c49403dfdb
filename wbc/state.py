"""One pinocchio pass per control tick: everything the tasks, contacts and laws read.

``RobotState.update(q, v)`` computes, once:
  - ``M`` (nv x nv, symmetric), the joint-space inertia matrix (kg m²);
  - ``h`` (nv), the nonlinear effects (Coriolis, centrifugal and gravity torques, N m);
  - for every registered frame: its placement ``oMf`` (WORLD), its 6 x nv Jacobian ``J`` in
    LOCAL_WORLD_ALIGNED (linear rows 0-2, angular rows 3-5), its spatial velocity ``J v`` and its drift
    ``J̇ v`` (the classical acceleration of the frame origin, linear rows 0-2, and the angular
    acceleration, rows 3-5, when q̈ = 0), all expressed in WORLD axes.
Tasks and contacts read these arrays; none of them calls pinocchio's dynamics again.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def has_free_flyer(model: pin.Model) -> bool:
    """True for a floating-base model (its first joint is a free flyer: 6 unactuated dofs)."""
    return model.njoints > 1 and model.joints[1].shortname() == "JointModelFreeFlyer"


class RobotState:
    """Kinematics and dynamics of ``model`` at the latest (q, v), for the frames registered with it."""

    def __init__(self, model: pin.Model):
        self.model = model
        self.data = model.createData()
        self.nq, self.nv = model.nq, model.nv
        self.q = pin.neutral(model)
        self.v = np.zeros(self.nv)
        self.M = np.zeros((self.nv, self.nv))
        self.h = np.zeros(self.nv)
        self._zero = np.zeros(self.nv)
        self._lower = np.tril_indices(self.nv, -1)  # pinocchio's CRBA fills the upper triangle only
        self._frame_index: dict[str, int] = {}
        self._frame_ids: list[int] = []
        self.J: list[np.ndarray] = []
        self.drift: list[np.ndarray] = []
        self.velocity: list[np.ndarray] = []
        self.placement: list[pin.SE3] = []
        self.floating_base = has_free_flyer(model)

    def register_frame(self, name: str) -> int:
        """Ask for frame ``name`` to be computed each update; returns its index in this state's lists."""
        if name in self._frame_index:
            return self._frame_index[name]
        if not self.model.existFrame(name):
            known = [f.name for f in self.model.frames]
            raise ValueError(f"unknown frame {name!r}; the model's frames are {known}")
        idx = len(self._frame_ids)
        self._frame_index[name] = idx
        self._frame_ids.append(self.model.getFrameId(name))
        self.J.append(np.zeros((6, self.nv)))
        self.drift.append(np.zeros(6))
        self.velocity.append(np.zeros(6))
        self.placement.append(pin.SE3.Identity())
        return idx

    def twin(self) -> "RobotState":
        """A new state of the same model with the same frames registered in the same order (so that the indices
        the tasks and contacts hold are valid in it too) and the same opt-in quantities: a place to evaluate
        their rows at another configuration without touching this one (``wbc.conditioning``)."""
        other = RobotState(self.model)
        for name in self._frame_index:
            other.register_frame(name)
        if self._centroidal_on:
            other.require_centroidal()
        elif self._com_on:
            other.require_com()
        return other

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """Recompute everything at (q, v).  q: configuration (nq), v: velocity (nv, tangent space)."""
        model, data = self.model, self.data
        self.q[:] = q
        self.v[:] = v
        pin.forwardKinematics(model, data, self.q, self.v, self._zero)
        for k, fid in enumerate(self._frame_ids):
            self.placement[k] = pin.updateFramePlacement(model, data, fid)  # the registered frames only
            self.drift[k][:3] = pin.getFrameClassicalAcceleration(model, data, fid, LWA).linear
            self.drift[k][3:] = pin.getFrameAcceleration(model, data, fid, LWA).angular
            self.velocity[k][:] = pin.getFrameVelocity(model, data, fid, LWA).vector
        pin.computeJointJacobians(model, data, self.q)
        for k, fid in enumerate(self._frame_ids):
            self.J[k][:] = pin.getFrameJacobian(model, data, fid, LWA)
        pin.crba(model, data, self.q)
        self.M[:] = data.M
        self.M[self._lower] = self.M.T[self._lower]
        self.h[:] = pin.nonLinearEffects(model, data, self.q, self.v)
        if self._com_on or self._centroidal_on:
            self._update_opt_in()

    # ------------------------------------------------------------------------------------------------------
    # Opt-in quantities: computed by ``update`` only once a task has asked for them (``require_com``,
    # ``require_centroidal``), so that ticks without a centre-of-mass or momentum task do not pay for them.
    #
    #   com (3, WORLD, m), com_velocity ċ (3, m/s), com_jacobian J_com (3 x nv, ċ = J_com v) and com_drift
    #       J̇_com v (3, m/s²: the CoM acceleration when q̈ = 0), from pinocchio's ``centerOfMass`` (q, v, 0)
    #       and ``jacobianCenterOfMass``;
    #   centroidal_matrix A_g (6 x nv, the centroidal momentum matrix: linear rows 0-2, angular rows 3-5, the
    #       angular momentum about the CoM, WORLD axes), centroidal_momentum h_g = A_g v (N s, N m s) and
    #       centroidal_drift Ȧ_g v (6, N, N m: the rate of h_g when q̈ = 0), from pinocchio's
    #       ``computeCentroidalMapTimeVariation`` (dccrba).  ḣ_g = A_g q̈ + Ȧ_g v, and its linear part is
    #       m c̈ (so A_g[:3] = m J_com).
    # ------------------------------------------------------------------------------------------------------

    _com_on = False
    _centroidal_on = False

    def require_com(self) -> None:
        """From the next ``update`` on, also compute ``com``, ``com_velocity``, ``com_jacobian``, ``com_drift``
        (see above) and ``mass`` (kg).  Idempotent; called by tasks at bind time."""
        if not self._com_on:
            self._com_on = True
            self._allocate_opt_in()

    def require_centroidal(self) -> None:
        """From the next ``update`` on, also compute ``centroidal_matrix``, ``centroidal_momentum`` and
        ``centroidal_drift`` (see above), and the CoM quantities.  Idempotent; called by tasks at bind time."""
        if not self._centroidal_on:
            self._centroidal_on = True
            self._com_on = True
            self._allocate_opt_in()

    def _allocate_opt_in(self) -> None:
        if not hasattr(self, "com"):
            self.mass = float(pin.computeTotalMass(self.model))
            self.com = np.zeros(3)
            self.com_velocity = np.zeros(3)
            self.com_jacobian = np.zeros((3, self.nv))
            self.com_drift = np.zeros(3)
        if self._centroidal_on and not hasattr(self, "centroidal_matrix"):
            self.centroidal_matrix = np.zeros((6, self.nv))
            self.centroidal_momentum = np.zeros(6)
            self.centroidal_drift = np.zeros(6)

    def _update_opt_in(self) -> None:
        """The opt-in quantities at the state ``update`` just stored."""
        model, data = self.model, self.data
        if self._centroidal_on:
            pin.computeCentroidalMapTimeVariation(model, data, self.q, self.v)  # A_g, Ȧ_g and the CoM
            self.centroidal_matrix[:] = data.Ag
            np.matmul(data.Ag, self.v, out=self.centroidal_momentum)
            np.matmul(data.dAg, self.v, out=self.centroidal_drift)
            self.com[:] = data.com[0]
            self.com_jacobian[:] = data.Ag[:3] / self.mass
            self.com_velocity[:] = self.centroidal_momentum[:3] / self.mass
            self.com_drift[:] = self.centroidal_drift[:3] / self.mass
            return
        pin.centerOfMass(model, data, self.q, self.v, self._zero)
        self.com[:] = data.com[0]
        self.com_velocity[:] = data.vcom[0]
        self.com_drift[:] = data.acom[0]
        self.com_jacobian[:] = pin.jacobianCenterOfMass(model, data, self.q, False)
