"""wbc against PlaCo 0.10.2 and TSID 1.9.0 on the same robot, tasks and states, as separate processes.

    python benchmarks/peers_compare.py [--cases panda_contact,panda_free,solo12_com,talos_com] [--ticks 5000]
                                       [--rounds 5] [--peers-dir out/peers] [--out benchmarks/results]

Each case of ``benchmarks/cases.py`` is written once to a case file (the spec of wbc's controller, its
reference tables, the recorded states, the robot's URDF description).  Then every participant replays it in
its own process, one after the other, in ``--rounds`` repeated rounds (A B C D, A B C D, ...): wbc on each path
(``--paths``: the pure-Python tick, and the compiled one when ``wbc._native`` is built) and formulation
(``--formulations``) and back end (``--solvers``, proxsuite by default), through ``benchmarks/tick_worker.py``; PlaCo through
``benchmarks/peers/placo_tick.py`` in ``PEERS_DIR/placo``; TSID through ``benchmarks/peers/tsid_tick.py`` in
``PEERS_DIR/tsid`` (with LD_LIBRARY_PATH at its cmeel.prefix/lib).  Each process warms up on ``--warmup``
ticks, then times every tick (the whole tick: references, model quantities, the QP, the solve, the read-out).
A peer whose venv is missing (``benchmarks/peers/build_peers.sh`` builds them) or that cannot pose a case is
skipped, saying why.

Reported per case: each participant's p50 and p95 per-tick time (the median over rounds of each process's),
the ratios wbc / PlaCo and wbc / TSID (issue 11's targets: <= 0.5 x PlaCo's and <= 0.67 x TSID's), and two
torque comparisons:

  - on the timed problem, max |τ_wbc − τ_peer| (TSID 1.9's Python cannot pose the torque regularisation of
    the cases, so TSID differs by it there);
  - the **equal-problem check** on the first ``--check-ticks`` states: the case without its torque
    regularisation, and with the peers' own Hessian regularisation (1e-8 on [q̈; λ], which both add and cannot
    switch off) posed in wbc as an acceleration and a force regularisation; every participant must agree with
    wbc (python, τ eliminated: ``reference_label``) to ``CHECK_TOL``.

Every remaining difference between the problems is in ``benchmarks/results/PEERS.md``.  Writes
``peers.json`` and ``peers.md`` into ``--out``.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scenarios.cli.flags import output_folder, parse, script_parser
from scenarios.cli.output import progress

from cases import CASES, STATES_CACHE, Prepared, prepare, write_case_file
from options import (add_cache, add_cases, add_formulations, add_out, add_paths, add_rounds, add_solvers, add_ticks,
                     add_warmup, nonnegative_int)
from report import RESULTS, ROOT, Run, markdown_table, native_status, rounds_summary, write
from spec import piece

HERE = Path(__file__).resolve().parent
WORKER = HERE / "tick_worker.py"
PEER_SCRIPTS = {"placo": HERE / "peers" / "placo_tick.py", "tsid": HERE / "peers" / "tsid_tick.py"}
PEER_CASES = tuple(name for name, info in CASES.items() if info.peers)
HIDDEN_REGULARIZATION = 1e-8  # TSID's DEFAULT_HESSIAN_REGULARIZATION and PlaCo's problem.regularization
CHECK_TOL = 1e-6  # N m: the equal-problem check


@dataclass
class Participant:
    """One process kind: a label, the command (without the case and output files) and its environment."""

    label: str
    command: list[str]
    env: dict[str, str]
    skip: str | None = None  # why it cannot run at all
    peer: str | None = None  # "placo" / "tsid"


def peer_participants(peers_dir: Path) -> list[Participant]:
    """PlaCo and TSID from their venvs under ``peers_dir`` (skipped, saying why, where a venv is missing)."""
    out = []
    for peer in ("placo", "tsid"):
        python = peers_dir / peer / "bin" / "python"
        env = dict(os.environ)
        env.pop("PYTHONPATH", None)
        skip = None
        if not python.exists():
            skip = (f"skipped: {peer}'s venv is missing ({python} does not exist; build it with "
                    f"benchmarks/peers/build_peers.sh {peers_dir})")
        elif peer == "tsid":
            libs = sorted((peers_dir / peer).glob("lib/python3*/site-packages/cmeel.prefix/lib"))
            if not libs:
                skip = f"skipped: tsid's venv has no cmeel.prefix/lib under {peers_dir / peer}"
            else:
                env["LD_LIBRARY_PATH"] = str(libs[0]) + (f":{env['LD_LIBRARY_PATH']}" if env.get("LD_LIBRARY_PATH") else "")
        out.append(Participant(peer, [str(python), str(PEER_SCRIPTS[peer])], env, skip, peer))
    return out


def wbc_participants(paths: list[str], formulations: list[str], solvers: list[str]) -> list[Participant]:
    """wbc on each path, formulation and back end (the native path skipped, saying why, when not built)."""
    native_ok, native_why = native_status()
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = []
    for path in paths:
        for formulation in formulations:
            for solver in solvers:
                out.append(Participant(f"wbc {path}/{formulation}/{solver}",
                                       [sys.executable, str(WORKER), "--path", path, "--formulation", formulation,
                                        "--solver", solver, "--expect-tree", str(ROOT)], env,
                                       None if path == "python" or native_ok else native_why))
    return out


def reference_label(participants: list[Participant]) -> str | None:
    """The check's reference: wbc with τ eliminated (the most accurate formulation without a torque cost), the
    pure-Python tick before the compiled one, proxsuite before another back end; else the first wbc participant."""
    wbc = [p.label for p in participants if p.peer is None and not p.skip]
    for wanted in ("wbc python/eliminated/proxsuite", "wbc python/eliminated/", "wbc native/eliminated/proxsuite",
                   "wbc native/eliminated/"):
        for label in wbc:
            if label.startswith(wanted):
                return label
    return wbc[0] if wbc else None


def run_process(p: Participant, case_file: Path, out_file: Path, warmup: int) -> tuple[dict | None, str]:
    """(output arrays, "") or (None, why it did not run: the last line of its stderr)."""
    r = subprocess.run([*p.command[:2], str(case_file), str(out_file), *p.command[2:], "--warmup", str(warmup)],
                       env=p.env, check=False, capture_output=True, text=True, cwd=str(ROOT))
    if r.returncode != 0:
        lines = [x for x in r.stderr.strip().splitlines() if x.strip()]
        return None, (lines[-1] if lines else f"exit status {r.returncode}")
    z = np.load(out_file)
    out = {k: z[k] for k in z.files}
    out["meta"] = json.loads(str(out["meta"]))
    return out, ""


def check_spec(spec: dict) -> dict:
    """The equal-problem variant of a spec: no torque regularisation, and the peers' own 1e-8 on [q̈; λ] posed
    in wbc (``hidden_regularization`` tells the peers that these pieces stand for their own)."""
    s = copy.deepcopy(spec)
    s["tasks"] = [t for t in s["tasks"] if t["kind"] != "TorqueRegularization"]
    h = HIDDEN_REGULARIZATION
    s["tasks"].append(piece("AccelerationRegularization", weight=h, name="peers_hessian_qdd"))
    s["tasks"].append(piece("ForceRegularization", weight=h, name="peers_hessian_forces"))
    s["hidden_regularization"] = h
    return s


def max_dev(a: dict, b: dict, key: str = "tau") -> float | None:
    """max |a[key] − b[key]| over the ticks both solved (None if none, or if the shapes differ)."""
    both = a["ok"] & b["ok"]
    if not both.any() or a[key].shape != b[key].shape:
        return None
    return float(np.abs(a[key][both] - b[key][both]).max())


def compare_case(prepared: Prepared, participants: list[Participant], args: argparse.Namespace, work: Path,
                 reference: str | None) -> dict:
    """The equal-problem check, then the timed rounds, of one case: its JSON entry."""
    name = prepared.name
    allowed = CASES[name].peers
    timed_file = write_case_file(work / "cases" / f"{name}.npz", prepared)
    check_file = write_case_file(work / "cases" / f"{name}-check.npz", prepared,
                                 ticks=min(args.check_ticks, len(prepared.states)), spec=check_spec(prepared.spec))
    outs = work / "out"
    outs.mkdir(parents=True, exist_ok=True)
    why: dict[str, str] = {}
    for p in participants:
        if p.skip:
            why[p.label] = p.skip
        elif p.peer is not None and p.peer not in allowed:
            why[p.label] = f"skipped: {p.peer} is not set up for this case (see PEERS.md)"
    entry: dict = {"robot": prepared.robot.name, "description": prepared.info.description, "participants": {},
                   "check": {"ticks": min(args.check_ticks, len(prepared.states)), "tolerance_Nm": CHECK_TOL,
                             "reference": reference, "max_tau_dev_Nm": {}}}
    # the equal-problem check (untimed)
    check: dict[str, dict] = {}
    if args.check_ticks:
        for p in participants:
            if p.label in why:
                continue
            progress(f"{name}: equal-problem check: {p.label}")
            out, reason = run_process(p, check_file, outs / f"{name}-check-{_slug(p.label)}.npz", 0)
            if out is None:
                why[p.label] = reason
            else:
                check[p.label] = out
        ref = check.get(reference)
        for label, out in check.items():
            if ref is not None and label != reference:
                d = max_dev(out, ref)
                entry["check"]["max_tau_dev_Nm"][label] = d
        entry["check"]["passed"] = {label: d is not None and d <= CHECK_TOL
                                    for label, d in entry["check"]["max_tau_dev_Nm"].items()}
    # the timed rounds
    runs: dict[str, list] = {p.label: [] for p in participants}
    for r in range(args.rounds):
        for p in participants:
            if p.label in why:
                continue
            progress(f"{name}: round {r + 1}/{args.rounds}: {p.label}")
            out, reason = run_process(p, timed_file, outs / f"{name}-{_slug(p.label)}.npz", args.warmup)
            if out is None:
                why[p.label] = reason
                continue
            runs[p.label].append(out)
    for p in participants:
        if p.label in why or not runs[p.label]:
            entry["participants"][p.label] = {"status": "skipped", "reason": why.get(p.label, "did not run")}
            continue
        last = runs[p.label][-1]
        e = {"status": "ok", **rounds_summary(o["total"] for o in runs[p.label]),
             "failed_ticks": int((~last["ok"]).sum()),
             "notes": last["meta"].get("notes", []), "left_out": last["meta"].get("left_out", []),
             "versions": {k: last["meta"][k] for k in ("placo", "tsid", "pinocchio", "python", "wbc", "path_ran")
                          if k in last["meta"]}}
        entry["participants"][p.label] = e
    # ratios and the timed problem's torque differences
    done = {label: runs[label][-1] for label, e in entry["participants"].items() if e["status"] == "ok"}
    for label, e in entry["participants"].items():
        if e["status"] != "ok" or not label.startswith("wbc"):
            continue
        for peer in ("placo", "tsid"):
            pe = entry["participants"].get(peer, {})
            if pe.get("status") == "ok":
                e[f"ratio_to_{peer}"] = e["p50_us"] / pe["p50_us"]
                e[f"ratio_to_{peer}_p95"] = e["p95_us"] / pe["p95_us"]
                e[f"best_ratio_to_{peer}"] = e["p50_best_us"] / pe["p50_best_us"]
                mine, theirs = e["p50_per_round_us"], pe["p50_per_round_us"]
                if len(mine) == len(theirs):  # each round's two processes ran minutes apart at most: a drift of the
                    # machine's speed between rounds cancels in their ratio
                    e[f"paired_ratio_to_{peer}"] = float(np.median(np.divide(mine, theirs)))
                e[f"max_tau_dev_to_{peer}_Nm"] = max_dev(done[label], done[peer])
    return entry


def _slug(label: str) -> str:
    """A participant's label as a file-name part."""
    return label.replace(" ", "_").replace("/", "-")


def markdown(run: Run, data: dict) -> list[str]:
    """The markdown report: the run\'s header, then the tables."""
    s = data["settings"]
    lines = run.markdown_header("wbc against PlaCo and TSID (benchmarks/peers_compare.py)")
    lines += [f"{s['ticks']} ticks per process, {s['rounds']} rounds (one process per participant per round, in "
              f"turn), warm-up {s['warmup']}. p50 / p95: the median over rounds of "
              "each process's per-tick percentile (µs); wbc / peer: the ratio of those medians; paired: the median "
              "over rounds of each round's ratio (robust to the machine's speed drifting between rounds); best: "
              "the fastest round's p50 of each, and their ratio (the machine alternated between two speeds). "
              "Targets (issue 11): wbc <= 0.5 x PlaCo, <= 0.67 x TSID. "
              f"Equal-problem check: {s['check_ticks']} ticks, tolerance {CHECK_TOL:g} N m against {s['reference']}. "
              "Differences between the problems: PEERS.md.", ""]
    rows, notes = [], []
    for case, r in data["cases"].items():
        for label, e in r["participants"].items():
            if e["status"] != "ok":
                notes.append(f"- {case}, {label}: {e['reason']}")
                continue
            rows.append([case, label, e["p50_us"], e["p95_us"], e["p50_best_us"], e.get("ratio_to_placo"),
                         e.get("ratio_to_tsid"), e.get("paired_ratio_to_placo"), e.get("paired_ratio_to_tsid"),
                         e.get("best_ratio_to_placo"), e.get("best_ratio_to_tsid"), e.get("max_tau_dev_to_placo_Nm"),
                         e.get("max_tau_dev_to_tsid_Nm"), r["check"]["max_tau_dev_Nm"].get(label), e["failed_ticks"]])
        c = r["check"]
        if c.get("passed"):
            verdicts = ", ".join(f"{k} {'agrees' if ok else 'DIFFERS'} ({c['max_tau_dev_Nm'][k]:.2g} N m)"
                                 if c["max_tau_dev_Nm"][k] is not None else f"{k} n/a" for k, ok in c["passed"].items())
            notes.append(f"- {case}: equal-problem check against {c['reference']}: {verdicts}")
        for label, e in r["participants"].items():
            if e.get("left_out"):
                notes.append(f"- {case}, {label} left out: {'; '.join(e['left_out'])}")
    lines += markdown_table(["case", "participant", "p50", "p95", "best p50", "wbc / PlaCo", "wbc / TSID",
                             "paired wbc / PlaCo", "paired wbc / TSID", "best wbc / PlaCo", "best wbc / TSID",
                             "max abs Δτ to PlaCo",
                             "max abs Δτ to TSID", "check abs Δτ", "failed"], rows)
    return lines + ([""] + notes if notes else [])


def parser() -> argparse.ArgumentParser:
    """The command line (each flag checked when parsed)."""
    p = script_parser(__doc__)
    add_cases(p, PEER_CASES, default=",".join(PEER_CASES))
    add_ticks(p, 5000)
    add_rounds(p, 5, "rounds of one process per participant")
    add_warmup(p)
    add_paths(p)
    add_formulations(p)
    add_solvers(p, default="proxsuite", controller=True)
    p.add_argument("--check-ticks", type=nonnegative_int, default=300, metavar="N",
                   help="ticks of the equal-problem check, >= 0 (0: no check; default: %(default)s)")
    p.add_argument("--peers-dir", default=str(ROOT / "out" / "peers"), metavar="DIR",
                   help="the folder holding the peers' venvs placo/ and tsid/ (default: %(default)s)")
    p.add_argument("--work-dir", type=output_folder(), default=str(ROOT / "out" / "bench" / "peers"), metavar="DIR",
                   help="where the case files and the processes' outputs go (default: %(default)s)")
    add_out(p, RESULTS)
    add_cache(p)
    return p


def main(argv: list[str] | None = None) -> dict:
    """Run the benchmark (see the module docstring) and return its JSON data."""
    p = parser()
    args = parse(p, argv)
    if Path(args.peers_dir).exists() and not Path(args.peers_dir).is_dir():
        p.error(f"argument --peers-dir: invalid value {args.peers_dir!r}: it is a file; need a folder")
    run = Run("benchmarks/peers_compare.py", argv)
    participants = wbc_participants(args.paths, args.formulations, args.solvers) + peer_participants(Path(args.peers_dir))
    reference = reference_label(participants)
    data = {"settings": {"ticks": args.ticks, "rounds": args.rounds, "warmup": args.warmup, "cases": args.cases,
                         "paths": args.paths, "formulations": args.formulations, "solvers": args.solvers,
                         "reference": reference,
                         "check_ticks": args.check_ticks, "peers_dir": str(Path(args.peers_dir).resolve()),
                         "targets": {"wbc_over_placo": 0.5, "wbc_over_tsid": 0.67}},
            "cases": {}}
    for name in args.cases:
        prepared = prepare(name, args.ticks, cache=None if args.no_cache else STATES_CACHE)
        data["cases"][name] = compare_case(prepared, participants, args, Path(args.work_dir), reference)
    run.finish()
    data = {**run.header(), **data}
    json_path, md_path = write(args.out, "peers", data, markdown(run, data))
    print("\n".join(markdown(run, data)))
    progress(f"wrote {json_path} and {md_path}")
    return data


if __name__ == "__main__":
    main()
