"""Joint posture task: q̈ = q̈_ref + K_d (v_ref − v) + K_p (q_ref ⊖ q) on the actuated joints (rad, rad/s)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.protocol import Layout, Task, TickContext, check_gain, check_weight
from wbc.reference import ConstantReference
from wbc.state import RobotState


class PostureTask(Task):
    """Hold or track a joint configuration.

    Args:
        reference: target configuration (nq, rad) or a callable t -> (q_ref, v_ref, a_ref).
        kp, kd: gains (1/s², 1/s), scalars or one per actuated joint.
        weight: cost weight (>= 0).
        joints: names of the joints to hold (default: every actuated joint).
    """

    def __init__(self, reference, kp=10.0, kd=None, weight: float = 1e-3, joints=None, name: str = "posture"):
        self.name = name
        self.joints = None if joints is None else list(joints)
        self.weight = check_weight(name, weight)
        self._reference_in = reference
        self.kp_in = check_gain(name, "kp", kp)
        self.kd_in = check_gain(name, "kd", 2.0 * np.sqrt(self.kp_in) if kd is None else kd)
        self.dim = 0

    def bind(self, layout: Layout, state: RobotState) -> None:
        model = state.model
        self.model = model
        self._first = layout.nv - layout.na  # skip the floating base's 6 rows
        if self.joints is None:
            self._dofs = np.arange(self._first, layout.nv)
        else:
            dofs = []
            for j in self.joints:
                if not model.existJointName(j):
                    known = [n for n in model.names[1:]]
                    raise ValueError(f"{self.name}: unknown joint {j!r}; the model's joints are {known}")
                jid = model.getJointId(j)
                if model.joints[jid].nv != 1 or model.joints[jid].idx_v < self._first:
                    raise ValueError(f"{self.name}: joint {j!r} is not a one-dof actuated joint")
                dofs.append(model.joints[jid].idx_v)
            self._dofs = np.array(dofs, dtype=int)
        self.dim = len(self._dofs)
        self._rows = np.arange(self.dim)
        contiguous = self.dim > 0 and np.array_equal(self._dofs, np.arange(self._dofs[0], self._dofs[0] + self.dim))
        self._dof_index = slice(int(self._dofs[0]), int(self._dofs[0]) + self.dim) if contiguous else self._dofs
        self.reference = self._checked_reference(self._reference_in)
        ref = self.reference  # a fixed target (v_ref = q̈_ref = 0) takes a shorter path each tick
        fixed = isinstance(ref, ConstantReference) and not (np.any(ref.value[1]) or np.any(ref.value[2]))
        self._fixed = ref if fixed else None
        for label, g in (("kp", self.kp_in), ("kd", self.kd_in)):
            if g.size not in (1, self.dim):
                raise ValueError(f"{self.name}: {label} needs 1 or {self.dim} values, got {g.size}")
        self.kp = np.broadcast_to(self.kp_in, (self.dim,)).copy()
        self.kd = np.broadcast_to(self.kd_in, (self.dim,)).copy()

    def _checked_reference(self, ref):
        model = self.model
        if not callable(ref):
            q = np.asarray(ref, dtype=float)
            if q.shape != (model.nq,):
                raise ValueError(f"{self.name}: reference must have nq={model.nq} entries, got {q.shape}")
            zero = np.zeros(model.nv)
            ref = ConstantReference((q.copy(), zero, zero))
        q0, v0, a0 = ref(0.0)
        if np.shape(q0) != (model.nq,) or np.shape(v0) != (model.nv,) or np.shape(a0) != (model.nv,):
            raise ValueError(f"{self.name}: reference must return (q (nq={model.nq}), v (nv), a (nv))")
        if not (np.all(np.isfinite(q0)) and np.all(np.isfinite(v0)) and np.all(np.isfinite(a0))):
            raise ValueError(f"{self.name}: reference is not finite at t=0")
        return ref

    @property
    def dofs(self) -> np.ndarray:
        """Indices (in v) of the joints this task holds."""
        return self._dofs

    def acceleration_command(self, state: RobotState, t: float) -> np.ndarray:
        """q̈_ref + K_d (v_ref − v) + K_p (q_ref ⊖ q) on ``dofs`` (rad/s²), ⊖ pinocchio's ``difference``."""
        d = self._dof_index
        ref = self.reference
        if ref is self._fixed:  # a fixed target: v_ref = q̈_ref = 0
            err = pin.difference(self.model, state.q, ref.value[0])[d]
            return self.kp * err - self.kd * state.v[d]
        q_ref, v_ref, a_ref = ref(t)
        err = pin.difference(self.model, state.q, q_ref)[d]
        return np.asarray(a_ref)[d] + self.kd * (np.asarray(v_ref)[d] - state.v[d]) + self.kp * err

    def motion_jacobian(self, state: RobotState) -> np.ndarray:
        """The selection of the task's dofs: row i is 1 at dof ``dofs()[i]``, 0 elsewhere."""
        S = np.zeros((self.dim, state.nv))
        S[self._rows, self._dofs] = 1.0
        return S

    def fill(self, state: RobotState, tick: TickContext, A: np.ndarray, b: np.ndarray) -> None:
        A[self._rows, self._dofs] = 1.0  # motion_jacobian's selection, written into the zeroed rows
        b[:] = self.acceleration_command(state, tick.t)
