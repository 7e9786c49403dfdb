"""An unknown constraint surface: the real surface tilted by up to 20° from the believed one, every controller
with and without the online estimate of its normal (docs/REFERENCES.md [30], [63]; review §2.2, §4.1).

Hybrid control is written for a known constraint: S = n nᵀ, J_c = nᵀ J_lin and the tangent axes of the motion
all come from the surface normal n.  Here the real surface is turned by ``--tilts`` degrees about the tool's
start centre (the tool touches it at the start; planar robots: about the normal of their plane, 3-D robots:
about the surface's tangent at ``--azimuth`` from its first tangent), while the controllers believe it is not.
Each controller runs twice per tilt:

  belief    the controller uses the believed normal;
  estimate  it estimates the normal online from the measured force and the contact point's velocity (Yoshikawa &
            Sudou's idea [30]: the force minus friction is along the normal, the sliding velocity orthogonal to
            it; the estimator, a recursive total least squares with forgetting and a confidence, is
            ``wbc.hybrid.surface_estimate``'s) and feeds it to the contact's basis, the QP's motion axes, the laws'
            S and J_c, every tick.

The errors are measured against the *real* surface (MuJoCo's data after the 0.5 s settle): ``force_rms_N``, the
contact force along the real normal minus its reference; ``motion_rms_m``, the tool centre's distance to its
reference along the real surface (the normal part of the reference cannot be met: the real surface is not where
the reference runs); ``contact_loss``, ``failed_ticks``; with the estimate, ``estimate_error_deg`` (the angle
between the estimated and the real normal at the end), ``converged_s`` (the time after which it stays within
``CONVERGED_DEG``) and the mean confidence.  The force sensor is in the loop (the estimate needs it), with the
scenario's PI force loop unless ``--feed-forward``.

    python scenarios/unknown_surface.py --controller all --json out/unknown_surface.json
    python scenarios/unknown_surface.py --scenario wipe --controller qp,khatib,aghili_force --tilts 0,10,20
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from typing import Callable, Mapping

import matplotlib
import numpy as np

import scenarios
from scenarios.cli.flags import (finite_float, number_list, parse, positive_int, scenario_list, scenario_parser,
                                 selected_controllers)
from scenarios.cli.output import format_table, mark_undefined, per_controller_path, progress, quiet_empty_means, write_json
from scenarios.cli.runs import StudyPlan, execute, refusals
from scenarios.cli.watch import hold_views, watch_factory
from wbc.campaign import Job, default_workers
from wbc.hybrid import CONTROLLER_NAMES, TOOL_CONTACT
from wbc.hybrid.scenario import Variant
from wbc.hybrid.surface_estimate import angle_between
from wbc.simulation import metrics
from wbc.simulation.log import RunLog

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (after the backend is chosen)

DEFAULT_TILTS_DEG = (0.0, 5.0, 10.0, 15.0, 20.0)
CONVERGED_DEG = 1.0
MODES = ("belief", "estimate")
COLUMNS = ("force_rms_N", "motion_rms_m", "contact_loss", "failed_ticks", "estimate_error_deg", "converged_s",
           "mean_confidence")


def true_frame_metrics(log: RunLog, normal: np.ndarray, settle: float) -> dict:
    """Force and motion errors against the real surface of outward normal ``normal`` (WORLD), after ``settle`` s."""
    after = log.t >= settle
    if not after.any():
        return {"force_rms_N": float("nan"), "motion_rms_m": float("nan"), "contact_loss": float("nan")}
    f_n = log.measured[TOOL_CONTACT] @ normal
    err = log.tool - log.references["position"]
    tangential = err - np.outer(err @ normal, normal)
    return {"force_rms_N": metrics.rms(f_n[after] - log.references["force"][after, 0]),
            "motion_rms_m": float(np.sqrt(np.mean(np.sum(tangential[after] ** 2, axis=1)))),
            "contact_loss": metrics.contact_loss(log, TOOL_CONTACT, after)}


def convergence(history, normal: np.ndarray, threshold_deg: float = CONVERGED_DEG) -> dict:
    """From ``SurfaceEstimation.history`` ((t, n used, raw estimate, confidence) per tick): the angle (deg)
    between the normal used and the real one at the end, the time after which it stays below ``threshold_deg``
    (nan if it ends above), the mean confidence."""
    if not history:
        return {"estimate_error_deg": float("nan"), "converged_s": float("nan"), "mean_confidence": float("nan")}
    t = np.array([h[0] for h in history])
    angle = np.degrees([angle_between(h[1], normal) for h in history])
    above = np.flatnonzero(angle >= threshold_deg)
    converged = float(t[0]) if above.size == 0 else (float(t[above[-1] + 1]) if above[-1] + 1 < t.size else float("nan"))
    return {"estimate_error_deg": float(angle[-1]), "converged_s": converged,
            "mean_confidence": float(np.mean([h[3] for h in history]))}


@dataclass(frozen=True)
class SurfaceRun:
    """One run (a ``wbc.campaign.Job``: params tilt_deg, estimate): metrics against the real surface."""

    scenario: str
    duration: float
    solver: str = "proxsuite"
    feedback: bool = True
    azimuth_deg: float = 0.0
    log_path: str | None = None
    watch: Callable | None = None  # label -> a watch factory (--view / --record; this process only)

    def variant(self, tilt_deg: float, estimate: bool) -> Variant:
        return Variant(surface_tilt_rad=math.radians(tilt_deg), surface_tilt_azimuth_rad=math.radians(self.azimuth_deg),
                       surface_tilt_about_tool=True, normal_estimate=estimate, force_feedback=self.feedback)

    def __call__(self, job: Job) -> dict:
        scenario = scenarios.load(self.scenario)
        watch = None if self.watch is None else self.watch(f"{job.controller}_{job.variant}")
        captured = {}

        def capture(robot, controller, q0):
            captured["controller"], captured["robot"] = controller, robot
            return None if watch is None else watch(robot, controller, q0)

        with quiet_empty_means():
            m, log = scenario.simulate(job.controller, self.variant(job.params["tilt_deg"], job.params["estimate"]),
                                       self.duration, self.solver, watch=capture)
        normal = np.asarray(captured["robot"].surfaces[0].normal)
        out = true_frame_metrics(log, normal, scenario.settle)
        out.update(failed_ticks=m["failed_ticks"], peak_force_N=m["peak_force_N"], effort_Nm2s=m["effort_Nm2s"])
        if job.params["estimate"]:
            out.update(convergence(captured["controller"].history, normal))
        if self.log_path:
            log.save(per_controller_path(self.log_path, f"{job.controller}_{job.variant}", True))
        return out


def parser() -> argparse.ArgumentParser:
    ap = scenario_parser(__doc__.splitlines()[0], 2.0, doc=__doc__, settle=0.5, default_controller="all")
    ap.add_argument("--scenario", type=scenario_list(scenarios.names()), default=["wall"], metavar="NAME",
                    help=f"the contact scenario, one of {', '.join(scenarios.names())} (default: wall)")
    ap.add_argument("--tilts", type=number_list(lambda a: abs(a) <= 45.0, "tilts (deg, |a| <= 45)"),
                    default=DEFAULT_TILTS_DEG, metavar="DEG,...",
                    help="tilts of the real surface (deg, |a| <= 45) (default: "
                         f"{','.join(f'{v:g}' for v in DEFAULT_TILTS_DEG)})")
    ap.add_argument("--azimuth", type=finite_float("deg"), default=0.0,
                    help="3-D robots: the tilt axis, from the surface's first tangent towards its second (deg) "
                         "(default: %(default)s)")
    ap.add_argument("--feed-forward", action="store_true",
                    help="no PI loop on the measured force (the estimate still reads the sensor) (default: PI loop)")
    ap.add_argument("--workers", type=positive_int, default=None, metavar="N",
                    help=f"processes (1: this process; --view and --record imply 1) (default: every core, here "
                         f"{default_workers()})")
    return ap





def plot(results: dict, path: str) -> None:
    """Force and motion error against the tilt, belief (dashed) and estimate (solid), per controller."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    tilts = results["settings"]["tilts_deg"]
    colours = plt.cm.tab20(np.linspace(0, 1, 20))
    for i, (name, per) in enumerate(results["controllers"].items()):
        if "refused" in per:
            continue
        for mode, style in (("belief", "--"), ("estimate", "-")):
            for ax, col, scale in ((axes[0], "force_rms_N", 1.0), (axes[1], "motion_rms_m", 1e3)):
                ys = [per[f"{t:g}"][mode][col] for t in tilts]
                ax.plot(tilts, [np.nan if y is None else scale * y for y in ys], style, marker=".",
                        color="k" if name == "qp" else colours[(2 * i) % 20], label=f"{name} ({mode})")
    for ax, label in zip(axes, ("force error along the real normal (N RMS)", "motion error along the real surface (mm RMS)")):
        ax.set_xlabel("tilt of the real surface (deg)")
        ax.set_ylabel(label)
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=6, ncol=2)
    fig.suptitle(f"{results['settings']['scenario']}: believed normal (dashed) vs online estimate (solid)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plan(names, scenario_name: str, duration: float, tilts, solver: str = "proxsuite", feedback: bool = True,
         azimuth_deg: float = 0.0, log_path: str | None = None, watch: Callable | None = None) -> StudyPlan:
    """The runs (every controller at every tilt, with and without the estimate) and how to assemble them (what
    --json writes); ``watch(label)`` -> a ``watch`` factory for the live view / replay of a run (serial only)."""
    scenario = scenarios.load(scenario_name)
    _, task, _ = scenario.build(Variant(), duration)
    refused = refusals(names, task, solver)
    points = [(t, mode) for t in tilts for mode in MODES]
    jobs = [Job(scenario_name, name, f"tilt{t:g}_{mode}", i, 0, {"tilt_deg": t, "estimate": mode == "estimate"})
            for i, (t, mode) in enumerate(points) for name in names if name not in refused]
    sample = {p: i for i, p in enumerate(points)}

    def assemble(outcomes: Mapping) -> dict:
        results: dict = {"settings": {"scenario": scenario_name, "duration_s": duration, "tilts_deg": list(tilts),
                                      "azimuth_deg": azimuth_deg, "force_feedback": feedback, "solver": solver,
                                      "converged_deg": CONVERGED_DEG, "settle_s": scenario.settle},
                         "controllers": {}}
        for name in names:
            if name in refused:
                results["controllers"][name] = {"refused": refused[name]}
                continue
            results["controllers"][name] = {
                f"{t:g}": {mode: outcomes[(scenario_name, name, f"tilt{t:g}_{mode}", sample[(t, mode)])]
                           for mode in MODES} for t in tilts}
        return mark_undefined(results)

    runner = SurfaceRun(scenario_name, duration, solver, feedback, azimuth_deg, log_path, watch)
    return StudyPlan("unknown surface", jobs, runner, assemble)


def run_study(names, scenario_name: str, duration: float, tilts, solver: str = "proxsuite", feedback: bool = True,
              azimuth_deg: float = 0.0, workers: int | None = None, json_path: str | None = None,
              plot_path: str | None = None, log_path: str | None = None, view: bool = False, record: str | None = None,
              view_host: str | None = None, quiet: bool = False) -> dict:
    """Every controller at every tilt, with and without the estimate; returns what --json writes."""
    watchers: list = []
    watch = None
    if view or record:
        def watch(label):
            return watch_factory(view, record, label, True, watchers, host=view_host)
    study = plan(names, scenario_name, duration, tilts, solver, feedback, azimuth_deg, log_path, watch)
    (results,) = execute([study], workers, serial=watch is not None, quiet=quiet)
    if not quiet:
        for t in tilts:
            rows = {f"{n} ({mode})": per[f"{t:g}"][mode] for n, per in results["controllers"].items()
                    if "refused" not in per for mode in MODES}
            print(format_table(f"\n{scenario_name}, real surface tilted by {t:g} deg (errors against the real surface; "
                               f"{'PI force loop' if feedback else 'feed-forward force'})", rows, COLUMNS))
        for n, per in results["controllers"].items():
            if "refused" in per:
                print(f"{n}: refused: {per['refused']}")
    if json_path:
        write_json(json_path, results)
        progress(f"wrote {json_path}")
    if plot_path:
        plot(results, plot_path)
        progress(f"wrote {plot_path}")
    hold_views(watchers)
    return results


def main(argv=None) -> dict:
    ap = parser()

    def check(args):
        if len(args.scenario) != 1:
            ap.error("argument --scenario: give one scenario")

    args = parse(ap, argv, check)
    if args.list:
        print("\n".join(CONTROLLER_NAMES))
        return {}
    return run_study(selected_controllers(args.controller), args.scenario[0], args.duration, args.tilts, args.solver,
                     not args.feed_forward, args.azimuth, args.workers, args.json, args.plot, args.log, args.view,
                     args.record, args.view_host)


if __name__ == "__main__":
    main()
