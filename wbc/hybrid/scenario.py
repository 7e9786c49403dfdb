"""A contact scenario as data: robot, surface, start, motion and force profiles, and the variants the
comparison suite runs (paired references for decoupling, motion-only profile, model uncertainty, force
sensor or not).  The scripts in ``scenarios/`` define one each and hand it to their command line
(``scenarios.cli``); ``scenarios.load(name)`` finds one by name.

Metrics (computed from MuJoCo's data in the log, after ``settle`` seconds):
  force_rms_N      RMS of MuJoCo's normal contact force minus its reference (N);
  peak_force_N     the largest normal force over the whole run, settle included (impacts), from the second
                   tick on: the first reading is MuJoCo's at the initial state, before any torque (N);
  motion_rms_m     RMS of the tool centre's distance to its reference, tangential part only (m);
  effort_Nm2s      ∫ ‖τ‖² dt of the applied torques;  peak_torque_Nm  max |τ_i| commanded;
  torque_violation fraction of ticks with a commanded |τ_i| beyond its limit (MuJoCo clamps it);
  cone_violation   fraction of ticks with MuJoCo's contact force outside ‖f_t‖ ≤ μ f_n (+1 % slack); with the
                   simulation's kinetic friction this only happens when the tool bounces;
  contact_loss     fraction of ticks without contact;  failed_ticks  ticks on the safe torque.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Callable, Mapping, Protocol

import numpy as np

import robots
from robots.robot import Robot
from robots.scene import Surface
from wbc.controller import Controller
from wbc.hybrid.controllers import make_controller
from wbc.hybrid.measurement_delay import MeasurementDelay, delay_ticks
from wbc.hybrid.surface_estimate import SurfaceEstimate, SurfaceEstimation
from wbc.hybrid.task import TOOL_CONTACT, HybridTask
from wbc.hybrid.uncertainty import (ForceSensorErrors, add_payload, alternating_factors, believed_robot,
                                    scale_link_masses, set_surface_solref, tilted_surface)
from wbc.ik import solve_ik
from wbc.simulation import metrics
from wbc.simulation.log import RunLog
from wbc.simulation.mujoco_loop import MujocoSimulation, run

UNCERTAINTIES = ("none", "masses", "payload", "surface")
MASS_SPREAD = 0.2  # ±20 % link masses
PAYLOAD_KG = 0.5  # unknown point mass at the tool
SURFACE_ERROR_M = 0.005  # the real surface is 5 mm farther than the controller believes
FORCE_KP, FORCE_KI = 0.5, 20.0  # PI on the measured force when the force sensor is used
RAMP = 0.3  # s: motions start at rest and reach their rate, forces build up from 0, over this time (in the settle)
CONTROL_DT = 1e-3  # s: the control period of a run unless its variant sets ``control_dt_s``
#: the ``HybridTask`` gains a ``Variant`` may set (``Variant.gains``)
GAIN_NAMES = ("kp", "kd", "kp_rot", "kd_rot", "force_kp", "force_ki", "posture_kp", "contact_kd")


@dataclass(frozen=True)
class Variant:
    """What one run changes with respect to the nominal one.

    The first five fields are the comparison suite's variants (``uncertainty`` names one of the fixed model
    errors of ``UNCERTAINTIES``).  The others are the parameterised model errors and run options of the
    campaigns (``wbc.hybrid.variants`` draws them from stated distributions); each is neutral by default, and
    a variant that leaves them so runs exactly as it did before they existed.  A parameter cannot be given
    with the fixed error of the same quantity (``mass_factors`` / ``inertia_factors`` with "masses",
    ``payload_kg`` with "payload", ``surface_offset_m`` with "surface"): ``build`` raises ValueError.

    What the controller believes is the scenario's nominal robot and surface; what MuJoCo simulates differs by
    the payload and the surface fields; the controller's model differs by the mass and inertia factors.
    """

    force_offset: float = 0.0  # N added to the force profile (decoupling: force changed only)
    motion_rate: float = 1.0  # factor on the motion's frequency (decoupling: motion changed only)
    motion_only: bool = False  # the motion-only profile: the smallest force that keeps the contact
    uncertainty: str = "none"
    force_feedback: bool = False
    #: per joint body, the controller's mass is the true one times its factor (None: exact masses)
    mass_factors: tuple[float, ...] | None = None
    #: per joint body, the controller's rotational inertia is the true one times its factor (None: the mass
    #: factors, i.e. the body scaled as a whole; exact if both are None)
    inertia_factors: tuple[float, ...] | None = None
    payload_kg: float | None = None  # an unknown point mass (MuJoCo only) at the tool site plus payload_offset_m
    payload_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  # from the tool site, in its body's frame (m)
    surface_offset_m: float | None = None  # the real surface is this much farther than believed (m, against n)
    #: the real surface is turned by this angle (rad) about the believed contact point (moved with the offset):
    #: for a planar robot about the normal of its motion plane, else about the tangent axis at angle
    #: ``surface_tilt_azimuth_rad`` from the surface's first tangent t1 (towards t2)
    surface_tilt_rad: float = 0.0
    surface_tilt_azimuth_rad: float = 0.0
    #: turn the real surface about the tool's start centre instead (moved with the offset): the tool then
    #: touches the real surface at the start whatever the tilt (about the contact point a tilt a cuts the tool
    #: sphere by r (1 − cos a): 1.2 mm, an impact, for the planar 3R's 2 cm sphere at 20°)
    surface_tilt_about_tool: bool = False
    surface_mu: float | None = None  # the real surface's friction coefficient (the controller believes the scenario's)
    #: MuJoCo's solref (time constant s, damping ratio) of the real surface: its stiffness, simulated model only
    surface_solref: tuple[float, float] | None = None
    #: ``HybridTask`` gains (names in ``GAIN_NAMES``) replacing the scenario's and force_feedback's; a mapping
    #: is stored as sorted (name, value) pairs
    gains: tuple[tuple[str, float], ...] = ()
    force_noise_N: float = 0.0  # white Gaussian noise (std, N) on each component of each measured force, each tick
    force_bias_N: tuple[float, float, float] = (0.0, 0.0, 0.0)  # constant bias of the measured forces (WORLD, N)
    noise_seed: int = 0  # seeds the force-sensor noise (``ForceSensorErrors``)
    #: the control period (s): MuJoCo runs the controller (given it as its dt) every control_dt_s (None: CONTROL_DT)
    control_dt_s: float | None = None
    #: the force sensor's readings reach the controller this late (s): k = ceil(δ / T) ticks (``MeasurementDelay``)
    force_delay_s: float = 0.0
    #: the controllers estimate the surface normal online from the measured force and motion and use it
    #: (``wbc.hybrid.surface_estimate``); the loop then hands them the force sensor's readings
    normal_estimate: bool = False
    #: the closed-form laws model kinetic friction as the QP does (``friction=True``: ``<law>_friction``)
    law_friction: bool = False

    @property
    def control_period(self) -> float:
        """The run's control period (s)."""
        return CONTROL_DT if self.control_dt_s is None else float(self.control_dt_s)

    def __post_init__(self) -> None:
        def floats(value):
            return None if value is None else tuple(float(x) for x in value)

        for name in ("mass_factors", "inertia_factors", "surface_solref"):
            object.__setattr__(self, name, floats(getattr(self, name)))
        for name in ("payload_offset_m", "force_bias_N"):
            value = floats(getattr(self, name))
            if len(value) != 3:
                raise ValueError(f"variant {name} must be 3 values, got {getattr(self, name)}")
            object.__setattr__(self, name, value)
        gains = self.gains.items() if isinstance(self.gains, Mapping) else self.gains
        object.__setattr__(self, "gains", tuple(sorted((str(k), float(v)) for k, v in gains)))

    @property
    def sensor_errors(self) -> bool:
        """True when the force sensor is noisy or biased (``ForceSensorErrors`` wraps the controller)."""
        return self.force_noise_N != 0.0 or any(b != 0.0 for b in self.force_bias_N)

    def check(self) -> None:
        """Raise ValueError if a field is out of range or clashes with ``uncertainty``."""
        if self.uncertainty not in UNCERTAINTIES:
            raise ValueError(f"unknown uncertainty {self.uncertainty!r}; choose from {UNCERTAINTIES}")
        clashes = {"masses": ("mass_factors", "inertia_factors"), "payload": ("payload_kg",),
                   "surface": ("surface_offset_m",)}.get(self.uncertainty, ())
        given = [name for name in clashes if getattr(self, name) is not None]
        if given:
            raise ValueError(f"variant: {', '.join(given)} cannot be given with uncertainty {self.uncertainty!r} "
                             "(the fixed error of the same quantity)")
        unknown = [k for k, _ in self.gains if k not in GAIN_NAMES]
        if unknown:
            raise ValueError(f"variant: unknown gain {', '.join(map(repr, unknown))}; "
                             f"choose from {', '.join(GAIN_NAMES)}")
        for name, value in (("surface_offset_m", self.surface_offset_m), ("surface_tilt_rad", self.surface_tilt_rad),
                            ("surface_tilt_azimuth_rad", self.surface_tilt_azimuth_rad)):
            if value is not None and not np.isfinite(value):
                raise ValueError(f"variant {name} must be finite, got {value}")
        if self.surface_mu is not None and not (np.isfinite(self.surface_mu) and self.surface_mu >= 0):
            raise ValueError(f"variant surface_mu must be finite and >= 0, got {self.surface_mu}")
        if self.control_dt_s is not None and not (np.isfinite(self.control_dt_s) and self.control_dt_s > 0):
            raise ValueError(f"variant control_dt_s must be finite and > 0 (s), got {self.control_dt_s}")
        if not (np.isfinite(self.force_delay_s) and self.force_delay_s >= 0):
            raise ValueError(f"variant force_delay_s must be finite and >= 0 (s), got {self.force_delay_s}")
        if self.surface_solref is not None and len(self.surface_solref) != 2:
            raise ValueError(f"variant surface_solref must be (time constant, damping ratio), "
                             f"got {self.surface_solref}")


@dataclass
class ContactScenario:
    """A tool sliding on one surface while pressing on it.

    ``motion(centre, rate)`` gives the tool-centre motion reference; ``force(duration)`` the normal-force
    profile (N); ``surface(offset)`` the surface moved ``offset`` metres against its normal.
    """

    name: str
    description: str
    robot_name: str
    surface: Callable[[float], Surface]
    contact_point: np.ndarray  # on the surface (m): the tool centre's motion is centred one radius above it
    orientation: np.ndarray  # of the tool frame (WORLD)
    ik_guess: np.ndarray
    motion: Callable[[np.ndarray, float], Callable]
    force: Callable[[float], Callable]
    ik_rows: tuple[int, ...] | None = None
    settle: float = 0.5
    duration: float = 5.0
    motion_only_force: float = 2.0  # N (1 N chatters off the wall 1.6 % of the time on the wall scenario)
    gains: dict = field(default_factory=dict)
    robot_params: dict = field(default_factory=dict)
    #: contacts away from the tool, placed from the start configuration: (robot, q0) -> ExtraContacts
    extra: Callable[[Robot, np.ndarray], tuple] | None = None

    # -- building --------------------------------------------------------------------------------------
    def build(self, variant: Variant = Variant(), duration: float | None = None):
        """(simulated robot, hybrid task the controller is built from, start configuration)."""
        variant.check()
        duration = self.duration if duration is None else duration
        believed_surface = self.surface(0.0)
        nominal = robots.load(self.robot_name, surfaces=(believed_surface,), **self.robot_params)
        n = np.asarray(believed_surface.normal)
        centre = np.asarray(self.contact_point) + n * nominal.tool_radius
        motion = self.motion(centre, variant.motion_rate)
        q0 = solve_ik(nominal.model, nominal.tool_frame, motion(0.0)[0], self.orientation, q_init=self.ik_guess,
                      rows=list(self.ik_rows) if self.ik_rows is not None else None)
        extras = () if self.extra is None else tuple(self.extra(nominal, q0))
        others = tuple(c.surface for c in extras)
        true_offset = SURFACE_ERROR_M if variant.uncertainty == "surface" else (variant.surface_offset_m or 0.0)
        true_surface = self.surface(true_offset)
        if variant.surface_tilt_rad:
            axis = _tilt_axis(nominal, true_surface, variant)
            pivot = motion(0.0)[0] if variant.surface_tilt_about_tool else np.asarray(self.contact_point)
            true_surface = tilted_surface(true_surface, variant.surface_tilt_rad, axis, pivot=pivot - true_offset * n)
        if variant.surface_mu is not None:
            true_surface = dataclasses.replace(true_surface, mu=float(variant.surface_mu))
        if others or true_offset or variant.surface_tilt_rad or variant.surface_mu is not None:
            # the simulated scene differs from the nominal one
            sim_robot = robots.load(self.robot_name, surfaces=(true_surface,) + others, **self.robot_params)
        else:
            sim_robot = nominal
        model = None
        mass_factors = variant.mass_factors
        if variant.uncertainty == "masses":
            mass_factors = alternating_factors(sim_robot.model.njoints - 1, MASS_SPREAD)
        if mass_factors is not None or variant.inertia_factors is not None:
            if mass_factors is None:
                mass_factors = np.ones(sim_robot.model.njoints - 1)
            model = scale_link_masses(sim_robot.model, mass_factors, variant.inertia_factors)
        belief = believed_robot(sim_robot, model=model, surfaces=(believed_surface,) + others)
        payload = PAYLOAD_KG if variant.uncertainty == "payload" else variant.payload_kg
        if payload is not None:  # a point mass at the tool, in MuJoCo only
            mj = sim_robot.mj_model
            site = mj.site(sim_robot.tool_frame)
            body = mj.body(int(site.bodyid[0])).name
            offset = variant.payload_offset_m
            position = site.pos if not any(offset) else site.pos + np.asarray(offset)
            sim_robot = dataclasses.replace(sim_robot, mj_model=add_payload(mj, body, position, payload))
        if variant.surface_solref is not None:  # the surface's stiffness, in MuJoCo only
            softened = set_surface_solref(sim_robot.mj_model, true_surface.name, variant.surface_solref)
            sim_robot = dataclasses.replace(sim_robot, mj_model=softened)
        base_force = self.force(duration)

        def ramp(t: float) -> float:  # the force builds up over RAMP seconds from the untouched start
            x = min(max(t / RAMP, 0.0), 1.0)
            return x * x * (3.0 - 2.0 * x)

        if variant.motion_only:
            force = lambda t: ramp(t) * np.array([self.motion_only_force])  # noqa: E731
        else:
            force = lambda t: ramp(t) * (np.atleast_1d(base_force(t)) + variant.force_offset)  # noqa: E731
        extras = tuple(dataclasses.replace(c, normal_force=lambda t, f=c.normal_force: ramp(t) * np.atleast_1d(f(t)))
                       for c in extras)
        gains = dict(self.gains)
        if variant.force_feedback:
            gains.update(force_kp=FORCE_KP, force_ki=FORCE_KI)
        gains.update(variant.gains)
        estimate = SurfaceEstimate(believed_surface, belief.plane) if variant.normal_estimate else None
        task = HybridTask(robot=belief, surface=believed_surface, motion=motion, orientation=self.orientation,
                          normal_force=force, posture=q0, extra_contacts=extras, surface_estimate=estimate, **gains)
        return sim_robot, task, q0

    # -- running ---------------------------------------------------------------------------------------
    def simulate(self, controller: str, variant: Variant = Variant(), duration: float | None = None,
                 solver: str = "proxsuite", watch: "WatchFactory | None" = None) -> tuple[dict, RunLog]:
        """Run ``controller`` (a name of ``wbc.hybrid.CONTROLLER_NAMES``) on one variant for ``duration``
        seconds (default: the scenario's) and return (metrics, log).  ``watch(robot, controller, q0)``, if
        given, returns an observer of the run (``on_tick`` each tick, ``finish(log)`` at the end), e.g. the
        meshcat view of ``scenarios.cli``; it cannot change the run's numbers.  A variant with force-sensor
        errors runs the controller behind ``ForceSensorErrors`` (they matter with ``force_feedback`` or
        ``normal_estimate`` only).  The controller runs every ``variant.control_period`` s; with ``normal_estimate``
        behind ``SurfaceEstimation``, then with a ``force_delay_s`` behind ``MeasurementDelay`` (the estimate sees
        the late readings too), then behind the sensor errors."""
        duration = self.duration if duration is None else duration
        sim_robot, task, q0 = self.build(variant, duration)
        dt = variant.control_period
        options = {"friction": True} if variant.law_friction and controller != "qp" else {}
        ctrl = make_controller(controller, task, dt=dt, solver=solver, **options)
        if variant.normal_estimate:
            ctrl = SurfaceEstimation(ctrl, task, dt=dt)
        if variant.force_delay_s:
            ctrl = MeasurementDelay(ctrl, delay_ticks(variant.force_delay_s, dt))
        if variant.sensor_errors:
            ctrl = ForceSensorErrors(ctrl, variant.force_noise_N, variant.force_bias_N, variant.noise_seed)
        watcher = None if watch is None else watch(sim_robot, ctrl, q0)
        log = run(ctrl, sim_robot, duration, q0, control_dt=dt, contacts=task.contact_geoms,
                  on_tick=None if watcher is None else watcher.on_tick,
                  force_feedback=variant.force_feedback or variant.normal_estimate,
                  references={"force": task.normal_force, "position": lambda t: task.motion(t)[0]})
        if watcher is not None:
            watcher.finish(log)
        return self.evaluate(log, task, sim_robot), log

    def evaluate(self, log: RunLog, task: HybridTask, robot: Robot) -> dict:
        m = log.t >= self.settle
        n = task.normal
        fn = metrics.normal_force(log, TOOL_CONTACT, n)
        err = log.tool - log.references["position"]
        tangential = err - np.outer(err @ n, n)
        mu = robot.surfaces[0].mu
        extra = {}
        for c in task.extra_contacts:
            f_c = metrics.normal_force(log, c.name, c.surface.normal)
            ref = np.array([np.atleast_1d(c.normal_force(tt))[0] for tt in log.t])
            extra[f"{c.name}_force_rms_N"] = metrics.rms(f_c[m] - ref[m])
            extra[f"{c.name}_contact_loss"] = metrics.contact_loss(log, c.name, m)
        return extra | {
            "force_rms_N": metrics.rms(fn[m] - log.references["force"][m, 0]),
            "peak_force_N": float(np.max(fn[1:])) if fn.size > 1 else float("nan"),
            "motion_rms_m": float(np.sqrt(np.mean(np.sum(tangential[m] ** 2, axis=1)))),
            "effort_Nm2s": metrics.effort(log, m),
            "peak_torque_Nm": metrics.peak_torque(log, m),
            "torque_violation": metrics.torque_limit_violation(log, robot.torque_limits, m),
            "cone_violation": (metrics.friction_cone_violation(log, TOOL_CONTACT, n, 1.01 * mu, m) if mu > 0 else 0.0),
            "contact_loss": metrics.contact_loss(log, TOOL_CONTACT, m),
            "failed_ticks": metrics.failure_ticks(log),
            "mean_tick_us": float(np.mean(log.total_time) * 1e6),
        }

    def coupling(self, controller: str, duration: float | None = None, solver: str = "proxsuite",
                 base: Variant = Variant(), nominal: RunLog | None = None) -> dict:
        """The review's decoupling test: change only the force reference (+5 N), then only the motion
        (1.5 x faster); report how far the trajectory and the force move (RMS after the settle)."""
        if nominal is None:
            _, nominal = self.simulate(controller, base, duration, solver)
        _, force_changed = self.simulate(controller, dataclasses.replace(base, force_offset=5.0), duration, solver)
        _, motion_changed = self.simulate(controller, dataclasses.replace(base, motion_rate=1.5), duration, solver)
        return self.coupling_of(nominal, force_changed, motion_changed)

    def coupling_of(self, nominal: RunLog, force_changed: RunLog, motion_changed: RunLog) -> dict:
        """``coupling``'s two numbers from the logs of its three runs (nominal; force reference +5 N only;
        motion 1.5 x faster only), for callers that keep the logs."""
        m = nominal.t >= self.settle
        n = np.asarray(self.surface(0.0).normal)
        f_a = metrics.normal_force(nominal, TOOL_CONTACT, n)
        f_c = metrics.normal_force(motion_changed, TOOL_CONTACT, n)
        dp = nominal.tool - force_changed.tool
        dp_t = dp - np.outer(dp @ n, n)
        return {"coupling_force_to_motion_m": float(np.sqrt(np.mean(np.sum(dp_t[m] ** 2, axis=1)))),
                "coupling_motion_to_force_N": metrics.rms(f_a[m] - f_c[m])}


COLUMNS = ("force_rms_N", "peak_force_N", "motion_rms_m", "effort_Nm2s", "peak_torque_Nm", "torque_violation", "cone_violation",
           "contact_loss", "failed_ticks", "mean_tick_us")
COUPLING_COLUMNS = ("coupling_force_to_motion_m", "coupling_motion_to_force_N")


def _tilt_axis(robot: Robot, surface: Surface, variant: Variant) -> np.ndarray:
    """The WORLD axis a surface is tilted about: the normal of a planar robot's motion plane, else the tangent
    at ``variant.surface_tilt_azimuth_rad`` from the surface's t1 towards t2."""
    if robot.plane is not None:
        axis = np.zeros(3)
        axis[3 - sum(robot.plane)] = 1.0  # the WORLD axis that is not in the plane (x, z -> y)
        return axis
    R = surface.rotation
    a = variant.surface_tilt_azimuth_rad
    return np.cos(a) * R[:, 0] + np.sin(a) * R[:, 1]


class RunObserver(Protocol):
    """What ``ContactScenario.simulate``'s ``watch`` returns: called each tick, then once with the log."""

    on_tick: Callable[[int, MujocoSimulation, RunLog], None] | None

    def finish(self, log: RunLog) -> None: ...


#: ``watch(robot, controller, q0)`` -> an observer of the run, or None
WatchFactory = Callable[[Robot, Controller, np.ndarray], "RunObserver | None"]
