"""The wall time of a whole scenario run, ``scenarios/compare.py``, in this tree and in an older commit's.

    python benchmarks/scenario_time.py [--old-commit 884ef99] [--rounds 2] [--duration 5]
                                       [--scenarios wall,wipe,wipe_demanding] [--out benchmarks/results]

Issue 11 asks for the whole scenarios' wall time before and after.  Both trees run the same command line —
the same controllers (``--controller``, by default the ten that both trees have: the QP and the nine laws of
884ef99), scenarios and simulated seconds, each writing its files into its own folder under ``--work-dir`` —
as separate processes, interleaved: round 1 old, new; round 2 old, new…  The old tree is a git worktree of
the commit (``benchmarks/old_vs_new.py`` makes and reuses it) run without this tree's editable install.  What
is timed is the whole process: imports, model loading, the MuJoCo simulation (2 kHz on the Panda), every
controller's ticks, the metrics and the plots.  Only the QP's tick changed between the trees, and the QP is
one controller of ten: the ratio says what that is worth to a user's whole run, not what the tick gained.

Writes ``scenario_time.json`` and ``scenario_time.md`` into ``--out``: per round and per tree the seconds,
the median per tree, and old / new.
"""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

import numpy as np

from scenarios.cli.flags import parse, positive_float, script_parser
from scenarios.cli.output import progress

from old_vs_new import add_old_tree_flags, failure, old_tree, python_on
from options import add_out, add_rounds, name_list
from report import RESULTS, ROOT, Run, markdown_table, write

#: the controllers both trees have (884ef99's qp and nine laws; the names are the same in this tree)
COMMON_CONTROLLERS = ("qp", "raibert_craig", "fisher_mujtaba", "khatib", "yoshikawa", "west_asada", "aghili",
                      "aghili_force", "mistry_righetti", "qr_id")
COMMON_SCENARIOS = ("wall", "wipe", "wipe_demanding")  # compare.py's scenarios in both trees
SCRIPT = "scenarios/compare.py"


def parser():
    """The command line (each flag checked when parsed)."""
    p = script_parser(__doc__)
    add_old_tree_flags(p, "compare.py", "the worktree and the runs' outputs")
    add_rounds(p, 2, "rounds of one run per tree, interleaved")
    p.add_argument("--duration", type=positive_float("s"), default=5.0, metavar="SECONDS",
                   help="simulated seconds per run, passed to compare.py (default: %(default)s)")
    p.add_argument("--scenarios", type=name_list(COMMON_SCENARIOS, "scenario"), default=",".join(COMMON_SCENARIOS),
                   metavar="NAMES", help=f"passed to compare.py: among {', '.join(COMMON_SCENARIOS)}, or 'all' "
                                         "(default: %(default)s)")
    p.add_argument("--controller", type=name_list(COMMON_CONTROLLERS, "controller"), default="all", metavar="NAMES",
                   help=f"passed to compare.py: among the controllers both trees have ({', '.join(COMMON_CONTROLLERS)}),"
                        " or 'all' (default: %(default)s)")
    add_out(p, RESULTS)
    return p


def imported_from(tree: Path, work: Path, isolated: bool) -> str:
    """The folder that a process started on ``tree`` as ``run_compare`` starts it imports ``wbc`` from."""
    script = work / "imported_from.py"
    script.parent.mkdir(parents=True, exist_ok=True)
    script.write_text("import os, wbc\nprint(os.path.dirname(os.path.dirname(os.path.abspath(wbc.__file__))))\n")
    r = subprocess.run(python_on(script, isolated), env=dict(os.environ, PYTHONPATH=str(tree)), check=False,
                       capture_output=True, text=True, cwd=str(tree))
    return r.stdout.strip()


def run_compare(tree: Path, out_dir: Path, args, isolated: bool) -> tuple[float | None, str]:
    """One ``compare.py`` process on ``tree``: (its wall time in s, "") or (None, why it failed)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, PYTHONPATH=str(tree), MPLBACKEND="Agg")
    cmd = [*python_on(tree / SCRIPT, isolated), "--controller", ",".join(args.controller),
           "--scenarios", ",".join(args.scenarios), "--duration", str(args.duration), "--out", str(out_dir)]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, env=env, check=False, capture_output=True, text=True, cwd=str(tree))
    seconds = time.perf_counter() - t0
    if r.returncode != 0:
        return None, failure(r)
    return seconds, ""


def main(argv: list[str] | None = None) -> dict:
    """Run the benchmark (see the module docstring) and return its JSON data."""
    p = parser()
    args = parse(p, argv)
    run = Run("benchmarks/scenario_time.py", argv)
    work = Path(args.work_dir)
    tree, old_head = old_tree(p, args)
    for root in (tree, ROOT):  # each process must run its own tree's wbc
        where = imported_from(root, work, isolated=root != ROOT)
        if Path(where or "/nonexistent").resolve() != root.resolve():
            raise SystemExit(f"a run in {root} imports wbc from {where or 'nowhere'}: check PYTHONPATH")
    seconds: dict[str, list[float]] = {"old": [], "new": []}
    failed: dict[str, str] = {}
    for r in range(args.rounds):
        for label, root in (("old", tree), ("new", ROOT)):
            if label in failed:
                continue
            progress(f"round {r + 1}/{args.rounds}: {label} ({root})")
            s, why = run_compare(root, work / "compare" / label, args, isolated=root != ROOT)
            if s is None:
                failed[label] = why
            else:
                seconds[label].append(s)
    run.finish()
    medians = {k: float(np.median(v)) if v else None for k, v in seconds.items()}
    ratio = medians["old"] / medians["new"] if medians["old"] and medians["new"] else None
    data = {**run.header(),
            "settings": {"rounds": args.rounds, "duration_s": args.duration, "scenarios": ",".join(args.scenarios),
                         "controller": ",".join(args.controller), "old_tree": str(tree), "old_commit": old_head or args.old_commit},
            "seconds": seconds, "median_s": medians, "old_over_new": ratio, "failed": failed}
    lines = run.markdown_header("Whole-scenario wall time (benchmarks/scenario_time.py)")
    lines += [f"`scenarios/compare.py --controller {','.join(args.controller)} --scenarios {','.join(args.scenarios)} --duration "
              f"{args.duration:g}` in the old tree ({tree}, {old_head or args.old_commit}) and in this one, "
              f"{args.rounds} interleaved rounds; wall time of the whole process (s).", ""]
    rows = [(label, *[f"{x:.1f}" for x in seconds[label]], medians[label]) for label in ("old", "new")]
    lines += markdown_table(["tree", *[f"round {k + 1}" for k in range(args.rounds)], "median"], rows)
    lines += ["", f"old / new: {ratio:.3g}" if ratio else "old / new: n/a"]
    lines += [f"- {label} failed: {why}" for label, why in failed.items()]
    json_path, md_path = write(args.out, "scenario_time", data, lines)
    print("\n".join(lines))
    progress(f"wrote {json_path} and {md_path}")
    return data


if __name__ == "__main__":
    main()
