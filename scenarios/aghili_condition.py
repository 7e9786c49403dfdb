"""Aghili's perfect-decoupling condition (docs/REFERENCES.md [37], review eq. (32)), measured.

Aghili's P law without force term (``aghili``: τ = P(M q̈_r + h)) lets the constraint carry what it can; a
change δu of its motion command changes the contact force by δλ = (J_cᵀ)⁺(I − P) M P δu, which vanishes for
every δu iff ∀ w ∈ N(J_c): M w ∈ N(J_c) (eq. 32), i.e. iff P M = M P.  The distance from the condition is
``wbc.hybrid.laws.projector.decoupling_defect``, δ = ‖(I − P) M P‖₂ / ‖M‖₂ = ‖PM − MP‖₂ / ‖M‖₂ (dimensionless; the
largest principal angle between M N(J_c) and N(J_c), ``decoupling_angle``, is reported next to it).  Two
experiments, each with the review's paired runs (``ContactScenario.coupling``: the motion 1.5 x faster only,
and the force reference +5 N only; RMS differences after the settle, from MuJoCo's contact force and tool
position):

1. **Where (32) holds exactly**: the Cartesian arm ``cartesian_pp`` (M = diag(m1 + m2, m2) everywhere) sliding
   on a frictionless plane tilted by a from the horizontal, the tool's sine along the plane (``--amplitude``
   m at ``--frequency`` Hz).  N(J_c) is the plane's tangent t, so δ = m1 |sin 2a| / (2 (m1 + m2)): zero on the
   floor (a = 0), where M t ∥ t, and the leakage is exactly δλ = −m1 sin a cos a δa (δa: the tangential
   acceleration's change) — the gravity share m2 g cos a does not depend on the position.  ``--angles``.
2. **The wall** (``scenarios/wall.py``'s planar 3R, its force and motion profiles), the wall moved
   (``--walls``, its x in m) and the contact point moved along it (``--heights``, its z in m): δ changes with
   the configuration.  There the leakage has a second source that eq. (32) does not cover: the gravity share
   the wall carries depends on the configuration, and the faster run passes through the configurations at
   other times.  Both parts are replayed from the logs through the law's model: the inertial one
   (J_cᵀ)⁺ M (q̈_r − c) and the rest (J_cᵀ)⁺ (M c + h).  Configurations where the wall would have to pull (the
   gravity share at rest below ``MIN_PRESS``) cannot be run without a force term and are listed as skipped.

The table reports per configuration δ at the start and averaged over the nominal run, the angle, the
dimensional coupling gain ‖(J_cᵀ)⁺ M P (J_m P)⁺‖₂ at the start (N per m/s² of the task's motion command: δ
times the inertia and the contact's lever, the size of the leak rather than the distance from (32)), the gravity
share at rest, the measured motion→force leakage (N) and force→motion coupling (m), and the replayed parts;
then the correlation (Pearson r) of the leakage with δ.

    python scenarios/aghili_condition.py [--controller aghili] [--duration 3] [--angles 0,10,20,30,45]
        [--walls 1.5,1.8,2.1,2.4] [--heights 0,0.3,0.6] [--wall-amplitude 0.1] [--wall-frequency 0.5]
        [--amplitude 0.1] [--frequency 1] [--json out.json] [--plot out.png]
"""

from __future__ import annotations

import dataclasses

import matplotlib
import numpy as np

import robots
from scenarios import wall
from scenarios.cli.flags import (PLOT_SUFFIXES, add_controller_flags, add_duration_flag, add_solver_flag, number_list,
                                 output_file, parse, positive_float, script_parser)
from scenarios.cli.output import format_table, mark_undefined, progress, quiet_empty_means, write_json
from wbc.hybrid import CONTROLLER_NAMES, make_controller
from wbc.hybrid.laws.projector import decoupling_angle, decoupling_defect, pinv
from wbc.hybrid.scenario import RAMP, ContactScenario, Variant
from wbc.reference import sine_motion
from wbc.simulation import metrics
from wbc.simulation.log import RunLog

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (after the backend is chosen)

MIN_PRESS = 2.0  # N: the least gravity share at rest that lets aghili (no force term) keep the contact
CARTESIAN_POINT = (1.0, 0.0, 0.0)  # m: where the tool touches the tilted plane
CARTESIAN_FORCE = 10.0  # N: the force reference (the laws with a force term press with it; aghili ignores it)
DEFAULT_ANGLES = (0.0, 10.0, 20.0, 30.0, 45.0)
DEFAULT_WALLS = (1.5, 1.8, 2.1, 2.4)
DEFAULT_HEIGHTS = (0.0, 0.3, 0.6)
AMPLITUDE, FREQUENCY = 0.1, 1.0  # m, Hz: the Cartesian arm's sine along the plane
REACH = 2.0  # m: links 1 + 2 of the planar 3R (the last link is held horizontal on the wall)
TOOL_RADIUS = 0.02  # m: the planar 3R's tool sphere


def cartesian_scenario(angle_deg: float, amplitude: float = AMPLITUDE, frequency: float = FREQUENCY) -> ContactScenario:
    """The Cartesian arm on a frictionless plane tilted by ``angle_deg`` (rising towards +x), through
    ``CARTESIAN_POINT``; the tool slides on a sine along the plane's in-plane tangent."""
    a = np.deg2rad(angle_deg)
    n = np.array([-np.sin(a), 0.0, np.cos(a)])
    tangent = np.array([np.cos(a), 0.0, np.sin(a)])
    point = np.asarray(CARTESIAN_POINT)

    def surface(offset: float):
        return robots.incline(angle_deg, point=tuple(point - offset * n), mu=0.0, name="plane")

    return ContactScenario(
        name=f"cartesian_{angle_deg:g}deg", description=f"cartesian_pp on a plane tilted by {angle_deg:g} deg",
        robot_name="cartesian_pp", surface=surface, contact_point=point, orientation=np.eye(3),
        ik_guess=np.array([point[0], point[2] + 0.02]), ik_rows=(0, 2),
        motion=lambda centre, rate: sine_motion(centre, tangent, amplitude, frequency * rate, ramp=RAMP),
        force=lambda duration: (lambda t: np.array([CARTESIAN_FORCE])))


def wall_scenario(x: float, z: float, amplitude: float = wall.AMPLITUDE, frequency: float = wall.FREQUENCY
                  ) -> ContactScenario:
    """``scenarios/wall.py``'s scenario with the wall at x (m), the contact point at height z (m), and its sine
    along the wall of ``amplitude`` (m) at ``frequency`` (Hz) (the wall scenario's by default)."""
    return dataclasses.replace(wall.SCENARIO, name=f"wall_x{x:g}_z{z:g}", surface=lambda offset: robots.wall(x=x + offset),
                               contact_point=np.array([x, 0.0, z]),
                               motion=lambda centre, rate: sine_motion(centre, [0, 0, 1], amplitude, frequency * rate,
                                                                       ramp=RAMP))


def replay(scenario: ContactScenario, variant: Variant, log: RunLog, duration: float, stride: int = 1
           ) -> dict[str, np.ndarray]:
    """Aghili's model along a logged run, every ``stride``-th tick: δ and the angle at the logged q, and the two
    parts of the force the law predicts (N): inertial (J_cᵀ)⁺ M (q̈_r − c) (what eq. (32) is about) and the rest
    (J_cᵀ)⁺ (M c + h) (the constraint's share of gravity and of the velocity terms); "t": the ticks' times."""
    _, task, _ = scenario.build(variant, duration)
    law = make_controller("aghili", task)
    ticks = range(0, len(log.t), stride)
    out = {k: np.zeros(len(ticks)) for k in ("defect", "angle", "inertial", "rest")}
    out["t"] = log.t[::stride].copy()
    for i, k in enumerate(ticks):
        d = law.quantities(log.q[k], log.v[k], float(log.t[k]), {})
        pr = d.proj
        qdd_r = law.reference_acceleration(d)
        out["defect"][i] = decoupling_defect(d.M, d.Jc)
        out["angle"][i] = decoupling_angle(d.M, d.Jc)
        out["inertial"][i] = pr.force_from_joint(d.M @ (qdd_r - pr.c))[0]
        out["rest"][i] = pr.force_from_joint(d.M @ pr.c + d.h)[0]
    return out


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x ** 2))) if x.size else float("nan")


def measure(scenario: ContactScenario, controller: str, duration: float, solver: str = "proxsuite",
            replay_stride: int = 1) -> dict:
    """One configuration: δ, the angle, the gravity share at rest, and the paired runs' coupling (with the
    replayed parts of the leakage, every ``replay_stride``-th tick); ``{"skipped": why}`` where aghili cannot
    keep the contact."""
    _, task, q0 = scenario.build(Variant(), duration)
    law = make_controller("aghili", task)
    _, _, lam0, d0 = law.evaluate(q0, np.zeros(len(q0)), 0.0)
    JmP = d0.Jm @ d0.proj.P
    gain = np.linalg.solve(d0.proj.R, d0.proj.Qc.T @ d0.M @ d0.proj.P @ pinv(JmP))  # δλ per δÿ_m (N per m/s²)
    row = {"q0": q0.tolist(), "defect_start": decoupling_defect(d0.M, d0.Jc),
           "angle_start_rad": decoupling_angle(d0.M, d0.Jc), "gravity_share_N": float(lam0[0]),
           "coupling_gain_N_per_m_s2": float(np.linalg.norm(gain, 2))}
    if lam0[0] < MIN_PRESS:
        row["skipped"] = (f"the surface's share of the arm's weight at rest is {lam0[0]:.3g} N (< {MIN_PRESS:g} N): "
                          "without a force term the tool would leave the surface")
        return row
    variants = {"nominal": Variant(), "force": Variant(force_offset=5.0), "motion": Variant(motion_rate=1.5)}
    logs = {}
    with quiet_empty_means():
        for key, variant in variants.items():
            _, logs[key] = scenario.simulate(controller, variant, duration, solver)
    row.update(scenario.coupling_of(logs["nominal"], logs["force"], logs["motion"]))
    a = replay(scenario, variants["nominal"], logs["nominal"], duration, replay_stride)
    b = replay(scenario, variants["motion"], logs["motion"], duration, replay_stride)
    m = a["t"] >= scenario.settle
    row.update({"defect_mean": float(np.mean(a["defect"][m])) if m.any() else float("nan"),
                "defect_max": float(np.max(a["defect"][m])) if m.any() else float("nan"),
                "angle_mean_rad": float(np.mean(a["angle"][m])) if m.any() else float("nan"),
                "predicted_inertial_leak_N": _rms(a["inertial"][m] - b["inertial"][m]),
                "predicted_other_leak_N": _rms(a["rest"][m] - b["rest"][m]),
                "predicted_total_leak_N": _rms(a["inertial"][m] + a["rest"][m] - b["inertial"][m] - b["rest"][m]),
                "failed_ticks": int(sum(metrics.failure_ticks(lg) for lg in logs.values()))})
    return row


def correlation(rows: list[dict], x: str, y: str) -> float | None:
    """Pearson r of two columns over the rows that ran (None with fewer than three, or no spread)."""
    pts = [(r[x], r[y]) for r in rows if "skipped" not in r and r.get(x) is not None and r.get(y) is not None
           and np.isfinite(r[x]) and np.isfinite(r[y])]
    if len(pts) < 3:
        return None
    a, b = np.array(pts).T
    if np.std(a) == 0 or np.std(b) == 0:
        return None
    return float(np.corrcoef(a, b)[0, 1])


COLUMNS = ("defect_start", "defect_mean", "angle_mean_rad", "coupling_gain_N_per_m_s2", "gravity_share_N",
           "coupling_motion_to_force_N",
           "predicted_total_leak_N", "predicted_inertial_leak_N", "predicted_other_leak_N", "coupling_force_to_motion_m",
           "failed_ticks")


def run_study(controller: str, duration: float, angles, walls, heights, solver: str = "proxsuite",
              amplitude: float = AMPLITUDE, frequency: float = FREQUENCY, wall_amplitude: float = wall.AMPLITUDE,
              wall_frequency: float = wall.FREQUENCY) -> dict:
    """Both experiments for one controller (module docstring)."""
    out: dict = {"cartesian_incline": {}, "wall": {}}
    for a in angles:
        progress(f"    cartesian_pp, plane tilted by {a:g} deg ...")
        row = measure(cartesian_scenario(a, amplitude, frequency), controller, duration, solver)
        m1, m2 = 1.0, 1.0  # robots.load("cartesian_pp") defaults
        row["defect_closed_form"] = m1 * abs(np.sin(2 * np.deg2rad(a))) / (2 * (m1 + m2))
        out["cartesian_incline"][f"{a:g} deg"] = row
    for x in walls:
        for z in heights:
            progress(f"    planar_3r, wall at x = {x:g} m, contact at z = {z:g} m ...")
            scenario = wall_scenario(x, z, wall_amplitude, wall_frequency)
            out["wall"][f"x={x:g} z={z:g}"] = dict(measure(scenario, controller, duration, solver), wall_x_m=x,
                                                   contact_z_m=z)
    rows = list(out["wall"].values())
    out["correlation"] = {
        "wall_leak_vs_defect_mean": correlation(rows, "defect_mean", "coupling_motion_to_force_N"),
        "wall_leak_vs_angle_mean": correlation(rows, "angle_mean_rad", "coupling_motion_to_force_N"),
        "wall_inertial_leak_vs_defect_mean": correlation(rows, "defect_mean", "predicted_inertial_leak_N"),
        "wall_leak_vs_predicted_inertial_leak": correlation(rows, "predicted_inertial_leak_N", "coupling_motion_to_force_N"),
        "wall_leak_vs_predicted_total_leak": correlation(rows, "predicted_total_leak_N", "coupling_motion_to_force_N"),
        "wall_leak_vs_coupling_gain": correlation(rows, "coupling_gain_N_per_m_s2", "coupling_motion_to_force_N"),
        "incline_leak_vs_defect": correlation(list(out["cartesian_incline"].values()), "defect_mean",
                                              "coupling_motion_to_force_N"),
    }
    out["motion"] = {"cartesian_amplitude_m": amplitude, "cartesian_frequency_Hz": frequency,
                     "wall_amplitude_m": wall_amplitude, "wall_frequency_Hz": wall_frequency}
    out["units"] = {"defect": "1 (‖(I − P) M P‖₂ / ‖M‖₂)", "angle": "rad", "force": "N", "motion": "m"}
    return out


def plot(results: dict, path: str) -> None:
    """Leakage against δ: the Cartesian arm's inclines (left) and the wall's configurations (right)."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    for name, r in results.items():
        inc = [v for v in r["cartesian_incline"].values() if "skipped" not in v]
        if inc:
            x = [v["defect_mean"] for v in inc]
            axes[0].plot(x, [v["coupling_motion_to_force_N"] for v in inc], "o-", label=f"{name}: MuJoCo")
            axes[0].plot(x, [v["predicted_inertial_leak_N"] for v in inc], "k+", ms=10, label=f"{name}: (J_cᵀ)⁺MPδu replayed")
        ran = [v for v in r["wall"].values() if "skipped" not in v]
        if ran:
            x = np.array([v["defect_mean"] for v in ran])
            sc = axes[1].scatter(x, [v["coupling_motion_to_force_N"] for v in ran], c=[v["wall_x_m"] for v in ran],
                                 cmap="viridis", label=f"{name}: MuJoCo (colour: wall x)")
            axes[1].scatter(x, [v["predicted_inertial_leak_N"] for v in ran], marker="+", c="k",
                            label=f"{name}: inertial part, replayed")
            fig.colorbar(sc, ax=axes[1], label="wall x (m)")
            rr = r["correlation"]["wall_leak_vs_defect_mean"]
            axes[1].set_title(f"planar_3r on the wall: Pearson r = {rr if rr is None else f'{rr:.2f}'}")
    axes[0].set_title("cartesian_pp on a tilted plane (δ = 0 on the floor)")
    for ax in axes:
        ax.set_xlabel("δ = ‖(I − P) M P‖ / ‖M‖ (mean over the run)")
        ax.set_ylabel("motion → force leakage (N RMS)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def parser():
    ap = script_parser(__doc__)
    add_controller_flags(ap, default="aghili", all_means="qp and every model-based law")
    add_duration_flag(ap, 3.0, "simulated seconds of each of the three paired runs per configuration",
                      note="; the coupling is measured after the 0.5 s settle")
    wall_max = 1.0 + REACH - 0.05  # the planar 3R reaches a wall at 1 < x < wall_max
    ap.add_argument("--angles", type=number_list(lambda a: 0.0 <= a < 80.0, "plane angles (0 <= angle < 80 deg)"),
                    default=DEFAULT_ANGLES,
                    metavar="DEG,...", help="the Cartesian arm's plane tilts, from the horizontal (deg, 0 <= a < 80) "
                                            f"(default: {','.join(f'{a:g}' for a in DEFAULT_ANGLES)})")
    ap.add_argument("--walls", type=number_list(lambda x: 1.0 < x < wall_max, f"wall positions x the planar 3R "
                                                f"reaches (m, 1 < x < {wall_max:g})"), default=DEFAULT_WALLS,
                    metavar="X,...", help=f"the planar 3R's wall positions (m, 1 < x < {wall_max:g}) "
                                          f"(default: {','.join(f'{x:g}' for x in DEFAULT_WALLS)})")
    ap.add_argument("--heights", type=number_list(lambda z: True, "contact heights z (m)"), default=DEFAULT_HEIGHTS,
                    metavar="Z,...", help="the contact point's heights on each wall (m; the sine moves ±0.1 m about it) "
                                          f"(default: {','.join(f'{z:g}' for z in DEFAULT_HEIGHTS)})")
    ap.add_argument("--amplitude", type=positive_float("m"), default=AMPLITUDE,
                    help="amplitude of the Cartesian arm's sine along the plane (m, > 0) (default: %(default)s)")
    ap.add_argument("--frequency", type=positive_float("Hz"), default=FREQUENCY,
                    help="frequency of the Cartesian arm's sine (Hz, > 0) (default: %(default)s)")
    ap.add_argument("--wall-amplitude", type=positive_float("m"), default=wall.AMPLITUDE,
                    help="amplitude of the planar 3R's sine along the wall (m, > 0) (default: %(default)s, the wall "
                         "scenario's)")
    ap.add_argument("--wall-frequency", type=positive_float("Hz"), default=wall.FREQUENCY,
                    help="frequency of that sine (Hz, > 0); a faster, smaller sine makes the inertial part of the "
                         "leakage dominate the gravity share's (default: %(default)s, the wall scenario's)")
    ap.add_argument("--json", metavar="PATH", type=output_file(),
                    help="write the tables and correlations to PATH as strict JSON (null where undefined) "
                         "(default: not written)")
    ap.add_argument("--plot", metavar="PATH.png", type=output_file(PLOT_SUFFIXES, "an image format"),
                    help="plot the leakage against δ for both experiments; the format follows the suffix: "
                         f"{', '.join(PLOT_SUFFIXES)} (default: not written)")
    add_solver_flag(ap)
    return ap


def main(argv=None) -> dict:
    ap = parser()

    def check(args):
        for x in args.walls:
            for z in args.heights:
                wrist = (x - TOOL_RADIUS - 1.0, abs(z) + args.wall_amplitude)  # the last link (1 m) is held horizontal
                if np.hypot(*wrist) >= REACH - 0.02:
                    ap.error(f"argument --heights: z = {z:g} m (± the {args.wall_amplitude:g} m sine) is out of the "
                             f"planar 3R's reach on the wall at x = {x:g} m; lower --heights or move --walls closer")

    args = parse(ap, argv, check)
    if args.list:
        print("\n".join(CONTROLLER_NAMES))
        return {}
    results = {}
    for i, name in enumerate(args.controller.names, 1):
        progress(f"[{i}/{len(args.controller.names)}] {name} ...")
        try:
            results[name] = run_study(name, args.duration, args.angles, args.walls, args.heights, args.solver,
                                      args.amplitude, args.frequency, args.wall_amplitude, args.wall_frequency)
        except ValueError as exc:  # a law that cannot express the task says so at construction
            progress(f"    {name}: cannot run here: {exc}")
            results[name] = {"refused": str(exc)}
    mark_undefined(results)
    for name, r in results.items():
        if "refused" in r:
            print(f"{name}: refused: {r['refused']}")
            continue
        for part in ("cartesian_incline", "wall"):
            rows = {k: v for k, v in r[part].items() if "skipped" not in v}
            cols = (("defect_closed_form",) if part == "cartesian_incline" else ()) + COLUMNS
            text = format_table(f"\n{name}: {part} (δ = ‖(I − P) M P‖ / ‖M‖; forces N, motion m)", rows, cols)
            lines = text.split("\n")
            lines[2] = lines[2].replace("controller", "config    ", 1)  # the rows are configurations
            print("\n".join(lines))
            for k, v in r[part].items():
                if "skipped" in v:
                    print(f"  {k}: skipped: {v['skipped']}")
        print(f"\ncorrelations ({name}): " + ", ".join(f"{k} = {v if v is None else f'{v:.3f}'}"
                                                    for k, v in r["correlation"].items()))
    if args.json:
        write_json(args.json, results)
        progress(f"wrote {args.json}")
    if args.plot:
        plot({k: v for k, v in results.items() if "refused" not in v}, args.plot)
        progress(f"wrote {args.plot}")
    return results


if __name__ == "__main__":
    main()
