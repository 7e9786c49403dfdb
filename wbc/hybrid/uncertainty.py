"""Model uncertainty for robustness studies (the review's section 4.1): make the controller's model
differ from the simulated robot.

- ``scale_link_masses``: the controller believes each link's mass (and rotational inertia) is off by a
  factor (e.g. ±20 %), while MuJoCo simulates the nominal robot;
- ``add_payload``: MuJoCo simulates an extra point mass on a body that the controller does not know;
- a surface that is not where the controller believes it is: build the simulated robot with the true
  surface and give the controller a robot record with the believed one (see ``believed_robot``);
  ``tilted_surface`` turns a surface about a point, ``set_surface_solref`` makes a surface of the simulated
  model softer or stiffer (MuJoCo's ``solref``);
- ``ForceSensorErrors``: a controller wrapper whose force sensor is noisy and biased;
- ``ForceSensorFaults`` / ``SensorFault``: a force sensor that fails on a schedule (drops out, sticks, reads
  zero, saturates, turns noisy or biased), the sensor half of the fault injection of ``wbc.simulation.faults``.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from robots.robot import Robot
from robots.scene import Surface
from wbc.controller import ControlResult, Controller, ControllerWrapper


def scale_link_masses(model: pin.Model, factors, inertia_factors=None) -> pin.Model:
    """A copy of ``model`` in which body i's mass is multiplied by factors[i-1] and its rotational inertia (about
    its centre of mass) by inertia_factors[i-1] (default: the mass factors), one factor per joint body; the
    centre of mass is unchanged."""
    factors = np.asarray(factors, dtype=float)
    if factors.shape != (model.njoints - 1,) or not np.all(factors > 0):
        raise ValueError(f"need {model.njoints - 1} positive mass factors, got {factors}")
    rotational = factors if inertia_factors is None else np.asarray(inertia_factors, dtype=float)
    if rotational.shape != (model.njoints - 1,) or not np.all(rotational > 0):
        raise ValueError(f"need {model.njoints - 1} positive inertia factors, got {rotational}")
    scaled = model.copy()
    for i, (f, g) in enumerate(zip(factors, rotational), start=1):
        I = model.inertias[i]
        scaled.inertias[i] = pin.Inertia(I.mass * f, I.lever, I.inertia * g)
    return scaled


def alternating_factors(n: int, spread: float = 0.2) -> np.ndarray:
    """(1 + spread, 1 − spread, 1 + spread, ...): the ±20 % mass error of the robustness study."""
    return np.array([1.0 + spread if i % 2 == 0 else 1.0 - spread for i in range(n)])


def add_payload(mj_model: mujoco.MjModel, body: str, position, mass: float) -> mujoco.MjModel:
    """A copy of ``mj_model`` with a point mass (kg) fixed at ``position`` (m, in ``body``'s frame)."""
    if not (np.isfinite(mass) and mass > 0):
        raise ValueError(f"payload mass must be > 0 (kg), got {mass}")
    m = copy.deepcopy(mj_model)
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)
    if b < 0:
        raise ValueError(f"unknown body {body!r}")
    p = np.asarray(position, dtype=float)
    m_b, c_b = float(m.body_mass[b]), m.body_ipos[b].copy()
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, m.body_iquat[b])
    R = R.reshape(3, 3)
    I_b = R @ np.diag(m.body_inertia[b]) @ R.T
    total = m_b + mass
    c = (m_b * c_b + mass * p) / total

    def shift(mass_, r):
        return mass_ * (r @ r * np.eye(3) - np.outer(r, r))

    I = I_b + shift(m_b, c_b - c) + shift(mass, p - c)
    eig, V = np.linalg.eigh(I)
    if np.linalg.det(V) < 0:
        V[:, 0] *= -1
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, V.reshape(-1))
    m.body_mass[b], m.body_ipos[b], m.body_iquat[b], m.body_inertia[b] = total, c, quat, eig
    mujoco.mj_setConst(m, mujoco.MjData(m))
    return m


def believed_robot(robot: Robot, model: pin.Model | None = None, surfaces=None) -> Robot:
    """The robot record a controller is built from, with another pinocchio model and/or other surfaces."""
    changes = {}
    if model is not None:
        changes["model"] = model
    if surfaces is not None:
        changes["surfaces"] = tuple(surfaces)
    return dataclasses.replace(robot, **changes)


def tilted_surface(surface: Surface, angle: float, axis, pivot) -> Surface:
    """``surface`` turned by ``angle`` (rad) about the WORLD ``axis`` through the WORLD point ``pivot``: its
    normal, its point and its tangent hint are rotated (right-hand rule about ``axis``)."""
    axis = np.asarray(axis, dtype=float)
    if axis.shape != (3,) or not np.isfinite(angle) or not np.linalg.norm(axis) > 1e-12:
        raise ValueError(f"need a finite angle and a non-zero 3-vector axis, got {angle}, {axis}")
    R = pin.exp3(float(angle) * axis / np.linalg.norm(axis))
    pivot = np.asarray(pivot, dtype=float)
    point = pivot + R @ (np.asarray(surface.point, dtype=float) - pivot)
    return dataclasses.replace(surface, point=tuple(float(c) for c in point),
                               normal=tuple(float(c) for c in R @ np.asarray(surface.normal)),
                               tangent_hint=tuple(float(c) for c in R @ np.asarray(surface.tangent_hint, dtype=float)))


def set_surface_solref(mj_model: mujoco.MjModel, geom: str, solref) -> mujoco.MjModel:
    """A copy of ``mj_model`` in which geom ``geom`` (a surface) has MuJoCo's ``solref`` = (time constant s,
    damping ratio): a smaller time constant is a stiffer contact (MuJoCo's stiffness scales as 1/time²); the
    scenes use ``robots.robot.SURFACE_SOLREF``.  MuJoCo raises the time constant to twice the time step."""
    solref = np.asarray(solref, dtype=float)
    if solref.shape != (2,) or not np.all(np.isfinite(solref)) or not np.all(solref > 0):
        raise ValueError(f"solref must be (time constant > 0 s, damping ratio > 0), got {solref}")
    m = copy.deepcopy(mj_model)
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, geom)
    if g < 0:
        raise ValueError(f"unknown geom {geom!r}")
    m.geom_solref[g] = solref
    return m


class ForceSensorErrors(ControllerWrapper):
    """``controller`` with a force sensor that is off: every measured force it is handed (3-vector, WORLD, N)
    reaches it as ``f + bias + noise``, noise white Gaussian of standard deviation ``noise_std`` (N) on each
    component, drawn anew each tick from ``np.random.default_rng(seed)`` (contacts in the order the loop
    gives them).  Without measurements (no force sensor in the loop) it changes nothing.  ``reset`` restarts
    the noise sequence.  Everything else (name, model, contacts, the never-raise contract) is the wrapped
    controller's."""

    def __init__(self, controller: Controller, noise_std: float = 0.0, bias=(0.0, 0.0, 0.0), seed: int = 0):
        if not (np.isfinite(noise_std) and noise_std >= 0):
            raise ValueError(f"force noise standard deviation must be finite and >= 0 (N), got {noise_std}")
        bias = np.asarray(bias, dtype=float)
        if bias.shape != (3,) or not np.all(np.isfinite(bias)):
            raise ValueError(f"force bias must be 3 finite values (N, WORLD), got {bias}")
        super().__init__(controller)
        self.noise_std, self.bias, self.seed = float(noise_std), bias, int(seed)
        self._rng = np.random.default_rng(self.seed)

    def corrupt(self, measured_forces):
        """The readings the wrapped controller sees (None stays None)."""
        if not measured_forces:
            return measured_forces
        return {k: self.reading(f, self.noise_std, self.bias) for k, f in measured_forces.items()}

    def reading(self, force, noise_std: float, bias) -> np.ndarray:
        """One reading of ``force`` (WORLD, N): ``force + bias + noise``, the noise (std ``noise_std`` N per
        component) drawn from this sensor's generator only when ``noise_std`` > 0."""
        noise = self._rng.normal(0.0, noise_std, 3) if noise_std > 0 else 0.0
        return np.asarray(force, dtype=float) + bias + noise

    def compute(self, q, v, t: float = 0.0, measured_forces=None) -> ControlResult:
        return self.inner.compute(q, v, t, self.corrupt(measured_forces))

    def reset(self) -> None:
        self.inner.reset()
        self._rng = np.random.default_rng(self.seed)


#: the kinds of ``SensorFault``
SENSOR_FAULT_KINDS = ("dropout", "stuck", "zero", "saturation", "noise", "bias")


@dataclass(frozen=True)
class SensorFault:
    """A force-sensor fault over [start, end) s of simulated time, on the readings of ``contacts`` (contact names;
    empty: every measured contact).  ``kind``:

      dropout     no reading: every component NaN (what a driver hands on for a sample it lost);
      stuck       the reading frozen at its value at the fault's first tick;
      zero        the reading stuck at zero (a dead transducer);
      saturation  each component clipped to ±``value`` N (the sensor's range);
      noise       white Gaussian noise of standard deviation ``value`` N on each component, each tick;
      bias        a constant offset ``bias`` (WORLD, N).
    """

    kind: str
    start: float
    end: float
    value: float = 0.0
    bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    contacts: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in SENSOR_FAULT_KINDS:
            raise ValueError(f"unknown sensor fault {self.kind!r}; choose from {', '.join(SENSOR_FAULT_KINDS)}")
        if not (np.isfinite(self.start) and self.start >= 0 and self.end > self.start):
            raise ValueError(f"a sensor fault needs 0 <= start < end (s; end may be inf), got {self.start}, {self.end}")
        if self.kind in ("saturation", "noise") and not (np.isfinite(self.value) and self.value > 0):
            raise ValueError(f"a {self.kind} fault needs a value > 0 (N), got {self.value}")
        bias = tuple(float(b) for b in self.bias)
        if len(bias) != 3 or not all(np.isfinite(bias)):
            raise ValueError(f"sensor bias must be 3 finite values (N, WORLD), got {self.bias}")
        object.__setattr__(self, "bias", bias)
        object.__setattr__(self, "contacts", tuple(self.contacts))

    def active(self, t: float) -> bool:
        return self.start <= t < self.end

    def applies_to(self, contact: str) -> bool:
        return not self.contacts or contact in self.contacts


class ForceSensorFaults(ForceSensorErrors):
    """``controller`` behind a force sensor that fails on a schedule (``SensorFault``): each tick, the readings
    of the faults active at the tick's time t go through, in the order of the signal chain, the transducer's
    noise and bias (``ForceSensorErrors.reading``, the noise from ``np.random.default_rng(seed)``), the range
    (saturation), then the output stage (stuck, zero, dropout).  Outside every window the readings pass
    unchanged.  Without measurements (no force sensor in the loop) it changes nothing.  ``reset`` restarts the
    noise sequence and forgets the stuck values."""

    def __init__(self, controller: Controller, faults, seed: int = 0):
        super().__init__(controller, seed=seed)
        self.faults = tuple(faults)
        if not all(isinstance(f, SensorFault) for f in self.faults):
            raise ValueError(f"faults must be SensorFault objects, got {self.faults}")
        self._held: dict[tuple[int, str], np.ndarray] = {}

    def read(self, measured_forces, t: float):
        """The readings the wrapped controller sees at time t (s) (None stays None)."""
        if not measured_forces:
            return measured_forces
        active = [(i, f) for i, f in enumerate(self.faults) if f.active(t)]
        for key in [k for k in self._held if not self.faults[k[0]].active(t)]:
            del self._held[key]
        if not active:
            return measured_forces
        out = {}
        for name, value in measured_forces.items():
            try:
                value = np.asarray(value, dtype=float)
            except (TypeError, ValueError):  # malformed: handed on as it is (the controller reports it)
                out[name] = value
                continue
            noise = [f.value for _, f in active if f.kind == "noise" and f.applies_to(name)]
            bias = [f.bias for _, f in active if f.kind == "bias" and f.applies_to(name)]
            if noise or bias:
                noise_std = float(np.sqrt(np.sum(np.square(noise)))) if noise else 0.0
                f_read = self.reading(value, noise_std, np.sum(bias, axis=0) if bias else np.zeros(3))
            else:
                f_read = value
            for i, f in sorted(active, key=lambda item: ("saturation", "stuck", "zero", "dropout",
                                                          "noise", "bias").index(item[1].kind)):
                if not f.applies_to(name):
                    continue
                if f.kind == "saturation":
                    f_read = np.clip(f_read, -f.value, f.value)
                elif f.kind == "stuck":
                    f_read = self._held.setdefault((i, name), np.array(f_read, dtype=float, copy=True)).copy()
                elif f.kind == "zero":
                    f_read = np.zeros_like(f_read)
                elif f.kind == "dropout":
                    f_read = np.full_like(f_read, np.nan)
            out[name] = f_read
        return out

    def compute(self, q, v, t: float = 0.0, measured_forces=None) -> ControlResult:
        try:
            readings = self.read(measured_forces, t)
        except Exception:  # malformed readings (not a mapping): handed on as they are, the controller reports them
            readings = measured_forces
        return self.inner.compute(q, v, t, readings)

    def reset(self) -> None:
        super().reset()
        self._held.clear()
