"""Per-tick cost of the QP controller, split into its parts, on real scenario trajectories.

    python benchmarks/tick.py [--ticks 5000] [--cases all] [--solvers all] [--formulations all] [--paths all]
                              [--rounds 5] [--warmup 200] [--out benchmarks/results]

For every case of ``benchmarks/cases.py`` (planar 3R on the wall, the Panda with and without a contact,
Solo-12 and Talos standing), the states of a closed-loop MuJoCo run are recorded once and replayed *open loop*
through fresh controllers: every path (the pure-Python tick; the compiled one when ``wbc._native`` is built),
every formulation (τ kept, τ eliminated) and every QP back end solve the same problems.  Each configuration
first runs ``--warmup`` ticks untimed and is reset; then the ticks are timed in ``--rounds`` chunks that
alternate between the configurations of a case (chunk 1 of every configuration, then chunk 2, ...), so that
a change in the machine's load hits all of them alike.

Per tick: ``total`` is this script's timer around ``compute()``; ``update`` (pinocchio), ``assembly`` (the
QP's rows) and ``solve`` come from ``ControlResult.timings``; ``rest`` = total − the three (read-out of the
solution, the state and result checks).  Each is summarised at p50, p95, p99, max (µs).  ``ratio`` is a
configuration's p50 total over the baseline's (python, full, proxsuite) in the same run; ``max |Δτ|`` its
largest torque difference from the baseline's on the ticks both solved, and ``|Δτ| full-elim`` the largest
difference between the two formulations with the same path and back end.  No wall-clock figure is asserted.

Writes ``tick.json`` and ``tick.md`` into ``--out`` (with the machine, versions and this command).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field

import numpy as np

from scenarios.cli.flags import parse, script_parser
from scenarios.cli.output import progress
from wbc import QPController

from cases import CASES, STATES_CACHE, Prepared, prepare
from options import (FORMULATIONS, add_cache, add_cases, add_formulations, add_out, add_paths, add_rounds, add_solvers,
                     add_ticks, add_warmup, check_rounds)
from report import RESULTS, Run, has_path_option, markdown_table, native_status, summary, write

PARTS = ("total", "update", "assembly", "solve", "rest")
BASELINE = ("python", "full", "proxsuite")


@dataclass
class Config:
    """One way to run a case's controller."""

    path: str
    formulation: str
    solver: str

    @property
    def key(self) -> tuple[str, str, str]:
        return self.path, self.formulation, self.solver

    @property
    def label(self) -> str:
        return "/".join(self.key)

    def options(self) -> dict:
        out = {}
        if self.formulation == "eliminated":
            out["eliminate_torques"] = True
        if self.path == "native" or has_path_option():  # name the path whenever the tree has the option
            out["path"] = self.path
        return out


@dataclass
class Measurement:
    """The per-tick record of one configuration."""

    config: Config
    n: int
    na: int
    times: dict[str, np.ndarray] = field(init=False)
    tau: np.ndarray = field(init=False)
    ok: np.ndarray = field(init=False)
    iterations: np.ndarray = field(init=False)
    path_ran: str | None = None

    def __post_init__(self) -> None:
        self.times = {p: np.full(self.n, np.nan) for p in PARTS}
        self.tau = np.full((self.n, self.na), np.nan)
        self.ok = np.zeros(self.n, dtype=bool)
        self.iterations = np.zeros(self.n, dtype=int)


def configurations(paths: list[str], formulations: list[str], solvers: list[str]) -> list[Config]:
    """Every (path, formulation, back end), the baseline first when selected."""
    configs = [Config(p, f, s) for p in paths for f in formulations for s in solvers]
    configs.sort(key=lambda c: c.key != BASELINE)
    return configs


def time_ticks(ctrl: QPController, m: Measurement, prepared: Prepared, ticks: range) -> None:
    """Run and time ``ticks`` of the recorded states through ``ctrl`` into ``m``."""
    s = prepared.states
    times = m.times
    for k in ticks:
        measured = s.measurement(k)
        start = time.perf_counter()
        res = ctrl.compute(s.q[k], s.v[k], s.t[k], measured)
        total = time.perf_counter() - start
        timings = res.timings or {}
        times["total"][k] = total
        used = 0.0
        for part in ("update", "assembly", "solve"):
            value = timings.get(part, np.nan)
            times[part][k] = value
            used += value
        times["rest"][k] = total - used
        m.ok[k] = res.ok
        m.iterations[k] = res.iterations
        m.tau[k] = res.tau
        if m.path_ran is None:
            m.path_ran = getattr(res, "path", "python")


def run_case(prepared: Prepared, configs: list[Config], rounds: int, warmup: int, native: tuple[bool, str]) -> dict:
    """Warm up, then time every configuration of one case in interleaved chunks; the case's JSON entry."""
    n = len(prepared.states)
    na = prepared.robot.torque_limits.size
    runs: dict[tuple, dict] = {}
    active: list[tuple[Config, object, Measurement]] = []
    for cfg in configs:
        if cfg.path == "native" and not native[0]:
            runs[cfg.key] = {"status": "skipped", "reason": native[1]}
            continue
        try:
            ctrl = prepared.controller(cfg.solver, **cfg.options())
        except (ValueError, TypeError) as exc:  # a back end or an option this path does not have
            runs[cfg.key] = {"status": "skipped", "reason": f"skipped: {exc}"}
            continue
        except Exception as exc:  # the compiled tick refusing a problem: say so, time the rest
            if cfg.path != "native":
                raise
            runs[cfg.key] = {"status": "skipped", "reason": f"skipped: {type(exc).__name__}: {exc}"}
            continue
        s = prepared.states
        for k in range(min(warmup, n)):
            ctrl.compute(s.q[k], s.v[k], s.t[k], s.measurement(k))
        ctrl.reset()
        active.append((cfg, ctrl, Measurement(cfg, n, na)))
    bounds = np.linspace(0, n, rounds + 1).astype(int)
    for r in range(rounds):
        for cfg, ctrl, m in active:
            time_ticks(ctrl, m, prepared, range(bounds[r], bounds[r + 1]))
    measured = {cfg.key: m for cfg, _, m in active}
    base = measured.get(BASELINE) or (active[0][2] if active else None)
    for cfg, _, m in active:
        entry = {"status": "ok", "path_ran": m.path_ran, "ticks": n, "failed_ticks": int((~m.ok).sum()),
                 "iterations_p50": float(np.median(m.iterations)),
                 "us": {part: summary(m.times[part]) for part in PARTS}}
        if base is not None:
            both = m.ok & base.ok
            entry["ratio_to_baseline"] = entry["us"]["total"]["p50"] / summary(base.times["total"])["p50"]
            entry["max_tau_dev_to_baseline_Nm"] = float(np.abs(m.tau[both] - base.tau[both]).max()) if both.any() else None
        other = measured.get((cfg.path, "eliminated" if cfg.formulation == "full" else "full", cfg.solver))
        if other is not None:
            both = m.ok & other.ok
            entry["max_tau_dev_full_vs_eliminated_Nm"] = (float(np.abs(m.tau[both] - other.tau[both]).max())
                                                          if both.any() else None)
        runs[cfg.key] = entry
    sizes = {}
    for formulation in FORMULATIONS:
        f = prepared.controller("proxsuite", **({"eliminate_torques": True} if formulation == "eliminated" else {})
                                ).formulation
        sizes[formulation] = {"variables": int(f.n), "equalities": int(f.n_eq), "inequalities": int(f.n_in)}
    return {"robot": prepared.robot.name, "nv": int(prepared.robot.model.nv), "description": prepared.info.description,
            "problem": sizes, "baseline": "/".join(BASELINE) if BASELINE in measured else (active[0][0].label if active else None),
            "runs": [{"path": k[0], "formulation": k[1], "solver": k[2], **v} for k, v in runs.items()]}


def markdown(run: Run, results: dict) -> list[str]:
    """The markdown report: the run\'s header, then the tables."""
    lines = run.markdown_header("Per-tick cost (benchmarks/tick.py)")
    lines += ["Median over the timed ticks unless a column says otherwise; µs. `rest` = total − update − assembly "
              "− solve (read-out and checks). The parts' percentiles are taken separately and do not add up.", ""]
    for case, r in results["cases"].items():
        sizes = ", ".join(f"{k}: {v['variables']} variables, {v['equalities']} equalities, {v['inequalities']} "
                          "inequalities" for k, v in r["problem"].items())
        lines += [f"## {case} ({r['robot']}, nv = {r['nv']})", "", f"{r['description']}. {sizes}. Baseline: "
                  f"{r['baseline']}.", ""]
        rows, skipped = [], {}
        for e in r["runs"]:
            label = f"{e['path']}/{e['formulation']}/{e['solver']}"
            if e["status"] == "ok" and e.get("path_ran") not in (None, e["path"]):
                label += f" (ran: {e['path_ran']})"
            if e["status"] != "ok":
                skipped.setdefault(e["reason"], []).append(label)
                continue
            u = e["us"]
            rows.append([label, u["total"]["p50"], u["total"]["p95"], u["total"]["p99"], u["total"]["max"],
                         u["update"]["p50"], u["assembly"]["p50"], u["solve"]["p50"], u["rest"]["p50"],
                         e.get("ratio_to_baseline"), e.get("max_tau_dev_to_baseline_Nm"),
                         e.get("max_tau_dev_full_vs_eliminated_Nm"), e["failed_ticks"]])
        lines += markdown_table(["path/formulation/back end", "p50", "p95", "p99", "max", "update", "assembly", "solve",
                                 "rest", "ratio", "max abs Δτ (N m)", "abs Δτ full-elim", "failed"], rows)
        lines += [""] + [f"- {', '.join(labels)}: {reason}" for reason, labels in skipped.items()]
        lines += [""] if skipped else []
    return lines


def parser() -> argparse.ArgumentParser:
    """The command line (each flag checked when parsed)."""
    p = script_parser(__doc__)
    add_ticks(p, 5000)
    add_cases(p, CASES)
    add_solvers(p, controller=True)
    add_formulations(p)
    add_paths(p)
    add_rounds(p, 5, "chunks the timed ticks are split into, alternating between configurations")
    add_warmup(p)
    add_out(p, RESULTS)
    add_cache(p)
    return p


def main(argv: list[str] | None = None) -> dict:
    """Run the benchmark (see the module docstring) and return its JSON data."""
    p = parser()
    args = parse(p, argv, check=lambda a: check_rounds(p, a))
    run = Run("benchmarks/tick.py", argv)
    native = native_status()
    configs = configurations(args.paths, args.formulations, args.solvers)
    results = {"settings": {"ticks": args.ticks, "rounds": args.rounds, "warmup": args.warmup, "cases": args.cases,
                            "solvers": args.solvers, "formulations": args.formulations, "paths": args.paths},
               "cases": {}}
    for name in args.cases:
        progress(f"{name}: recording or loading {args.ticks} states")
        prepared = prepare(name, args.ticks, cache=None if args.no_cache else STATES_CACHE)
        progress(f"{name}: timing {len(configs)} configurations")
        results["cases"][name] = run_case(prepared, configs, args.rounds, args.warmup, native)
    run.finish()
    data = {**run.header(), **results}
    json_path, md_path = write(args.out, "tick", data, markdown(run, data))
    print("\n".join(markdown(run, data)))
    progress(f"wrote {json_path} and {md_path}")
    return data


if __name__ == "__main__":
    main()
