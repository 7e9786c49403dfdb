"""Variant families: model errors and run options drawn from stated distributions, for robustness campaigns.

A *family* names one kind of error (``masses``, ``payload``, ``surface``, ...): the parameters it draws, the
distribution of each, and the ``Variant`` fields they set.  Families combine with ``+``: ``payload+sensor``
draws a payload and a noisy, biased force sensor (and closes the force loop).  ``FAMILIES`` lists them;
``describe(name)`` prints them with their distributions.

Drawing (``draw``) is deterministic: each family of a combination draws from its own generator,
``np.random.default_rng([seed, crc32(family name)])`` (numpy's SeedSequence over both), where ``seed`` is the
sample's seed; so ``payload``, ``payload+feedback`` and ``payload+sensor`` meet the same payloads in sample i
(paired comparisons), and a record's seed and variant name give back its parameters.  Some families are
*grids* instead (the gain sweep, the stiffness sweep): sample i takes the (i mod G)-th point of the Cartesian
product of their grids (G points; the last parameter varies fastest), and the random families of the
combination still draw from the seed.  Loads MuJoCo (through ``wbc.hybrid.scenario``).

The parameters are plain JSON values (floats, lists of floats, an integer noise seed), keyed by name; each
family turns them into ``Variant`` fields (``variant(name, params, context)``), and ``sizes`` gives the
scalar sizes of the errors that the campaign plots put on their x axes.  ``DrawContext`` is what a family
needs to know of the scenario (links, planar or not, the believed friction coefficient).

Distributions (what the controller believes is the scenario's nominal robot and surface):

  masses       per link, the controller's mass and rotational inertia = true x f, f ~ U(0.8, 1.2)
  inertia      per link, the controller's rotational inertia = true x f, f ~ U(0.5, 1.5) (exact masses)
  payload      an unknown point mass m ~ U(0.1, 1.0) kg at the tool, offset ~ U(-2, 2) cm per axis
  surface      the real surface d ~ U(0, 10) mm farther than believed and tilted by a ~ U(-3, 3) deg about
               the believed contact point (3-D robots: about a tangent axis at azimuth ~ U(0, 360) deg)
  friction     the real μ = max(0, μ_believed + e), e ~ U(-0.2, 0.2)
  stiffness    the real surface's solref time constant τ ~ logU(1, 20) ms (scenes: 2 ms; stiffness ~ 1/τ²)
  feedback     PI loop on the measured force (the scenario's gains), an exact sensor
  sensor       PI loop on a sensor with white noise σ ~ U(0, 2) N per axis per tick and bias ~ N(0, 1 N) per axis
  gains        motion gains kp ~ logU(100, 1600) 1/s², kd = 2 ζ √kp with ζ ~ U(0.5, 1.5) (rotation alike)
  force_gains  grid: PI force loop kp in (0.25, 0.35, 0.5, 0.7, 1, 1.4, 2, 4), ki = 40 kp /s (the scenarios'
               feedback, kp = 0.5 and ki = 20 /s, is one point)
  stiffness_grid  grid: solref time constant in (1, 2, 5, 10, 20) ms
  sampling_grid   grid: control period in (1, 2, 5, 10) ms (1 kHz to 100 Hz; the controllers get it as their dt)
  delay_grid      grid: force-measurement delay in (0, 1, 2, 5, 10) ms, k = ceil(delay / period) ticks, with the
                  PI loop on the measured force (the scenario's gains)
  tilt_grid       grid: the real surface tilted by (0, 5, 10, 15, 20) deg about the tool's start centre (3-D robots:
                  about the surface's first tangent), the believed one untilted
  estimate        the controllers estimate the surface normal online from the measured force and motion
  law_friction    the closed-form laws model kinetic friction as the QP does (``<law>_friction``)
  none         the nominal run (no parameter)

The grids of claim 4 (scenarios/sampling.py) and 5 (scenarios/unknown_surface.py) run in a campaign as, e.g.,
``--variant sampling_grid+delay_grid``, ``--variant sampling_grid+stiffness_grid+feedback``, ``--variant
tilt_grid+feedback`` and ``--variant tilt_grid+estimate+feedback``.
"""

from __future__ import annotations

import dataclasses
import math
import zlib
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from wbc.hybrid.scenario import FORCE_KP, Variant

Params = dict  # parameter name -> float, list of floats or int (JSON values)


# -- distributions ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Uniform:
    """U(low, high)."""

    low: float
    high: float

    def sample(self, rng: np.random.Generator, size: int | None = None):
        return rng.uniform(self.low, self.high, size)

    def __str__(self) -> str:
        return f"U({self.low:g}, {self.high:g})"


@dataclass(frozen=True)
class LogUniform:
    """log-uniform on [low, high] (low > 0): uniform in log(x)."""

    low: float
    high: float

    def sample(self, rng: np.random.Generator, size: int | None = None):
        return np.exp(rng.uniform(math.log(self.low), math.log(self.high), size))

    def __str__(self) -> str:
        return f"logU({self.low:g}, {self.high:g})"


@dataclass(frozen=True)
class Normal:
    """N(mean, std²)."""

    mean: float
    std: float

    def sample(self, rng: np.random.Generator, size: int | None = None):
        return rng.normal(self.mean, self.std, size)

    def __str__(self) -> str:
        return f"N({self.mean:g}, {self.std:g}²)"


@dataclass(frozen=True)
class Seed:
    """A whole number in [0, 2**53) (exact in JSON): seeds a noise sequence."""

    def sample(self, rng: np.random.Generator, size: int | None = None):
        return rng.integers(0, 2 ** 53, size)

    def __str__(self) -> str:
        return "integer seed"


@dataclass(frozen=True)
class Grid:
    """Not random: the listed values, enumerated by the sample index (see the module docstring)."""

    values: tuple[float, ...]

    def __str__(self) -> str:
        return "grid (" + ", ".join(f"{v:g}" for v in self.values) + ")"


Distribution = Uniform | LogUniform | Normal | Seed | Grid


@dataclass(frozen=True)
class Parameter:
    """One drawn value: ``shape`` "scalar", "link" (one per joint body of the robot) or "vector3"."""

    name: str
    distribution: Distribution
    unit: str
    doc: str
    shape: str = "scalar"

    def draw(self, rng: np.random.Generator, context: "DrawContext"):
        size = {"scalar": None, "link": context.n_links, "vector3": 3}[self.shape]
        value = self.distribution.sample(rng, size)
        if isinstance(self.distribution, Seed):
            return int(value)
        return float(value) if size is None else [float(x) for x in value]


@dataclass(frozen=True)
class DrawContext:
    """What a family needs to know of the scenario: its robot's joint bodies, whether it is planar, and the
    friction coefficient of the believed surface."""

    n_links: int
    planar: bool
    mu: float = 0.0


@dataclass(frozen=True)
class Family:
    """One kind of error: its parameters, the ``Variant`` fields they set (``fields``), and the sizes of the
    error (``sizes``: label -> scalar, for plots).  ``sets`` names the fields it sets (``gains.NAME`` for one
    gain); two families of one combination may not set the same one, except ``force_feedback`` (every family
    that sets it sets it to True)."""

    name: str
    description: str
    parameters: tuple[Parameter, ...]
    fields: Callable[[Params, DrawContext], dict]
    sets: tuple[str, ...]
    sizes: Callable[[Params, DrawContext], dict] = field(default=lambda params, context: {})
    skip_planar: tuple[str, ...] = ()  # parameters that do not apply to a planar robot (not drawn there)

    @property
    def grid(self) -> tuple[Parameter, ...]:
        return tuple(p for p in self.parameters if isinstance(p.distribution, Grid))


def _rms_error(factors: Sequence[float]) -> float:
    f = np.asarray(factors, dtype=float)
    return float(np.sqrt(np.mean((f - 1.0) ** 2)))


def _solref(tau: float) -> tuple[float, float]:
    return (float(tau), 1.0)


FAMILIES: dict[str, Family] = {f.name: f for f in (
    Family("none", "the nominal run: exact models, the scenario's gains, no force sensor", (),
           fields=lambda p, c: {}, sets=()),
    Family("masses", "link masses (and rotational inertias, scaled with them) in the controller's model are off",
           (Parameter("mass_factors", Uniform(0.8, 1.2), "-", "per link: believed mass / true mass", "link"),),
           fields=lambda p, c: {"mass_factors": tuple(p["mass_factors"])}, sets=("mass_factors",),
           sizes=lambda p, c: {"RMS link-mass error (fraction)": _rms_error(p["mass_factors"])}),
    Family("inertia", "link rotational inertias in the controller's model are off (exact masses)",
           (Parameter("inertia_factors", Uniform(0.5, 1.5), "-", "per link: believed / true rotational inertia",
                      "link"),),
           fields=lambda p, c: {"inertia_factors": tuple(p["inertia_factors"])}, sets=("inertia_factors",),
           sizes=lambda p, c: {"RMS link-inertia error (fraction)": _rms_error(p["inertia_factors"])}),
    Family("payload", "an unknown point mass at the tool (MuJoCo only)",
           (Parameter("payload_kg", Uniform(0.1, 1.0), "kg", "mass of the payload"),
            Parameter("payload_offset_m", Uniform(-0.02, 0.02), "m",
                      "payload position from the tool site, in the tool body's frame", "vector3")),
           fields=lambda p, c: {"payload_kg": p["payload_kg"], "payload_offset_m": tuple(p["payload_offset_m"])},
           sets=("payload_kg", "payload_offset_m"),
           sizes=lambda p, c: {"payload (kg)": p["payload_kg"]}),
    Family("surface", "the real surface is farther than believed and tilted about the believed contact point",
           (Parameter("surface_offset_m", Uniform(0.0, 0.01), "m", "how much farther the real surface is"),
            Parameter("surface_tilt_deg", Uniform(-3.0, 3.0), "deg", "tilt of the real surface"),
            Parameter("surface_tilt_azimuth_deg", Uniform(0.0, 360.0), "deg",
                      "3-D robots: the tilt axis, from the surface's first tangent towards the second")),
           fields=lambda p, c: {"surface_offset_m": p["surface_offset_m"],
                                "surface_tilt_rad": math.radians(p["surface_tilt_deg"]),
                                "surface_tilt_azimuth_rad": math.radians(p.get("surface_tilt_azimuth_deg", 0.0))},
           sets=("surface_offset_m", "surface_tilt_rad", "surface_tilt_azimuth_rad"),
           sizes=lambda p, c: {"surface offset (mm)": 1e3 * p["surface_offset_m"],
                            "|surface tilt| (deg)": abs(p["surface_tilt_deg"])},
           skip_planar=("surface_tilt_azimuth_deg",)),
    Family("friction", "the real surface's friction coefficient differs from the believed one (clipped at 0)",
           (Parameter("mu_error", Uniform(-0.2, 0.2), "-", "real μ - believed μ"),),
           fields=lambda p, c: {"surface_mu": max(0.0, c.mu + p["mu_error"])}, sets=("surface_mu",),
           sizes=lambda p, c: {"friction error |Δμ|": abs(max(0.0, c.mu + p["mu_error"]) - c.mu)}),
    Family("stiffness", "the real surface is softer or stiffer than the scenes' (MuJoCo solref, simulated only)",
           (Parameter("surface_timeconst_s", LogUniform(0.001, 0.02), "s",
                      "solref time constant of the surface (damping ratio 1); scenes: 0.002 s"),),
           fields=lambda p, c: {"surface_solref": _solref(p["surface_timeconst_s"])}, sets=("surface_solref",),
           sizes=lambda p, c: {"surface time constant (ms)": 1e3 * p["surface_timeconst_s"]}),
    Family("stiffness_grid", "the stiffness family on a grid of solref time constants",
           (Parameter("surface_timeconst_s", Grid((0.001, 0.002, 0.005, 0.01, 0.02)), "s",
                      "solref time constant of the surface (damping ratio 1); scenes: 0.002 s"),),
           fields=lambda p, c: {"surface_solref": _solref(p["surface_timeconst_s"])}, sets=("surface_solref",),
           sizes=lambda p, c: {"surface time constant (ms)": 1e3 * p["surface_timeconst_s"]}),
    Family("sampling_grid", "grid: the control period (1 kHz to 100 Hz); the controllers get it as their dt",
           (Parameter("control_dt_s", Grid((0.001, 0.002, 0.005, 0.01)), "s", "control period"),),
           fields=lambda p, c: {"control_dt_s": p["control_dt_s"]}, sets=("control_dt_s",),
           sizes=lambda p, c: {"control period (ms)": 1e3 * p["control_dt_s"]}),
    Family("delay_grid", "grid: the force sensor's readings reach the controller late; PI loop on the measured force",
           (Parameter("force_delay_s", Grid((0.0, 0.001, 0.002, 0.005, 0.01)), "s",
                      "force-measurement delay (k = ceil(delay / period) ticks)"),),
           fields=lambda p, c: {"force_feedback": True, "force_delay_s": p["force_delay_s"]},
           sets=("force_feedback", "force_delay_s"),
           sizes=lambda p, c: {"force delay (ms)": 1e3 * p["force_delay_s"]}),
    Family("tilt_grid", "grid: the real surface is tilted about the tool's start centre (the believed one is not)",
           (Parameter("surface_tilt_deg", Grid((0.0, 5.0, 10.0, 15.0, 20.0)), "deg", "tilt of the real surface"),),
           fields=lambda p, c: {"surface_tilt_rad": math.radians(p["surface_tilt_deg"]),
                                "surface_tilt_about_tool": True},
           sets=("surface_tilt_rad", "surface_tilt_about_tool"),
           sizes=lambda p, c: {"surface tilt (deg)": p["surface_tilt_deg"]}),
    Family("estimate", "the controllers estimate the surface normal online (force and motion of the contact point)", (),
           fields=lambda p, c: {"normal_estimate": True}, sets=("normal_estimate",)),
    Family("law_friction", "the closed-form laws model kinetic friction as the QP does (<law>_friction)", (),
           fields=lambda p, c: {"law_friction": True}, sets=("law_friction",)),
    Family("feedback", "a PI loop on the measured contact force (the scenario's force gains), an exact sensor", (),
           fields=lambda p, c: {"force_feedback": True}, sets=("force_feedback",)),
    Family("sensor", "a PI loop on the measured contact force, from a noisy and biased force sensor",
           (Parameter("force_noise_N", Uniform(0.0, 2.0), "N", "std of the white noise per axis, each tick"),
            Parameter("force_bias_N", Normal(0.0, 1.0), "N", "constant bias per WORLD axis", "vector3"),
            Parameter("noise_seed", Seed(), "-", "seeds the noise sequence")),
           fields=lambda p, c: {"force_feedback": True, "force_noise_N": p["force_noise_N"],
                                "force_bias_N": tuple(p["force_bias_N"]), "noise_seed": p["noise_seed"]},
           sets=("force_feedback", "force_noise_N", "force_bias_N", "noise_seed"),
           sizes=lambda p, c: {"sensor noise σ (N)": p["force_noise_N"],
                            "‖sensor bias‖ (N)": float(np.linalg.norm(p["force_bias_N"]))}),
    Family("gains", "the motion gains differ from the scenario's (translation and rotation alike)",
           (Parameter("kp", LogUniform(100.0, 1600.0), "1/s²", "motion stiffness gain"),
            Parameter("damping_ratio", Uniform(0.5, 1.5), "-", "kd = 2 ζ √kp")),
           fields=lambda p, c: {"gains": {"kp": p["kp"], "kp_rot": p["kp"],
                                          "kd": 2.0 * p["damping_ratio"] * math.sqrt(p["kp"]),
                                          "kd_rot": 2.0 * p["damping_ratio"] * math.sqrt(p["kp"])}},
           sets=("gains.kp", "gains.kd", "gains.kp_rot", "gains.kd_rot"),
           sizes=lambda p, c: {"kp (1/s²)": p["kp"], "damping ratio": p["damping_ratio"]}),
    Family("force_gains", "grid: the force loop's PI gains (kp, ki = 40 kp), on the measured force",
           (Parameter("force_kp", Grid((0.25, 0.35, 0.5, 0.7, 1.0, 1.4, 2.0, 4.0)), "-",
                      f"proportional gain on the force error (the scenarios' feedback: {FORCE_KP:g}); ki = 40 kp /s"),),
           fields=lambda p, c: {"force_feedback": True, "gains": {"force_kp": p["force_kp"],
                                                                  "force_ki": 40.0 * p["force_kp"]}},
           sets=("force_feedback", "gains.force_kp", "gains.force_ki"),
           sizes=lambda p, c: {"force kp": p["force_kp"]}),
)}


# -- combinations ----------------------------------------------------------------------------------------
def families(name: str) -> tuple[Family, ...]:
    """The families of a variant name (``"payload+sensor"``); ValueError for an unknown or clashing one."""
    parts = [part.strip() for part in name.split("+")]
    unknown = [p for p in parts if p not in FAMILIES]
    if unknown or not parts:
        raise ValueError(f"unknown variant {unknown[0] if unknown else name!r}; choose from {', '.join(FAMILIES)} "
                         "or combine them with '+'")
    if len(set(parts)) != len(parts):
        raise ValueError(f"variant {name!r} names a family twice")
    if "none" in parts and len(parts) > 1:
        raise ValueError(f"variant {name!r}: 'none' combines with nothing")
    seen: dict[str, str] = {}
    for fam in (FAMILIES[p] for p in parts):
        for target in fam.sets:
            if target != "force_feedback" and target in seen:
                raise ValueError(f"variant {name!r}: {seen[target]} and {fam.name} both set {target}")
            seen[target] = fam.name
    return tuple(FAMILIES[p] for p in parts)


def check(name: str) -> str:
    """``name`` if it is a valid variant name (else ValueError)."""
    families(name)
    return name


def grid(name: str) -> tuple[Parameter, ...]:
    """The grid parameters of a variant, in enumeration order (the last varies fastest)."""
    return tuple(p for fam in families(name) for p in fam.grid)


def grid_size(name: str) -> int:
    """G, the number of grid points of a variant (1 without grid)."""
    return math.prod(len(p.distribution.values) for p in grid(name))


def grid_point(name: str, sample: int) -> dict:
    """The grid values of sample ``sample`` (the (sample mod G)-th point)."""
    params = grid(name)
    sizes = [len(p.distribution.values) for p in params]
    index, point = sample % max(1, math.prod(sizes)), {}
    for p, n in zip(reversed(params), reversed(sizes)):
        index, i = divmod(index, n)
        point[p.name] = float(p.distribution.values[i])
    return {p.name: point[p.name] for p in params}


def family_rng(seed: int, family: str) -> np.random.Generator:
    """The generator family ``family`` draws from for a sample of seed ``seed`` (a whole number >= 0)."""
    return np.random.default_rng([int(seed), zlib.crc32(family.encode())])


def draw(name: str, sample: int, seed: int, context: DrawContext) -> Params:
    """The parameters of sample ``sample`` of variant ``name``: its grid point, then each family's random
    parameters from ``family_rng(seed, family)`` (see the module docstring)."""
    params = grid_point(name, sample)
    for fam in families(name):
        rng = family_rng(seed, fam.name)
        for p in fam.parameters:
            if isinstance(p.distribution, Grid) or (context.planar and p.name in fam.skip_planar):
                continue
            params[p.name] = p.draw(rng, context)
    return params


def variant(name: str, params: Mapping, context: DrawContext, base: Variant = Variant()) -> Variant:
    """The ``Variant`` that runs ``params`` (as ``draw`` gives them) of variant ``name``, on top of ``base``."""
    changes: dict = {}
    gains = dict(base.gains)
    for fam in families(name):
        missing = [p.name for p in fam.parameters if p.name not in params
                   and not (context.planar and p.name in fam.skip_planar)]
        if missing:
            raise ValueError(f"variant {name!r}: missing parameter {', '.join(missing)}")
        fields = dict(fam.fields(params, context))
        gains.update(fields.pop("gains", {}))
        changes.update(fields)
    if gains:
        changes["gains"] = gains
    return dataclasses.replace(base, **changes)


def sizes(name: str, params: Mapping, context: DrawContext) -> dict:
    """Label -> scalar size of each error of the variant (the x axes of the campaign's plots)."""
    out: dict = {}
    for fam in families(name):
        out.update(fam.sizes(params, context))
    return out


def describe(name: str | None = None) -> str:
    """The families (or one variant's), their parameters and distributions, as text."""
    chosen = FAMILIES.values() if name is None else families(name)
    lines = []
    for fam in chosen:
        lines.append(f"{fam.name}: {fam.description}")
        for p in fam.parameters:
            shape = {"scalar": "", "link": " (one per link)", "vector3": " (3 values)"}[p.shape]
            lines.append(f"    {p.name}{shape} ~ {p.distribution} [{p.unit}]: {p.doc}")
    return "\n".join(lines)
