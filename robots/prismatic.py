"""Planar arms with prismatic joints, in the vertical x-z plane like ``robots.planar``: a polar arm
(revolute + prismatic, ``polar_rp``) and a Cartesian arm (two prismatic joints, ``cartesian_pp``).

The source of both models (pinocchio and MuJoCo) is one MJCF text generated here (``chain_mjcf``), as for
the planar arms.  Gravity is -9.81 m/s² along WORLD z unless ``gravity=False`` (a horizontal arm).  The
tool is a sphere of radius ``tool_radius`` (m) centred on the frame ``tool``.

``polar_rp`` (An & Hollerbach's polar manipulator, docs/REFERENCES.md [21]):
    joint1 (rad): revolute about WORLD +y at the origin; q1 = 0 points the arm along +x and a positive q1
        turns it from +x towards -z (right-hand rule about +y, as the planar arms);
    joint2 (m): prismatic along the arm; q2 is the distance from the shoulder axis to the tool centre, so
        that the tool is at (q2 cos q1, 0, -q2 sin q1).
    Link 1 is a uniform rod of length L1 and mass m1 from the shoulder along the arm (the sleeve); link 2 a
    uniform rod of length L2 and mass m2 that ends at the tool and slides in the sleeve (its centre at
    q2 - L2/2 from the shoulder, on the arm's axis).  Both centres lie on the arm's axis, so
        M(q) = diag(I1 + I2 + m2 (q2 - L2/2)², m2),   I1 = m1 L1²/3,   I2 = m2 L2²/12,
    and the tool Jacobian J = [q2 t̂, r̂] (r̂ = (cos q1, -sin q1) radial, t̂ = (-sin q1, -cos q1) tangential,
    in (x, z)) has orthogonal columns: det J = q2, singular only at q2 = 0, which the joint range
    [``reach``] keeps out.
``cartesian_pp``:
    joint1 (m): prismatic along WORLD x (the carriage, mass m1); joint2 (m): prismatic along WORLD z on the
    carriage (the tool's link, mass m2); the tool is at (q1, 0, q2).  M = diag(m1 + m2, m2) everywhere, and
    the tool Jacobian (x, z) is the identity.  No joint rotates: the tool's orientation is constant.

The prismatic joints have end stops in MuJoCo (their ``range``) at pinocchio's position limits; the
revolute joint is limited to ±π in pinocchio only, like the planar arms.  Joint efforts are N m for the
revolute joint and N for the prismatic ones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robots.planar import GRAVITY, SIM_TIMESTEP, robot_from_mjcf
from robots.robot import Robot
from robots.scene import Surface


@dataclass(frozen=True)
class Link:
    """One body of a planar chain, in its parent's frame (metres, kg, kg m²).

    Attributes:
        name: body name; its joint is ``joint<i>``.
        joint: "hinge" (revolute about local +y) or "slide" (prismatic along ``axis``).
        axis: the joint axis in the parent body's frame.
        pos: the body origin in the parent body's frame at q = 0.
        com: the centre of mass in the body frame.
        mass: kg (> 0).
        inertia: principal moments about the centre of mass along the body's x, y, z (kg m², > 0).
        rod: (from, to) of the body's capsule drawn in the body frame (visual only: it does not collide).
        range: joint limits (rad or m) for a limited joint, None for none.
    """

    name: str
    joint: str
    axis: tuple[float, float, float]
    pos: tuple[float, float, float]
    com: tuple[float, float, float]
    mass: float
    inertia: tuple[float, float, float]
    rod: tuple[tuple[float, float, float], tuple[float, float, float]]
    range: tuple[float, float] | None = None


def _vec(v) -> str:
    return " ".join(repr(float(x)) for x in v)


def chain_mjcf(name: str, links: tuple[Link, ...], tool_pos: tuple[float, float, float], tool_radius: float,
               timestep: float = SIM_TIMESTEP, gravity: bool = True) -> str:
    """The MJCF text of a serial chain of ``links`` (each the child of the one before), with the ``tool`` site
    and the ``tool_tip`` sphere at ``tool_pos`` in the last body's frame; ``gravity=False``: no gravity."""
    if not links:
        raise ValueError("a chain needs at least one link")
    body, close = "", ""
    for i, link in enumerate(links, start=1):
        if link.joint not in ("hinge", "slide"):
            raise ValueError(f"link {link.name!r}: joint must be 'hinge' or 'slide', got {link.joint!r}")
        if not (np.isfinite(link.mass) and link.mass > 0 and all(np.isfinite(x) and x > 0 for x in link.inertia)):
            raise ValueError(f"link {link.name!r}: mass and inertia must be finite and > 0, got {link.mass}, {link.inertia}")
        limit = ""
        if link.range is not None:
            lo, hi = link.range
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise ValueError(f"link {link.name!r}: need a finite range lo < hi, got {link.range}")
            limit = f' limited="true" range="{lo!r} {hi!r}"'
        body += (f'<body name="{link.name}" pos="{_vec(link.pos)}">'
                 f'<joint name="joint{i}" type="{link.joint}" axis="{_vec(link.axis)}"{limit}/>'
                 f'<inertial pos="{_vec(link.com)}" mass="{link.mass!r}" diaginertia="{_vec(link.inertia)}"/>'
                 f'<geom name="rod{i}" type="capsule" fromto="{_vec(link.rod[0])} {_vec(link.rod[1])}" size="0.025" '
                 'rgba="0.2 0.4 0.8 1"/>')
        close = "</body>" + close
    body += (f'<site name="tool" pos="{_vec(tool_pos)}"/>'
             f'<geom name="tool_tip" type="sphere" pos="{_vec(tool_pos)}" size="{tool_radius!r}" rgba="0.9 0.3 0.1 1"/>')
    return (f'<mujoco model="{name}">'
            '<compiler angle="radian" inertiafromgeom="false" autolimits="true"/>'
            f'<option gravity="0 0 {-GRAVITY if gravity else 0.0}" timestep="{timestep}" integrator="implicitfast"/>'
            f"<worldbody>{body}{close}</worldbody>"
            "</mujoco>")


def build_chain(name: str, links: tuple[Link, ...], tool_pos, q0, lower, upper, torque_limits, tool_radius: float,
                surfaces: tuple[Surface, ...], gravity: bool) -> Robot:
    """A planar chain as a ``Robot``: both models from :func:`chain_mjcf` (``robots.planar.robot_from_mjcf``);
    pinocchio's position limits ``lower``/``upper`` (rad or m), effort limits ``torque_limits`` (N m or N),
    velocity limits 10 (rad/s or m/s); ``q0`` must lie within the position limits."""
    xml = chain_mjcf(name, links, tool_pos, tool_radius, gravity=gravity)
    robot = robot_from_mjcf(name, xml, q0, lower, upper, torque_limits, tool_radius, surfaces, gravity)
    model, q0 = robot.model, robot.q0
    if np.any(q0 < model.lowerPositionLimit) or np.any(q0 > model.upperPositionLimit):
        raise ValueError(f"q0 = {q0} is outside the joint limits [{model.lowerPositionLimit}, {model.upperPositionLimit}]")
    return robot


def _rod_inertia(m: float, L: float) -> tuple[float, float, float]:
    """A thin uniform rod along x about its centre: m L²/12 about y and z (1e-6 kg m² about its axis)."""
    return (1e-6, m * L * L / 12.0, m * L * L / 12.0)


def polar_rp(lengths=(1.0, 1.0), masses=(1.0, 1.0), reach=(0.25, 1.75), q0=(-0.5, 1.2),
             surfaces: tuple[Surface, ...] = (), tool_radius: float = 0.02, torque_limit: float = 200.0,
             gravity: bool = True) -> Robot:
    """The polar (revolute–prismatic) arm of the module docstring: sleeve length L1 and slider length L2 (m),
    masses (kg), ``reach`` the prismatic range (m: the tool's distance from the shoulder), ``torque_limit``
    for both joints (N m and N); ``gravity=False``: a horizontal arm."""
    (L1, L2), (m1, m2) = lengths, masses
    for L, m in zip(lengths, masses):
        if not (np.isfinite(L) and L > 0 and np.isfinite(m) and m > 0):
            raise ValueError(f"link lengths and masses must be finite and > 0, got L={L}, m={m}")
    lo, hi = float(reach[0]), float(reach[1])
    if not (0 < lo < hi):
        raise ValueError(f"reach must satisfy 0 < min < max (m; q2 = 0 is the arm's singularity), got {reach}")
    links = (
        Link("sleeve", "hinge", (0, 1, 0), (0, 0, 0), (L1 / 2, 0, 0), m1, _rod_inertia(m1, L1), ((0, 0, 0), (L1, 0, 0))),
        Link("slider", "slide", (1, 0, 0), (0, 0, 0), (-L2 / 2, 0, 0), m2, _rod_inertia(m2, L2),
             ((-L2, 0, 0), (0, 0, 0)), range=(lo, hi)),
    )
    return build_chain("polar_rp", links, (0.0, 0.0, 0.0), q0, (-np.pi, lo), (np.pi, hi),
                       (torque_limit, torque_limit), tool_radius, surfaces, gravity)


def cartesian_pp(masses=(1.0, 1.0), travel=(2.5, 2.5), q0=(1.0, 0.5), surfaces: tuple[Surface, ...] = (),
                 tool_radius: float = 0.02, force_limit: float = 200.0, gravity: bool = True) -> Robot:
    """The Cartesian (prismatic–prismatic) arm of the module docstring: carriage and tool-link masses (kg),
    ``travel`` the half-ranges of q1 (x) and q2 (z) (m), ``force_limit`` of both joints (N)."""
    m1, m2 = masses
    for m in masses:
        if not (np.isfinite(m) and m > 0):
            raise ValueError(f"masses must be finite and > 0, got {masses}")
    tx, tz = float(travel[0]), float(travel[1])
    if not (tx > 0 and tz > 0):
        raise ValueError(f"travel must be > 0 (m), got {travel}")
    box = (1e-3, 1e-3, 1e-3)  # the bodies only translate: their rotational inertia never enters M
    links = (
        Link("carriage", "slide", (1, 0, 0), (0, 0, 0), (0, 0, 0), m1, box, ((-0.2, 0, 0), (0.2, 0, 0)), range=(-tx, tx)),
        Link("column", "slide", (0, 0, 1), (0, 0, 0), (0, 0, 0), m2, box, ((0, 0, 0), (0, 0, 0.5)), range=(-tz, tz)),
    )
    return build_chain("cartesian_pp", links, (0.0, 0.0, 0.0), q0, (-tx, -tz), (tx, tz), (force_limit, force_limit),
                       tool_radius, surfaces, gravity)
