"""Planar serial arms: revolute joints about WORLD y, moving in the vertical x-z plane.

The source of both models is one MJCF text generated here.  Link i is a uniform rod of length L_i (m)
and mass m_i (kg) along its local x axis; its inertia about its centre is m L² / 12 about y and z (a
thin rod; a tiny 1e-6 kg m² about its own axis keeps the inertia positive definite).  With q = 0 the arm
lies along +x.  A positive joint angle turns the next link from +x towards -z (right-hand rule about +y).
Gravity is -9.81 m/s² along z.  The tool is a sphere of radius ``tool_radius`` (m) centred at the tip of
the last link; its centre is the frame ``tool``.
"""

from __future__ import annotations

import os
import tempfile

import mujoco
import numpy as np
import pinocchio as pin

from robots.robot import Robot, add_motors, add_surfaces, only_contact_geoms_collide
from robots.scene import Surface

SIM_TIMESTEP = 0.0002  # s; five physics steps per 1 kHz control tick
GRAVITY = 9.81  # m/s², along -z


def planar_mjcf(lengths, masses, tool_radius: float, timestep: float = SIM_TIMESTEP, gravity: bool = True) -> str:
    """The MJCF text of a planar arm with the given link lengths (m) and masses (kg); without ``gravity`` the
    arm moves as if in a horizontal plane (no gravity torque on its joints)."""
    if len(lengths) != len(masses) or len(lengths) == 0:
        raise ValueError(f"need one mass per link: {len(lengths)} lengths, {len(masses)} masses")
    for L, m in zip(lengths, masses):
        if not (np.isfinite(L) and L > 0 and np.isfinite(m) and m > 0):
            raise ValueError(f"link lengths and masses must be finite and > 0, got L={L}, m={m}")
    body = ""
    close = ""
    for i, (L, m) in enumerate(zip(lengths, masses), start=1):
        pos = "0 0 0" if i == 1 else f"{lengths[i - 2]} 0 0"
        I = m * L * L / 12.0
        body += (
            f'<body name="link{i}" pos="{pos}">'
            f'<joint name="joint{i}" type="hinge" axis="0 1 0"/>'
            f'<inertial pos="{L / 2} 0 0" mass="{m}" diaginertia="1e-6 {I!r} {I!r}"/>'
            f'<geom name="rod{i}" type="capsule" fromto="0 0 0 {L} 0 0" size="0.025" rgba="0.2 0.4 0.8 1"/>'
        )
        close = "</body>" + close
    n = len(lengths)
    tool = (f'<site name="tool" pos="{lengths[-1]} 0 0"/>'
            f'<geom name="tool_tip" type="sphere" pos="{lengths[-1]} 0 0" size="{tool_radius}" rgba="0.9 0.3 0.1 1"/>')
    body = body + tool + close
    return (
        f'<mujoco model="planar_{n}r">'
        '<compiler angle="radian" inertiafromgeom="false" autolimits="true"/>'
        f'<option gravity="0 0 {-GRAVITY if gravity else 0.0}" timestep="{timestep}" integrator="implicitfast"/>'
        f"<worldbody>{body}</worldbody>"
        "</mujoco>"
    )


def build_planar(name: str, lengths, masses, q0, tool_radius: float = 0.02,
                 surfaces: tuple[Surface, ...] = (), torque_limit: float = 200.0, gravity: bool = True) -> Robot:
    """Build a planar arm as a ``Robot``; both models come from :func:`planar_mjcf` (``gravity``: see there)."""
    n = len(lengths)
    return robot_from_mjcf(name, planar_mjcf(lengths, masses, tool_radius, gravity=gravity), q0, np.full(n, -np.pi),
                           np.full(n, np.pi), np.full(n, float(torque_limit)), tool_radius, surfaces, gravity)


def robot_from_mjcf(name: str, xml: str, q0, lower, upper, torque_limits, tool_radius: float,
                    surfaces: tuple[Surface, ...], gravity: bool) -> Robot:
    """A planar chain in the x-z plane as a ``Robot``, both models from one MJCF text ``xml`` (joints ``joint1``,
    ``joint2``, ..., a ``tool`` site and a ``tool_tip`` sphere): pinocchio's position limits ``lower``/``upper``
    (rad or m), effort limits ``torque_limits`` (N m or N, one per joint, also MuJoCo's motor ranges),
    velocity limits 10 (rad/s or m/s); MuJoCo gets the ``surfaces``, and only the tool tip collides."""
    with tempfile.NamedTemporaryFile("w", suffix=".xml", delete=False) as f:
        f.write(xml)
    try:
        model = pin.buildModelFromMJCF(f.name)
    finally:
        os.unlink(f.name)
    model.gravity.linear = np.array([0.0, 0.0, -GRAVITY if gravity else 0.0])
    limits = np.asarray(torque_limits, dtype=float)
    n = limits.size
    joint_names = tuple(f"joint{i}" for i in range(1, n + 1))
    model.effortLimit = limits.copy()
    model.velocityLimit = np.full(n, 10.0)
    model.lowerPositionLimit = np.asarray(lower, dtype=float)
    model.upperPositionLimit = np.asarray(upper, dtype=float)
    spec = mujoco.MjSpec.from_string(xml)
    only_contact_geoms_collide(spec, ("tool_tip",))
    add_surfaces(spec, tuple(surfaces))
    add_motors(spec, joint_names, limits)
    mj_model = spec.compile()
    q0 = np.asarray(q0, dtype=float)
    if q0.shape != (n,):
        raise ValueError(f"q0 must have {n} entries, got {q0.shape}")
    return Robot(name=name, model=model, mj_model=mj_model, q0=q0, tool_frame="tool", tool_radius=tool_radius,
                 contact_frames=("tool",), contact_geoms=("tool_tip",), surfaces=tuple(surfaces),
                 torque_limits=limits, source=xml, plane=(0, 2), joint_names=joint_names)


def planar_2r(lengths=(1.0, 1.0), masses=(1.0, 1.0), q0=(-0.5, 1.2), surfaces: tuple[Surface, ...] = (),
              tool_radius: float = 0.02, torque_limit: float = 200.0, gravity: bool = True) -> Robot:
    """Two-link planar arm (defaults: 1 m, 1 kg rods); ``gravity=False``: a horizontal arm."""
    return build_planar("planar_2r", lengths, masses, q0, tool_radius, surfaces, torque_limit, gravity)


def planar_3r(lengths=(1.0, 1.0, 1.0), masses=(1.0, 1.0, 1.0), q0=(-0.6, 0.9, 0.6),
              surfaces: tuple[Surface, ...] = (), tool_radius: float = 0.02, torque_limit: float = 200.0,
              gravity: bool = True) -> Robot:
    """Three-link planar arm (defaults: 1 m, 1 kg rods); ``gravity=False``: a horizontal arm."""
    return build_planar("planar_3r", lengths, masses, q0, tool_radius, surfaces, torque_limit, gravity)
