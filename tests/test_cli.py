"""The scripts' command lines, run as a user runs them: ``python scenarios/X.py ...`` in a subprocess, from the
repository.

* Every bad argument exits non-zero before any work: nothing is written, no traceback, and stderr names the
  argument, the value and what is allowed.
* One short good run per script (a fraction of a second of simulated time) writes what its flags ask, and
  its JSON is strict (no NaN: null where a metric is undefined, with a warning that says why).
* ``--help`` of every script shows every flag, each with a description and its default.
* No run touches the committed results/ and docs/img.

The reviewer's bad arguments and the good runs are subprocesses; they are independent, so they all run once,
a few at a time, when the first test asks for one (the ``ran`` fixture), and each test then checks its own.
The other bad arguments and --help go through the scripts' ``main(argv)`` in this process (the same parsers;
a subprocess costs a second and a half of imports).
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from wbc.view.chromium import chromium

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = {name: f"scenarios/{name}.py" for name in (
    "wall", "incline", "wipe", "multicontact", "make_break", "kinematic_stability", "compare", "robustness",
    "report", "screenshots", "singularity", "aghili_condition", "faults", "sampling", "unknown_surface", "friction",
    "claims", "campaign", "quadruped", "humanoid")} | {"solvers": "benchmarks/solvers.py"}
HAVE_CHROMIUM = chromium() is not None
STANDARD = ("--controller", "--duration", "--json", "--log", "--plot", "--view", "--view-host", "--record")
#: the flags each script must offer (its --help must show each with a description and a default)
FLAGS = {
    "wall": STANDARD + ("--solver", "--list", "--profile", "--uncertainty", "--force-feedback", "--coupling"),
    "incline": STANDARD + ("--solver", "--list", "--profile", "--uncertainty", "--force-feedback", "--coupling"),
    "wipe": STANDARD + ("--solver", "--list", "--profile", "--uncertainty", "--force-feedback", "--coupling",
                        "--demanding"),
    "multicontact": STANDARD + ("--solver", "--list", "--profile", "--uncertainty", "--force-feedback", "--coupling"),
    "make_break": STANDARD + ("--solver", "--list", "--switch"),
    "kinematic_stability": ("--duration", "--json", "--log", "--plot", "--view", "--view-host", "--record", "--kp",
                            "--kv", "--at", "--step", "--margin", "--perturbation", "--no-sim", "--robot", "--law",
                            "--extension-step"),
    "compare": STANDARD + ("--solver", "--list", "--scenarios", "--out", "--refresh-results"),
    "robustness": ("--controller", "--duration", "--json", "--log", "--solver", "--list", "--scenarios"),
    "singularity": STANDARD + ("--solver", "--list", "--distances", "--amplitude", "--force"),
    "aghili_condition": ("--controller", "--duration", "--json", "--plot", "--solver", "--list", "--angles", "--walls",
                         "--heights", "--amplitude", "--frequency", "--wall-amplitude", "--wall-frequency"),
    "report": ("--results",),
    "screenshots": ("--controller", "--only", "--out", "--refresh-images"),
    "solvers": ("--ticks", "--solvers", "--json"),
    "faults": ("--controller", "--duration", "--json", "--log", "--plot", "--solver", "--list", "--fault", "--scenario"),
    "sampling": STANDARD + ("--solver", "--list", "--scenario", "--periods", "--delays", "--timeconsts", "--force-gains",
                            "--maps", "--mu", "--workers"),
    "unknown_surface": STANDARD + ("--solver", "--list", "--scenario", "--tilts", "--azimuth", "--feed-forward",
                                   "--workers"),
    "friction": ("--controller", "--duration", "--json", "--solver", "--list", "--scenario", "--workers"),
    "claims": ("--claims", "--tiny", "--workers", "--json", "--solver"),
    "campaign": ("--preset", "--scenario", "--controllers", "--variant", "--samples", "--seed", "--duration", "--solver",
                 "--out", "--workers", "--ray", "--resume", "--retry-failed", "--list-variants", "--dry-run",
                 "--summary-only", "--no-plots", "--quiet", "--lost-contact-above", "--diverged-chatter-above",
                 "--diverged-motion-above"),
    "quadruped": STANDARD + ("--solver", "--list", "--push-force", "--push-duration"),
    "humanoid": STANDARD + ("--solver", "--list", "--push-force", "--push-duration"),
}
#: the standard flags a script leaves out on purpose (the README says so script by script)
LEFT_OUT = {"kinematic_stability": ("--controller",), "robustness": ("--plot", "--view", "--view-host", "--record"),
            "aghili_condition": ("--log", "--view", "--view-host", "--record"),
            "report": STANDARD, "screenshots": STANDARD[1:], "solvers": tuple(f for f in STANDARD if f != "--json"),
            "faults": ("--view", "--view-host", "--record"),
            "friction": ("--log", "--plot", "--view", "--view-host", "--record"),  # tables only: refused, not shown
            "claims": tuple(f for f in STANDARD if f != "--json"),
            "campaign": tuple(f for f in STANDARD if f != "--duration")}


@dataclass
class Case:
    script: str
    args: tuple[str, ...]
    expect: tuple[str, ...] = ()  # strings stderr must contain (bad cases)
    status: int = 2
    setup: dict = field(default_factory=dict)  # relative path -> text, written into the case's folder first
    env: dict = field(default_factory=dict)
    timeout: float = 120.0


#: the reviewer's bad arguments, run as subprocesses: exit ``status``, write nothing, say ``expect`` (the argument,
#: the value, what is allowed)
BAD = {
    "wall_negative_duration": Case("wall", ("--duration", "-1", "--json", "{tmp}/new/m.json", "--log", "{tmp}/l/r.npz"),
                                   ("--duration", "'-1'", "seconds", "at least 0.001")),
    "wall_nan_duration": Case("wall", ("--duration", "nan", "--plot", "{tmp}/p/w.png"), ("--duration", "'nan'", "finite")),
    "wall_unknown_solver": Case("wall", ("--solver", "nosuch", "--json", "{tmp}/m.json"),
                                ("--solver", "'nosuch'", "proxsuite", "osqp")),
    "wall_unknown_controller": Case("wall", ("--controller", "qp,nosuch"),
                                    ("--controller", "'nosuch'", "khatib", "aghili_force", "'all'", "'list'")),
    "compare_negative_duration": Case("compare", ("--duration", "-1", "--out", "{tmp}/out"), ("--duration", "'-1'", "seconds")),
    "compare_nan_duration": Case("compare", ("--duration", "nan"), ("--duration", "'nan'", "finite")),
    "compare_unknown_scenario": Case("compare", ("--scenarios", "foo", "--out", "{tmp}/out"),
                                     ("--scenarios", "'foo'", "wall", "wipe_demanding", "multicontact")),
    "compare_partial_refresh": Case("compare", ("--refresh-results", "--duration", "1"),
                                    ("--refresh-results", "--duration 1", "--out")),
    "kinematic_stability_negative_duration": Case("kinematic_stability", ("--duration", "-1", "--json", "{tmp}/k.json"),
                                                  ("--duration", "'-1'", "seconds")),
    "solvers_negative_ticks": Case("solvers", ("--ticks", "-5", "--json", "{tmp}/s.json"), ("--ticks", "'-5'", ">= 1")),
    "solvers_zero_ticks": Case("solvers", ("--ticks", "0"), ("--ticks", "'0'", ">= 1")),
    "report_missing_folder": Case("report", ("--results", "/nonexistent"), ("--results", "/nonexistent", "existing folder")),
    "screenshots_without_chromium": Case("screenshots", ("--out", "{tmp}/img"), ("chromium", "apt-get install chromium"),
                                         status=1, env={"PATH": "{tmp}/bin"}),
    "claims_unknown_claim": Case("claims", ("--claims", "9", "--tiny", "--json", "{tmp}/new/c.json"),
                                 ("--claims", "'9'", "from 1 to 7")),
}

#: every other check, through the scripts' ``main(argv)`` in this process (the same parsers, faster)
BAD_IN_PROCESS = {
    "incline_infinite_duration": Case("incline", ("--duration", "inf"), ("--duration", "'inf'", "finite")),
    "wipe_zero_duration": Case("wipe", ("--duration", "0", "--demanding"), ("--duration", "'0'", "at least 0.001")),
    "multicontact_unknown_solver": Case("multicontact", ("--solver", "nosuch"), ("--solver", "'nosuch'", "proxsuite")),
    "make_break_unknown_controller": Case("make_break", ("--controller", "nosuch", "--json", "{tmp}/m.json"),
                                          ("--controller", "'nosuch'", "qp", "khatib")),
    "make_break_nan_duration": Case("make_break", ("--duration", "nan"), ("--duration", "'nan'", "finite")),
    "wall_json_is_a_folder": Case("wall", ("--json", "{tmp}/folder"), ("--json", "folder", "is a folder"),
                                  setup={"folder/keep": ""}),
    "wall_json_under_a_file": Case("wall", ("--json", "{tmp}/file.txt/m.json"), ("--json", "file.txt", "is a file"),
                                   setup={"file.txt": "x"}),
    "wall_log_suffix": Case("wall", ("--log", "{tmp}/run.json"), ("--log", "run.json", ".npz")),
    "wall_plot_suffix": Case("wall", ("--plot", "{tmp}/plot.txt"), ("--plot", "plot.txt", ".png")),
    "wall_record_suffix": Case("wall", ("--record", "{tmp}/replay.txt"), ("--record", "replay.txt", ".html")),
    "wall_same_path_twice": Case("wall", ("--json", "{tmp}/a.png", "--plot", "{tmp}/a.png"), ("--plot", "a.png", "--json")),
    "wall_view_host_without_view": Case("wall", ("--view-host", "0.0.0.0"), ("--view-host", "'0.0.0.0'", "--view")),
    "wall_bad_view_host": Case("wall", ("--view", "--view-host", "not a host"), ("--view-host", "'not a host'", "IP address")),
    "wall_bad_profile": Case("wall", ("--profile", "fast"), ("--profile", "'fast'", "motion_only")),
    "compare_unknown_controller": Case("compare", ("--controller", "nosuch"), ("--controller", "'nosuch'", "khatib")),
    "compare_partial_out_results": Case("compare", ("--out", "results", "--controller", "qp"),
                                        ("--out", "--controller qp", "results")),
    "compare_refresh_with_out": Case("compare", ("--refresh-results", "--out", "{tmp}/o"), ("--refresh-results", "--out")),
    "compare_out_is_a_file": Case("compare", ("--out", "{tmp}/f"), ("--out", "is a file"), setup={"f": ""}),
    "robustness_unknown_scenario": Case("robustness", ("--scenarios", "foo", "--json", "{tmp}/r.json"),
                                        ("--scenarios", "'foo'", "incline")),
    "robustness_nan_duration": Case("robustness", ("--duration", "nan"), ("--duration", "'nan'", "finite")),
    "robustness_unknown_solver": Case("robustness", ("--solver", "x"), ("--solver", "'x'", "proxsuite")),
    "kinematic_stability_zero_kp": Case("kinematic_stability", ("--kp", "0"), ("--kp", "'0'", "> 0")),
    "kinematic_stability_margin": Case("kinematic_stability", ("--margin", "90"), ("--margin", "'90'", "< 90")),
    "kinematic_stability_nan_at": Case("kinematic_stability", ("--at", "0", "nan"), ("--at", "'nan'", "finite")),
    "kinematic_stability_empty_grid": Case("kinematic_stability", ("--step", "7", "--margin", "89.9"),
                                           ("--margin", "89.9", "--step")),
    "kinematic_stability_no_sim_record": Case("kinematic_stability", ("--no-sim", "--record", "{tmp}/r.html"),
                                              ("--no-sim", "--record")),
    "kinematic_stability_unknown_law": Case("kinematic_stability", ("--law", "stiffness,hogan", "--json", "{tmp}/k.json"),
                                            ("--law", "'hogan'", "raibert_craig_kinematic", "stiffness", "'all'")),
    "kinematic_stability_unknown_robot": Case("kinematic_stability", ("--robot", "panda"),
                                              ("--robot", "'panda'", "planar_2r", "polar_rp")),
    "kinematic_stability_margin_on_polar": Case("kinematic_stability", ("--robot", "polar_rp", "--margin", "5"),
                                                ("--margin", "planar_2r", "polar")),
    "kinematic_stability_extension_step_on_2r": Case("kinematic_stability", ("--extension-step", "0.1",),
                                                     ("--extension-step", "polar_rp", "planar_2r")),
    "kinematic_stability_polar_at_out_of_range": Case("kinematic_stability", ("--robot", "polar_rp", "--at", "0", "2.5"),
                                                      ("--at", "2.5", "prismatic range", "1.75")),
    "singularity_negative_distance": Case("singularity", ("--distances", "0.01,-1", "--json", "{tmp}/s.json"),
                                          ("--distances", "'-1'", "0 <= d < 1")),
    "singularity_zero_amplitude": Case("singularity", ("--amplitude", "0"), ("--amplitude", "'0'", "> 0")),
    "singularity_unknown_controller": Case("singularity", ("--controller", "qp,nosuch"), ("--controller", "'nosuch'")),
    "aghili_condition_wall_out_of_reach": Case("aghili_condition", ("--walls", "1.8,3.5"), ("--walls", "'3.5'", "1 < x")),
    "aghili_condition_height_out_of_reach": Case("aghili_condition", ("--walls", "2.9", "--heights", "1.5", "--json",
                                                                      "{tmp}/a.json"), ("--heights", "1.5", "reach")),
    "aghili_condition_steep_plane": Case("aghili_condition", ("--angles", "0,90"), ("--angles", "'90'", "80 deg")),
    "solvers_fractional_ticks": Case("solvers", ("--ticks", "1.5"), ("--ticks", "'1.5'", ">= 1")),
    "solvers_unknown_solver": Case("solvers", ("--solvers", "nosuch"), ("--solvers", "'nosuch'", "proxsuite", "daqp")),
    "report_empty_folder": Case("report", ("--results", "{tmp}/empty"), ("--results", "compare.json"),
                                setup={"empty/other.txt": ""}),
    "report_bad_json": Case("report", ("--results", "{tmp}/res"), ("--results", "compare.json"),
                            setup={"res/compare.json": "{not json"}),
    "screenshots_unknown_controller": Case("screenshots", ("--controller", "nosuch", "--out", "{tmp}/img"),
                                           ("--controller", "'nosuch'", "qp")),
    "screenshots_several_controllers": Case("screenshots", ("--controller", "qp,khatib", "--out", "{tmp}/img"),
                                            ("--controller", "'qp,khatib'", "one controller")),
    "screenshots_partial_refresh": Case("screenshots", ("--refresh-images", "--only", "wall"),
                                        ("--refresh-images", "--only", "docs/img")),
    "faults_unknown_fault": Case("faults", ("--fault", "push,nosuch", "--json", "{tmp}/f.json"),
                                 ("--fault", "'nosuch'", "surface_vanish", "'all'")),
    "faults_too_short": Case("faults", ("--scenario", "wall", "--duration", "1", "--json", "{tmp}/f.json"),
                             ("--duration", "need at least 1.7 s")),
    "sampling_unknown_controller": Case("sampling", ("--controller", "qp,nosuch", "--json", "{tmp}/s.json"),
                                        ("--controller", "'nosuch'", "khatib", "'all'")),
    "sampling_zero_period": Case("sampling", ("--periods", "1,0"), ("--periods", "'0'", "ms, >= 0.2")),
    "sampling_nan_delay": Case("sampling", ("--delays", "0,nan"), ("--delays", "'nan'", ">= 0")),
    "sampling_soft_limit_timeconst": Case("sampling", ("--timeconsts", "0.1"), ("--timeconsts", "'0.1'", ">= 0.5")),
    "sampling_unpaired_gains": Case("sampling", ("--force-gains", "0.5:20,0.5"), ("--force-gains", "'0.5'", "KP:KI")),
    "sampling_negative_gain": Case("sampling", ("--force-gains=-1:20",), ("--force-gains", "'-1:20'", ">= 0")),
    "sampling_unknown_map": Case("sampling", ("--maps", "period_delay,foo", "--plot", "{tmp}/s.png"),
                                 ("--maps", "'period_delay,foo'", "period_stiffness")),
    "sampling_two_scenarios": Case("sampling", ("--scenario", "wall,wipe"), ("--scenario", "one scenario")),
    "sampling_negative_mu": Case("sampling", ("--mu", "-0.1"), ("--mu", "'-0.1'", ">= 0")),
    "unknown_surface_nan_tilt": Case("unknown_surface", ("--tilts", "0,nan", "--json", "{tmp}/u.json"),
                                     ("--tilts", "'nan'", "|a| <= 45")),
    "unknown_surface_steep_tilt": Case("unknown_surface", ("--tilts", "50"), ("--tilts", "'50'", "|a| <= 45")),
    "unknown_surface_negative_duration": Case("unknown_surface", ("--duration", "-1"), ("--duration", "'-1'", "at least 0.001")),
    "unknown_surface_infinite_azimuth": Case("unknown_surface", ("--azimuth", "inf"), ("--azimuth", "'inf'", "finite")),
    "friction_unknown_controller": Case("friction", ("--controller", "nosuch", "--json", "{tmp}/f.json"),
                                        ("--controller", "'nosuch'", "khatib")),
    "friction_negative_duration": Case("friction", ("--duration", "-1"), ("--duration", "'-1'", "at least 0.001")),
    "friction_plot_refused": Case("friction", ("--plot", "{tmp}/f.png"), ("--plot", "tables only", "--law-friction")),
    "friction_zero_workers": Case("friction", ("--workers", "0"), ("--workers", "'0'", ">= 1")),
    "claims_zero": Case("claims", ("--claims", "0,1"), ("--claims", "'0,1'", "from 1 to 7")),
    "claims_not_a_number": Case("claims", ("--claims", "one"), ("--claims", "'one'", "from 1 to 7")),
    "claims_unknown_solver": Case("claims", ("--solver", "nosuch"), ("--solver", "'nosuch'", "proxsuite")),
    "claims_json_is_a_folder": Case("claims", ("--tiny", "--json", "{tmp}/folder"), ("--json", "folder", "is a folder"),
                                    setup={"folder/keep": ""}),
    "campaign_negative_duration": Case("campaign", ("--scenario", "wall", "--variant", "payload", "--duration", "-1",
                                                    "--out", "{tmp}/o"), ("--duration", "'-1'", "at least 0.001")),
    "campaign_unknown_variant": Case("campaign", ("--scenario", "wall", "--variant", "payload+nosuch", "--out", "{tmp}/o"),
                                     ("--variant", "'nosuch'", "masses", "'+'")),
    "campaign_unknown_controller": Case("campaign", ("--preset", "model", "--controllers", "qp,nosuch", "--out",
                                                     "{tmp}/o"), ("--controllers", "'nosuch'", "khatib")),
    "campaign_zero_samples": Case("campaign", ("--preset", "model", "--samples", "0", "--out", "{tmp}/o"),
                                  ("--samples", "'0'", ">= 1")),
    "campaign_without_out": Case("campaign", ("--scenario", "wall", "--variant", "payload"),
                                 ("--out", "required", "--dry-run")),
    "campaign_retry_without_resume": Case("campaign", ("--preset", "model", "--retry-failed", "--out", "{tmp}/o"),
                                          ("--retry-failed", "--resume")),
    "campaign_nan_threshold": Case("campaign", ("--preset", "model", "--lost-contact-above", "nan", "--out", "{tmp}/o"),
                                   ("--lost-contact-above", "'nan'", "finite")),
    "quadruped_unknown_controller": Case("quadruped", ("--controller", "qp,nosuch", "--json", "{tmp}/q.json"),
                                         ("--controller", "'nosuch'", "mistry_righetti")),
    "quadruped_negative_push": Case("quadruped", ("--push-force", "-1"), ("--push-force", "'-1'", ">= 0")),
    "quadruped_negative_duration": Case("quadruped", ("--duration", "-1"), ("--duration", "'-1'", "at least 0.001")),
    "humanoid_nan_duration": Case("humanoid", ("--duration", "nan", "--plot", "{tmp}/h.png"), ("--duration", "'nan'", "finite")),
    "humanoid_zero_push_duration": Case("humanoid", ("--push-duration", "0"), ("--push-duration", "'0'", "> 0")),
}

#: one short good run per script: (case, files it must write, JSON files among them)
GOOD = {
    "wall": Case("wall", ("--controller", "qp,khatib", "--duration", "0.6", "--json", "{tmp}/a/wall.json", "--log",
                          "{tmp}/b/c/run.npz", "--plot", "{tmp}/wall.png", "--record", "{tmp}/d/replay.html")),
    "incline": Case("incline", ("--duration", "0.5", "--json", "{tmp}/incline.json", "--coupling")),
    "wipe": Case("wipe", ("--demanding", "--duration", "0.2", "--json", "{tmp}/wipe.json")),
    "multicontact": Case("multicontact", ("--controller", "qp,khatib", "--duration", "0.2", "--json",
                                          "{tmp}/multicontact.json")),
    "make_break": Case("make_break", ("--duration", "1", "--json", "{tmp}/mb.json")),
    "kinematic_stability": Case("kinematic_stability", ("--step", "60", "--duration", "0.05", "--json", "{tmp}/ks.json",
                                                        "--plot", "{tmp}/ks.png", "--log", "{tmp}/ks.npz")),
    "compare": Case("compare", ("--scenarios", "wall", "--controller", "qp", "--duration", "0.2", "--out", "{tmp}/out")),
    "robustness": Case("robustness", ("--scenarios", "wall", "--controller", "qp", "--duration", "0.1", "--json",
                                      "{tmp}/robustness.json")),
    "report": Case("report", ("--results", "{tmp}/res"), setup={"res/compare.json": json.dumps(
        {"wall": {"qp": {"force_rms_N": 0.25, "motion_rms_m": None}, "khatib": {"refused": "cannot: no"}}})}),
    "screenshots": Case("screenshots", ("--only", "wall", "--out", "{tmp}/img")),
    "singularity": Case("singularity", ("--controller", "qp", "--distances", "0.01", "--duration", "0.6", "--json",
                                        "{tmp}/sing.json", "--plot", "{tmp}/sing.png", "--log", "{tmp}/l/run.npz")),
    "aghili_condition": Case("aghili_condition", ("--angles", "0", "--walls", "1.8", "--heights", "0.3", "--duration",
                                                  "0.6", "--json", "{tmp}/ac.json", "--plot", "{tmp}/ac.png")),
    "solvers": Case("solvers", ("--ticks", "3", "--solvers", "daqp", "--json", "{tmp}/solvers.json")),
    "faults": Case("faults", ("--scenario", "wall", "--fault", "sensor_dropout", "--duration", "1.4", "--json", "{tmp}/f.json")),
    "sampling": Case("sampling", ("--controller", "qp", "--periods", "10", "--delays", "0", "--timeconsts", "2", "--maps",
                                  "period_delay", "--duration", "0.6", "--workers", "1", "--json", "{tmp}/s/sampling.json",
                                  "--plot", "{tmp}/sampling.png", "--log", "{tmp}/l/run.npz")),
    "unknown_surface": Case("unknown_surface", ("--controller", "qp", "--tilts", "10", "--duration", "0.6", "--workers",
                                                "1", "--json", "{tmp}/u.json", "--plot", "{tmp}/p/u.png", "--log",
                                                "{tmp}/l/run.npz")),
    "friction": Case("friction", ("--controller", "qp,khatib", "--duration", "0.55", "--workers", "1", "--json",
                                  "{tmp}/f/friction.json")),
    # claims 4 and 7 in process, with their rows' keys: tests/test_claims.py; here claim 1 (the cheapest)
    "claims": Case("claims", ("--tiny", "--claims", "1", "--workers", "1", "--json", "{tmp}/c/claims.json")),
    # campaign.py's runs, --resume and --summary-only: tests/test_campaign.py; here the dry run (writes nothing)
    "campaign": Case("campaign", ("--preset", "sensor", "--scenario", "wall", "--controllers", "qp,khatib", "--dry-run")),
    # quadruped.py's --json and --log: tests/test_legged_scenarios.py; here --plot and --record
    "quadruped": Case("quadruped", ("--duration", "0.6", "--json", "{tmp}/q.json", "--plot", "{tmp}/p/q.png", "--record",
                                    "{tmp}/r/q.html")),
    "humanoid": Case("humanoid", ("--duration", "0.6", "--json", "{tmp}/h/humanoid.json", "--plot", "{tmp}/humanoid.png",
                                  "--log", "{tmp}/l/h.npz")),
}
WRITES = {
    "wall": ("a/wall.json", "b/c/run_qp.npz", "b/c/run_khatib.npz", "wall.png", "d/replay_qp.html", "d/replay_khatib.html"),
    "incline": ("incline.json",), "wipe": ("wipe.json",), "multicontact": ("multicontact.json",),
    "make_break": ("mb.json",),
    "kinematic_stability": ("ks.json", "ks.png", "ks_raibert_craig_kinematic.npz", "ks_fisher_mujtaba_kinematic.npz",
                            "ks_stiffness.npz", "ks_raibert_craig_kinematic_stable.npz", "ks_stiffness_stable.npz"),
    "compare": ("out/compare.json", "out/wall.png"), "robustness": ("robustness.json",), "report": (),
    "screenshots": ("img/wall.png",), "solvers": ("solvers.json",),
    "singularity": ("sing.json", "sing.png", "l/run.npz"), "aghili_condition": ("ac.json", "ac.png"),
    "faults": ("f.json",),
    "sampling": ("s/sampling.json", "sampling.png", "l/run_qp_cell_0.npz"),
    "unknown_surface": ("u.json", "p/u.png", "l/run_qp_tilt10_belief.npz", "l/run_qp_tilt10_estimate.npz"),
    "friction": ("f/friction.json",), "claims": ("c/claims.json",), "campaign": (),
    "quadruped": ("q.json", "p/q.png", "r/q.html"), "humanoid": ("h/humanoid.json", "humanoid.png", "l/h.npz"),
}


@dataclass
class Ran:
    case: Case
    folder: Path
    returncode: int
    stdout: str
    stderr: str

    def files(self) -> set[str]:
        return {str(p.relative_to(self.folder)) for p in self.folder.rglob("*") if p.is_file()}


def _snapshot() -> dict:
    """Every file of the committed results/ and docs/img, and of the untracked out/, with its mtime and size."""
    out = {}
    for top in ("results", "docs/img", "out"):
        for p in (REPO / top).rglob("*"):
            if p.is_file():
                st = p.stat()
                out[str(p.relative_to(REPO))] = (st.st_mtime_ns, st.st_size)
    return out


def _run(key: str, case: Case, root: Path) -> Ran:
    folder = root / key
    folder.mkdir(parents=True)
    for rel, text in case.setup.items():
        (folder / rel).parent.mkdir(parents=True, exist_ok=True)
        (folder / rel).write_text(text)
    env = dict(os.environ, MPLBACKEND="Agg")
    env.update({k: v.replace("{tmp}", str(folder)) for k, v in case.env.items()})
    args = [a.replace("{tmp}", str(folder)) for a in case.args]
    proc = subprocess.run([sys.executable, SCRIPTS[case.script], *args], cwd=REPO, env=env, stdin=subprocess.DEVNULL,
                          capture_output=True, text=True, timeout=case.timeout, check=False)
    return Ran(case, folder, proc.returncode, proc.stdout, proc.stderr)


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    """Every case above, run once (a few at a time), by key; plus the committed files before and after."""
    root = tmp_path_factory.mktemp("cli")
    cases = dict(BAD) | {f"good_{k}": v for k, v in GOOD.items()}
    if not HAVE_CHROMIUM:
        cases.pop("good_screenshots")
    before = _snapshot()
    slow_first = sorted(cases, key=lambda k: not k.startswith("good_"))
    with ThreadPoolExecutor(max_workers=max(2, min(4, os.cpu_count() or 2))) as pool:
        futures = {k: pool.submit(_run, k, cases[k], root) for k in slow_first}
        results = {k: f.result() for k, f in futures.items()}
    results["_snapshots"] = (before, _snapshot())
    return results


def strict_json(text: str):
    """``json.loads`` that refuses NaN and ±Infinity (what strict JSON readers do)."""
    def refuse(token):
        raise ValueError(f"non-standard JSON constant {token}")
    return json.loads(text, parse_constant=refuse)


def _main(script: str):
    """The ``main`` of a script, imported as the tests import scenarios (benchmarks/ by its path)."""
    if script == "solvers":
        spec = importlib.util.spec_from_file_location("benchmarks_solvers", REPO / SCRIPTS["solvers"])
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module.main
    return importlib.import_module(f"scenarios.{script}").main


def _run_in_process(key: str, case: Case, root: Path, capsys, monkeypatch) -> Ran:
    folder = root / key
    folder.mkdir(parents=True)
    for rel, text in case.setup.items():
        (folder / rel).parent.mkdir(parents=True, exist_ok=True)
        (folder / rel).write_text(text)
    monkeypatch.chdir(REPO)
    main = _main(case.script)
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_:
        main([a.replace("{tmp}", str(folder)) for a in case.args])
    out, err = capsys.readouterr()
    code = exit_.value.code
    return Ran(case, folder, code if isinstance(code, int) else 1, out, err if code is None or isinstance(code, int)
               else f"{err}{code}")


@pytest.mark.parametrize("key", list(BAD_IN_PROCESS))
def test_bad_argument_in_process(key, tmp_path, capsys, monkeypatch):
    _check_bad(_run_in_process(key, BAD_IN_PROCESS[key], tmp_path, capsys, monkeypatch))


@pytest.mark.parametrize("key", list(BAD))
def test_bad_argument_exits_before_any_work(ran, key):
    _check_bad(ran[key])


def _check_bad(r: Ran) -> None:
    assert r.returncode == r.case.status, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr, r.stderr
    for text in r.case.expect:
        assert text in r.stderr, f"{text!r} not in {r.stderr!r}"
    assert r.files() == set(r.case.setup), "something was written"
    assert not r.stdout.strip(), r.stdout  # no table: nothing ran
    assert "wrote" not in r.stderr and "[1/" not in r.stderr


@pytest.mark.parametrize("name", list(GOOD))
def test_short_good_run_writes_strict_json(ran, name):
    if name == "screenshots" and not HAVE_CHROMIUM:
        pytest.skip("no Chromium-family browser (Debian: apt-get install chromium)")
    r = ran[f"good_{name}"]
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr and "RuntimeWarning" not in r.stderr, r.stderr
    assert set(WRITES[name]) <= r.files(), (WRITES[name], r.files())
    for rel in WRITES[name]:
        path = r.folder / rel
        assert path.stat().st_size > 0, rel
        if rel.endswith(".json"):
            strict_json(path.read_text())


def test_undefined_metrics_are_null_and_say_why(ran):
    """A run no longer than the 0.5 s settle: the metrics after the settle are null in the JSON, the whole-run
    ones are numbers, and stderr says which and why."""
    r = ran["good_incline"]
    data = strict_json((r.folder / "incline.json").read_text())["qp"]
    assert data["force_rms_N"] is None and data["motion_rms_m"] is None and data["contact_loss"] is None
    assert data["coupling_motion_to_force_N"] is None
    assert isinstance(data["peak_force_N"], float) and data["failed_ticks"] == 0
    assert re.search(r"force_rms_N.* undefined: the run \(0\.5 s\) is not longer than the 0\.5 s settle", r.stderr)
    assert "n/a" in r.stdout
    wall = strict_json((ran["good_wall"].folder / "a/wall.json").read_text())  # 0.6 s: defined
    assert all(isinstance(wall[c]["force_rms_N"], float) for c in ("qp", "khatib"))
    assert "undefined" not in ran["good_wall"].stderr


def test_make_break_short_run_nulls_with_reasons(ran):
    r = ran["good_make_break"]
    data = strict_json((r.folder / "mb.json").read_text())["qp"]
    assert data["press_force_rms_N"] is None and data["slide_motion_rms_m"] is None and data["liftoff_s"] is None
    assert isinstance(data["impact_peak_N"], float)
    assert "ends before the press (1.5-4 s)" in r.stderr and "ends before the slide (2-4 s)" in r.stderr
    assert "liftoff_s is undefined" in r.stderr


def test_refusals_and_nested_results_are_kept(ran):
    multi = strict_json((ran["good_multicontact"].folder / "multicontact.json").read_text())
    assert "refused" in multi["khatib"] and isinstance(multi["qp"]["peak_force_N"], float)
    compare = strict_json((ran["good_compare"].folder / "out/compare.json").read_text())
    assert set(compare) == {"wall"} and set(compare["wall"]) == {"qp"}
    robust = strict_json((ran["good_robustness"].folder / "robustness.json").read_text())
    assert len(robust["wall"]["qp"]) == 8  # 4 uncertainties x force feed-forward / feedback
    report = ran["good_report"].stdout
    assert "#### wall" in report and "| qp | 0.25 |" in report and "refused" in report


def test_studies_write_what_they_ran(ran):
    """The short runs of the studies hold what their flags asked: one sampling cell with its stability verdict and
    boundary, both unknown-surface modes at the tilt, the friction split, one claim row, the campaign's dry-run
    job counts, the legged runs' null torque jump (no contact change in 0.6 s) with its warning."""
    s = strict_json((ran["good_sampling"].folder / "s/sampling.json").read_text())
    (cell,) = s["maps"]["0.5:20"]["period_delay"]["qp"]
    assert cell["cell"]["period_ms"] == 10.0 and isinstance(cell["stability"]["stable"], bool)
    assert s["boundary"]["0.5:20"]["qp"]["cells"] == 1
    u = strict_json((ran["good_unknown_surface"].folder / "u.json").read_text())["controllers"]["qp"]["10"]
    assert set(u) == {"belief", "estimate"} and "estimate_error_deg" in u["estimate"]
    f = strict_json((ran["good_friction"].folder / "f/friction.json").read_text())
    assert set(f["split"]) == {"khatib"} and set(f["tables"]["friction"]) == {"qp", "khatib_friction"}
    (row,) = strict_json((ran["good_claims"].folder / "c/claims.json").read_text())
    assert {"claim", "section", "settled_by", "verdict", "evidence", "numbers"} == set(row)
    assert "120 jobs, 120 to run" in ran["good_campaign"].stdout
    for name, rel in (("quadruped", "q.json"), ("humanoid", "h/humanoid.json")):
        data = strict_json((ran[f"good_{name}"].folder / rel).read_text())["qp"]
        assert data["fell"] is False and data["torque_jump_Nm"] is None
        assert "torque_jump_Nm and torque_jump_rel are undefined: the run (0.6 s) ends before the contact change" \
            in ran[f"good_{name}"].stderr


@pytest.mark.parametrize("name", list(SCRIPTS))
def test_help_shows_every_flag_with_a_default(name, tmp_path, capsys, monkeypatch):
    r = _run_in_process("help", Case(name, ("--help",)), tmp_path, capsys, monkeypatch)
    assert r.returncode == 0, r.stderr
    text = r.stdout
    assert "options:" in text
    options = text.split("options:", 1)[1]
    options = options.split("\n\n")[0]  # up to the epilog
    blocks = {block.split()[0].rstrip(","): block for block in re.split(r"\n(?=  -)", options.strip("\n"))}
    for flag in FLAGS[name]:
        assert flag in blocks, f"{name} --help does not show {flag}"
    for flag, block in blocks.items():
        if flag in ("-h", "--help"):
            continue
        assert "default" in block, f"{name} --help: {flag} does not state its default"
        assert len(block.split()) > 6, f"{name} --help: {flag} has no description"
    for flag in LEFT_OUT.get(name, ()):
        assert flag not in blocks, f"{name} --help shows {flag}, which the README says it does not take"
    if name in ("wall", "compare", "screenshots", "make_break"):
        assert "Output paths:" in text  # the output-path rule


def test_screenshots_without_chromium_creates_no_folder(ran):
    r = ran["screenshots_without_chromium"]
    assert not (r.folder / "img").exists()


def test_bad_claims_creates_no_folder(ran):
    assert not (ran["claims_unknown_claim"].folder / "new").exists()


def test_committed_results_and_pictures_are_untouched(ran):
    before, after = ran["_snapshots"]
    changed = {k for k in set(before) | set(after) if before.get(k) != after.get(k)}
    assert not changed, changed


def test_default_output_folders_are_untracked():
    """compare.py and screenshots.py write into out/ by default, which git ignores."""
    if shutil.which("git") is None:
        pytest.skip("no git")
    ignored = subprocess.run(["git", "check-ignore", "out/compare.json", "out/img/wall.png"], cwd=REPO,
                             capture_output=True, check=False)
    if ignored.returncode == 128:
        pytest.skip("not a git checkout")
    assert ignored.returncode == 0


def test_shared_checks_in_process(tmp_path, capsys):
    """The helpers of scenarios.cli.flags the scripts share: --view-host stays on loopback unless asked, a
    bad argument creates no folder even when an earlier output flag named a new one, good ones create it."""
    from scenarios.cli import flags
    from wbc.view.server import LOOPBACK

    assert flags.LOOPBACK == LOOPBACK == "127.0.0.1"
    parser = flags.scenario_parser("test", 1.0)
    args = flags.parse(parser, ["--view"])
    assert args.view_host == LOOPBACK and args.controller.names == ("qp",) and not args.list
    assert flags.parse(parser, ["--controller", "list"]).list
    assert flags.parse(parser, ["--controller", "all"]).controller.names == flags.COMPARED_NAMES
    with pytest.raises(SystemExit):
        flags.parse(parser, ["--json", str(tmp_path / "new" / "m.json"), "--duration", "-1"])
    assert not (tmp_path / "new").exists()
    with pytest.raises(SystemExit):
        flags.parse(parser, ["--json", str(tmp_path / "new" / "m.json")],
                    check=lambda a: parser.error("argument --x: refused by the script's own check"))
    assert not (tmp_path / "new").exists()  # the script's check runs before any folder is made
    flags.parse(parser, ["--json", str(tmp_path / "new" / "m.json"), "--record", str(tmp_path / "r" / "x.html")])
    assert (tmp_path / "new").is_dir() and (tmp_path / "r").is_dir()
    assert flags.selected_controllers("qp,khatib") == ["qp", "khatib"]  # the old string form still works


def test_strict_json_writer(tmp_path, capsys):
    from scenarios.cli.output import mark_undefined, settle_reason, write_json

    results = {"qp": {"force_rms_N": float("nan"), "peak_force_N": 3.0, "failed_ticks": 0}, "khatib": {"refused": "no"}}
    mark_undefined(results, lambda path: settle_reason(0.5, 0.5))
    assert results["qp"]["force_rms_N"] is None
    err = capsys.readouterr().err
    assert "force_rms_N is undefined: the run (0.5 s) is not longer than the 0.5 s settle" in err and "qp" in err
    write_json(tmp_path / "x.json", {"a": [1.0, float("inf")], "b": {"c": float("nan")}})
    assert strict_json((tmp_path / "x.json").read_text()) == {"a": [1.0, None], "b": {"c": None}}
    assert "undefined" in capsys.readouterr().err  # the writer's safety net still says so
