"""Campaigns: the review's robustness claims (its section 4) as statistics over many closed-loop runs, on every
local core or on a Ray cluster.

A campaign runs every scenario x controller x variant x sample as one independent job.  A variant draws its
model errors from stated distributions (--list-variants shows them; combine families with '+', e.g.
payload+sensor); sample i of a scenario has one seed, derived from --seed, so every controller and every
variant meets the same draws in sample i.  A grid variant (force_gains, stiffness_grid) enumerates its grid
instead: --samples runs per grid point.  Controllers that cannot express a scenario (a law refusing at
construction) are left out of it, saying so on stderr.

Each job's record is appended to DIR/records.jsonl as soon as it finishes (strict JSON: scenario, controller,
variant, sample, seed, params, status ok|failed, error, metrics with the keys of the scenario's own --json,
code: a fingerprint of the sources that ran it, elapsed_s); a failed job is recorded with its error and the
campaign goes on; --resume runs only the jobs without a record (and warns if the code changed since).  The
same seed gives the same records on one core, many cores or Ray (all but elapsed_s and mean_tick_us, which
measure wall time).  At the end: DIR/summary.json (one row per scenario, controller,
variant and metric: mean, ci95_low, ci95_high, n; Student t interval on the mean, Wilson interval for the
shares of runs), DIR/summary.md (the tables, also printed) and DIR/plots/ (box plots of the distributions,
metrics against the size of the error, stability maps of a sweep).

A run "lost the contact" when a contact was lost on more than --lost-contact-above of the ticks after the
settle; it "diverged" when its force loop chatters (force_chatter_N, a diagnostic of each record: the RMS of
the tick-to-tick change of the tool's normal-force error after the settle, beyond --diverged-chatter-above;
stable runs stay near 1 N, unstable force loops reach tens of N), its motion RMS exceeds
--diverged-motion-above, or a metric is not finite.  A large but steady force error (a law without force
term) is not a divergence: the force RMS says how large it is.

Presets (--preset NAME sets the scenarios, controllers, variants, samples and duration; flags override):
  model       section 4's model uncertainty: masses, payload, surface; 50 samples; wall and wipe; every
              compared controller; 2 s runs
  sensor      with and without a force sensor under an unknown payload: payload (feed-forward),
              payload+feedback (an exact sensor), payload+sensor (noise and bias); 20 samples; 2 s runs
  gain_sweep  the force loop's gain against the surface stiffness: force_gains+stiffness_grid (8 x 5 grid
              points, 1 run each); where each controller stays stable; 2 s runs

    python scenarios/campaign.py --preset model --out out/model --workers 2
    python scenarios/campaign.py --scenario wall --controllers qp,khatib --variant masses --samples 50 \
        --seed 1 --out out/masses
    python scenarios/campaign.py --preset gain_sweep --out out/gains --ray local
    python scenarios/campaign.py --preset model --out out/model --resume
    python scenarios/campaign.py --preset sensor --dry-run
    python scenarios/campaign.py --list-variants
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.metadata
import importlib.util
import json
import platform
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

import scenarios
from scenarios.cli.flags import (add_solver_flag, controllers, duration, finish, nonnegative_float, nonnegative_int,
                                 output_folder, positive_float, positive_int, scenario_list, script_parser)
from scenarios.cli.output import blank_after_settle, progress, quiet_empty_means
from scenarios.cli.runs import refusals
from wbc.campaign import (BackendError, CampaignInterrupted, Job, JobOutput, LocalPool, RayCluster, RecordStore, Serial,
                          default_workers, expand, markdown_tables, run, summarize)
from wbc.campaign.plots import box_plots, size_plots, stability_maps
from wbc.campaign.records import dumps
from wbc.hybrid import CONTROLLER_NAMES, TOOL_CONTACT, variants
from wbc.hybrid.scenario import ContactScenario, Variant
from wbc.hybrid.variants import DrawContext
from wbc.simulation import metrics as sim_metrics
from wbc.simulation.log import RunLog

CONTROL_DT = 1e-3  # s, the control period of ContactScenario.simulate
CODE_PACKAGES = ("wbc", "robots", "tasks", "scenarios")  # what code_version fingerprints
DEFAULT_DURATION = 2.0  # s
LOST_CONTACT_ABOVE = 0.01  # a run lost the contact: no contact on more than 1 % of the ticks after the settle
DIVERGED_CHATTER_ABOVE = 5.0  # N: force chatter beyond which a run diverged (stable: <= 1.3 N, unstable: >= 20 N)
DIVERGED_MOTION_ABOVE = 0.1  # m: motion RMS beyond which a run diverged (the wall's amplitude, twice the wipe's radius)

#: the summary's columns: (metric, label, scale)
COLUMNS = (("force_rms_N", "force RMS (N)", 1.0), ("motion_rms_m", "motion RMS (mm)", 1e3),
           ("effort_Nm2s", "effort (N²m²s)", 1.0), ("peak_torque_Nm", "peak torque (N m)", 1.0),
           ("torque_violation", "τ-limit violations (% of ticks)", 100.0),
           ("lost_or_diverged", "lost contact or diverged (% of runs)", 100.0))
SIZE_COLUMNS = COLUMNS[:3]  # plotted against the size of the error
COMPARE_COLUMNS = (COLUMNS[0], COLUMNS[1], COLUMNS[5])  # the variants side by side


@dataclass(frozen=True)
class Preset:
    """An example campaign."""

    description: str
    scenarios: tuple[str, ...]
    controllers: str
    variants: tuple[str, ...]
    samples: int
    duration: float


PRESETS = {
    "model": Preset("section 4's model uncertainty", ("wall", "wipe"), "all", ("masses", "payload", "surface"), 50,
                    2.0),
    "sensor": Preset("with and without a force sensor, under an unknown payload", ("wall", "wipe"), "all",
                     ("payload", "payload+feedback", "payload+sensor"), 20, 2.0),
    "gain_sweep": Preset("the force loop's gain against the surface stiffness", ("wall", "wipe"), "all",
                         ("force_gains+stiffness_grid",), 1, 2.0),
}


# -- one job -----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ScenarioJob:
    """Runs one job: ``controller`` on ``scenarios.load(scenario)`` under the job's variant and parameters, for
    ``duration`` s; returns the scenario's metrics (the keys of its --json; undefined ones null) and the
    diagnostic ``force_chatter_N``.  Picklable (the pool and Ray send it to their workers)."""

    duration: float
    solver: str
    contexts: Mapping[str, DrawContext]

    def variant(self, job: Job) -> Variant:
        return variants.variant(job.variant, job.params, self.contexts[job.scenario])

    def __call__(self, job: Job) -> JobOutput:
        scenario = scenarios.load(job.scenario)
        with quiet_empty_means():
            metrics, log = scenario.simulate(job.controller, self.variant(job), self.duration, self.solver)
            blank_after_settle(metrics, log, scenario.settle)
        return JobOutput(metrics, {"force_chatter_N": force_chatter(scenario, log)})


def force_chatter(scenario: ContactScenario, log: RunLog) -> float | None:
    """RMS of the tick-to-tick change of the tool's normal-force error after the settle (N); None without two
    ticks there.  A stable loop changes its force smoothly (the reference steps add a few ticks: about 0.4 N
    on the wall's 2 s run); an unstable force loop chatters from tick to tick (tens of N)."""
    after = log.t >= scenario.settle
    if np.count_nonzero(after) < 2:
        return None
    normal = np.asarray(scenario.surface(0.0).normal)
    error = sim_metrics.normal_force(log, TOOL_CONTACT, normal) - log.references["force"][:, 0]
    return float(np.sqrt(np.mean(np.diff(error[after]) ** 2)))


def code_version() -> str:
    """A fingerprint of the code the runs depend on, as it is on disk where this runs: the first 16 hex digits
    of the SHA-256 of every Python source of the packages wbc, robots, tasks and scenarios (and of wbc's
    compiled extension, if any)."""
    digest = hashlib.sha256()
    for package in CODE_PACKAGES:
        spec = importlib.util.find_spec(package)
        root = Path(spec.origin).parent
        for path in sorted(root.rglob("*.py")):
            if "__pycache__" not in path.parts:
                digest.update(f"{package}/{path.relative_to(root)}\0".encode() + path.read_bytes())
    native = importlib.util.find_spec("wbc._native")
    if native is not None and native.origin:
        digest.update(Path(native.origin).read_bytes())
    return digest.hexdigest()[:16]


def draw_context(scenario: ContactScenario, robot) -> DrawContext:
    """What the variant families need to know of a scenario (``robot``: its simulated nominal robot)."""
    return DrawContext(n_links=robot.model.njoints - 1, planar=robot.plane is not None, mu=scenario.surface(0.0).mu)


# -- the outcomes of a run (shares of runs in the summary) ----------------------------------------------------
def outcomes(lost_above: float, chatter_above: float, motion_above: float) -> dict:
    """name -> record -> True / False / None (undefined: a run no longer than the settle)."""

    def short(r) -> bool:
        return r["metrics"].get("contact_loss") is None

    def lost(r):
        if short(r):
            return None
        losses = [v for k, v in r["metrics"].items() if k == "contact_loss" or k.endswith("_contact_loss")]
        return any(v is None or v > lost_above for v in losses)

    def diverged(r):
        if short(r):
            return None
        m = r["metrics"]
        values = [m.get("force_rms_N"), m.get("motion_rms_m"), m.get("effort_Nm2s")]
        diagnostics = r.get("diagnostics") or {}
        if "force_chatter_N" not in diagnostics:  # a record made before the diagnostic existed
            return None
        chatter = diagnostics["force_chatter_N"]
        if any(v is None for v in values) or chatter is None:
            return True
        return chatter > chatter_above or values[1] > motion_above

    def lost_or_diverged(r):
        a, b = lost(r), diverged(r)
        return None if a is None or b is None else (a or b)

    def fell_back(r):
        ticks = r["metrics"].get("failed_ticks")
        return None if ticks is None else ticks > 0

    return {"lost_contact": lost, "diverged": diverged, "lost_or_diverged": lost_or_diverged, "fell_back": fell_back}


# -- the command line -------------------------------------------------------------------------------------
def variant_name(text: str) -> str:
    """``type=`` for a variant: a family of ``wbc.hybrid.variants`` or several joined by '+'."""
    try:
        return variants.check(text.strip())
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def ray_address(text: str) -> str:
    """``type=`` for --ray: 'local', 'auto' or a cluster address (HOST:PORT or ray://HOST:PORT)."""
    text = text.strip()
    if text in ("local", "auto") or (":" in text and not text.endswith(":") and " " not in text):
        return text
    raise argparse.ArgumentTypeError(f"invalid value {text!r}: need 'local' (start a Ray on this machine), 'auto' "
                                     "or a cluster address HOST:PORT or ray://HOST:PORT")


def parser() -> argparse.ArgumentParser:
    p = script_parser(__doc__)
    p.add_argument("--preset", choices=tuple(PRESETS), default=None,
                   help="an example campaign (see above); flags given with it override its values (default: none)")
    p.add_argument("--scenario", action="append", type=scenario_list(scenarios.names()), metavar="NAME",
                   help=f"a contact scenario (repeat the flag or give a comma-separated list) among "
                        f"{', '.join(scenarios.names())} (default: the preset's; required without one)")
    p.add_argument("--controllers", type=controllers(), default=None, metavar="NAMES|all|list",
                   help="comma-separated controllers, 'all' (qp and every model-based law) or 'list' (print the "
                        "names and exit) (default: the preset's, else all)")
    p.add_argument("--variant", action="append", type=variant_name, metavar="NAME",
                   help="a variant: a family of --list-variants or several joined by '+' (repeat the flag for "
                        "several) (default: the preset's; required without one)")
    p.add_argument("--samples", type=positive_int, default=None, metavar="N",
                   help="samples per variant (per grid point for a grid variant) (default: the preset's, else 1)")
    p.add_argument("--seed", type=nonnegative_int, default=0, metavar="S",
                   help="the campaign seed: every draw derives from it (default: %(default)s)")
    p.add_argument("--duration", type=duration(), default=None, metavar="SECONDS",
                   help=f"simulated seconds of each run; the metrics are measured after each scenario's 0.5 s "
                        f"settle (default: the preset's, else {DEFAULT_DURATION:g})")
    add_solver_flag(p)
    p.add_argument("--out", type=output_folder(), default=None, metavar="DIR",
                   help="the campaign folder: records.jsonl, campaign.json, summary.json, summary.md, plots/ "
                        "(default: none; required to run)")
    p.add_argument("--workers", type=positive_int, default=None, metavar="N",
                   help=f"processes on this machine (1: run in this process), or with --ray local the CPUs of the "
                        f"local Ray, with a cluster address the most jobs in flight (default: every core, here "
                        f"{default_workers()}; on a cluster, no cap)")
    p.add_argument("--ray", type=ray_address, default=None, metavar="local|ADDRESS",
                   help="run the jobs as Ray tasks: 'local' starts a Ray on this machine (listening on 127.0.0.1 "
                        "only), an address joins a cluster (its nodes need this project installed); needs "
                        "pip install -e '.[cluster]' (default: joblib's local process pool)")
    p.add_argument("--resume", action="store_true",
                   help="complete the campaign in --out: run only the jobs without a record; the seed, duration "
                        "and solver must be the folder's (default: off; a folder with records is refused)")
    p.add_argument("--retry-failed", action="store_true",
                   help="with --resume, run the failed jobs again too (default: off)")
    p.add_argument("--list-variants", action="store_true",
                   help="print the variant families, their parameters and distributions, and the presets, then exit "
                        "(default: off)")
    p.add_argument("--dry-run", action="store_true",
                   help="print the jobs the campaign would run (counts, refused controllers, the first job of "
                        "each variant with its parameters) and exit without running (default: off)")
    p.add_argument("--summary-only", action="store_true",
                   help="summarise the records already in --out again (summary.json, summary.md, plots: e.g. with "
                        "other thresholds) and run no job; the seed, duration and solver are the folder's "
                        "(default: off)")
    p.add_argument("--no-plots", action="store_true", help="write no plot (default: plots in DIR/plots)")
    p.add_argument("--quiet", action="store_true", help="no progress bar (default: a progress bar on stderr)")
    p.add_argument("--lost-contact-above", type=nonnegative_float("fraction of ticks"), default=LOST_CONTACT_ABOVE,
                   metavar="FRACTION", help="a run lost the contact beyond this fraction of ticks without it, "
                                            "after the settle (default: %(default)s)")
    p.add_argument("--diverged-chatter-above", type=positive_float("N"), default=DIVERGED_CHATTER_ABOVE, metavar="N",
                   help="a run diverged beyond this force chatter (RMS of the tick-to-tick change of the normal-force "
                        "error) (default: %(default)s)")
    p.add_argument("--diverged-motion-above", type=positive_float("m"), default=DIVERGED_MOTION_ABOVE, metavar="M",
                   help="a run diverged beyond this motion RMS (default: %(default)s)")
    return p


def parse_args(argv=None) -> argparse.Namespace:
    """Parse and check ``argv``, then apply the preset (explicit flags win)."""
    p = parser()
    args = p.parse_args(argv)
    preset = PRESETS.get(args.preset)
    args.scenarios = list(dict.fromkeys(n for names in (args.scenario or []) for n in names)) or (
        list(preset.scenarios) if preset else [])
    args.variants = list(dict.fromkeys(args.variant or [])) or (list(preset.variants) if preset else [])
    if args.controllers is None:
        args.controllers = controllers()(preset.controllers if preset else "all")
    args.samples = args.samples or (preset.samples if preset else 1)
    args.duration = args.duration or (preset.duration if preset else DEFAULT_DURATION)

    def check(a: argparse.Namespace) -> None:
        if a.list_variants or a.controllers.list:
            return
        if a.summary_only:
            if a.out is None or not (Path(a.out) / "records.jsonl").exists():
                p.error("argument --summary-only: needs --out, a campaign folder with records")
            return
        if not a.scenarios:
            p.error("argument --scenario: give at least one scenario (or a --preset)")
        if not a.variants:
            p.error("argument --variant: give at least one variant (or a --preset)")
        if a.out is None and not a.dry_run:
            p.error("argument --out: the campaign folder is required to run (or use --dry-run)")
        if a.retry_failed and not a.resume:
            p.error("argument --retry-failed: needs --resume")

    return finish(p, args, check)


def settings(args: argparse.Namespace) -> dict:
    """What the numbers depend on besides the jobs: a resumed campaign must have the same."""
    return {"seed": args.seed, "duration_s": args.duration, "solver": args.solver, "control_dt_s": CONTROL_DT}


def info() -> dict:
    """Stored with the records, not compared on resume: versions, platform, command line."""
    versions = {}
    for package in ("wbc", "numpy", "scipy", "mujoco", "pin", "proxsuite", "joblib", "ray"):
        try:
            versions[package] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            pass
    try:
        commit = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=Path(__file__).resolve().parents[1],
                                capture_output=True, text=True, timeout=10).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        commit = None
    return {"python": sys.version.split()[0], "platform": platform.platform(), "versions": versions,
            "git": commit, "command": sys.argv}


# -- running ---------------------------------------------------------------------------------------------
def scenario_context(name: str, duration: float):
    """(the draw context of scenario ``name``, its nominal hybrid task)."""
    scenario = scenarios.load(name)
    robot, task, _ = scenario.build(Variant(), duration)
    return draw_context(scenario, robot), task


def plan(args: argparse.Namespace) -> tuple[list[Job], dict, dict]:
    """(jobs, draw contexts per scenario, refused controllers per scenario: name -> reason)."""
    contexts, runnable, refused = {}, {}, {}
    for name in args.scenarios:
        contexts[name], task = scenario_context(name, args.duration)
        refused[name] = refusals(args.controllers.names, task, args.solver)
        runnable[name] = [c for c in args.controllers.names if c not in refused[name]]

    def draw(scenario: str, variant: str, sample: int, seed: int) -> dict:
        return variants.draw(variant, sample, seed, contexts[scenario])

    jobs = expand(args.scenarios, runnable, args.variants, lambda v: variants.grid_size(v) * args.samples, args.seed,
                  draw)
    return jobs, contexts, refused


def backend(args: argparse.Namespace):
    if args.ray:
        return RayCluster(args.ray, args.workers)
    workers = args.workers or default_workers()
    return Serial() if workers == 1 else LocalPool(workers)


def dry_run(args: argparse.Namespace, jobs: list[Job], refused: dict) -> None:
    missing = len(jobs)
    if args.out and args.resume:
        done = RecordStore(args.out).done(args.retry_failed)
        missing = sum(j.key not in done for j in jobs)
    for name in args.scenarios:
        mine = [j for j in jobs if j.scenario == name]
        print(f"{name}: {len({j.controller for j in mine})} controllers"
              + (f" ({', '.join(refused[name])} refused)" if refused[name] else ""))
        for v in args.variants:
            count = sum(j.variant == v for j in mine)
            grid = variants.grid_size(v)
            print(f"    {v}: {count} jobs" + (f" ({grid} grid points x {args.samples})" if grid > 1 else
                                               f" ({args.samples} samples)"))
    print(f"{len(jobs)} jobs, {missing} to run, {args.duration:g} s each, seed {args.seed}")
    for v in args.variants:
        first = next((j for j in jobs if j.variant == v), None)
        if first is not None:
            print(dumps(first.describe()))


def report(args: argparse.Namespace, records: list[dict], contexts: dict, refused: Mapping | None = None) -> dict:
    """summary.json, summary.md and the plots of ``records`` (``refused``: scenario -> controller -> why it was
    left out); returns the summary."""
    out = Path(args.out)
    contexts = dict(contexts)
    for name in {r["scenario"] for r in records} - set(contexts):  # recorded by an earlier run of the folder
        contexts[name] = scenario_context(name, args.duration)[0]
    grid_keys = {v: [p.name for p in variants.grid(v)] for v in {r["variant"] for r in records}}
    shares = outcomes(args.lost_contact_above, args.diverged_chatter_above, args.diverged_motion_above)
    summary = summarize(records, shares=shares,
                        point=lambda r: {k: r["params"][k] for k in grid_keys[r["variant"]]})
    summary["settings"] = settings(args)
    summary["left_out"] = {k: dict(v) for k, v in (refused or {}).items() if v}
    summary["outcomes"] = {
        "lost_contact": f"a contact lost on more than {args.lost_contact_above:g} of the ticks after the settle",
        "diverged": f"force chatter > {args.diverged_chatter_above:g} N, motion RMS > "
                    f"{args.diverged_motion_above:g} m, or a metric not finite",
        "lost_or_diverged": "either", "fell_back": "at least one tick on the safe torque or a relaxed QP"}
    (out / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
    header = (f"# Campaign {out.name}: seed {args.seed}, {args.duration:g} s runs, solver {args.solver}\n\n"
              f"{summary['jobs']['ok']} runs ok, {summary['jobs']['failed']} failed.  Cells: mean [95 % CI] "
              f"({summary['ci']['mean']}; shares of runs: {summary['ci']['share']}).  "
              f"Lost contact: {summary['outcomes']['lost_contact']}; diverged: {summary['outcomes']['diverged']}.\n\n")
    if len(summary["code_versions"]) > 1:
        header += ("**The records were made by several versions of the code** (records per version: "
                   + ", ".join(f"{k}: {v}" for k, v in summary["code_versions"].items()) + ").\n\n")
    for scenario, reasons in summary["left_out"].items():
        header += f"Left out of {scenario}: " + "; ".join(f"{c} ({why})" for c, why in reasons.items()) + ".\n\n"
    text = header + markdown_tables(summary, COLUMNS, stability="lost_or_diverged",
                                    map_metric=("force_rms_N", "force RMS (N)", 1.0), compare=COMPARE_COLUMNS)
    (out / "summary.md").write_text(text)
    if not args.no_plots:
        folder = out / "plots"
        folder.mkdir(exist_ok=True)
        for scenario, variant in dict.fromkeys((r["scenario"], r["variant"]) for r in records):
            mine = [r for r in records if r["scenario"] == scenario and r["variant"] == variant]
            stem = f"{scenario}_{variant.replace('+', '_')}"
            if grid_keys[variant]:
                stability_maps(summary, folder / f"{stem}_stability.png", scenario, variant, "lost_or_diverged",
                               f"{scenario}, {variant}: share of runs that lost the contact or diverged "
                               "(labels: force RMS, N)", annotate=("force_rms_N", 1.0))
                continue
            box_plots(mine, folder / f"{stem}_box.png", COLUMNS[:5],
                      f"{scenario}, {variant} ({args.duration:g} s runs)")
            size_plots(mine, lambda r: variants.sizes(r["variant"], r["params"], contexts[r["scenario"]]),
                       folder / f"{stem}_size.png", SIZE_COLUMNS, f"{scenario}, {variant}: error against its size")
    return summary


def _terminate(signum, frame) -> None:
    """SIGTERM (a scheduler's stop, ``kill``) stops a campaign as Ctrl-C does: every finished job recorded."""
    raise KeyboardInterrupt


def summarise_folder(args: argparse.Namespace) -> dict:
    """--summary-only: the report of the records in --out, with the folder's settings."""
    store = RecordStore(args.out)
    manifest = json.loads(store.manifest_path.read_text()) if store.manifest_path.exists() else {}
    stored = manifest.get("settings", {})
    args.seed = stored.get("seed", args.seed)
    args.duration = stored.get("duration_s", args.duration)
    args.solver = stored.get("solver", args.solver)
    store.repair()
    records = store.records()
    summary = report(args, records, {}, manifest.get("info", {}).get("left_out"))
    print((Path(args.out) / "summary.md").read_text())
    progress(f"summarised {len(records)} records of {args.out}: summary.json, summary.md"
             + ("" if args.no_plots else ", plots/"))
    return summary


def main(argv=None) -> dict:
    args = parse_args(argv)
    if args.list_variants:
        print(variants.describe())
        print("\npresets:")
        for name, preset in PRESETS.items():
            print(f"  {name}: {preset.description}: {', '.join(preset.scenarios)}; controllers {preset.controllers}; "
                  f"variants {', '.join(preset.variants)}; {preset.samples} samples; {preset.duration:g} s")
        return {}
    if args.controllers.list:
        print("\n".join(CONTROLLER_NAMES))
        return {}
    if args.summary_only:
        return summarise_folder(args)
    jobs, contexts, refused = plan(args)
    for name, reasons in refused.items():
        for c, reason in reasons.items():
            progress(f"{name}: {c} left out: {reason}")
    if args.dry_run:
        dry_run(args, jobs, refused)
        return {}
    runner = ScenarioJob(args.duration, args.solver, contexts)
    chosen = backend(args)
    progress(f"{len(jobs)} jobs on {chosen.name}" + (f" ({args.ray})" if args.ray else
                                                      f" ({getattr(chosen, 'workers', 1)} workers)"))
    start = time.perf_counter()
    try:
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread: leave SIGTERM alone
        previous = None
    try:
        result = run(jobs, runner, args.out, backend=chosen, settings=settings(args),
                     info=info() | {"left_out": refused},
                     resume=args.resume, retry_failed=args.retry_failed, progress=not args.quiet,
                     code_version=code_version)
    except CampaignInterrupted as stop:
        r = stop.result
        progress(f"interrupted: {r.already + r.ran} of {r.total} jobs recorded in {args.out}; rerun with --resume "
                 f"to run the other {r.missing}")
        raise SystemExit(130) from None
    except (ValueError, BackendError) as exc:  # the folder holds another campaign; Ray cannot start or join
        raise SystemExit(f"error: {exc}") from None
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    wall = time.perf_counter() - start
    progress(f"ran {result.ran} jobs ({result.failed} failed; {result.already} recorded before) in "
             f"{wall:.0f} s of wall time")
    summary = report(args, result.records, contexts, refused)
    print((Path(args.out) / "summary.md").read_text())
    progress(f"wrote {args.out}/records.jsonl, summary.json, summary.md" + ("" if args.no_plots else ", plots/"))
    return summary


if __name__ == "__main__":
    main()
