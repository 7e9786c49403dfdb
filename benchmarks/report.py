"""What every benchmark writes besides its numbers: the machine, the versions, the command, and the tables.

``Run`` is opened at a script's start (it reads the CPU, the core count, the load average and the git state)
and closed at its end (the load again); ``write`` puts a script's JSON and markdown side by side in the
results folder, each with the machine, the versions and the exact command that made it.  ``summary`` gives
the percentiles the benchmarks quote (microseconds).  ``native_status`` says whether the compiled tick can
run here, and why not.
"""

from __future__ import annotations

import datetime
import inspect
import json
import math
import os
import platform
import shlex
import subprocess
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

import numpy as np

from scenarios.cli.output import write_json
from wbc import QPController

try:  # the compiled tick, when it is built (``pip install -e .`` compiles it; see native/)
    from wbc import _native
except ImportError:
    _native = None

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
NATIVE_MISSING = "skipped: the native module is not built"
#: the distributions whose versions a result records (those that exist here)
DISTRIBUTIONS = ("numpy", "scipy", "pin", "proxsuite", "qpsolvers", "daqp", "osqp", "clarabel", "piqp", "quadprog",
                 "eiquadprog", "mujoco", "wbc")
PERCENTILES = (("p50", 50.0), ("p95", 95.0), ("p99", 99.0))


def has_path_option() -> bool:
    """Whether this tree's ``QPController`` takes ``path=`` (then every benchmark names the path it wants,
    whatever the default)."""
    return "path" in inspect.signature(QPController.__init__).parameters


def native_status() -> tuple[bool, str]:
    """(available, reason): the compiled tick runs if ``wbc._native`` imports and ``QPController`` takes
    ``path=``; otherwise the reason starts with "skipped:"."""
    if _native is None:
        return False, NATIVE_MISSING
    if not has_path_option():
        return False, "skipped: wbc._native imports but QPController has no path= option in this tree"
    return True, "wbc._native imports"


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (the platform's processor string elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def load_average() -> list[float] | None:
    """The 1, 5 and 15 min load averages (None where the platform has none)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def versions() -> dict[str, str]:
    """Python and the installed versions of ``DISTRIBUTIONS`` (missing ones left out)."""
    out = {"python": platform.python_version()}
    for dist in DISTRIBUTIONS:
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            continue
    return out


def git_state(root: Path = ROOT) -> dict:
    """The commit of the tree the benchmark ran from and how many files differ from it."""
    def git(*args: str) -> str:
        """git's output, or "" if git is missing or fails."""
        try:
            return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, check=True,
                                  timeout=20).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""
    status = git("status", "--porcelain", "--untracked-files=no")
    return {"commit": git("rev-parse", "HEAD"), "modified_tracked_files": len(status.splitlines()) if status else 0}


def command_line(argv: Sequence[str] | None = None) -> str:
    """The exact command: this interpreter, the script as it was run, and its arguments."""
    args = sys.argv[1:] if argv is None else list(argv)
    return shlex.join([sys.executable, sys.argv[0], *args])


@dataclass
class Run:
    """A benchmark run's context (see the module docstring); ``finish`` records the end."""

    script: str
    argv: Sequence[str] | None = None
    started: str = field(default_factory=lambda: datetime.datetime.now().isoformat(timespec="seconds"))
    load_start: list[float] | None = field(default_factory=load_average)
    load_end: list[float] | None = None
    ended: str | None = None

    def finish(self) -> None:
        """Record the end time and the load average then."""
        self.load_end = load_average()
        self.ended = datetime.datetime.now().isoformat(timespec="seconds")

    def header(self) -> dict:
        """The JSON header: machine, versions, git state, command, times and load."""
        affinity = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
        available, reason = native_status()
        return {
            "script": self.script,
            "command": command_line(self.argv),
            "machine": {"cpu": cpu_model(), "cores": os.cpu_count(), "cores_usable": affinity,
                        "platform": platform.platform(), "load_average_start": self.load_start,
                        "load_average_end": self.load_end},
            "started": self.started, "ended": self.ended,
            "versions": versions(), "git": git_state(),
            "native": {"available": available, "reason": reason},
        }

    def markdown_header(self, title: str) -> list[str]:
        """The markdown lines of ``header``, under ``title``."""
        h = self.header()
        m = h["machine"]
        v = ", ".join(f"{k} {val}" for k, val in h["versions"].items())
        return [f"# {title}", "",
                f"- command: `{h['command']}`",
                f"- machine: {m['cpu']}, {m['cores']} cores ({m['cores_usable']} usable), {m['platform']}",
                f"- load average (1, 5, 15 min): start {m['load_average_start']}, end {m['load_average_end']}",
                f"- started {h['started']}, ended {h['ended']}",
                f"- git: {h['git']['commit'] or 'unknown'} ({h['git']['modified_tracked_files']} modified tracked files)",
                f"- versions: {v}",
                f"- native path: {'available' if h['native']['available'] else h['native']['reason']}", ""]


def summary(seconds: Iterable[float]) -> dict[str, float]:
    """p50, p95, p99, max and mean (µs) of per-tick times in seconds (NaN entries dropped; all NaN if none)."""
    a = np.asarray(list(seconds), dtype=float) * 1e6
    a = a[np.isfinite(a)]
    if a.size == 0:
        return {k: math.nan for k in ("p50", "p95", "p99", "max", "mean")}
    out = {name: float(np.percentile(a, q)) for name, q in PERCENTILES}
    out.update(max=float(a.max()), mean=float(a.mean()))
    return out


def rounds_summary(per_round_seconds: Iterable[Iterable[float]]) -> dict:
    """One participant's rounds (each a process's per-tick times, s): the median over rounds of each round's p50
    and p95 (µs), every round's p50 and the fastest round's (the machine's speed may change between rounds)."""
    rounds = [summary(seconds) for seconds in per_round_seconds]
    p50s = [x["p50"] for x in rounds]
    return {"rounds": len(rounds), "p50_us": float(np.median(p50s)),
            "p95_us": float(np.median([x["p95"] for x in rounds])), "p50_per_round_us": p50s,
            "p50_best_us": float(min(p50s))}


def markdown_table(headers: Sequence[str], rows: Iterable[Sequence]) -> list[str]:
    """A markdown table; floats with 4 significant digits (``n/a`` for NaN and None)."""
    def cell(x: object) -> str:
        if x is None:
            return "n/a"
        if isinstance(x, (float, np.floating)):
            return "n/a" if not math.isfinite(float(x)) else f"{float(x):.4g}"
        return str(x)
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" if i == 0 else "---:" for i in range(len(headers))) + "|"]
    lines += ["| " + " | ".join(cell(x) for x in row) + " |" for row in rows]
    return lines


def write(out_dir: Path | str, stem: str, data: dict, markdown: list[str]) -> tuple[Path, Path]:
    """``out_dir/stem.json`` (strict JSON) and ``out_dir/stem.md``; returns both paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    json_path, md_path = out / f"{stem}.json", out / f"{stem}.md"
    write_json(str(json_path), data)
    md_path.write_text("\n".join(markdown) + "\n")
    return json_path, md_path


def read_json(path: Path | str) -> dict:
    """A JSON result file."""
    return json.loads(Path(path).read_text())
