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

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """Recompute everything at (q, v).  q: configuration (nq), v: velocity (nv, tangent space)."""
        model, data = self.model, self.data
        self.q[:] = q
        self.v[:] = v
        pin.forwardKinematics(model, data, self.q, self.v, self._zero)
        pin.updateFramePlacements(model, data)
        for k, fid in enumerate(self._frame_ids):
            self.drift[k][:3] = pin.getFrameClassicalAcceleration(model, data, fid, LWA).linear
            self.drift[k][3:] = pin.getFrameAcceleration(model, data, fid, LWA).angular
            self.velocity[k][:] = pin.getFrameVelocity(model, data, fid, LWA).vector
            self.placement[k] = data.oMf[fid]
        pin.computeJointJacobians(model, data, self.q)
        for k, fid in enumerate(self._frame_ids):
            self.J[k][:] = pin.getFrameJacobian(model, data, fid, LWA)
        pin.crba(model, data, self.q)
        self.M[:] = data.M
        self.M[self._lower] = self.M.T[self._lower]
        self.h[:] = pin.nonLinearEffects(model, data, self.q, self.v)
