"""The common description of a hybrid motion/force task, shared by the QP and the closed-form laws.

A ``HybridTask`` asks the tool frame to follow a motion reference in the directions the contact leaves
free, to keep an orientation, and to apply a normal force on a surface.  Every comparison controller is
built from one (``wbc.hybrid.make_controller``).  The task objects both kinds of controller compute their
commands with come from the same factories here (``motion_task``, ``force_task``, ``posture_task``,
``tool_contact``, ``extra_point_contacts``): the QP puts them in its cost, the closed-form laws read
their errors and commands (``wbc.hybrid.laws.base``), so each formula exists once, in ``tasks/``.

Task coordinates y (WORLD axes): for a planar robot in the x-z plane, y = (x, z, θ_y) (rows 0, 2, 4 of
the LOCAL_WORLD_ALIGNED frame Jacobian); for a 3-D robot, the full 6-D (linear, angular).
The selection matrix S (k x k, in task coordinates) is n nᵀ on the linear rows, 0 on the angular rows:
S selects the force-controlled direction (the surface normal n), I − S the motion directions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from typing import TYPE_CHECKING, Sequence

import numpy as np

from tasks import ContactForceTask, FrameTask, PointContact, PostureTask
from wbc.hybrid.surface_estimate import SurfaceEstimate, TrackedFrameTask, TrackedPointContact
from wbc.reference import ForceReference, MotionReference, as_force_reference, as_motion_reference

if TYPE_CHECKING:  # the types only: importing ``robots`` would load MuJoCo, which the study's maths do not need
    from robots.robot import Robot
    from robots.scene import Surface

#: the name of the tool's contact on the task surface (forces and measurements are keyed by it)
TOOL_CONTACT = "tool"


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
            friction-cone rows.  The closed-form laws use the normal row only either way (their
            ``friction=True`` option models the kinetic friction as the QP does, with the sliding contact).
        surface_estimate: a live estimate of the surface's orientation (``wbc.hybrid.surface_estimate``), or
            None: the controllers built from this task then read the normal, the contact basis and the motion
            task's tangent axes from it each tick (``contact_normal``, ``surface_rotation``, ``tool_contact``,
            ``motion_task(follow_surface=True)``); ``normal`` stays the believed surface's.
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
    surface_estimate: SurfaceEstimate | None = None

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
    def contact_normal(self) -> np.ndarray:
        """The normal the controllers use now (WORLD): the surface estimate's if the task has one, else
        ``normal``."""
        return self.normal if self.surface_estimate is None else self.surface_estimate.normal.copy()

    @property
    def surface_rotation(self) -> np.ndarray:
        """The surface's axes the controllers use now (columns t1, t2, n, WORLD): the estimate's, else the
        believed surface's ``rotation``."""
        if self.surface is None:
            raise ValueError("a hybrid task in free space has no surface")
        return self.surface.rotation if self.surface_estimate is None else self.surface_estimate.rotation.copy()

    @property
    def selection(self) -> np.ndarray:
        """S in task coordinates: n nᵀ on the linear rows (force direction), zero elsewhere."""
        return selection_matrix(self.normal, self.task_rows)

    @property
    def gains(self) -> tuple[np.ndarray, np.ndarray]:
        """(K_p, K_d) per axis of the 6-D task coordinates (linear: kp, kd; angular: kp_rot, kd_rot)."""
        return (np.array([self.kp] * 3 + [self.kp_rot] * 3), np.array([self.kd] * 3 + [self.kd_rot] * 3))

    def motion_task(self, axes=None, mask: Sequence[int] = (1, 1, 1, 1, 1, 1), weight: float = 1.0,
                    name: str = "tool_motion", follow_surface: bool = False) -> FrameTask:
        """The tool's ``FrameTask``: motion reference, held orientation, this task's gains, on the axes
        ``mask`` of the task axes ``axes`` (default WORLD).  With ``follow_surface`` and a surface estimate, the
        task axes are the estimate's (``surface_rotation``) and follow it (``TrackedFrameTask``)."""
        kp, kd = self.gains
        if follow_surface and self.surface_estimate is not None:
            return TrackedFrameTask(self.tool_frame, position=self.motion, orientation=self.orientation, mask=mask,
                                    axes=self.surface_rotation, kp=kp, kd=kd, weight=weight,
                                    name=name).follow(self.surface_estimate)
        return FrameTask(self.tool_frame, position=self.motion, orientation=self.orientation, mask=mask, axes=axes,
                         kp=kp, kd=kd, weight=weight, name=name)

    def posture_task(self, weight: float = 1e-3) -> PostureTask:
        """The ``PostureTask`` that pulls the redundancy to ``posture`` (K_p = posture_kp, K_d = 2 √K_p)."""
        return PostureTask(self.posture, kp=self.posture_kp, weight=weight)

    def force_task(self, contact: PointContact, normal_force: ForceReference | None = None, weight: float = 1.0,
                   integral_limit: float = 50.0, name: str | None = None) -> ContactForceTask:
        """A ``ContactForceTask`` on ``contact``: the normal force ``normal_force`` (default: this task's), zero
        tangential components, and this task's PI gains on the measured force."""
        reference = normal_only(self.normal_force if normal_force is None else normal_force, contact.dim)
        return ContactForceTask(contact, reference, kp=self.force_kp, ki=self.force_ki, weight=weight,
                                integral_limit=integral_limit, name=name)

    def tool_contact(self, frictionless: bool = False, **kwargs) -> PointContact:
        """The ``PointContact`` of the tool on the task surface: with friction-cone rows, or sliding with
        kinetic friction when ``sliding`` (on a surface with friction), or normal-only when the surface is
        frictionless or ``frictionless`` is asked (what the closed-form laws model by default).  With a surface
        estimate, a ``TrackedPointContact`` whose basis follows it."""
        if self.surface is None:
            raise ValueError("a hybrid task in free space has no contact")
        if frictionless:
            kwargs.update(mu=0.0, sliding=False)
        kwargs.setdefault("kd", self.contact_kd)
        kwargs.setdefault("sliding", self.sliding and self.surface.mu > 0)
        if self.surface_estimate is None:
            return PointContact.on_surface(TOOL_CONTACT, self.tool_frame, self.surface, plane=self.robot.plane,
                                           offset=self.robot.tool_radius, **kwargs)
        contact = TrackedPointContact.on_surface(TOOL_CONTACT, self.tool_frame, self.surface_estimate.surface,
                                                 plane=self.robot.plane, offset=self.robot.tool_radius, **kwargs)
        mu = self.surface.mu if kwargs.get("mu") is None else kwargs["mu"]
        return contact.follow(self.surface_estimate, mu, self.robot.plane, kwargs["sliding"])

    def extra_point_contacts(self, frictionless: bool = False, sliding: bool | None = None) -> list[PointContact]:
        """The ``PointContact`` of every extra contact, as ``tool_contact`` builds the tool's (``sliding``
        overrides the task's ``sliding``)."""
        contacts = []
        slides = self.sliding if sliding is None else sliding
        for c in self.extra_contacts:
            sliding = slides and c.surface.mu > 0 and not frictionless
            contacts.append(PointContact.on_surface(c.name, c.frame, c.surface, plane=self.robot.plane,
                                                    mu=0.0 if frictionless else None, offset=c.radius,
                                                    kd=self.contact_kd, sliding=sliding))
        return contacts

    @property
    def contact_geoms(self) -> dict[str, str]:
        """Contact name -> MuJoCo geom whose force is measured (the tool's and the extra contacts')."""
        geoms = {TOOL_CONTACT: self.robot.contact_geoms[0]} if self.surface is not None else {}
        geoms.update({c.name: c.geom for c in self.extra_contacts})
        return geoms


def selection_matrix(normal, rows) -> np.ndarray:
    """The selection matrix S (k x k) on the rows ``rows`` of the 6-D task coordinates (linear, angular):
    n nᵀ on the linear block (the force-controlled direction, the surface normal n), zero elsewhere
    (docs/REFERENCES.md, review eq. (8)-(10))."""
    n = np.asarray(normal, dtype=float)
    S6 = np.zeros((6, 6))
    S6[:3, :3] = np.outer(n, n)
    rows = np.asarray(rows)
    return S6[np.ix_(rows, rows)]


def normal_only(normal_force: ForceReference, dim: int) -> ForceReference:
    """A force reference in a contact basis [t.., n] of ``dim`` columns from a normal-force one: zero
    tangential components."""
    if dim == 1:
        return normal_force
    zeros = np.zeros(dim - 1)
    return lambda t: np.concatenate([zeros, np.atleast_1d(normal_force(t))])
