"""Damped least-squares inverse kinematics, used to place a robot at a scenario's start."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def solve_ik(model: pin.Model, frame: str, position, rotation=None, q_init=None, rows=None,
             iterations: int = 500, tol: float = 1e-10, damping: float = 1e-6) -> np.ndarray:
    """A configuration that puts ``frame`` at ``position`` (WORLD, m) and, if given, ``rotation`` (3x3).

    ``rows`` picks the rows of the 6-D error (x, y, z, rx, ry, rz) to satisfy (default: all that are
    specified).  Angles of one-dof revolute joints are shifted by whole turns into their limits.  Raises
    ValueError if the target is not reached to ``tol`` or the result is outside the joint limits.
    """
    if not model.existFrame(frame):
        raise ValueError(f"unknown frame {frame!r}")
    data = model.createData()
    fid = model.getFrameId(frame)
    q = pin.neutral(model) if q_init is None else np.array(q_init, dtype=float)
    if rows is None:
        rows = list(range(3)) if rotation is None else list(range(6))
    rows = np.asarray(rows)
    err = np.zeros(6)
    for _ in range(iterations):
        pin.framesForwardKinematics(model, data, q)
        oMf = data.oMf[fid]
        err[:3] = np.asarray(position) - oMf.translation
        err[3:] = 0.0 if rotation is None else pin.log3(np.asarray(rotation) @ oMf.rotation.T)
        e = err[rows]
        if np.linalg.norm(e) < tol:
            return _wrapped_within_limits(model, q)
        J = pin.computeFrameJacobian(model, data, q, fid, LWA)[rows]
        dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(len(rows)), e)
        q = pin.integrate(model, q, dq)
    raise ValueError(f"inverse kinematics of {frame!r} did not converge (residual {np.linalg.norm(e):.2e})")


def _wrapped_within_limits(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """Shift each one-dof revolute angle by whole turns into its limits (nearest to 0 when several fit);
    raise if some joint fits in no shift."""
    q = q.copy()
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    for j in model.joints[1:]:
        if j.shortname() in ("JointModelRY", "JointModelRX", "JointModelRZ", "JointModelRevoluteUnaligned"):
            i = j.idx_q
            base = (q[i] + np.pi) % (2 * np.pi) - np.pi  # any number of turns away, then the shifts that fit
            candidates = [base + 2 * np.pi * k for k in range(-2, 3)]
            inside = [c for c in candidates if lo[i] - 1e-9 <= c <= hi[i] + 1e-9]
            if inside:
                q[i] = min(inside, key=abs)
    if np.any(q < lo - 1e-9) or np.any(q > hi + 1e-9):
        raise ValueError(f"inverse kinematics found q = {np.round(q, 3)} outside the joint limits; try another q_init")
    return q
