"""Sampling, delay and surface stiffness: where each controller stays stable (docs/REFERENCES.md [27]).

Yabuta 1992 ([27], review §2.1) studies hybrid control's nonlinear closed loop "in the presence of friction,
phase lag and discrete control" and finds that the inverse Jacobian of Raibert–Craig [19] adversely affects
stability; the paper's equations were not available, so this script measures the claim instead.  Every
controller runs a contact scenario (default: the wall of ``scenarios/wall.py``, with the PI loop on the
measured force, the scenario's gains K_p = 0.5, K_i = 20 /s) against

  - the control period T (``--periods``, ms: 1 kHz down to 100 Hz; the controllers get T as their dt, MuJoCo
    holds each torque for T),
  - a force-measurement delay δ (``--delays``, ms): the controller gets the reading of k = ceil(δ / T) ticks
    ago (``wbc.hybrid.measurement_delay``; the effective delay k T is reported),
  - the surface stiffness: MuJoCo's solref time constant τ of the surface (``--timeconsts``, ms, damping ratio
    1; the scenes use 2 ms; MuJoCo's contact stiffness scales as 1/τ², so 1 ms is 4 x stiffer, 20 ms 100 x
    softer),

as two maps per controller: T x δ (the scenes' stiffness) and T x τ (no delay).  ``--force-gains KP:KI,...``
draws the maps again at other PI gains (e.g. 0.5:200, a ten times faster integral).  ``--mu`` gives the
real surface a friction the controllers do not know (the wall's believed μ is 0).

**Stable**, from the log, after the scenario's settle (0.5 s), when all of these hold:
  1. no fallback: no tick on the safe torque, and every logged q, v, τ finite;
  2. contact kept: no contact force on at most 1 % of the ticks (``LOST_CONTACT_ABOVE``);
  3. no oscillation: the *ripple* of the normal-force error e_f = f_n − f_ref (MuJoCo's contact force along the
     normal minus the reference) — the RMS of e_f minus its centred 100 ms moving average — is at most 20 % of
     the largest force reference (``RIPPLE_SHARE``; 3 N on the wall).  A steady error (a law without force
     term) is not an instability; a force loop that rings is (stable runs here: ≤ 1.4 N; unstable: ≥ 7 N);
  4. bounded errors: the tool's tangential motion error stays below 5 cm (``MOTION_BOUND_M``) and |e_f| below
     5 times the largest reference (``FORCE_BOUND_SHARE``);
  5. no divergence: the RMS of the motion error over the last quarter of the time after the settle is at most
     twice that over the first quarter plus 1 mm (``GROWTH``; the motion references are smooth, while the force
     references step, so a growing force error is judged by 3 and 4).
The table marks an unstable cell by the criteria it fails: f (fallback), c (contact), o (oscillation), b
(bound), d (divergence).  The **stability boundary** of a controller along an axis is read with the other axes
at the nominal point (T = 1 ms, δ = 0, τ = 2 ms): the largest period (delay) up to which every value is stable,
and the stiffnesses at which it is unstable.

    python scenarios/sampling.py --controller all --json out/sampling.json --plot out/sampling.png
    python scenarios/sampling.py --controller qp,khatib --periods 1,10 --delays 0,10 --timeconsts 2,20 --duration 1
    python scenarios/sampling.py --controller all --force-gains 0.5:20,0.5:200 --json out/sampling_gains.json

The campaign runner sweeps the same axes as variant families (``sampling_grid``, ``delay_grid``,
``stiffness_grid``; its "lost contact or diverged" share is its own, coarser criterion):

    python scenarios/campaign.py --scenario wall --variant sampling_grid+delay_grid \\
        --variant sampling_grid+stiffness_grid+feedback --samples 1 --out out/sampling_campaign
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from typing import Callable, Mapping

import matplotlib
import numpy as np

import scenarios
from robots.robot import SURFACE_SOLREF
from scenarios.cli.flags import (nonnegative_float, number_list, parse, positive_int, scenario_list, scenario_parser,
                                 selected_controllers)
from scenarios.cli.output import format_table, mark_undefined, per_controller_path, progress, quiet_empty_means, write_json
from scenarios.cli.runs import StudyPlan, execute, refusals
from scenarios.cli.watch import hold_views, watch_factory
from wbc.campaign import Job, default_workers
from wbc.hybrid import CONTROLLER_NAMES, TOOL_CONTACT
from wbc.hybrid.measurement_delay import delay_ticks
from wbc.hybrid.scenario import FORCE_KI, FORCE_KP, ContactScenario, Variant
from wbc.simulation import metrics
from wbc.simulation.log import RunLog

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (after the backend is chosen)

DEFAULT_PERIODS_MS = (1.0, 2.0, 5.0, 10.0)
DEFAULT_DELAYS_MS = (0.0, 1.0, 2.0, 5.0, 10.0)
DEFAULT_TIMECONSTS_MS = (1.0, 2.0, 5.0, 10.0, 20.0)
NOMINAL_TIMECONST_MS = 1e3 * SURFACE_SOLREF[0]  # the scenes' surface
LOST_CONTACT_ABOVE = 0.01  # share of ticks after the settle
RIPPLE_WINDOW_S = 0.1
RIPPLE_SHARE = 0.2  # of the largest force reference
MOTION_BOUND_M = 0.05
FORCE_BOUND_SHARE = 5.0  # times the largest force reference
GROWTH = (2.0, 1e-3)  # factor, motion floor (m)
MAPS = ("period_delay", "period_stiffness")
CODES = {"fallback": "f", "contact": "c", "oscillation": "o", "bound": "b", "divergence": "d"}


# -- the criterion ---------------------------------------------------------------------------------------
def ripple(t: np.ndarray, x: np.ndarray, window: float = RIPPLE_WINDOW_S) -> float:
    """RMS of ``x`` minus its centred moving average over ``window`` seconds (edges padded with the end values);
    nan for an empty signal."""
    if x.size == 0:
        return float("nan")
    dt = float(np.median(np.diff(t))) if t.size > 1 else window
    w = max(1, int(round(window / dt)))
    padded = np.pad(x, (w // 2, w - 1 - w // 2), mode="edge")
    average = np.convolve(padded, np.ones(w) / w, mode="valid")
    return float(np.sqrt(np.mean((x - average) ** 2)))


def _quarters(x: np.ndarray) -> tuple[float, float]:
    """RMS of the first and of the last quarter of ``x`` (the whole of it if shorter than 4 samples)."""
    q = max(1, x.size // 4)
    return float(np.sqrt(np.mean(x[:q] ** 2))), float(np.sqrt(np.mean(x[-q:] ** 2)))


def stability(log: RunLog, scenario: ContactScenario, normal: np.ndarray) -> dict:
    """The criterion of the module docstring on one run: ``stable`` (bool), ``why`` (the failed criteria) and the
    numbers it rests on (N, m, shares of ticks).  ``normal``: the surface's outward normal (WORLD)."""
    after = log.t >= scenario.settle
    if not after.any():
        return {"stable": None, "why": ["no tick after the settle"]}
    f_ref = log.references["force"][:, 0]
    e_f = (log.measured[TOOL_CONTACT] @ normal - f_ref)[after]
    err = log.tool - log.references["position"]
    e_m = np.linalg.norm(err - np.outer(err @ normal, normal), axis=1)[after]
    largest = float(np.max(np.abs(f_ref[after]))) or 1.0
    finite = bool(np.all(np.isfinite(log.q)) and np.all(np.isfinite(log.v)) and np.all(np.isfinite(log.tau)))
    out = {"failed_ticks": metrics.failure_ticks(log), "contact_loss": metrics.contact_loss(log, TOOL_CONTACT, after),
           "force_ripple_N": ripple(log.t[after], e_f), "peak_force_error_N": float(np.max(np.abs(e_f))),
           "peak_motion_error_m": float(np.max(e_m)), "force_rms_N": float(np.sqrt(np.mean(e_f ** 2))),
           "motion_rms_m": float(np.sqrt(np.mean(e_m ** 2)))}
    (f0, f1), (m0, m1) = _quarters(e_f), _quarters(e_m)
    out.update(force_rms_first_quarter_N=f0, force_rms_last_quarter_N=f1, motion_rms_first_quarter_m=m0,
               motion_rms_last_quarter_m=m1)
    factor, motion_floor = GROWTH
    why = []
    if out["failed_ticks"] or not finite:
        why.append("fallback")
    if out["contact_loss"] > LOST_CONTACT_ABOVE:
        why.append("contact")
    if not out["force_ripple_N"] <= RIPPLE_SHARE * largest:
        why.append("oscillation")
    if not (out["peak_motion_error_m"] <= MOTION_BOUND_M and out["peak_force_error_N"] <= FORCE_BOUND_SHARE * largest):
        why.append("bound")
    if not m1 <= factor * m0 + motion_floor:
        why.append("divergence")
    out["stable"], out["why"] = not why, why
    return out


# -- the cells of the maps -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Cell:
    """One point of a map: period T, delay δ, time constant τ (s) and PI gains; ``variant`` is its run."""

    period: float
    delay: float
    timeconst: float
    force_kp: float
    force_ki: float

    def variant(self, mu: float | None = None) -> Variant:
        solref = None if abs(self.timeconst - SURFACE_SOLREF[0]) < 1e-12 else (self.timeconst, 1.0)
        return Variant(force_feedback=True, control_dt_s=self.period, force_delay_s=self.delay, surface_solref=solref,
                       gains={"force_kp": self.force_kp, "force_ki": self.force_ki}, surface_mu=mu)

    def describe(self) -> dict:
        return {"period_ms": 1e3 * self.period, "delay_ms": 1e3 * self.delay,
                "delay_ticks": delay_ticks(self.delay, self.period),
                "effective_delay_ms": 1e3 * delay_ticks(self.delay, self.period) * self.period,
                "timeconst_ms": 1e3 * self.timeconst, "force_kp": self.force_kp, "force_ki": self.force_ki}


def map_cells(name: str, periods, delays, timeconsts, gains: tuple[float, float]) -> list[Cell]:
    """The cells of map ``name`` (s): period x delay at the scenes' stiffness, or period x stiffness without delay."""
    kp, ki = gains
    if name == "period_delay":
        return [Cell(T, d, SURFACE_SOLREF[0], kp, ki) for T in periods for d in delays]
    return [Cell(T, 0.0, tc, kp, ki) for T in periods for tc in timeconsts]


@dataclass(frozen=True)
class SamplingRun:
    """Runs one cell for one controller (a ``wbc.campaign.Job`` whose params are the cell's fields): the
    scenario's metrics and the stability criterion.  Picklable for the process pool."""

    scenario: str
    duration: float
    solver: str = "proxsuite"
    mu: float | None = None
    log_path: str | None = None
    watch: Callable | None = None  # label -> a watch factory (--view / --record; this process only)

    def __call__(self, job: Job) -> dict:
        cell = Cell(**job.params)
        watch = None if self.watch is None else self.watch(f"{job.controller}_{job.sample}")
        scenario = scenarios.load(self.scenario)
        with quiet_empty_means():
            m, log = scenario.simulate(job.controller, cell.variant(self.mu), self.duration, self.solver, watch=watch)
            verdict = stability(log, scenario, np.asarray(scenario.surface(0.0).normal))
        if self.log_path:
            path = per_controller_path(self.log_path, f"{job.controller}_{job.variant}_{job.sample}", True)
            log.save(path)
        keep = ("force_rms_N", "motion_rms_m", "peak_torque_Nm", "torque_violation", "contact_loss", "failed_ticks")
        return {"metrics": {k: m[k] for k in keep}} | {"stability": verdict}


# -- the boundaries ----------------------------------------------------------------------------------------------
def boundary(cells: list[dict]) -> dict:
    """Per axis, with the others at the nominal point (T = 1 ms or the smallest period, δ = 0, τ = 2 ms): the
    largest period / delay up to which every value is stable (None: unstable at the first), the first unstable
    one (None: none), and the unstable time constants; ``stable_at_nominal``."""
    def value(c, key):
        return c["cell"][key]

    periods = sorted({value(c, "period_ms") for c in cells})
    nominal_T = periods[0]
    out = {}
    axes = (("period_ms", lambda c: value(c, "delay_ms") == 0 and abs(value(c, "timeconst_ms") - NOMINAL_TIMECONST_MS) < 1e-9),
            ("delay_ms", lambda c: value(c, "period_ms") == nominal_T and abs(value(c, "timeconst_ms") - NOMINAL_TIMECONST_MS) < 1e-9),
            ("timeconst_ms", lambda c: value(c, "period_ms") == nominal_T and value(c, "delay_ms") == 0))
    for key, on_axis in axes:
        line = sorted({value(c, key): c["stability"]["stable"] for c in cells if on_axis(c)}.items())
        if key == "timeconst_ms":
            out["unstable_timeconsts_ms"] = [v for v, ok in line if ok is False]
            continue
        last, first_bad = None, None
        for v, ok in line:
            if ok:
                last = v
                continue
            first_bad = v
            break
        out[f"stable_up_to_{key}"], out[f"first_unstable_{key}"] = last, first_bad
    nominal = [c for c in cells if value(c, "period_ms") == nominal_T and value(c, "delay_ms") == 0
               and abs(value(c, "timeconst_ms") - NOMINAL_TIMECONST_MS) < 1e-9]
    out["stable_at_nominal"] = nominal[0]["stability"]["stable"] if nominal else None
    out["unstable_cells"] = sum(c["stability"]["stable"] is False for c in cells)
    out["cells"] = len(cells)
    return out


# -- text and plot ------------------------------------------------------------------------------------------------
def cell_text(stab: dict) -> str:
    if stab["stable"] is None:
        return "n/a"
    return "S" if stab["stable"] else "U:" + "".join(CODES[w] for w in stab["why"])


def print_maps(results: dict) -> None:
    for gain, per_map in results["maps"].items():
        for name, per_controller in per_map.items():
            col = "delay_ms" if name == "period_delay" else "timeconst_ms"
            label = "δ (ms)" if name == "period_delay" else "τ (ms)"
            for controller, cells in per_controller.items():
                if isinstance(cells, dict):  # refused
                    continue
                values = sorted({c["cell"][col] for c in cells})
                rows = {}
                for T in sorted({c["cell"]["period_ms"] for c in cells}):
                    rows[f"{controller} T={T:g}"] = {f"{label}={v:g}": cell_text(c["stability"]) for c in cells
                                                     for v in [c["cell"][col]] if c["cell"]["period_ms"] == T}
                print(format_table(f"\n{name}, force gains {gain}: {controller}", rows,
                                   [f"{label}={v:g}" for v in values]).replace("controller", "cell      ", 1))


def _shown(key: str, value):
    """A boundary entry as the table shows it: lists as text, a missing first unstable value as "none", a missing
    last stable one as "-" (unstable at the axis' first value)."""
    if isinstance(value, list):
        return ", ".join(f"{v:g}" for v in value) or "none"
    if value is None and key.startswith("first_unstable"):
        return "none"
    if value is None and key.startswith("stable_up_to"):
        return "-"
    return value


def plot(results: dict, path: str) -> None:
    """One panel per (gain, map): controllers x cells, green stable, red unstable, grey refused/undefined."""
    panels = [(g, m, pc) for g, per_map in results["maps"].items() for m, pc in per_map.items()]
    fig, axes = plt.subplots(1, len(panels), figsize=(7 * len(panels), 0.45 * len(results["controllers"]) + 2.5),
                             squeeze=False)
    for ax, (gain, name, per_controller) in zip(axes[0], panels):
        names = list(per_controller)
        col = "delay_ms" if name == "period_delay" else "timeconst_ms"
        cols = None
        grid = []
        for controller in names:
            cells = per_controller[controller]
            if isinstance(cells, dict):
                grid.append(None)
                continue
            ordered = sorted(cells, key=lambda c: (c["cell"]["period_ms"], c["cell"][col]))
            cols = [f"{c['cell']['period_ms']:g}|{c['cell'][col]:g}" for c in ordered]
            grid.append([np.nan if c["stability"]["stable"] is None else float(c["stability"]["stable"])
                         for c in ordered])
        width = len(cols or [0])
        data = np.array([row if row is not None else [np.nan] * width for row in grid])
        ax.imshow(data, cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
        ax.set_yticks(range(len(names)), names, fontsize=8)
        ax.set_xticks(range(width), cols or [], rotation=90, fontsize=7)
        ax.set_xlabel("T (ms) | " + ("δ (ms)" if name == "period_delay" else "τ (ms)"))
        ax.set_title(f"{name}, force K_p:K_i = {gain} (green stable)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# -- the command line ---------------------------------------------------------------------------------------------
def ms_list(minimum: float, what: str):
    """``type=`` for a comma-separated list of milliseconds >= ``minimum`` (sorted, duplicates dropped)."""
    return number_list(lambda v: v >= minimum, f"{what} (ms, >= {minimum:g})", order="ascending")



def gain_list(text: str) -> tuple[tuple[float, float], ...]:
    """``type=`` for ``--force-gains``: comma-separated KP:KI pairs (>= 0)."""
    pairs = []
    for item in (s.strip() for s in text.split(",")):
        try:
            kp, ki = (float(x) for x in item.split(":"))
        except ValueError:
            kp = ki = float("nan")
        if not (math.isfinite(kp) and math.isfinite(ki) and kp >= 0 and ki >= 0):
            raise argparse.ArgumentTypeError(f"invalid value {item!r} in {text!r}: need comma-separated KP:KI pairs of "
                                             "PI force gains (>= 0; dimensionless, 1/s)")
        pairs.append((kp, ki))
    return tuple(dict.fromkeys(pairs))


def parser() -> argparse.ArgumentParser:
    ap = scenario_parser(__doc__.splitlines()[0], 2.0, doc=__doc__, settle=0.5, default_controller="all")
    ap.add_argument("--scenario", type=scenario_list(scenarios.names()), default=["wall"], metavar="NAME",
                    help=f"the contact scenario, one of {', '.join(scenarios.names())} (default: wall)")
    ap.add_argument("--periods", type=ms_list(0.2, "control periods"), default=DEFAULT_PERIODS_MS, metavar="MS,...",
                    help=f"control periods (ms, >= 0.2) (default: {','.join(f'{v:g}' for v in DEFAULT_PERIODS_MS)})")
    ap.add_argument("--delays", type=ms_list(0.0, "force-measurement delays"), default=DEFAULT_DELAYS_MS,
                    metavar="MS,...", help="force-measurement delays (ms, >= 0) (default: "
                                           f"{','.join(f'{v:g}' for v in DEFAULT_DELAYS_MS)})")
    ap.add_argument("--timeconsts", type=ms_list(0.5, "solref time constants"), default=DEFAULT_TIMECONSTS_MS,
                    metavar="MS,...", help="the surface's solref time constants (ms, >= 0.5; scenes 2 ms) (default: "
                                           f"{','.join(f'{v:g}' for v in DEFAULT_TIMECONSTS_MS)})")
    ap.add_argument("--force-gains", type=gain_list, default=((FORCE_KP, FORCE_KI),), metavar="KP:KI,...",
                    help=f"PI gains of the force loop, one set of maps per pair (default: {FORCE_KP:g}:{FORCE_KI:g}, the "
                         "scenarios' force feedback)")
    ap.add_argument("--maps", default=",".join(MAPS), metavar="NAMES",
                    help=f"which maps: a comma-separated subset of {', '.join(MAPS)} (default: both)")
    ap.add_argument("--mu", type=nonnegative_float("-"), default=None,
                    help="the real surface's friction coefficient, unknown to the controllers (default: the scenario's)")
    ap.add_argument("--workers", type=positive_int, default=None, metavar="N",
                    help=f"processes (1: this process; --view and --record imply 1) (default: every core, here "
                         f"{default_workers()})")
    return ap


def main(argv=None) -> dict:
    ap = parser()

    def check(args):
        maps = tuple(m.strip() for m in args.maps.split(",") if m.strip())
        if not maps or any(m not in MAPS for m in maps):
            ap.error(f"argument --maps: invalid value {args.maps!r}: choose a comma-separated subset of {', '.join(MAPS)}")
        args.maps = maps
        if len(args.scenario) != 1:
            ap.error("argument --scenario: give one scenario")

    args = parse(ap, argv, check)
    if args.list:
        print("\n".join(CONTROLLER_NAMES))
        return {}
    return run_study(selected_controllers(args.controller), args.scenario[0], args.duration, args.periods, args.delays,
                     args.timeconsts, args.force_gains, args.maps, solver=args.solver, mu=args.mu,
                     workers=args.workers, json_path=args.json, plot_path=args.plot, log_path=args.log,
                     view=args.view, record=args.record, view_host=args.view_host)


def plan(names, scenario_name: str, duration: float, periods_ms, delays_ms, timeconsts_ms, gains, maps=MAPS,
         solver: str = "proxsuite", mu: float | None = None, log_path: str | None = None,
         watch: Callable | None = None) -> StudyPlan:
    """The runs of the maps (one job per controller and unique cell) and how to assemble their results (what
    --json writes); ``watch(label)`` -> a ``watch`` factory for the live view / replay of a run (serial only)."""
    scenario = scenarios.load(scenario_name)
    _, task, _ = scenario.build(Variant(), duration)
    refused = refusals(names, task, solver)
    periods, delays, timeconsts = (tuple(1e-3 * v for v in xs) for xs in (periods_ms, delays_ms, timeconsts_ms))
    labels = {g: f"{g[0]:g}:{g[1]:g}" for g in gains}
    layout = {labels[g]: {m: map_cells(m, periods, delays, timeconsts, g) for m in maps} for g in gains}
    unique = list(dict.fromkeys(c for per in layout.values() for cells in per.values() for c in cells))
    index = {cell: i for i, cell in enumerate(unique)}
    jobs = [Job(scenario_name, name, "cell", i, 0, vars(cell)) for i, cell in enumerate(unique)
            for name in names if name not in refused]

    def assemble(outcomes: Mapping) -> dict:
        results: dict = {"settings": {"scenario": scenario_name, "duration_s": duration, "solver": solver, "mu": mu,
                                      "periods_ms": list(periods_ms), "delays_ms": list(delays_ms),
                                      "timeconsts_ms": list(timeconsts_ms), "force_gains": [list(g) for g in gains],
                                      "settle_s": scenario.settle},
                         "definition": {"lost_contact_above": LOST_CONTACT_ABOVE, "ripple_window_s": RIPPLE_WINDOW_S,
                                        "ripple_share_of_largest_reference": RIPPLE_SHARE,
                                        "motion_bound_m": MOTION_BOUND_M,
                                        "force_bound_share_of_largest_reference": FORCE_BOUND_SHARE,
                                        "growth_factor": GROWTH[0], "growth_floor_m": GROWTH[1]},
                         "controllers": list(names), "refused": refused, "maps": {}, "boundary": {}}
        for gain, per_map in layout.items():
            results["maps"][gain], results["boundary"][gain] = {}, {}
            for m, cells in per_map.items():
                results["maps"][gain][m] = {}
                for name in names:
                    if name in refused:
                        results["maps"][gain][m][name] = {"refused": refused[name]}
                        continue
                    results["maps"][gain][m][name] = [{"cell": c.describe()} | outcomes[(scenario_name, name, "cell",
                                                                                          index[c])] for c in cells]
            for name in names:
                if name not in refused:
                    every = [c for m in per_map for c in results["maps"][gain][m][name]]
                    results["boundary"][gain][name] = boundary(every)
        return mark_undefined(results)

    return StudyPlan("sampling", jobs, SamplingRun(scenario_name, duration, solver, mu, log_path, watch), assemble)


def run_study(names, scenario_name: str, duration: float, periods_ms, delays_ms, timeconsts_ms, gains, maps=MAPS,
              solver: str = "proxsuite", mu: float | None = None, workers: int | None = None,
              json_path: str | None = None, plot_path: str | None = None, log_path: str | None = None,
              view: bool = False, record: str | None = None, view_host: str | None = None, quiet: bool = False) -> dict:
    """Run the maps and return the results (what --json writes); prints the tables unless ``quiet``."""
    watchers: list = []
    watch = None
    if view or record:
        def watch(label):
            return watch_factory(view, record, label, True, watchers, host=view_host)
    study = plan(names, scenario_name, duration, periods_ms, delays_ms, timeconsts_ms, gains, maps, solver, mu,
                 log_path, watch)
    (results,) = execute([study], workers, serial=watch is not None, quiet=quiet)
    if not quiet:
        print_maps(results)
        for gain, per in results["boundary"].items():
            print(format_table(f"\nstability boundary, {scenario_name}, force gains {gain} (periods and delays in ms; "
                               "first unstable 'none': stable over the whole axis; stable up to '-': unstable at its "
                               "first value)",
                               {n: {k: _shown(k, v) for k, v in b.items()} for n, b in per.items()},
                               ("stable_at_nominal", "stable_up_to_period_ms", "first_unstable_period_ms",
                                "stable_up_to_delay_ms", "first_unstable_delay_ms", "unstable_timeconsts_ms",
                                "unstable_cells", "cells")))
        for name, why in results["refused"].items():
            print(f"{name}: refused: {why}")
    if json_path:
        write_json(json_path, results)
        progress(f"wrote {json_path}")
    if plot_path:
        plot(results, plot_path)
        progress(f"wrote {plot_path}")
    hold_views(watchers)
    return results


if __name__ == "__main__":
    main()
