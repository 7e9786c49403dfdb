"""The common description of a hybrid motion/force task, shared by the QP and the closed-form laws.

A ``HybridTask`` asks the tool frame to follow a motion reference in the directions the contact leaves
free, to keep an orientation, and to apply a normal force on a surface.  Every comparison controller is
built from one (``wbc.laws.make_controller`` for the closed forms, :func:`build_qp` for the QP).

Task coordinates y (WORLD axes): for a planar robot in the x-z plane, y = (x, z, θ_y) (rows 0, 2, 4 of
the LOCAL_WORLD_ALIGNED frame Jacobian); for a 3-D robot, the full 6-D (linear, angular).
The selection matrix S (k x k, in task coordinates) is n nᵀ on the linear rows, 0 on the angular rows:
S selects the force-controlled direction (the surface normal n), I − S the motion directions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from robots.robot import Robot
from robots.scene import Surface
from wbc.reference import ForceReference, MotionReference, as_force_reference, as_motion_reference


@dataclass(frozen=True)
class ExtraContact:
    """A contact of the robot away from the tool (e.g. the forearm resting on an edge).

    Attributes:
        name: contact name (forces and measurements are keyed by it).
        frame: the robot frame at the contact point (the centre of a contact sphere).
        geom: the MuJoCo geom that touches (its force is measured).
        surface: the surface it rests on; frictionless surfaces give a normal-only contact.
        radius: frame-to-surface distance at contact (m).
        normal_force: the normal force on the robot the controllers that command it should apply (N), of t.
    """

    name: str
    frame: str
    geom: str
    surface: Surface
    radius: float
    normal_force: ForceReference


@dataclass
class HybridTask:
    """Motion of the tool in the free directions, a held orientation, a normal force on ``surface``.

    Attributes:
        robot: the robot as the controller believes it to be.
        surface: the contact surface (as the controller believes it), or None for free space.
        motion: tool-centre motion reference (WORLD, m); its normal component is ignored in contact.
        orientation: tool orientation to hold (3x3, WORLD).
        normal_force: force of the surface on the robot along the outward normal (N, >= 0), of t.
        kp, kd: motion gains (1/s², 1/s); kp_rot, kd_rot: orientation gains.
        force_kp, force_ki: PI gains on the measured force (dimensionless, 1/s); 0, 0 = feed-forward.
        posture: joint configuration the redundancy (null space) is pulled to; posture_kp its gain (1/s²).
        contact_kd: damping of the contact-velocity drift stabilisation (1/s).
        extra_contacts: contacts away from the tool (``ExtraContact``); the selection-matrix laws refuse them.
        sliding: on a surface with friction, the tool slides: the QP's contact models kinetic friction
            (a sliding ``PointContact``, force f_n (n − μ ŝ)); otherwise it is a sticking contact with
            friction-cone rows.  The closed-form laws use the normal row only either way.
    """

    robot: Robot
    surface: Surface | None
    motion: MotionReference
    orientation: np.ndarray
    normal_force: ForceReference = field(default=lambda t: np.zeros(1))
    kp: float = 400.0
    kd: float = 40.0
    kp_rot: float = 400.0
    kd_rot: float = 40.0
    force_kp: float = 0.0
    force_ki: float = 0.0
    posture: np.ndarray | None = None
    posture_kp: float = 25.0
    contact_kd: float = 0.0
    sliding: bool = True
    extra_contacts: tuple = ()

    def __post_init__(self) -> None:
        self.motion = as_motion_reference(self.motion, 3, "hybrid task motion")
        self.normal_force = as_force_reference(self.normal_force, 1, "hybrid task normal force")
        R = np.asarray(self.orientation, dtype=float)
        if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-6):
            raise ValueError("hybrid task orientation must be a 3x3 rotation matrix")
        for name in ("kp", "kd", "kp_rot", "kd_rot", "force_kp", "force_ki", "posture_kp", "contact_kd"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"hybrid task gain {name} must be finite and >= 0, got {value}")
        if self.posture is None:
            self.posture = self.robot.q0.copy()
        if np.shape(self.posture) != (self.robot.nq,):
            raise ValueError(f"hybrid task posture must have {self.robot.nq} entries")

    @property
    def tool_frame(self) -> str:
        return self.robot.tool_frame

    @property
    def planar(self) -> bool:
        return self.robot.plane is not None

    @property
    def task_rows(self) -> np.ndarray:
        """Rows of the 6-D LOCAL_WORLD_ALIGNED Jacobian that make the task coordinates."""
        return np.array([0, 2, 4]) if self.planar else np.arange(6)

    @property
    def normal(self) -> np.ndarray:
        """The surface's outward normal (WORLD); zeros in free space."""
        return np.zeros(3) if self.surface is None else np.asarray(self.surface.normal)

    @property
    def selection(self) -> np.ndarray:
        """S in task coordinates: n nᵀ on the linear rows (force direction), zero elsewhere."""
        rows = self.task_rows
        S6 = np.zeros((6, 6))
        S6[:3, :3] = np.outer(self.normal, self.normal)
        return S6[np.ix_(rows, rows)]

    def contact(self, **kwargs):
        """The ``tasks.PointContact`` of this task's tool on its surface (frictionless if the surface is)."""
        from tasks.point_contact import PointContact

        if self.surface is None:
            raise ValueError("a hybrid task in free space has no contact")
        kwargs.setdefault("kd", self.contact_kd)
        kwargs.setdefault("sliding", self.sliding and self.surface.mu > 0)
        return PointContact.on_surface("tool", self.tool_frame, self.surface, plane=self.robot.plane,
                                       offset=self.robot.tool_radius, **kwargs)

    def extra_point_contacts(self) -> list:
        """The ``tasks.PointContact`` of every extra contact (normal-only on a frictionless surface)."""
        from tasks.point_contact import PointContact

        return [PointContact.on_surface(c.name, c.frame, c.surface, plane=self.robot.plane, offset=c.radius,
                                        kd=self.contact_kd, sliding=self.sliding and c.surface.mu > 0)
                for c in self.extra_contacts]

    @property
    def contact_geoms(self) -> dict[str, str]:
        """Contact name -> MuJoCo geom whose force is measured (the tool's and the extra contacts')."""
        geoms = {"tool": self.robot.contact_geoms[0]} if self.surface is not None else {}
        geoms.update({c.name: c.geom for c in self.extra_contacts})
        return geoms

    def task_reference(self, t: float, oMf: pin.SE3):
        """(error e, velocity reference ẏ_ref, acceleration reference ÿ_ref) in task coordinates at t.

        Position part from ``motion``; orientation part from ``orientation`` (constant: zero velocity).
        """
        p_ref, v_ref, a_ref = self.motion(t)
        e6 = np.zeros(6)
        e6[:3] = np.asarray(p_ref) - oMf.translation
        e6[3:] = pin.log3(self.orientation @ oMf.rotation.T)
        v6 = np.concatenate([np.asarray(v_ref), np.zeros(3)])
        a6 = np.concatenate([np.asarray(a_ref), np.zeros(3)])
        rows = self.task_rows
        return e6[rows], v6[rows], a6[rows]


def _normal_only(normal_force, dim: int):
    """A contact-basis force reference from a normal-force one: zero tangential components (basis [t.., n])."""
    if dim == 1:
        return normal_force
    return lambda t: np.concatenate([np.zeros(dim - 1), np.atleast_1d(normal_force(t))])


def build_qp(task: HybridTask, solver: str = "proxsuite", dt: float = 1e-3, force_weight: float = 10.0,
             motion_weight: float = 1.0, posture_weight: float = 1e-3, torque_weight: float = 1e-6,
             joint_limits: bool = True, name: str = "qp"):
    """The QP controller for ``task``: contact + force task + motion task + posture + limits."""
    from tasks import (ContactForceTask, FrameTask, JointPositionLimits, PostureTask, TorqueLimits,
                       TorqueRegularization)
    from wbc.qp_controller import QPController

    robot = task.robot
    contacts, pieces = [], []
    if task.surface is not None:
        contact = task.contact()
        contacts.append(contact)
        axes = task.surface.rotation  # columns t1, t2, n
        lin_mask = (1, 1, 0)
        ref = _normal_only(task.normal_force, contact.dim)
        pieces.append(ContactForceTask(contact, ref, kp=task.force_kp, ki=task.force_ki, weight=force_weight))
    else:
        axes, lin_mask = np.eye(3), (1, 1, 1)
    for extra, point in zip(task.extra_contacts, task.extra_point_contacts()):
        contacts.append(point)
        pieces.append(ContactForceTask(point, _normal_only(extra.normal_force, point.dim), kp=task.force_kp,
                                       ki=task.force_ki, weight=force_weight, name=f"force_task[{extra.name}]"))
    if robot.plane is not None:  # in-plane axes only: the tangent in the plane and the rotation about y
        free_axes = [i for i in range(2) if abs(axes[1, i]) < 0.5] if task.surface is not None else [0, 2]
        lin_mask = tuple(1 if i in free_axes else 0 for i in range(3))
        ang_mask = tuple(1 if abs(axes[1, i]) > 0.5 else 0 for i in range(3))
    else:
        ang_mask = (1, 1, 1)
    pieces.append(FrameTask(task.tool_frame, position=task.motion, orientation=task.orientation,
                            mask=lin_mask + ang_mask, axes=axes,
                            kp=[task.kp] * 3 + [task.kp_rot] * 3, kd=[task.kd] * 3 + [task.kd_rot] * 3,
                            weight=motion_weight, name="tool_motion"))
    pieces.append(PostureTask(task.posture, kp=task.posture_kp, weight=posture_weight))
    pieces.append(TorqueRegularization(torque_weight))
    constraints = [TorqueLimits(robot.torque_limits)]
    if joint_limits:
        constraints.append(JointPositionLimits(robot.model.lowerPositionLimit, robot.model.upperPositionLimit))
    return QPController(robot, pieces, contacts, constraints, solver=solver, dt=dt, name=name)
