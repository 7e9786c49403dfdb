"""The QP controller of a hybrid task: the comparison's ``qp`` (docs/DESIGN.md, "The QP").

One ``QPController`` over x = [q̈; τ; λ] with the task's tool contact (sliding with kinetic friction on a
surface with friction, see ``HybridTask.sliding``) and its extra contacts as contacts, one force task per
contact, the tool motion on the surface's tangent axes (all six axes in free space; the in-plane ones for
a planar robot), the posture, a torque regularisation, torque limits and joint-limit braking.  With a
surface estimate (``HybridTask.surface_estimate``) the contact's basis and the motion task's tangent axes
follow the estimate each tick (``wbc.hybrid.surface_estimate``).
"""

from __future__ import annotations

import numpy as np

from tasks import JointPositionLimits, TorqueLimits, TorqueRegularization
from wbc.hybrid.task import HybridTask
from wbc.qp_controller import QPController


def build_qp(task: HybridTask, solver: str = "proxsuite", dt: float = 1e-3, force_weight: float = 10.0,
             motion_weight: float = 1.0, posture_weight: float = 1e-3, torque_weight: float = 1e-6,
             joint_limits: bool = True, name: str = "qp") -> QPController:
    """The QP controller for ``task``: contacts + force tasks + motion task + posture + limits.

    Weights are dimensionless cost weights (force in N, motion in m/s², posture in rad/s², torque in N m);
    ``solver`` is a back-end name of ``wbc.solvers``; ``dt`` the control period (s)."""
    robot = task.robot
    contacts, pieces = [], []
    if task.surface is not None:
        contact = task.tool_contact()
        contacts.append(contact)
        axes = task.surface_rotation  # columns t1, t2, n (the surface estimate's, if the task has one)
        lin_mask = (1, 1, 0)
        pieces.append(task.force_task(contact, weight=force_weight))
    else:
        axes, lin_mask = np.eye(3), (1, 1, 1)
    for extra, point in zip(task.extra_contacts, task.extra_point_contacts()):
        contacts.append(point)
        pieces.append(task.force_task(point, extra.normal_force, weight=force_weight))
    if robot.plane is not None:  # in-plane axes only: the tangent in the plane and the rotation about y
        free_axes = [i for i in range(2) if abs(axes[1, i]) < 0.5] if task.surface is not None else [0, 2]
        lin_mask = tuple(1 if i in free_axes else 0 for i in range(3))
        ang_mask = tuple(1 if abs(axes[1, i]) > 0.5 else 0 for i in range(3))
    else:
        ang_mask = (1, 1, 1)
    pieces.append(task.motion_task(axes=axes, mask=lin_mask + ang_mask, weight=motion_weight,
                                   follow_surface=task.surface is not None))
    pieces.append(task.posture_task(weight=posture_weight))
    pieces.append(TorqueRegularization(torque_weight))
    constraints = [TorqueLimits(robot.torque_limits)]
    if joint_limits:
        constraints.append(JointPositionLimits(robot.model.lowerPositionLimit, robot.model.upperPositionLimit))
    return QPController(robot, pieces, contacts, constraints, solver=solver, dt=dt, name=name)
