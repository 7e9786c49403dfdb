"""Hybrid control towards a kinematic singularity: the planar 3R stretched against the wall.

Yoshikawa (docs/REFERENCES.md [28], review §2.2): "desired position and force can both be realised if the
robot is not in a kinematic singularity".  The wall of ``scenarios/wall.py`` (frictionless, facing −x) is
moved out until the tool's reference — its centre on the wall at z = 0, the last link horizontal — is
``d`` metres short of the arm's full reach (3 m): d → 0 is the arm stretched along +x, pressing along its own
axis.  Near it the task Jacobian J (rows x, z, θ_y of the tool) loses the radial direction (σ_min(J) ∝ √d),
which is the force direction, and the heights the tool can reach on the wall shrink to |z| ≤ √(4d − d²): the
tool's sine along the wall (±``--amplitude`` m at 0.5 Hz, pressing ``--force`` N) leaves the workspace when
√(4d − d²) < amplitude.  Every controller runs at every distance; the table gives the force and motion errors,
the peak torque, the ticks beyond the torque limits or without contact, the failed ticks and the QP's
``near_singularity`` ticks (``QPController.singularity_check``), against d and against the distance to the
singularity σ_min(J): at the start, and its smallest value along the reference (0 where the reference is
out of reach).  A controller *breaks down* at a distance when its force error exceeds ``FORCE_BREAK`` N RMS,
its motion error ``MOTION_BREAK`` m RMS, it loses the contact, commands torques beyond the limits, or fails
a tick.  (``aghili_force_at_rest_N``: the force the P laws without force term, ``aghili`` and ``qr_id``, expect
from the wall at rest, (J_cᵀ)⁺h: on this horizontal arm it is a pull, growing as 1/σ_min, which a wall cannot
give — those two break down at every distance, for that reason.)

    python scenarios/singularity.py --controller all --json singularity.json --plot singularity.png
    python scenarios/singularity.py --controller qp,khatib --distances 0.01,0.001 --duration 1.5
"""

from __future__ import annotations

import dataclasses

import matplotlib
import numpy as np
import pinocchio as pin

import robots
from scenarios import wall
from scenarios.cli.flags import number_list, parse, positive_float, scenario_parser, selected_controllers
from scenarios.cli.output import format_table, mark_undefined, per_controller_path, progress, run_each, write_json
from scenarios.cli.watch import hold_views, watch_factory
from wbc.controller import Status
from wbc.hybrid import CONTROLLER_NAMES, make_controller
from wbc.hybrid.scenario import RAMP, ContactScenario, Variant
from wbc.reference import sine_motion
from wbc.simulation import metrics

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (after the backend is chosen)

REACH = 3.0  # m: the planar 3R's three 1 m links
TOOL_RADIUS = 0.02  # m
FREQUENCY = 0.5  # Hz: the sine along the wall
DEFAULT_DISTANCES = (0.3, 0.1, 0.03, 0.01, 0.003, 0.001, 3e-4, 1e-4, 3e-5, 0.0)
DEFAULT_AMPLITUDE = 0.02  # m
DEFAULT_FORCE = 10.0  # N
ZERO_AT = 1e-5  # m: where the plot draws d = 0
FORCE_BREAK, MOTION_BREAK = 1.0, 0.005  # N RMS, m RMS: where a controller counts as broken down
COLUMNS = ("force_rms_N", "motion_rms_m", "peak_torque_Nm", "torque_violation", "contact_loss", "failed_ticks",
           "near_singularity_ticks", "sigma_min_run")


def wrist_ik(x_tool: float, z: float) -> np.ndarray | None:
    """The 3R configuration (rad) with the tool centre at (x_tool, z) and the last link horizontal, elbow on the
    side the wall scenario uses (q2 ≥ 0); None out of reach.  Closed form: links 1-2 place the wrist at
    (x_tool − 1, z); with the model's angles (positive turns +x towards −z) β = −q is the usual planar angle."""
    wx, wz = x_tool - 1.0, z
    r2 = wx * wx + wz * wz
    c2 = (r2 - 2.0) / 2.0
    if c2 > 1.0 + 1e-12:
        return None
    b2 = -np.arccos(min(1.0, c2))
    b1 = np.arctan2(wz, wx) - np.arctan2(np.sin(b2), 1.0 + np.cos(b2))
    q1, q2 = -b1, -b2
    return np.array([q1, q2, -(q1 + q2)])


def task_sigma_min(robot, q: np.ndarray) -> float:
    """σ_min of the tool's task Jacobian (rows x, z, θ_y; m/rad and rad/rad) at q."""
    data = robot.model.createData()
    J = pin.computeFrameJacobian(robot.model, data, q, robot.model.getFrameId(robot.tool_frame),
                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[[0, 2, 4]]
    return float(np.linalg.svd(J, compute_uv=False)[-1])


def stretched_scenario(distance: float, amplitude: float = DEFAULT_AMPLITUDE, force: float = DEFAULT_FORCE
                       ) -> ContactScenario:
    """The wall moved so that the tool's reference at z = 0 is ``distance`` m short of the full reach."""
    x_wall = REACH + TOOL_RADIUS - distance
    guess = wrist_ik(REACH - distance, 0.0)
    return dataclasses.replace(
        wall.SCENARIO, name=f"stretched_d{distance:g}",
        description=f"planar_3r on a wall {distance:g} m inside its reach",
        surface=lambda offset: robots.wall(x=x_wall + offset), contact_point=np.array([x_wall, 0.0, 0.0]),
        ik_guess=guess, motion=lambda centre, rate: sine_motion(centre, [0, 0, 1], amplitude, FREQUENCY * rate, ramp=RAMP),
        force=lambda duration: (lambda t: np.array([force])))


def geometry(distance: float, amplitude: float, robot) -> dict:
    """The distance to the singularity of one wall placement: σ_min(J) at the start and along the reference."""
    x_tool = REACH - distance
    q0 = wrist_ik(x_tool, 0.0)
    sigmas = []
    for z in np.linspace(-amplitude, amplitude, 41):
        q = wrist_ik(x_tool, float(z))
        sigmas.append(0.0 if q is None else task_sigma_min(robot, q))
    reach_z = float(np.sqrt(max(0.0, 4.0 * distance - distance ** 2)))
    _, task, q_start = stretched_scenario(distance, amplitude).build(Variant(), 1.0)
    share = float("nan")
    if distance > 0:  # at d = 0 J_c = 0: the P laws cannot even be evaluated
        _, _, lam, _ = make_controller("aghili", task).evaluate(q_start, np.zeros(3), 0.0)
        share = float(lam[0])
    return {"distance_m": distance, "wall_x_m": REACH + TOOL_RADIUS - distance, "q0_rad": q0.tolist(),
            "sigma_min_start": task_sigma_min(robot, q0), "sigma_min_reference": float(min(sigmas)),
            "reachable_height_m": reach_z, "reference_reachable": bool(reach_z >= amplitude),
            "aghili_force_at_rest_N": share}


def run_one(scenario: ContactScenario, name: str, duration: float, solver: str, watch, robot) -> tuple[dict, object]:
    """One run: the scenario's metrics, the near_singularity ticks and the smallest σ_min(J) over the run
    (every tenth tick after the settle; ``robot``: a planar 3R model for the Jacobians)."""
    m, log = scenario.simulate(name, Variant(), duration, solver, watch=watch)
    after = log.t >= scenario.settle
    m["near_singularity_ticks"] = metrics.status_ticks(log, Status.NEAR_SINGULARITY.value)
    m["sigma_min_run"] = (float(min(task_sigma_min(robot, q) for q in log.q[after][::10])) if after.any()
                          else float("nan"))
    m["statuses"] = sorted(set(str(s) for s in log.status))
    return m, log


def broken(m: dict) -> list[str]:
    """Why a run counts as broken down (empty: it does not)."""
    why = []
    if not (m.get("force_rms_N") is not None and m["force_rms_N"] <= FORCE_BREAK):
        why.append("force")
    if not (m.get("motion_rms_m") is not None and m["motion_rms_m"] <= MOTION_BREAK):
        why.append("motion")
    if (m.get("contact_loss") or 0) > 0:
        why.append("contact lost")
    if (m.get("torque_violation") or 0) > 0:
        why.append("torque limits")
    if (m.get("failed_ticks") or 0) > 0:
        why.append("failed ticks")
    return why


def plot(results: dict, geom: dict, path: str) -> None:
    """Force error, motion error and peak torque of every controller against the distance d to the full reach
    (log scale; d = 0 drawn at ``ZERO_AT``), with the distance where the reference leaves the workspace."""
    fig, axes = plt.subplots(1, 3, figsize=(17, 5))
    keys = list(geom)
    colours = plt.cm.tab20(np.linspace(0, 1, 20))
    for i, (name, per) in enumerate(results["controllers"].items()):
        ran = [k for k in keys if k in per and "refused" not in per[k]]
        if not ran:
            continue
        xs = np.array([max(geom[k]["distance_m"], ZERO_AT) for k in ran])
        for ax, col in zip(axes, ("force_rms_N", "motion_rms_m", "peak_torque_Nm")):
            ys = [per[k][col] if per[k][col] is not None else np.nan for k in ran]
            ax.plot(xs, ys, "o-" if name == "qp" else ".-", lw=2.5 if name == "qp" else 1.0,
                    color="k" if name == "qp" else colours[(2 * i) % 20], label=name)
    amplitude = results["settings"]["amplitude_m"]
    edge = 2.0 - np.sqrt(4.0 - amplitude ** 2)  # √(4d − d²) = amplitude
    limits = [FORCE_BREAK, MOTION_BREAK, 200.0]
    for ax, col, lim in zip(axes, ("force error (N RMS)", "motion error (m RMS)", "peak |τ| commanded (N m)"), limits):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.axhline(lim, color="k", ls=":", lw=0.8)
        ax.axvline(edge, color="r", ls="--", lw=0.8)
        ax.set_xlabel(f"d: reference to full reach (m; d = 0 at {ZERO_AT:g}); σ_min(J) ≈ 0.82 √d")
        ax.set_ylabel(col)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    axes[1].set_title("planar 3R stretched against the wall; red: the reference leaves the workspace; "
                      "dotted: breakdown thresholds / torque limit", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)





def parser():
    ap = scenario_parser(__doc__.splitlines()[0], 2.0, doc=__doc__, settle=wall.SCENARIO.settle, default_controller="all")
    distances = number_list(lambda d: 0.0 <= d < 1.0, "distances inside the reach (m, 0 <= d < 1)", order="descending")
    ap.add_argument("--distances", type=distances, default=DEFAULT_DISTANCES, metavar="D,...",
                    help="how far inside the arm's reach the tool's reference is, per run (m, 0 <= d < 1) "
                         f"(default: {','.join(f'{d:g}' for d in DEFAULT_DISTANCES)})")
    ap.add_argument("--amplitude", type=positive_float("m"), default=DEFAULT_AMPLITUDE,
                    help="amplitude of the tool's sine along the wall (m, > 0) (default: %(default)s)")
    ap.add_argument("--force", type=positive_float("N"), default=DEFAULT_FORCE,
                    help="the normal force to hold on the wall (N, > 0) (default: %(default)s)")
    return ap


def main(argv=None) -> dict:
    args = parse(parser(), argv)
    if args.list:
        print("\n".join(CONTROLLER_NAMES))
        return {}
    names = selected_controllers(args.controller)
    robot = robots.load("planar_3r")
    geom = {f"d={d:g}": geometry(d, args.amplitude, robot) for d in args.distances}
    results: dict = {"geometry": geom, "controllers": {n: {} for n in names},
                     "settings": {"amplitude_m": args.amplitude, "frequency_Hz": FREQUENCY, "force_N": args.force,
                                  "duration_s": args.duration, "force_break_N": FORCE_BREAK,
                                  "motion_break_m": MOTION_BREAK}}
    watchers: list = []
    several = len(names) * len(args.distances) > 1
    for d in args.distances:
        key = f"d={d:g}"
        scenario = stretched_scenario(d, args.amplitude, args.force)
        progress(f"distance {d:g} m (σ_min(J) = {geom[key]['sigma_min_start']:.3g} at the start, "
                 f"{geom[key]['sigma_min_reference']:.3g} along the reference):")

        def one(name, scenario=scenario, d=d):
            label = f"{name}_d{d:g}"
            watch = watch_factory(args.view, args.record, label, True, watchers, host=args.view_host)
            return run_one(scenario, name, args.duration, args.solver, watch, robot)

        per, logs = run_each(names, one)
        for name in names:
            results["controllers"][name][key] = per[name]
        if args.log:
            for name, log in logs.items():
                path = per_controller_path(args.log, f"{name}_d{d:g}", several)
                log.save(path)
                progress(f"wrote {path}")
    summary = {}
    for name in names:
        per = results["controllers"][name]
        first = next((k for k in geom if k in per and "refused" not in per[k] and broken(per[k])), None)
        summary[name] = ({"breaks_down_at": first, "distance_m": geom[first]["distance_m"],
                          "sigma_min_reference": geom[first]["sigma_min_reference"], "why": broken(per[first])}
                         if first else {"breaks_down_at": None})
    results["breakdown"] = summary
    mark_undefined(results)
    print(format_table("\ndistance to the singularity (σ_min of the task Jacobian, rows x, z, θ_y)",
                       {k: {c: v for c, v in g.items() if not isinstance(v, list)} for k, g in geom.items()},
                       ("wall_x_m", "sigma_min_start", "sigma_min_reference", "reachable_height_m",
                        "reference_reachable", "aghili_force_at_rest_N")).replace("controller", "distance  ", 1))
    for key in geom:
        rows = {n: results["controllers"][n][key] for n in names}
        print(format_table(f"\n{key} m (σ_min along the reference {geom[key]['sigma_min_reference']:.3g})",
                           {n: r for n, r in rows.items() if "refused" not in r}, COLUMNS))
        for n, r in rows.items():
            if "refused" in r:
                print(f"{n}: refused: {r['refused']}")
    print("\nwhere each controller breaks down (force > "
          f"{FORCE_BREAK:g} N RMS, motion > {MOTION_BREAK:g} m RMS, contact lost, torques beyond the limits or a "
          "failed tick), from far to near:")
    for name, s in summary.items():
        if s["breaks_down_at"] is None:
            print(f"    {name:24s} does not break down over these distances")
        else:
            print(f"    {name:24s} at {s['breaks_down_at']} m (σ_min along the reference {s['sigma_min_reference']:.3g}): "
                  f"{', '.join(s['why'])}")
    if args.json:
        write_json(args.json, results)
        progress(f"wrote {args.json}")
    if args.plot:
        plot(results, geom, args.plot)
        progress(f"wrote {args.plot}")
    hold_views(watchers)
    return results


if __name__ == "__main__":
    main()
