"""The robot record that every loader returns, and the MuJoCo scene helpers shared by the loaders."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
import pinocchio as pin

from robots.scene import Surface

#: Contact softness used for every environment surface: a 2 ms time constant, critically damped, and an
#: impedance of 0.8 to 0.9 over 1 mm of penetration.  A higher impedance makes the 1 kHz closed loop
#: chatter on and off the surface at low forces (measured on the wall at 5 N with the sine 1.5 x faster:
#: impedance 0.99-0.999: 0.9 N RMS force error; 0.9-0.95: 0.6 N and 1.3 % of ticks without contact;
#: 0.8-0.9: 0.004 N and no loss of contact).  The simulation step must stay well below the time constant.
SURFACE_SOLREF = (0.002, 1.0)
SURFACE_SOLIMP = (0.8, 0.9, 0.001, 0.5, 2.0)


@dataclass(frozen=True)
class Robot:
    """One machine, as a pinocchio model and a MuJoCo model built from the same source.

    Attributes:
        name: the name ``robots.load`` takes.
        model: pinocchio model of the robot (fixed base, joints in the order of MuJoCo's ``qpos``).
        mj_model: MuJoCo model of the robot *and its scene*, one torque motor per actuated joint, with
            zero armature, damping and friction loss so that its M(q) and h(q, v) equal pinocchio's.
        q0: default configuration (rad), pinocchio's configuration space.
        tool_frame: name of the pinocchio frame at the centre of the spherical tool tip (also a MuJoCo site).
        tool_radius: radius (m) of the tool sphere; the contact point lies ``tool_radius`` from the frame.
        contact_frames: pinocchio frames (and MuJoCo sites) where the robot may touch its environment.
        contact_geoms: for each contact frame, the MuJoCo geom that touches; only these geoms collide.
        surfaces: the environment surfaces of the scene (WORLD frame), also MuJoCo geoms of the same names.
        torque_limits: symmetric actuator limits |τ_i| ≤ torque_limits[i] (N m).
        source: the text both models were built from (MJCF for the planar arms, URDF for the Panda).
        plane: for planar robots, the indices (x, z) of the WORLD axes of the motion plane; None in 3-D.
    """

    name: str
    model: pin.Model
    mj_model: mujoco.MjModel
    q0: np.ndarray
    tool_frame: str
    tool_radius: float
    contact_frames: tuple[str, ...]
    contact_geoms: tuple[str, ...]
    surfaces: tuple[Surface, ...]
    torque_limits: np.ndarray
    source: str
    plane: tuple[int, int] | None = None
    joint_names: tuple[str, ...] = field(default=())

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    def surface(self, name: str) -> Surface:
        """The scene surface called ``name``; raises KeyError naming the ones that exist."""
        for s in self.surfaces:
            if s.name == name:
                return s
        raise KeyError(f"robot {self.name!r} has no surface {name!r}; its surfaces: {[s.name for s in self.surfaces]}")


def add_surfaces(spec: mujoco.MjSpec, surfaces: tuple[Surface, ...]) -> None:
    """Add each surface to ``spec`` as a static box whose outer face is the surface's plane."""
    for s in surfaces:
        R = s.rotation
        n = R[:, 2]
        center = np.asarray(s.point) - 0.5 * s.thickness * n
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, R.reshape(-1))
        g = spec.worldbody.add_geom()
        g.name = s.name
        g.type = mujoco.mjtGeom.mjGEOM_BOX
        g.size = [s.half_extent[0], s.half_extent[1], 0.5 * s.thickness]
        g.pos = center
        g.quat = quat
        # Normal forces only: friction is applied by wbc.simulation as kinetic Coulomb friction (MuJoCo's own
        # soft friction makes a tool that is driven along a surface hop off it, see wbc/simulation.py).
        g.condim = 1
        g.friction = [s.mu, 0.005, 0.0001]
        g.solref = list(SURFACE_SOLREF)
        g.solimp = list(SURFACE_SOLIMP)
        g.contype = 1
        g.conaffinity = 1
        g.priority = 1  # the surface's condim and friction govern its contacts, not the robot geom's
        g.rgba = [0.6, 0.6, 0.65, 0.5]


def only_contact_geoms_collide(spec: mujoco.MjSpec, contact_geoms: tuple[str, ...]) -> None:
    """Disable collisions of every robot geom but the named contact geoms (no self-collision either)."""
    for g in spec.geoms:
        if g.name in contact_geoms:
            g.contype, g.conaffinity = 2, 1  # collides with surfaces (contype 1), not with each other
        else:
            g.contype, g.conaffinity = 0, 0


def add_motors(spec: mujoco.MjSpec, joint_names: tuple[str, ...], torque_limits: np.ndarray) -> None:
    """One torque motor (gear 1, control = joint torque in N m) per joint, clamped to the limits."""
    for jname, limit in zip(joint_names, torque_limits):
        a = spec.add_actuator()
        a.name = f"motor_{jname}"
        a.target = jname
        a.trntype = mujoco.mjtTrn.mjTRN_JOINT
        a.gear = [1, 0, 0, 0, 0, 0]
        a.ctrllimited = 1
        a.ctrlrange = [-float(limit), float(limit)]


def zero_passive_terms(spec: mujoco.MjSpec) -> None:
    """Zero joint armature, damping and friction loss so that MuJoCo's dynamics match pinocchio's."""
    for j in spec.joints:
        j.armature = 0.0
        j.damping = [0.0, 0.0, 0.0]
        j.frictionloss = 0.0
