"""The pure-Python tick of this tree against the one of an older commit, same problems, same run.

    python benchmarks/old_vs_new.py [--old-commit 884ef99] [--ticks 5000] [--rounds 5] [--cases all]
                                    [--configs full:proxsuite,eliminated:proxsuite] [--out benchmarks/results]

Issue 11's target: the pure-Python path at least 3x faster than at the session's start (commit 884ef99) on
every case.  The old code is checked out as a git worktree of the pinned commit into
``out/bench/old_vs_new/tree-<commit>`` (``git worktree add --detach``; reused when it is already there at that
commit; ``--old-tree`` names an existing checkout instead).  Each case of ``benchmarks/cases.py`` that the
old vocabulary can pose (``old_vocabulary``: no CoM task, no surface contact) is written once to a case file;
then ``benchmarks/tick_worker.py`` replays it in separate processes, the old tree's (``PYTHONPATH`` at the
worktree, checked) and this tree's in every configuration of ``--configs``, interleaved: round 1 old, new…,
round 2 old, new…  Each process warms up, resets and times every tick (see the worker).

Reported per case: the median over rounds of each process's p50 (and p95) per-tick time, the split, the
ratio old / new for each new configuration (the target is >= 3), and the largest torque difference between
old and new (the same problem: it should be at solver precision).  Writes ``old_vs_new.json`` and
``old_vs_new.md`` into ``--out``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from scenarios.cli.flags import existing_folder, output_folder, parse, script_parser
from scenarios.cli.output import progress

from cases import CASES, STATES_CACHE, prepare, write_case_file
from options import add_cache, add_cases, add_out, add_rounds, add_ticks, add_warmup, name_list
from report import RESULTS, ROOT, Run, markdown_table, rounds_summary, summary, write
from spec import OLD_KINDS, kinds_used

DEFAULT_COMMIT = "884ef99"  # the session's start (issue 11's "today")
WORKER = Path(__file__).resolve().with_name("tick_worker.py")
NEW_CONFIGS = ("full:proxsuite", "eliminated:proxsuite", "full:daqp_direct", "eliminated:daqp_direct")
OLD_CASES = tuple(name for name, info in CASES.items() if info.old_vocabulary)


def git(*args: str, cwd: Path = ROOT) -> str:
    """The output of ``git -C cwd ARGS`` (CalledProcessError if git fails)."""
    return subprocess.run(["git", "-C", str(cwd), *args], capture_output=True, text=True, check=True).stdout.strip()


def resolve_commit(parser_: argparse.ArgumentParser, commit: str) -> str:
    """The full hash of ``commit`` (a parser error naming --old-commit if git does not know it)."""
    try:
        return git("rev-parse", "--verify", f"{commit}^{{commit}}")
    except (OSError, subprocess.CalledProcessError):
        parser_.error(f"argument --old-commit: invalid value {commit!r}: need a commit of this repository "
                      "(git rev-parse does not know it)")  # exits
        return ""


def old_worktree(sha: str, work_dir: Path) -> Path:
    """A worktree of ``sha`` under ``work_dir`` (created, or reused if it is there at that commit)."""
    tree = work_dir / f"tree-{sha[:12]}"
    if tree.exists():
        head = git("rev-parse", "HEAD", cwd=tree)
        if head != sha:
            raise RuntimeError(f"{tree} is at {head}, not {sha}: remove it (git worktree remove {tree})")
        return tree
    work_dir.mkdir(parents=True, exist_ok=True)
    progress(f"git worktree add --detach {tree} {sha}")
    git("worktree", "add", "--detach", str(tree), sha)
    return tree


#: how a worker on another tree starts: without the editable-install finders of this tree's venv (setuptools'
#: and scikit-build-core's map ``wbc`` to this checkout whatever PYTHONPATH says; the worker's --expect-tree
#: would then refuse to run), the worker's folder on the path for its sibling ``spec``, then the worker itself
ISOLATED = ("import os, runpy, sys; "
            "sys.meta_path[:] = [f for f in sys.meta_path if not any(w in getattr(f, '__name__', type(f).__name__) "
            "for w in ('Editable', 'Redirecting'))]; "
            "worker = sys.argv[1]; sys.argv = sys.argv[1:]; sys.path.insert(0, os.path.dirname(worker)); "
            "runpy.run_path(worker, run_name='__main__')")


def python_on(script: Path | str, isolated: bool) -> list[str]:
    """The command that runs ``script`` with this interpreter, ``isolated`` from this tree's editable install
    when it is to import another checkout (``ISOLATED``)."""
    return [sys.executable, "-c", ISOLATED, str(script)] if isolated else [sys.executable, str(script)]


def failure(r: subprocess.CompletedProcess) -> str:
    """Why a process failed: the last line of its stderr, or its exit status."""
    return (r.stderr.strip().splitlines() or [f"exit status {r.returncode}"])[-1]


def add_old_tree_flags(p: argparse.ArgumentParser, baseline: str, work: str) -> None:
    """--old-commit (``baseline``: what of it is compared), --old-tree and --work-dir (``work``: what goes there)."""
    p.add_argument("--old-commit", default=DEFAULT_COMMIT, metavar="COMMIT",
                   help=f"the commit whose {baseline} is the baseline (default: %(default)s, the session's start)")
    p.add_argument("--old-tree", type=existing_folder, default=None, metavar="DIR",
                   help="an existing checkout of the old code to use instead of a worktree of --old-commit")
    p.add_argument("--work-dir", type=output_folder(), default=str(ROOT / "out" / "bench" / "old_vs_new"),
                   metavar="DIR", help=f"where {work} go (default: %(default)s)")


def old_tree(p: argparse.ArgumentParser, args: argparse.Namespace) -> tuple[Path, str | None]:
    """The old checkout (``--old-tree``, else the worktree of ``--old-commit`` under ``--work-dir``, made if
    missing) and the commit it is at (None if it is not a git checkout)."""
    sha = resolve_commit(p, args.old_commit) if args.old_tree is None else None
    tree = Path(args.old_tree).resolve() if args.old_tree else old_worktree(sha, Path(args.work_dir))
    return tree, git("rev-parse", "HEAD", cwd=tree) if (tree / ".git").exists() else None


def run_worker(tree: Path, case_file: Path, out_file: Path, formulation: str, solver: str, warmup: int,
               isolated: bool) -> tuple[dict | None, str]:
    """One worker process on ``tree`` (``isolated``: another checkout than this one, see ``ISOLATED``): (its
    output arrays, "") or (None, why it did not run)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    cmd = [*python_on(WORKER, isolated), str(case_file), str(out_file), "--formulation", formulation,
           "--solver", solver, "--warmup", str(warmup), "--expect-tree", str(tree)]
    r = subprocess.run(cmd, env=env, check=False, capture_output=True, text=True, cwd=str(tree))
    if r.returncode != 0:
        return None, failure(r)
    z = np.load(out_file)
    return {k: z[k] for k in z.files}, ""


def parser() -> argparse.ArgumentParser:
    """The command line (each flag checked when parsed)."""
    p = script_parser(__doc__)
    add_old_tree_flags(p, "pure-Python tick", "the worktree, the case files and the workers' outputs")
    add_ticks(p, 5000)
    add_rounds(p, 5, "rounds of one process per configuration, interleaved")
    add_warmup(p)
    add_cases(p, OLD_CASES, all_means="every case the old vocabulary can pose")
    p.add_argument("--configs", type=name_list(NEW_CONFIGS, "configuration"), default=",".join(NEW_CONFIGS[:2]),
                   metavar="LIST", help="this tree's configurations, formulation:back end, among "
                                        f"{', '.join(NEW_CONFIGS)}, or 'all' (default: %(default)s); the old tree "
                                        "runs full:proxsuite, all it has")
    add_out(p, RESULTS)
    add_cache(p)
    return p


def main(argv: list[str] | None = None) -> dict:
    """Run the benchmark (see the module docstring) and return its JSON data."""
    p = parser()
    args = parse(p, argv)
    run = Run("benchmarks/old_vs_new.py", argv)
    work = Path(args.work_dir)
    tree, old_head = old_tree(p, args)
    participants = [("old", tree, "full", "proxsuite")] + [
        (f"new {c}", ROOT, *c.split(":")) for c in args.configs]
    results = {"settings": {"ticks": args.ticks, "rounds": args.rounds, "warmup": args.warmup, "cases": args.cases,
                            "configs": args.configs, "old_tree": str(tree), "old_commit": old_head or args.old_commit,
                            "target_ratio": 3.0}, "cases": {}}
    for name in args.cases:
        prepared = prepare(name, args.ticks, cache=None if args.no_cache else STATES_CACHE)
        extra = [k for k in kinds_used(prepared.spec) if k not in OLD_KINDS]
        if extra:
            results["cases"][name] = {"status": "skipped", "reason": f"the old vocabulary has no {', '.join(extra)}"}
            continue
        case_file = write_case_file(work / "cases" / f"{name}.npz", prepared)
        (work / "out").mkdir(parents=True, exist_ok=True)
        per: dict[str, list] = {label: [] for label, *_ in participants}
        why: dict[str, str] = {}
        for r in range(args.rounds):
            for label, root, formulation, solver in participants:
                if label in why:
                    continue
                progress(f"{name}: round {r + 1}/{args.rounds}: {label}")
                out_file = work / "out" / f"{name}-{label.replace(' ', '_').replace(':', '_')}.npz"
                out, reason = run_worker(root, case_file, out_file, formulation, solver, args.warmup,
                                         isolated=root != ROOT)
                if out is None:
                    why[label] = reason
                    continue
                per[label].append(out)
        results["cases"][name] = summarise(per, why)
    run.finish()
    data = {**run.header(), **results}
    json_path, md_path = write(args.out, "old_vs_new", data, markdown(run, data))
    print("\n".join(markdown(run, data)))
    progress(f"wrote {json_path} and {md_path}")
    return data


def summarise(per: dict[str, list], why: dict[str, str]) -> dict:
    """Per participant: the median over rounds of its p50 and p95 (µs) and of its parts' p50; ratios old/new;
    the torque difference from the old tree's."""
    entry = {"status": "ok", "participants": {}}
    old = per.get("old") or []
    for label, outs in per.items():
        if label in why or not outs:
            entry["participants"][label] = {"status": "skipped", "reason": why.get(label, "no run")}
            continue
        e = {"status": "ok", **rounds_summary(o["total"] for o in outs),
             "failed_ticks": int(max((~o["ok"]).sum() for o in outs)),
             "parts_p50_us": {part: float(np.median([summary(o[part])["p50"] for o in outs]))
                              for part in ("update", "assembly", "solve")}}
        if old and label != "old":
            both = old[-1]["ok"] & outs[-1]["ok"]
            e["max_tau_dev_to_old_Nm"] = float(np.abs(old[-1]["tau"][both] - outs[-1]["tau"][both]).max())
        entry["participants"][label] = e
    base = entry["participants"].get("old", {})
    for label, e in entry["participants"].items():
        if label != "old" and e.get("status") == "ok" and base.get("status") == "ok":
            e["ratio_old_over_new"] = base["p50_us"] / e["p50_us"]
            e["best_ratio_old_over_new"] = base["p50_best_us"] / e["p50_best_us"]  # each tree's fastest round
            e["meets_3x"] = bool(e["ratio_old_over_new"] >= 3.0)
    return entry


def markdown(run: Run, data: dict) -> list[str]:
    """The markdown report: the run\'s header, then the tables."""
    s = data["settings"]
    lines = run.markdown_header("Old vs new pure-Python tick (benchmarks/old_vs_new.py)")
    lines += [f"Old: {s['old_tree']} at {s['old_commit']}; {s['ticks']} ticks, {s['rounds']} interleaved rounds of one "
              "process each. Times: the median over rounds of each process's per-tick p50 / p95 (µs); best p50: the "
              "fastest round's (the machine's speed may change between rounds). Target: old / new >= 3.", ""]
    rows, notes = [], []
    for case, r in data["cases"].items():
        if r["status"] != "ok":
            notes.append(f"- {case}: {r['reason']}")
            continue
        for label, e in r["participants"].items():
            if e["status"] != "ok":
                notes.append(f"- {case} {label}: {e['reason']}")
                continue
            parts = e["parts_p50_us"]
            rows.append([case, label, e["p50_us"], e["p95_us"], e["p50_best_us"], parts["update"], parts["assembly"],
                         parts["solve"], e.get("ratio_old_over_new"), e.get("best_ratio_old_over_new"),
                         e.get("max_tau_dev_to_old_Nm"), e["failed_ticks"]])
    lines += markdown_table(["case", "tree configuration", "p50", "p95", "best p50", "update", "assembly", "solve",
                             "old / new", "best old / best new", "max abs Δτ to old (N m)", "failed"], rows)
    return lines + ([""] + notes if notes else [])


if __name__ == "__main__":
    main()
