"""The benchmark scripts run end to end on a few ticks, and their JSON says what the full runs rely on.

Each script runs as a separate process, as it is meant to (``python benchmarks/NAME.py``), with a tiny tick
count, its trajectories recorded afresh (``--no-cache``) and its results written into a temporary folder.  The
checks are on structure and numbers that do not depend on the machine: the two formulations give the same
torques (1e-6 N m), the back ends agree, the old-vs-new runner replays the same problem in both trees, the
exported QPs replay to their stored solutions.  No timing is asserted.  The peers (PlaCo, TSID) are not
built here: ``peers_compare.py`` is run with a missing peers folder and must skip them, saying why.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks"
SKIPPED_NATIVE = "skipped: the native module is not built"


def run(script: str, *args: str, expect: int = 0) -> subprocess.CompletedProcess:
    """Run ``benchmarks/SCRIPT`` with ``args`` from the repository root; assert its exit status."""
    r = subprocess.run([sys.executable, str(BENCH / script), *args], check=False, capture_output=True, text=True, cwd=str(ROOT),
                       timeout=300)
    assert r.returncode == expect, f"{script} exited {r.returncode}:\n{r.stderr[-3000:]}"
    return r


def load(path: Path) -> dict:
    """A JSON file."""
    return json.loads(path.read_text())


def test_tick_splits_agree_and_record_the_machine(tmp_path: Path) -> None:
    run("tick.py", "--ticks", "20", "--warmup", "5", "--rounds", "2", "--cases", "panda_contact",
        "--solvers", "proxsuite,daqp_direct,quadprog", "--no-cache", "--out", str(tmp_path))
    data = load(tmp_path / "tick.json")
    assert (tmp_path / "tick.md").read_text().startswith("# Per-tick cost")
    assert data["machine"]["cpu"] and data["machine"]["cores"] >= 1 and "load_average_start" in data["machine"]
    assert "benchmarks/tick.py" in data["command"] and data["versions"]["pin"]
    case = data["cases"]["panda_contact"]
    assert case["problem"]["full"]["variables"] == 17 and case["problem"]["eliminated"]["variables"] == 10
    runs = {(r["path"], r["formulation"], r["solver"]): r for r in case["runs"]}
    assert len(runs) == 2 * 2 * 3
    for (path, formulation, solver), r in runs.items():
        if r["status"] != "ok":
            assert path == "native" and r["reason"].startswith("skipped:"), r
            continue
        assert r["ticks"] == 20 and r["failed_ticks"] == 0
        for part in ("total", "update", "assembly", "solve", "rest"):
            assert set(r["us"][part]) == {"p50", "p95", "p99", "max", "mean"}
        assert r["us"]["total"]["p50"] > 0
        assert r["max_tau_dev_full_vs_eliminated_Nm"] <= 1e-6, (path, solver)
        assert r["max_tau_dev_to_baseline_Nm"] <= 1e-6, (path, formulation, solver)
    assert runs[("python", "full", "proxsuite")]["ratio_to_baseline"] == 1.0
    if not data["native"]["available"]:
        assert all(runs[k]["reason"] == SKIPPED_NATIVE for k in runs if k[0] == "native")


def test_scaling_series_and_plot(tmp_path: Path) -> None:
    run("scaling.py", "--ticks", "12", "--warmup", "2", "--rounds", "1", "--series", "facets", "--paths", "python",
        "--formulations", "full",
        "--no-cache", "--out", str(tmp_path))
    data = load(tmp_path / "scaling.json")
    facets = [(p["line"], p["x"]) for p in data["points"]]
    assert ("panda_contact", 3.0) in facets and ("solo12_com", 16.0) in facets
    for p in data["points"]:
        n = int(p["x"])
        contacts = 1 if p["line"] == "panda_contact" else 4
        assert p["problem"]["full"]["inequalities"] == contacts * (1 + n) + (7 if contacts == 1 else 12)
        assert all(r["status"] == "ok" and r["failed_ticks"] == 0 for r in p["runs"])
    assert (tmp_path / "scaling.png").stat().st_size > 10_000


def test_old_vs_new_replays_the_same_problem_in_both_trees(tmp_path: Path) -> None:
    # this tree as the "old" one: the machinery (case file, PYTHONPATH, tree check, interleaving) without a worktree
    run("old_vs_new.py", "--old-tree", str(ROOT), "--ticks", "10", "--warmup", "2", "--rounds", "1",
        "--cases", "panda_free", "--configs", "full:proxsuite,eliminated:proxsuite", "--no-cache",
        "--work-dir", str(tmp_path / "work"), "--out", str(tmp_path))
    data = load(tmp_path / "old_vs_new.json")
    parts = data["cases"]["panda_free"]["participants"]
    assert set(parts) == {"old", "new full:proxsuite", "new eliminated:proxsuite"}
    assert all(p["status"] == "ok" and p["rounds"] == 1 for p in parts.values())
    assert parts["new full:proxsuite"]["max_tau_dev_to_old_Nm"] == 0.0
    assert parts["new eliminated:proxsuite"]["max_tau_dev_to_old_Nm"] <= 1e-6
    assert parts["new full:proxsuite"]["ratio_old_over_new"] > 0


def test_scenario_time_runs_compare_in_both_trees(tmp_path: Path) -> None:
    # this tree as the "old" one again: the command, the tree check and the interleaving, on a 0.1 s run
    run("scenario_time.py", "--old-tree", str(ROOT), "--rounds", "1", "--duration", "0.1", "--scenarios", "wall",
        "--controller", "qp,khatib", "--work-dir", str(tmp_path / "work"), "--out", str(tmp_path))
    data = load(tmp_path / "scenario_time.json")
    assert not data["failed"] and len(data["seconds"]["old"]) == len(data["seconds"]["new"]) == 1
    assert data["old_over_new"] > 0
    for tree in ("old", "new"):  # each run wrote compare.py's own output
        assert load(tmp_path / "work" / "compare" / tree / "compare.json")


def test_export_and_replay_qps(tmp_path: Path) -> None:
    data_dir = tmp_path / "data"
    run("export_qps.py", "--cases", "panda_contact", "--ticks", "6", "--stride", "2", "--no-cache",
        "--out-dir", str(data_dir))
    files = sorted(p.name for p in data_dir.glob("*.npz"))
    assert files == ["panda_contact-eliminated.npz", "panda_contact-full.npz"]
    z = np.load(data_dir / "panda_contact-full.npz")
    assert z["H_upper"].shape == (6, 17 * 18 // 2) and z["A"].shape == (6, 10, 17) and bool(z["C_constant"])
    assert list(z["tick"]) == [0, 2, 4, 6, 8, 10] and z["ok"].all()
    run("replay_qps.py", "--data", str(data_dir), "--solvers", "proxsuite,daqp_direct,clarabel", "--repeat", "1",
        "--out", str(tmp_path))
    replay = load(tmp_path / "replay_qps.json")
    for name in files:
        for solver, r in replay["files"][name]["solvers"].items():
            assert r["failed"] == 0, (name, solver)
            assert r["max_x_dev"] <= 1e-5 and r["max_eq_residual"] <= 1e-7 and r["max_bound_violation"] <= 1e-7, \
                (name, solver, r)


def test_committed_qp_data_set_replays(tmp_path: Path) -> None:
    files = sorted((BENCH / "data").glob("*.npz"))
    if not files:
        pytest.skip("benchmarks/data/ holds no exported QPs")
    assert sum(f.stat().st_size for f in files) <= 5_500_000
    run("replay_qps.py", "--data", str(BENCH / "data"), "--solvers", "proxsuite,daqp_direct", "--ticks", "3",
        "--repeat", "1", "--out", str(tmp_path))
    replay = load(tmp_path / "replay_qps.json")
    assert set(replay["files"]) == {f.name for f in files}
    for name, entry in replay["files"].items():
        for solver, r in entry["solvers"].items():
            assert r["failed"] == 0 and r["max_x_dev"] <= 1e-4, (name, solver, r)


def test_peers_compare_skips_missing_peers(tmp_path: Path) -> None:
    run("peers_compare.py", "--cases", "panda_free", "--ticks", "10", "--warmup", "2", "--rounds", "1",
        "--check-ticks", "5", "--paths", "python", "--formulations", "eliminated",
        "--peers-dir", str(tmp_path / "no-peers"), "--work-dir", str(tmp_path / "work"), "--no-cache",
        "--out", str(tmp_path))
    data = load(tmp_path / "peers.json")
    parts = data["cases"]["panda_free"]["participants"]
    assert parts["wbc python/eliminated/proxsuite"]["status"] == "ok"
    for peer in ("placo", "tsid"):
        assert parts[peer]["status"] == "skipped" and "venv is missing" in parts[peer]["reason"]
        assert "build_peers.sh" in parts[peer]["reason"]
    run("headline.py", "--results", str(tmp_path))
    assert "panda_free: wbc python/eliminated/proxsuite" in (tmp_path / "headline.md").read_text()


BAD_ARGUMENTS = [  # (script module, argv, the flag its error must name, the bad value)
    ("tick", ["--ticks", "0"], "--ticks", "'0'"),
    ("tick", ["--cases", "panda,nope"], "--cases", "nope"),
    ("tick", ["--ticks", "3", "--rounds", "4"], "--rounds", "4"),
    ("scaling", ["--series", "mass"], "--series", "mass"),
    ("old_vs_new", ["--old-commit", "no-such-commit"], "--old-commit", "no-such-commit"),
    ("old_vs_new", ["--configs", "full:cplex"], "--configs", "full:cplex"),
    ("export_qps", ["--stride", "-1"], "--stride", "-1"),
    ("replay_qps", ["--solvers", "cplex"], "--solvers", "cplex"),
    ("peers_compare", ["--cases", "talos_corners"], "--cases", "talos_corners"),
    ("peers_compare", ["--check-ticks", "x"], "--check-ticks", "x"),
    ("tick_worker", ["case.npz", "out.npz", "--path", "gpu"], "--path", "gpu"),
    ("scenario_time", ["--duration", "0"], "--duration", "'0'"),
    ("scenario_time", ["--controller", "qp,stiffness"], "--controller", "stiffness"),
    ("scenario_time", ["--old-commit", "no-such-commit"], "--old-commit", "no-such-commit"),
]
PROBE = """
import contextlib, io, json, sys
sys.path.insert(0, "benchmarks")
import importlib
out = []
for module, argv, flag, value in json.loads(sys.argv[1]):
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            importlib.import_module(module).main(argv)
            code = 0
        except SystemExit as exc:
            code = exc.code
    out.append([module, code, err.getvalue()])
print(json.dumps(out))
"""


def test_bad_arguments_exit_2_naming_the_flag_and_the_value() -> None:
    """Every script refuses a bad value before any work: exit status 2, the flag and the value named (one
    process calls each script's main with bad arguments)."""
    r = subprocess.run([sys.executable, "-c", PROBE, json.dumps(BAD_ARGUMENTS)], check=False, capture_output=True, text=True,
                       cwd=str(ROOT), timeout=120)
    assert r.returncode == 0, r.stderr[-3000:]
    for (module, argv, flag, value), (_, code, err) in zip(BAD_ARGUMENTS, json.loads(r.stdout.splitlines()[-1])):
        assert code == 2, (module, argv, err)
        assert f"argument {flag}" in err and value in err, (module, argv, err)
