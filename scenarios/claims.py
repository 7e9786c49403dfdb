"""The review's claims, settled with numbers: one row per claim — the claim, where the review makes it (section,
reference: docs/REFERENCES.md), the test or table that settles it, the verdict (holds / fails / holds only when
...) and the numbers, with units — rerunning what each needs at short durations.

  1  kinematic stability beyond the 2R (§2.1; [21], [22], [4]): scenarios/kinematic_stability.py on the planar 2R
     and the polar arm, every kinematic law (their stability maps, and MuJoCo at each law's worst point)
  2  Aghili's decoupling condition, eq. (32) (§3; [37]): scenarios/aghili_condition.py (the Cartesian arm on a
     tilted plane; the planar 3R on walls)
  3  singularities (§2.2; [28]): scenarios/singularity.py (the planar 3R stretched against the wall)
  4  sampling, delay and the surface stiffness (§2.1; [27]): scenarios/sampling.py (the wall, the PI force loop)
  5  an unknown constraint surface (§2.2, §4.1; [30], [63]): scenarios/unknown_surface.py (the wall tilted by
     20°, with and without the online normal estimate)
  6  a fair friction comparison (§4.1): scenarios/friction.py (the wipe, every force-controlling law with and
     without the QP's friction model)
  7  what optimisation adds (§4.3, §3): scenarios/make_break.py and scenarios/multicontact.py

Every claim's runs go to one process pool (``--workers``).  ``--tiny`` shrinks every study to a few short runs
(seconds; its verdicts are as good as its grids: for testing the table, not for reading it).

    python scenarios/claims.py --json out/claims.json
    python scenarios/claims.py --claims 4,5,6 --json out/claims_456.json
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import scenarios
from scenarios import aghili_condition, friction, kinematic_stability, make_break, sampling, singularity, unknown_surface
from scenarios.cli.flags import add_solver_flag, output_file, parse, positive_int, script_parser
from scenarios.cli.output import mark_undefined, progress, quiet_empty_means, write_json
from scenarios.cli.runs import StudyPlan, execute
from wbc.campaign import Job, default_workers
from wbc.hybrid import COMPARED_NAMES, make_controller
from wbc.hybrid.laws import PROJECTOR_LAWS
from wbc.hybrid.scenario import Variant

FORCE_LAWS = ("khatib", "yoshikawa", "fisher_mujtaba", "west_asada", "aghili_force", "mistry_righetti_force")


@dataclass(frozen=True)
class Settings:
    """How much each claim reruns (durations in s)."""

    kinematic_step_deg: float = 10.0
    kinematic_duration: float = 0.5
    aghili_angles: tuple = (0.0, 30.0)
    aghili_walls: tuple = (1.5, 2.1)
    aghili_heights: tuple = (0.0, 0.3)
    aghili_duration: float = 1.5
    singularity_controllers: tuple = COMPARED_NAMES
    singularity_distances: tuple = (0.1, 0.01, 0.001, 0.0)
    singularity_duration: float = 1.5
    sampling_controllers: tuple = COMPARED_NAMES
    sampling_periods_ms: tuple = (1.0, 5.0, 10.0)
    sampling_delays_ms: tuple = (0.0, 10.0)
    sampling_timeconsts_ms: tuple = (2.0, 20.0)
    sampling_gains: tuple = ((0.5, 20.0), (0.5, 200.0))
    sampling_duration: float = 1.5
    surface_controllers: tuple = COMPARED_NAMES
    surface_tilts_deg: tuple = (0.0, 20.0)
    surface_duration: float = 1.5
    friction_controllers: tuple = ("qp",) + FORCE_LAWS
    friction_duration: float = 2.0
    make_break_controllers: tuple = COMPARED_NAMES
    make_break_duration: float = 5.5
    multicontact_controllers: tuple = COMPARED_NAMES
    multicontact_duration: float = 2.0


TINY = Settings(kinematic_step_deg=45.0, kinematic_duration=0.05, aghili_angles=(0.0, 30.0), aghili_walls=(1.8,),
                aghili_heights=(0.3,), aghili_duration=0.6, singularity_controllers=("qp", "khatib"),
                singularity_distances=(0.1, 0.0), singularity_duration=0.55, sampling_controllers=("qp", "raibert_craig"),
                sampling_periods_ms=(1.0, 10.0), sampling_delays_ms=(0.0,), sampling_timeconsts_ms=(2.0,),
                sampling_gains=((0.5, 20.0),), sampling_duration=0.6, surface_controllers=("qp",),
                surface_tilts_deg=(20.0,), surface_duration=0.6, friction_controllers=("qp", "khatib"),
                friction_duration=0.55, make_break_controllers=("qp", "aghili"), make_break_duration=1.2,
                multicontact_controllers=("qp", "khatib", "aghili_force"), multicontact_duration=0.55)


# -- the script runs (claims 1-3 and 7) --------------------------------------------------------------------------
@contextlib.contextmanager
def _silent():
    """The scripts print their own tables: not here."""
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()), quiet_empty_means():
        yield


@dataclass(frozen=True)
class ScriptRun:
    """One run of a claim script (a ``wbc.campaign.Job`` whose params say which, with its arguments); picklable."""

    solver: str = "proxsuite"

    def __call__(self, job: Job) -> Any:
        p = job.params
        with _silent():
            if p["kind"] == "kinematic":
                return kinematic_stability.main(p["argv"])
            if p["kind"] == "aghili":
                return aghili_condition.main(p["argv"] + ["--solver", self.solver])
            if p["kind"] == "singularity":
                return singularity.main(p["argv"] + ["--solver", self.solver])
            if p["kind"] == "make_break":
                metrics, _ = make_break.simulate(job.controller, p["duration"], "schedule", self.solver)
                return metrics
            if p["kind"] == "multicontact":
                variant = Variant(law_friction=p["law_friction"])
                metrics, _ = scenarios.load("multicontact").simulate(job.controller, variant, p["duration"], self.solver)
                return metrics
        raise ValueError(f"unknown claim run {p['kind']!r}")


def _floats(values) -> str:
    return ",".join(f"{v:g}" for v in values)


def script_plan(claims: set[int], s: Settings, solver: str) -> StudyPlan:
    """The runs of claims 1, 2, 3 and 7 (longest first) and their assembly: {claim: script results}."""
    jobs: list[Job] = []

    def add(kind: str, controller: str = "", variant: str = "", **params) -> None:
        jobs.append(Job("claims", controller, f"{kind}:{variant}", len(jobs), 0, {"kind": kind} | params))

    if 2 in claims:
        add("aghili", argv=["--controller", "aghili", "--duration", f"{s.aghili_duration:g}", "--angles",
                            _floats(s.aghili_angles), "--walls", _floats(s.aghili_walls), "--heights",
                            _floats(s.aghili_heights)])
    if 7 in claims:
        for name in s.make_break_controllers:
            add("make_break", name, duration=s.make_break_duration)
    if 3 in claims:
        for d in s.singularity_distances:
            add("singularity", variant=f"{d:g}", argv=["--controller", ",".join(s.singularity_controllers),
                                                       "--distances", f"{d:g}", "--duration",
                                                       f"{s.singularity_duration:g}"])
    if 1 in claims:
        for robot in ("planar_2r", "polar_rp"):
            argv = ["--robot", robot, "--law", "all", "--step", f"{s.kinematic_step_deg:g}", "--duration",
                    f"{s.kinematic_duration:g}"]
            if robot == "polar_rp":
                argv += ["--extension-step", "0.25"]
            add("kinematic", variant=robot, argv=argv)
    refusals: dict = {}
    if 7 in claims:
        _, task, _ = scenarios.load("multicontact").build(Variant(), s.multicontact_duration)
        refusals = {n: why for n in s.multicontact_controllers if (why := _refusal(n, task)) is not None}
        for name in s.multicontact_controllers:
            if name in refusals:
                continue
            add("multicontact", name, "frictionless", duration=s.multicontact_duration, law_friction=False)
            if name in PROJECTOR_LAWS:
                add("multicontact", name, "friction", duration=s.multicontact_duration, law_friction=True)

    def assemble(outcomes: Mapping) -> dict:
        out: dict = {1: {}, 2: None, 3: {}, 7: {"make_break": {}, "multicontact": {}, "refused": refusals}}
        for job in jobs:
            r = outcomes[job.key]
            kind, p = job.params["kind"], job.params
            if kind == "kinematic":
                out[1][job.variant.split(":", 1)[1]] = r
            elif kind == "aghili":
                out[2] = r
            elif kind == "singularity":
                out[3][job.variant.split(":", 1)[1]] = r
            elif kind == "make_break":
                out[7]["make_break"][job.controller] = r
            elif kind == "multicontact":
                label = job.controller + ("_friction" if p["law_friction"] else "")
                out[7]["multicontact"][label] = r
        return out

    return StudyPlan("claims 1-3, 7", jobs, ScriptRun(solver), assemble)


def _refusal(name: str, task) -> str | None:
    """Why ``name`` cannot express ``task`` (None: it can)."""
    try:
        make_controller(name, task)
    except ValueError as exc:
        return str(exc)
    return None


# -- formatting ------------------------------------------------------------------------------------------------------
def _g(x, digits: int = 3, unit: str = "") -> str:
    """A number as the evidence shows it (n/a when undefined)."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    if isinstance(x, bool):
        return str(x)
    return f"{x:.{digits}g}{(' ' + unit) if unit else ''}"


@dataclass
class Row:
    claim: str
    section: str
    settled_by: str
    verdict: str
    evidence: str
    numbers: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"claim": self.claim, "section": self.section, "settled_by": self.settled_by, "verdict": self.verdict,
                "evidence": self.evidence, "numbers": self.numbers}


# -- the claims ------------------------------------------------------------------------------------------------------
def claim_1(ks: Mapping) -> Row:
    laws = kinematic_stability.LAWS
    n: dict = {}
    for robot, result in ks.items():
        for law in laws:
            r = result[law]
            sim = r.get("mujoco", {})
            n[f"{robot}/{law}"] = {"largest_real_part_per_s": r["largest_real_part"],
                                   "unstable_configurations": r["grid"]["unstable_points"],
                                   "configurations": r["grid"]["points"], "mujoco_diverged": sim.get("diverged"),
                                   "time_to_0.1_s": sim.get("time_to_0.1_rad_s")}
    rc2 = n.get("planar_2r/raibert_craig_kinematic")

    def stable(key):
        v = n.get(key)
        return v is not None and v["largest_real_part_per_s"] is not None and v["largest_real_part_per_s"] < 0 \
            and not v["mujoco_diverged"]

    checks = {"Raibert–Craig unstable on the 2R": rc2 is not None and (rc2["largest_real_part_per_s"] or 0) > 0
              and bool(rc2["mujoco_diverged"]),
              "Raibert–Craig stable on the polar arm": stable("polar_rp/raibert_craig_kinematic"),
              "stiffness control stable on both": stable("planar_2r/stiffness") and stable("polar_rp/stiffness"),
              "Fisher–Mujtaba stable on both": stable("planar_2r/fisher_mujtaba_kinematic")
              and stable("polar_rp/fisher_mujtaba_kinematic")}
    failed = [k for k, ok in checks.items() if not ok]
    verdict = ("holds away from singular configurations (the 2R grid keeps |sin Q2| >= sin 10°; the polar arm has "
               "none in its range): " + "; ".join(checks)) if not failed else "fails: not " + "; not ".join(failed)
    parts = []
    for robot in ks:
        bits = []
        for law in laws:
            v = n[f"{robot}/{law}"]
            bits.append(f"{law} max Re s = {_g(v['largest_real_part_per_s'], 4)} 1/s "
                        f"({v['unstable_configurations']}/{v['configurations']} configurations unstable"
                        + (f", MuJoCo 0.1 rad after {_g(v['time_to_0.1_s'], 2)} s" if v["mujoco_diverged"] else
                           ", no divergence in MuJoCo") + ")")
        parts.append(f"{robot}: " + "; ".join(bits))
    return Row("Kinematic stability beyond the 2R: Raibert–Craig unstable on a revolute 2R arm but stable on a polar "
               "arm; stiffness control stable except at singularities", "§2.1; [21] An & Hollerbach, [22] Zhang, "
               "[4] Salisbury", "scenarios/kinematic_stability.py --robot planar_2r|polar_rp --law all; "
               "tests/test_kinematic_stability.py", verdict,
               "; ".join(parts) + " (k_p = 100 N m/rad, k_v = 20 N m s/rad, horizontal arms)", n)


def claim_2(ag: Mapping | None) -> Row:
    settled = "scenarios/aghili_condition.py; tests/test_decoupling_condition.py"
    claim = ("Aghili's condition (32) ∀w ∈ N(J_c): M w ∈ N(J_c): where it holds, the P law without force term "
             "decouples; in general it does not")
    section = "§3, eq. (32); [37] Aghili 2005"
    if not ag or "aghili" not in ag or "refused" in ag["aghili"]:
        return Row(claim, section, settled, "undetermined: no run", "", {})
    a = ag["aghili"]
    inc = {k: v for k, v in a["cartesian_incline"].items() if "skipped" not in v}
    flat = inc.get("0 deg")
    tilted = max(inc.values(), key=lambda v: v["defect_mean"] or 0.0) if inc else None
    corr = a["correlation"]
    n = {"cartesian_leak_at_floor_N": None if flat is None else flat["coupling_motion_to_force_N"],
         "cartesian_defect_at_floor": None if flat is None else flat["defect_mean"],
         "cartesian_leak_tilted_N": None if tilted is None else tilted["coupling_motion_to_force_N"],
         "cartesian_defect_tilted": None if tilted is None else tilted["defect_mean"],
         "wall_configurations": {k: {"defect_mean": v.get("defect_mean"),
                                     "leak_N": v.get("coupling_motion_to_force_N"),
                                     "inertial_leak_N": v.get("predicted_inertial_leak_N"),
                                     "other_leak_N": v.get("predicted_other_leak_N")}
                                 for k, v in a["wall"].items() if "skipped" not in v},
         "r_wall_leak_defect": corr["wall_leak_vs_defect_mean"],
         "r_wall_inertial_leak_defect": corr["wall_inertial_leak_vs_defect_mean"],
         "r_wall_leak_predicted_total": corr["wall_leak_vs_predicted_total_leak"]}
    exact = flat is not None and flat["coupling_motion_to_force_N"] is not None \
        and flat["coupling_motion_to_force_N"] < 1e-3
    grows = tilted is not None and (tilted["coupling_motion_to_force_N"] or 0.0) > 0.1
    r_all, r_inertial = n["r_wall_leak_defect"], n["r_wall_inertial_leak_defect"]
    if exact and grows and r_inertial is not None and r_inertial > 0.9 and (r_all is None or r_all < 0.9):
        verdict = ("holds for the inertial coupling only: where (32) holds (δ = 0) aghili decouples exactly, and the "
                   "inertial leak grows with δ; on the wall the measured leak is set by the share of gravity the wall "
                   "carries, which changes with the configuration and which (32) does not cover")
    elif exact and grows:
        verdict = "holds: where (32) holds (δ = 0) aghili decouples exactly; away from it the leak grows with δ"
    else:
        verdict = "fails: " + ("the leak at δ = 0 is not zero" if not exact else "no leak away from δ = 0")
    wall = "; ".join(f"{k}: δ = {_g(v['defect_mean'])}, leak {_g(v['leak_N'])} N (inertial {_g(v['inertial_leak_N'])} "
                     f"N, gravity/velocity {_g(v['other_leak_N'])} N)" for k, v in n["wall_configurations"].items())
    evidence = (f"Cartesian arm on a plane: δ = {_g(n['cartesian_defect_at_floor'])} on the floor, motion→force leak "
                f"{_g(n['cartesian_leak_at_floor_N'])} N; tilted (δ = {_g(n['cartesian_defect_tilted'])}): "
                f"{_g(n['cartesian_leak_tilted_N'])} N.  Planar 3R on walls: {wall}; Pearson r(leak, δ) = "
                f"{_g(r_all)}, r(inertial part, δ) = {_g(r_inertial)}, r(leak, replayed total) = "
                f"{_g(n['r_wall_leak_predicted_total'], 4)} (paired runs: motion 1.5 x faster)")
    return Row(claim, section, settled, verdict, evidence, n)


def claim_3(sing: Mapping) -> Row:
    claim = ("Position and force can both be realised only away from a kinematic singularity; near one each controller "
             "breaks down, the QP should degrade gracefully and say so")
    section = "§2.2; [28] Yoshikawa 1987"
    settled = "scenarios/singularity.py; tests/test_singularity.py"
    if not sing:
        return Row(claim, section, settled, "undetermined: no run", "", {})
    keys = sorted(sing, key=lambda k: -float(k))
    per: dict = {}
    geometry = {}
    for d in keys:
        r = sing[d]
        geometry[d] = next(iter(r["geometry"].values()))
        for name, cells in r["controllers"].items():
            per.setdefault(name, {})[d] = next(iter(cells.values()))
    breakdown = {}
    for name, cells in per.items():
        first = next((d for d in keys if "refused" not in cells[d] and singularity.broken(cells[d])), None)
        breakdown[name] = None if first is None else float(first)
    n = {"distances_m": [float(d) for d in keys],
         "sigma_min_reference": {d: geometry[d]["sigma_min_reference"] for d in keys},
         "breaks_down_at_m": breakdown,
         "force_rms_N": {name: {d: c.get("force_rms_N") for d, c in cells.items()} for name, cells in per.items()},
         "peak_torque_Nm": {name: {d: c.get("peak_torque_Nm") for d, c in cells.items()} for name, cells in per.items()}}
    qp = per.get("qp")
    if qp is not None:
        n["qp"] = {d: {k: qp[d].get(k) for k in ("near_singularity_ticks", "failed_ticks", "torque_violation",
                                                   "force_rms_N", "motion_rms_m")} for d in keys}
    nearest_ok = [d for d in keys if float(d) > 0]
    closest = nearest_ok[-1] if nearest_ok else None
    survivors = [name for name, b in breakdown.items() if b is None or (closest is not None and b < float(closest))]
    at_zero = [name for name, b in breakdown.items() if b == 0.0]
    qp_warns = qp is not None and all((qp[d].get("near_singularity_ticks") or 0) > 0 for d in keys if float(d) <= 1e-3)
    qp_limits = qp is not None and all((qp[d].get("torque_violation") or 0) == 0 for d in keys)
    early = sorted((name for name, b in breakdown.items() if b is not None and closest is not None and b >= float(closest)),
                   key=lambda k: -breakdown[k])
    if "0" in keys and set(at_zero) | set(early) >= set(breakdown) and qp is not None:
        verdict = (f"holds: every controller loses force and motion at the singularity (d = 0, σ_min = 0); "
                   f"{', '.join(survivors) or 'none'} realise both down to d = {closest} m "
                   f"(σ_min = {_g(geometry[closest]['sigma_min_reference']) if closest else 'n/a'}); the QP "
                   + ("warns (near_singularity) and keeps its torques within the limits" if qp_warns and qp_limits
                      else "does not degrade gracefully"))
    else:
        verdict = "undetermined: the distances do not reach the singularity (d = 0)"
    bits = []
    for name in per:
        b = breakdown[name]
        bits.append(f"{name} {'holds throughout' if b is None else f'breaks down at d = {b:g} m'}")
    qp_bits = "" if qp is None else ("; qp: near_singularity on " + ", ".join(
        f"{qp[d].get('near_singularity_ticks')} ticks at d = {d} m" for d in keys) + ", failed ticks "
        + ", ".join(f"{qp[d].get('failed_ticks')}" for d in keys) + ", torque-limit violations "
        + ", ".join(f"{_g(100 * (qp[d].get('torque_violation') or 0), 2)} %" for d in keys))
    evidence = ("planar 3R stretched against the wall, d = distance of the reference to full reach "
                + ", ".join(f"{d} m (σ_min(J) = {_g(geometry[d]['sigma_min_reference'])})" for d in keys) + "; "
                + "; ".join(bits) + qp_bits + "; breakdown: force > 1 N or motion > 5 mm RMS, contact lost, torques "
                "beyond the limits or a failed tick; aghili, qr_id and mistry_righetti break down everywhere for "
                "another reason (at rest the wall would have to pull)")
    return Row(claim, section, settled, verdict, evidence, n)


def claim_4(sam: Mapping) -> Row:
    claim = ("Sampling, phase lag and the environment's stiffness govern the stability of hybrid control; the inverse "
             "Jacobian of Raibert–Craig hurts it")
    section = "§2.1; [27] Yabuta 1992"
    settled = "scenarios/sampling.py (maps per controller; campaign: sampling_grid+delay_grid, sampling_grid+stiffness_grid)"
    b = sam["boundary"]
    n = {"boundary": b, "settings": sam["settings"], "definition": sam["definition"]}
    gains = list(b)
    nominal = gains[0]
    bits = []
    for gain in gains:
        groups: dict = {}
        for name, x in b[gain].items():
            key = ("unstable at the nominal point" if x["stable_at_nominal"] is False else
                   f"T ≤ {_g(x['stable_up_to_period_ms'])} ms, δ ≤ {_g(x['stable_up_to_delay_ms'])} ms"
                   + (f", unstable at τ = {', '.join(f'{v:g}' for v in x['unstable_timeconsts_ms'])} ms"
                      if x["unstable_timeconsts_ms"] else ""))
            groups.setdefault(key, []).append(name)
        bits.append(f"PI force gains K_p:K_i = {gain}: " + "; ".join(f"{', '.join(v)}: {k}" for k, v in groups.items()))
    rc = b[nominal].get("raibert_craig")
    fm = b[nominal].get("fisher_mujtaba")
    inverse_hurts = (rc is not None and fm is not None and rc["first_unstable_period_ms"] is not None
                     and fm["first_unstable_period_ms"] is None)
    sensitive = any(x["unstable_cells"] for g in gains for x in b[g].values() if x["stable_at_nominal"])
    if sensitive and inverse_hurts:
        by_period = sorted(k for k, x in b[nominal].items()
                           if x["stable_at_nominal"] and x["first_unstable_period_ms"] is not None)
        verdict = (f"holds: at the scenario's force gains ({nominal}) the laws that lose stability with the sampling "
                   f"are {', '.join(by_period)} (Raibert–Craig from T = {_g(rc['first_unstable_period_ms'])} ms), "
                   f"not Fisher–Mujtaba's (S⊥J)⁺")
        for gain in gains[1:]:  # the other gains, as measured
            delay_bound = sorted(k for k, x in b[gain].items()
                                 if x["stable_at_nominal"]
                                 and (x["stable_up_to_delay_ms"] or 0) < max(sam["settings"]["delays_ms"]))
            soft = sorted(k for k, x in b[gain].items() if x["stable_at_nominal"] and x["unstable_timeconsts_ms"]
                          and max(sam["settings"]["timeconsts_ms"]) not in x["unstable_timeconsts_ms"])
            verdict += (f"; at {gain} the delay destabilises {len(delay_bound)}/{len(b[gain])} controllers"
                        + (f", and the softest surface restabilises {', '.join(soft)}" if soft else ""))
    elif sensitive:
        verdict = "holds only in part: stability depends on the sampling and the delay, but not more so for J⁻¹"
    else:
        verdict = "fails on this grid: every controller stable at every point"
    evidence = (f"wall, PI loop on the measured force, {sam['settings']['duration_s']:g} s runs; periods "
                f"{_floats(sam['settings']['periods_ms'])} ms, delays {_floats(sam['settings']['delays_ms'])} ms, solref "
                f"τ {_floats(sam['settings']['timeconsts_ms'])} ms (scenes 2 ms); stable = no fallback, contact on "
                f"≥ 99 % of the ticks, force ripple ≤ 20 % of the reference, bounded errors, no growth (after the "
                f"settle).  " + "  ".join(bits))
    return Row(claim, section, settled, verdict, evidence, n)


def claim_5(surf: Mapping) -> Row:
    claim = ("An unknown constraint surface can be estimated online from the measured force and motion (the normal "
             "along the force minus friction, orthogonal to the velocity) and fed to the controller")
    section = "§2.2, §4.1; [30] Yoshikawa & Sudou 1993, [63]"
    settled = "scenarios/unknown_surface.py; tests/test_surface_estimate.py"
    tilts = surf["settings"]["tilts_deg"]
    worst = f"{max(tilts, key=abs):g}"
    n: dict = {"tilt_deg": float(worst), "controllers": {}}
    for name, per in surf["controllers"].items():
        if "refused" in per:
            continue
        b, e = per[worst]["belief"], per[worst]["estimate"]
        n["controllers"][name] = {"belief": {k: b.get(k) for k in ("force_rms_N", "motion_rms_m", "contact_loss")},
                                  "estimate": {k: e.get(k) for k in ("force_rms_N", "motion_rms_m", "contact_loss",
                                                                     "estimate_error_deg", "converged_s")}}
    rows = n["controllers"]
    converged = [r["estimate"]["converged_s"] for r in rows.values() if r["estimate"]["converged_s"] is not None]
    errors = [r["estimate"]["estimate_error_deg"] for r in rows.values() if r["estimate"]["estimate_error_deg"] is not None]
    better_motion = [k for k, r in rows.items() if (r["estimate"]["motion_rms_m"] or 1e9) < 0.5 * (r["belief"]["motion_rms_m"] or 0)]
    better_force = [k for k, r in rows.items() if (r["estimate"]["force_rms_N"] or 1e9) < (r["belief"]["force_rms_N"] or 0)]
    all_conv = len(converged) == len(rows) and bool(rows)
    if all_conv and errors and max(errors) < unknown_surface.CONVERGED_DEG and better_motion:
        verdict = (f"holds: at {worst}° the estimate converges for every controller (within {unknown_surface.CONVERGED_DEG:g}° "
                   f"after {_g(max(converged), 2)} s at most, {_g(max(errors), 2)}° at the end) and removes the motion "
                   f"error along the real surface for {len(better_motion)}/{len(rows)} controllers, the force error "
                   f"for {len(better_force)}/{len(rows)}")
    elif rows:
        verdict = "fails: the estimate does not converge for every controller"
    else:
        verdict = "undetermined: no run"
    bits = "; ".join(f"{k}: force {_g(r['belief']['force_rms_N'])} → {_g(r['estimate']['force_rms_N'])} N, motion "
                     f"{_g(1e3 * (r['belief']['motion_rms_m'] or float('nan')))} → "
                     f"{_g(1e3 * (r['estimate']['motion_rms_m'] or float('nan')))} mm, estimate "
                     f"{_g(r['estimate']['estimate_error_deg'], 2)}° (within 1° after {_g(r['estimate']['converged_s'], 2)} s)"
                     for k, r in rows.items())
    evidence = (f"wall tilted by {worst}° about the tool's start, PI force loop, {surf['settings']['duration_s']:g} s; "
                f"errors against the real surface (believed normal → online estimate): {bits}")
    return Row(claim, section, settled, verdict, evidence, n)


def claim_6(fr: Mapping) -> Row:
    claim = ("On the wipe, the QP's advantage over the closed-form laws comes from its friction model, not from the "
             "formulation (review: the impact of unmodelled sliding friction)")
    section = "§4.1; [52]"
    settled = "scenarios/friction.py (the wipe both ways); tests/test_laws_friction.py"
    split = fr["split"]
    n = {"split": split, "tables": fr["tables"]}
    shares = []
    for name, parts in split.items():
        f = parts.get("force_rms_N")
        if f and f["advantage"] > 0:
            shares.append(f["model"] / f["advantage"])
    if shares and min(shares) > 0.8:
        verdict = (f"holds: with the QP's kinetic-friction model the laws recover {100 * min(shares):.0f}–"
                   f"{100 * max(shares):.0f} % of the QP's force-error advantage; what remains is the formulation")
    elif shares:
        verdict = (f"holds only in part: the friction model explains {100 * min(shares):.0f}–{100 * max(shares):.0f} % of "
                   "the QP's force-error advantage")
    else:
        verdict = "undetermined: no law behind the QP"
    t0, t1 = fr["tables"]["frictionless"], fr["tables"]["friction"]
    bits = "; ".join(f"{k}: force {_g(t0[k]['force_rms_N'])} → {_g(t1[k + '_friction']['force_rms_N'])} N, motion→force "
                     f"{_g(t0[k]['coupling_motion_to_force_N'])} → {_g(t1[k + '_friction']['coupling_motion_to_force_N'])} N"
                     for k in split)
    qp = t0.get("qp", {})
    evidence = (f"wipe (μ = {fr['settings']['mu']:g}), {fr['settings']['duration_s']:g} s; qp: force "
                f"{_g(qp.get('force_rms_N'))} N RMS, motion→force {_g(qp.get('coupling_motion_to_force_N'))} N; laws "
                f"(frictionless → with the friction model): {bits}")
    return Row(claim, section, settled, verdict, evidence, n)


def claim_7(s7: Mapping) -> Row:
    claim = ("What optimisation adds: transitions between free motion and contact, which HMFC does not include (§4.3), "
             "and several contacts, which S cannot express (§3)")
    section = "§4.3, §3; [35]"
    settled = "scenarios/make_break.py; scenarios/multicontact.py (--law-friction); tests/test_switching.py, " \
              "tests/test_multicontact.py"
    mb, mc, refusals = s7["make_break"], s7["multicontact"], s7["refused"]
    n = {"make_break": {k: {m: v.get(m) for m in ("impact_peak_N", "press_force_rms_N", "contact_loss", "liftoff_s",
                                                   "failed_ticks")} for k, v in mb.items()},
         "multicontact": {k: {m: v.get(m) for m in ("force_rms_N", "forearm_force_rms_N", "contact_loss",
                                                     "forearm_contact_loss", "torque_violation", "failed_ticks")}
                          for k, v in mc.items()},
         "multicontact_refused": dict(refusals)}

    def holds_both(m):
        return (m.get("contact_loss") or 0) <= 0.01 and (m.get("forearm_contact_loss") or 0) <= 0.01 \
            and (m.get("failed_ticks") or 0) == 0 and (m.get("torque_violation") or 0) == 0

    qp_mc = mc.get("qp")
    holders = [k for k, m in mc.items() if holds_both(m)]
    mb_ok = [k for k, m in mb.items() if (m.get("failed_ticks") or 0) == 0 and m.get("press_force_rms_N") is not None]
    refused = sorted(refusals)
    verdict = []
    if refused and qp_mc is not None and holds_both(qp_mc):
        verdict.append(f"multiple contacts: holds for S ({', '.join(refused)} refuse the contact away from the tool); "
                       f"the projector laws express it, and with the friction model "
                       f"{', '.join(k for k in holders if k.endswith('_friction')) or 'none'} hold both contacts as "
                       f"the QP does")
    if mb:
        verdict.append("transitions: holds only with a mode switch — every controller here, the QP included, makes and "
                       "breaks contact through the same free ⇄ contact switch (wbc.switching); with it "
                       f"{len(mb_ok)}/{len(mb)} controllers press without a failed tick")
    bits_mb = "; ".join(f"{k}: impact {_g(m.get('impact_peak_N'))} N, press {_g(m.get('press_force_rms_N'))} N RMS, "
                        f"lift-off {_g(m.get('liftoff_s'), 3)} s" for k, m in n["make_break"].items())
    bits_mc = "; ".join(f"{k}: tool {_g(m.get('force_rms_N'))} N, forearm {_g(m.get('forearm_force_rms_N'))} N RMS, "
                        f"no contact {_g(100 * (m.get('contact_loss') or 0), 2)} % / "
                        f"{_g(100 * (m.get('forearm_contact_loss') or 0), 2)} %" for k, m in n["multicontact"].items())
    evidence = f"make_break (planar 3R, wall, schedule): {bits_mb}.  multicontact (Panda, tool + forearm): {bits_mc}"
    return Row(claim, section, settled, "; ".join(verdict) or "undetermined: no run", evidence, n)


# -- the command line ------------------------------------------------------------------------------------------------
def claim_list(text: str) -> tuple[int, ...]:
    """``type=`` for ``--claims``: comma-separated claim numbers 1-7."""
    try:
        values = tuple(sorted({int(x) for x in text.split(",") if x.strip()}))
    except ValueError:
        values = ()
    if not values or any(v < 1 or v > 7 for v in values):
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: need comma-separated claim numbers from 1 to 7")
    return values


def parser() -> argparse.ArgumentParser:
    ap = script_parser(__doc__)
    ap.add_argument("--claims", type=claim_list, default=(1, 2, 3, 4, 5, 6, 7), metavar="N,...",
                    help="which claims (default: all seven)")
    ap.add_argument("--tiny", action="store_true",
                    help="a few very short runs per claim (for testing the table; default: off)")
    ap.add_argument("--workers", type=positive_int, default=None, metavar="N",
                    help=f"processes (1: this process) (default: every core, here {default_workers()})")
    ap.add_argument("--json", metavar="PATH", type=output_file(),
                    help="write the rows (claim, section, settled_by, verdict, evidence, numbers) as strict JSON "
                         "(default: not written)")
    add_solver_flag(ap)
    return ap


def run(claims=(1, 2, 3, 4, 5, 6, 7), settings: Settings = Settings(), workers: int | None = None,
        solver: str = "proxsuite", quiet: bool = False) -> list[dict]:
    """Rerun what the claims need and return their rows (dicts with claim, section, settled_by, verdict, evidence,
    numbers)."""
    claims = set(claims)
    s = settings
    plans: list[StudyPlan] = [script_plan(claims, s, solver)]
    index: dict[int, int] = {}
    if 4 in claims:
        index[4] = len(plans)
        plans.append(sampling.plan(list(s.sampling_controllers), "wall", s.sampling_duration, s.sampling_periods_ms,
                                   s.sampling_delays_ms, s.sampling_timeconsts_ms, s.sampling_gains, sampling.MAPS, solver))
    if 5 in claims:
        index[5] = len(plans)
        plans.append(unknown_surface.plan(list(s.surface_controllers), "wall", s.surface_duration, s.surface_tilts_deg,
                                          solver))
    if 6 in claims:
        index[6] = len(plans)
        plans.append(friction.plan(list(s.friction_controllers), "wipe", s.friction_duration, solver))
    outcome = execute(plans, workers, quiet=quiet)
    scripts = outcome[0]
    rows: list[Row] = []
    if 1 in claims:
        rows.append(claim_1(scripts[1]))
    if 2 in claims:
        rows.append(claim_2(scripts[2]))
    if 3 in claims:
        rows.append(claim_3(scripts[3]))
    if 4 in claims:
        rows.append(claim_4(outcome[index[4]]))
    if 5 in claims:
        rows.append(claim_5(outcome[index[5]]))
    if 6 in claims:
        rows.append(claim_6(outcome[index[6]]))
    if 7 in claims:
        rows.append(claim_7(scripts[7]))
    return mark_undefined([r.as_dict() for r in rows])


def markdown(numbers, rows: list[dict]) -> str:
    """The Claims table in markdown: #, claim, where in the review, settled by, verdict, numbers."""
    def cell(text: str) -> str:
        return str(text).replace("|", "\\|").replace("\n", " ")

    lines = ["| # | claim | where in the review | settled by | verdict | numbers |", "|---|---|---|---|---|---|"]
    lines += [f"| {n} | {cell(r['claim'])} | {cell(r['section'])} | {cell(r['settled_by'])} | {cell(r['verdict'])} | "
              f"{cell(r['evidence'])} |" for n, r in zip(numbers, rows)]
    return "\n".join(lines)


def main(argv=None) -> list[dict]:
    args = parse(parser(), argv)
    rows = run(args.claims, TINY if args.tiny else Settings(), args.workers, args.solver)
    print("Claims" + (" (--tiny: a few very short runs, not for reading)" if args.tiny else "") + "\n")
    print(markdown(args.claims, rows))
    if args.json:
        write_json(args.json, rows)
        progress(f"wrote {args.json}")
    return rows


if __name__ == "__main__":
    main()
