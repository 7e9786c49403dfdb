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

#: MuJoCo's no-slip post-pass on the friction of ``friction="mujoco"`` surfaces (iterations per step).  Its
#: soft friction alone lets a loaded sticking contact creep: Solo-12 standing on a μ = 0.8 floor with PD joint
#: torques holding q0 (kp = 10 N m/rad, kd = 0.2 N m s/rad) creeps at 2.1 mm/s after 3 s (elliptic cones;
#: 1.8 mm/s pyramidal, 0.5 mm/s with impratio 10); with this pass its feet stay within 0.1 µm from t = 0.5 s.
NOSLIP_ITERATIONS = 5


@dataclass(frozen=True)
class Foot:
    """One foot of a legged robot: its contact frames in pinocchio and its contact geom in MuJoCo.

    Attributes:
        name: short name of the foot (``"FL"``, ``"left"``...).
        frame: pinocchio frame (and MuJoCo site) of the foot: the centre of a spherical foot, or the centre
            of the bottom face of a flat sole (z axis along the sole's normal, out of the sole, towards the leg).
        geom: the MuJoCo geom that touches the floor (a sphere, or a box whose bottom face is the sole).
        radius: radius (m) of a spherical foot (the contact point lies ``radius`` below ``frame``); 0 for a sole.
        corners: for a flat sole, the pinocchio frames (and MuJoCo sites) at the four bottom corners of the
            box, ordered front-left, front-right, rear-left, rear-right (x forward, y left, in ``frame``);
            empty for a point foot.
        half_extent: half length (along x, m) and half width (along y, m) of a flat sole; (0, 0) for a sphere.
    """

    name: str
    frame: str
    geom: str
    radius: float = 0.0
    corners: tuple[str, ...] = ()
    half_extent: tuple[float, float] = (0.0, 0.0)

    @property
    def contact_frames(self) -> tuple[str, ...]:
        """The frames where this foot's contact forces act: its corners for a sole, else its ``frame``."""
        return self.corners if self.corners else (self.frame,)


@dataclass(frozen=True)
class Robot:
    """One machine, as a pinocchio model and a MuJoCo model built from the same source.

    Attributes:
        name: the name ``robots.load`` takes.
        model: pinocchio model of the robot (fixed base, or a free-flyer root joint when ``floating_base``;
            actuated joints in the order of MuJoCo's ``qpos``, after MuJoCo's free joint).
        mj_model: MuJoCo model of the robot *and its scene*, one torque motor per actuated joint, with
            zero armature, damping and friction loss so that its M(q) and h(q, v) equal pinocchio's
            (for a floating base, up to the change of velocity coordinates of :mod:`robots.floating_base`).
        q0: default configuration (rad; for a floating base, base position in m and quaternion first),
            pinocchio's configuration space (see :mod:`robots.floating_base` for MuJoCo's ``qpos``).
        tool_frame: name of the pinocchio frame at the centre of the spherical tool tip (also a MuJoCo site);
            for a legged robot (no tool), its base frame.
        tool_radius: radius (m) of the tool sphere; the contact point lies ``tool_radius`` from the frame
            (0 for a legged robot).
        contact_frames: pinocchio frames (and MuJoCo sites) where the robot may touch its environment.
        contact_geoms: for each contact frame, the MuJoCo geom that touches; only these geoms collide.
        surfaces: the environment surfaces of the scene (WORLD frame), also MuJoCo geoms of the same names.
        torque_limits: symmetric actuator limits |τ_i| ≤ torque_limits[i] (N m), one per actuated joint.
        source: the text both models were built from (MJCF for the planar arms, URDF for the others).
        plane: for planar robots, the indices (x, z) of the WORLD axes of the motion plane; None in 3-D.
        joint_names: the actuated joints, in the order of the motors (and of v after the base's 6 entries).
        floating_base: True when the base is free: pinocchio's first joint is a free flyer (nq = 7 + na,
            nv = 6 + na) and MuJoCo's is a free joint; the first 6 entries of v are not actuated.
        feet: for a legged robot, its feet (contact frames and geoms per foot); empty otherwise.
        base_frame: for a floating base, the pinocchio frame (and MuJoCo site) of the base body; "" otherwise.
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
    floating_base: bool = False
    feet: tuple[Foot, ...] = ()
    base_frame: str = ""

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    @property
    def na(self) -> int:
        """Number of actuated joints (motors): nv minus the base's 6 for a floating base."""
        return self.model.nv - 6 if self.floating_base else self.model.nv

    def foot(self, name: str) -> Foot:
        """The foot called ``name``; raises KeyError naming the ones that exist."""
        for f in self.feet:
            if f.name == name:
                return f
        raise KeyError(f"robot {self.name!r} has no foot {name!r}; its feet: {[f.name for f in self.feet]}")

    def surface(self, name: str) -> Surface:
        """The scene surface called ``name``; raises KeyError naming the ones that exist."""
        for s in self.surfaces:
            if s.name == name:
                return s
        raise KeyError(f"robot {self.name!r} has no surface {name!r}; its surfaces: {[s.name for s in self.surfaces]}")


def add_surfaces(spec: mujoco.MjSpec, surfaces: tuple[Surface, ...]) -> None:
    """Add each surface to ``spec``: a static box whose outer face is the surface's plane, or for an
    ``infinite`` surface a MuJoCo plane through ``point`` with normal ``normal``.

    A ``friction="wbc"`` surface is a ``condim=1`` geom (normal forces only; wbc.simulation applies the
    Coulomb friction); a ``friction="mujoco"`` surface is a ``condim=3`` geom with MuJoCo's friction ``mu``,
    and the scene then uses elliptic friction cones and :data:`NOSLIP_ITERATIONS` of MuJoCo's no-slip pass.
    """
    if any(s.friction == "mujoco" for s in surfaces):
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        spec.option.noslip_iterations = NOSLIP_ITERATIONS
    for s in surfaces:
        R = s.rotation
        n = R[:, 2]
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, R.reshape(-1))
        g = spec.worldbody.add_geom()
        g.name = s.name
        if s.infinite:
            g.type = mujoco.mjtGeom.mjGEOM_PLANE  # collides on its whole half-space below, local +z = normal
            g.size = [s.half_extent[0], s.half_extent[1], 0.1]  # drawn size and grid spacing only
            g.pos = np.asarray(s.point, dtype=float)
        else:
            g.type = mujoco.mjtGeom.mjGEOM_BOX
            g.size = [s.half_extent[0], s.half_extent[1], 0.5 * s.thickness]
            g.pos = np.asarray(s.point) - 0.5 * s.thickness * n
        g.quat = quat
        if s.friction == "mujoco":
            g.condim = 3  # MuJoCo's friction cone, coefficient mu (a sticking foot stays put)
        else:
            # Normal forces only: friction is applied by wbc.simulation as kinetic Coulomb friction (MuJoCo's
            # own soft friction makes a tool that is driven along a surface hop off it, see wbc/simulation/mujoco_loop.py).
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
