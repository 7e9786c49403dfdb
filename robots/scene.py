"""Environment surfaces that a robot's scene can hold (walls, inclined planes, tables, the floor).

Every surface is a flat face of a box, described by a point on the face and the face's outward unit
normal, both in the WORLD frame (metres).  The outward normal points from the surface towards the
robot, and is the direction of the normal contact force that the surface applies on the robot.  An
``infinite`` surface (the floor) is a MuJoCo plane instead of a box: it has no edges and no thickness.

Friction model (``Surface.friction``):

* ``"wbc"`` (the default, used by every fixed-base scene): the MuJoCo geom has ``condim=1`` (normal forces
  only) and ``wbc.simulation`` applies kinetic Coulomb friction with coefficient ``mu`` itself; MuJoCo's
  soft friction made a tool driven *along* a surface hop off it (see wbc/simulation/mujoco_loop.py).
* ``"mujoco"`` (the default of :func:`floor`): the geom has ``condim=3`` and MuJoCo's own friction cone
  with coefficient ``mu`` acts.  Standing feet mostly *stick*, and a sticking contact is what MuJoCo's
  friction constraint models well, whereas the regularised Coulomb force of ``"wbc"`` lets a loaded
  sticking contact creep.  A simulation loop must then not add its own friction on that surface.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: The friction models a surface can have (see the module docstring).
FRICTION_MODELS = ("wbc", "mujoco")


@dataclass(frozen=True)
class Surface:
    """A flat, rigid contact face.

    Attributes:
        name: geom name in the MuJoCo model.
        point: a point on the contact face, WORLD frame, metres.
        normal: outward unit normal of the face (towards the robot), WORLD frame.
        mu: Coulomb friction coefficient; 0 makes a frictionless surface (MuJoCo ``condim=1``).
        half_extent: half side lengths (m) of the face along its two tangent directions.
        thickness: thickness (m) of the box behind the face (unused for an infinite surface).
        tangent_hint: a WORLD direction that the face's second tangent t2 follows (projected on the face).
        friction: who applies the friction: ``"wbc"`` (condim-1 geom, wbc's Coulomb friction) or
            ``"mujoco"`` (condim-3 geom, MuJoCo's friction cone); see the module docstring.
        infinite: True for an unbounded plane (a MuJoCo plane geom; ``half_extent`` only sets its drawn size).
    """

    name: str
    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    mu: float = 0.0
    half_extent: tuple[float, float] = (1.0, 1.0)
    thickness: float = 0.05
    tangent_hint: tuple[float, float, float] = field(default=(0.0, 1.0, 0.0))
    friction: str = "wbc"
    infinite: bool = False

    def __post_init__(self) -> None:
        n = np.asarray(self.normal, dtype=float)
        if n.shape != (3,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) < 1e-12:
            raise ValueError(f"surface {self.name!r}: normal must be a finite non-zero 3-vector, got {self.normal}")
        if self.mu < 0 or not np.isfinite(self.mu):
            raise ValueError(f"surface {self.name!r}: friction mu must be finite and >= 0, got {self.mu}")
        if self.friction not in FRICTION_MODELS:
            raise ValueError(f"surface {self.name!r}: friction must be one of {FRICTION_MODELS}, got {self.friction!r}")
        object.__setattr__(self, "normal", tuple(float(c) for c in n / np.linalg.norm(n)))

    @property
    def rotation(self) -> np.ndarray:
        """3x3 rotation whose columns are (t1, t2, n): two face tangents and the outward normal (WORLD)."""
        n = np.asarray(self.normal)
        hint = np.asarray(self.tangent_hint, dtype=float)
        t2 = hint - hint.dot(n) * n
        if np.linalg.norm(t2) < 1e-9:
            t2 = np.cross(n, [1.0, 0.0, 0.0])
            if np.linalg.norm(t2) < 1e-9:
                t2 = np.cross(n, [0.0, 0.0, 1.0])
        t2 /= np.linalg.norm(t2)
        t1 = np.cross(t2, n)
        return np.column_stack([t1, t2, n])

    def signed_distance(self, p: np.ndarray) -> float:
        """Distance (m) of WORLD point ``p`` from the face plane, positive on the robot's side."""
        return float(np.dot(np.asarray(p) - np.asarray(self.point), self.normal))


def wall(x: float = 1.8, mu: float = 0.0, name: str = "wall") -> Surface:
    """A vertical wall facing -x whose face is the plane x = ``x`` (m); the robot presses towards +x."""
    return Surface(name=name, point=(x, 0.0, 0.0), normal=(-1.0, 0.0, 0.0), mu=mu, half_extent=(2.0, 0.5))


def incline(angle_deg: float = 30.0, point=(1.8, 0.0, -1.0), mu: float = 0.5, name: str = "incline") -> Surface:
    """A plane tilted by ``angle_deg`` from the horizontal, rising towards +x, through ``point`` (m).

    Its outward normal lies in the x-z plane: n = (-sin a, 0, cos a).
    """
    a = np.deg2rad(angle_deg)
    return Surface(name=name, point=tuple(point), normal=(-np.sin(a), 0.0, np.cos(a)), mu=mu, half_extent=(2.0, 0.5))


def table(height: float = 0.0, center_xy=(0.5, 0.0), mu: float = 0.3, name: str = "table") -> Surface:
    """A horizontal table top at z = ``height`` (m), facing +z, centred at ``center_xy``."""
    return Surface(name=name, point=(center_xy[0], center_xy[1], height), normal=(0.0, 0.0, 1.0), mu=mu,
                   half_extent=(0.4, 0.5), tangent_hint=(0.0, 1.0, 0.0))


def floor(mu: float = 0.8, friction: str = "mujoco", height: float = 0.0, name: str = "floor") -> Surface:
    """The ground of a legged robot: the infinite horizontal plane z = ``height`` (m), facing +z.

    ``friction`` defaults to ``"mujoco"`` (MuJoCo's condim-3 friction cone, coefficient ``mu``): with it a
    robot standing on the floor does not creep (see the module docstring); ``"wbc"`` gives a condim-1 floor
    whose friction ``wbc.simulation`` applies, as on the other surfaces.
    """
    return Surface(name=name, point=(0.0, 0.0, height), normal=(0.0, 0.0, 1.0), mu=mu, half_extent=(5.0, 5.0),
                   tangent_hint=(0.0, 1.0, 0.0), friction=friction, infinite=True)
