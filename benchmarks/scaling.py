"""How the per-tick cost grows with the robot's size, the number of contacts and the pyramid's facets.

    python benchmarks/scaling.py [--ticks 1000] [--series all] [--solvers proxsuite] [--formulations all] [--paths all]
                                 [--rounds 3] [--out benchmarks/results]

Three series of problems, each replayed on recorded states like ``benchmarks/tick.py`` (same timers, same
interleaved rounds within a point):

  dof       the main cases against their velocity dimension nv: planar_wall (3), panda_contact (7),
            solo12_com (18), talos_com (38);
  contacts  Talos at rest on k of its 8 sole-corner point contacts (talos_corners, k = 0, 1, 2, 4, 6, 8) and
            Solo-12 on k of its 4 feet (solo12_base, k = 0..4): each contact adds 3 force variables, 3
            equality rows and 1 + facets inequality rows;
  facets    panda_contact and solo12_com with n-facet friction pyramids (n = 3, 4, 6, 8, 12, 16).

Each point reports p50 and p95 of the total per-tick time (µs) for every path/formulation/back end asked.
Writes ``scaling.json``, ``scaling.md`` and the plot ``scaling.png`` into ``--out``.
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path

import matplotlib

from scenarios.cli.flags import parse, script_parser
from scenarios.cli.output import progress

from cases import STATES_CACHE, Prepared, prepare
from options import (add_cache, add_formulations, add_out, add_paths, add_rounds, add_solvers, add_ticks, add_warmup,
                     check_rounds, name_list)
from report import RESULTS, Run, markdown_table, native_status, write
from tick import configurations, run_case

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (after the backend is chosen)

SERIES = ("dof", "contacts", "facets")
DOF_CASES = ("planar_wall", "panda_contact", "solo12_com", "talos_com")
CONTACT_SERIES = {"talos_corners": (0, 1, 2, 4, 6, 8), "solo12_base": (0, 1, 2, 3, 4)}
FACET_SERIES = {"panda_contact": (3, 4, 6, 8, 12, 16), "solo12_com": (3, 4, 6, 8, 12, 16)}


def with_contacts(prepared: Prepared, k: int) -> Prepared:
    """The case with its first k contacts only (and no force task on a removed one)."""
    spec = copy.deepcopy(prepared.spec)
    keep = [c["args"]["name"] for c in spec["contacts"][:k]]
    spec["contacts"] = spec["contacts"][:k]
    spec["tasks"] = [t for t in spec["tasks"] if t["kind"] != "ContactForceTask" or t["args"]["contact"]["contact"] in keep]
    spec["name"] = f"{prepared.name}[{k} contacts]"
    measured = {n: f for n, f in prepared.states.measured.items() if n in keep}
    states = copy.copy(prepared.states)
    states.measured = measured
    return Prepared(prepared.info, prepared.robot, spec, prepared.tables, states)


def with_facets(prepared: Prepared, n: int) -> Prepared:
    """The case with n-facet pyramids on every contact."""
    spec = copy.deepcopy(prepared.spec)
    for c in spec["contacts"]:
        c["args"]["n_facets"] = n
    spec["name"] = f"{prepared.name}[{n} facets]"
    return Prepared(prepared.info, prepared.robot, spec, prepared.tables, prepared.states)


def points(args: argparse.Namespace) -> list[tuple[str, str, float, Prepared]]:
    """(series, line, x, problem) of every point of the series asked for."""
    out = []
    loaded: dict[str, Prepared] = {}

    def case(name: str) -> Prepared:
        """A case, prepared once."""
        if name not in loaded:
            loaded[name] = prepare(name, args.ticks, cache=None if args.no_cache else STATES_CACHE)
        return loaded[name]

    if "dof" in args.series:
        for name in DOF_CASES:
            p = case(name)
            out.append(("dof", "main cases", float(p.robot.model.nv), p))
    if "contacts" in args.series:
        for name, ks in CONTACT_SERIES.items():
            for k in ks:
                out.append(("contacts", name, float(k), with_contacts(case(name), k)))
    if "facets" in args.series:
        for name, ns in FACET_SERIES.items():
            for n in ns:
                out.append(("facets", name, float(n), with_facets(case(name), n)))
    return out


def plot(data: dict, path: Path) -> None:
    """Three panels (nv, contacts, facets): p50 solid, p95 dotted, one line per problem and configuration."""
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    titles = {"dof": ("velocity dimension nv", "the main cases"), "contacts": ("point contacts", "contacts"),
              "facets": ("facets per friction pyramid", "facets")}
    for ax, series in zip(axes, SERIES):
        lines: dict[tuple, list] = {}
        for pt in data["points"]:
            if pt["series"] != series:
                continue
            for run in pt["runs"]:
                if run["status"] != "ok":
                    continue
                key = (pt["line"], f"{run['path']}/{run['formulation']}/{run['solver']}")
                lines.setdefault(key, []).append((pt["x"], run["us"]["total"]["p50"], run["us"]["total"]["p95"]))
        for (line, config), values in sorted(lines.items()):
            values.sort()
            x, p50, p95 = (list(v) for v in zip(*values))
            label = config if series == "dof" else f"{line}: {config}"
            handle, = ax.plot(x, p50, "o-", lw=1.2, ms=4, label=label)
            ax.plot(x, p95, ":", color=handle.get_color(), lw=0.8)
        ax.set_xlabel(titles[series][0])
        ax.set_ylabel("µs per tick (solid p50, dotted p95)")
        ax.set_yscale("log")
        ax.set_title(f"per-tick time against {titles[series][1]}")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown(run: Run, data: dict) -> list[str]:
    """The markdown report: the run\'s header, then the tables."""
    lines = run.markdown_header("Scaling of the per-tick cost (benchmarks/scaling.py)")
    lines += ["Total per-tick time p50 / p95 (µs). Plot: scaling.png.", ""]
    rows = []
    for pt in data["points"]:
        for r in pt["runs"]:
            if r["status"] == "ok":
                sizes = pt["problem"][r["formulation"]]
                rows.append([pt["series"], pt["line"], pt["x"], f"{r['path']}/{r['formulation']}/{r['solver']}",
                             sizes["variables"], sizes["equalities"], sizes["inequalities"], r["us"]["total"]["p50"],
                             r["us"]["total"]["p95"]])
    lines += markdown_table(["series", "problem", "x", "path/formulation/back end", "variables", "equalities",
                             "inequalities", "p50", "p95"], rows)
    return lines


def parser() -> argparse.ArgumentParser:
    """The command line (each flag checked when parsed)."""
    p = script_parser(__doc__)
    add_ticks(p, 1000)
    p.add_argument("--series", type=name_list(SERIES, "series"), default="all", metavar="NAMES",
                   help="comma-separated series among dof, contacts, facets, or 'all' (default: %(default)s)")
    add_solvers(p, default="proxsuite", controller=True)
    add_formulations(p)
    add_paths(p)
    add_rounds(p, 3, "chunks the timed ticks are split into, alternating between configurations")
    add_warmup(p)
    add_out(p, RESULTS)
    add_cache(p)
    return p


def main(argv: list[str] | None = None) -> dict:
    """Run the benchmark (see the module docstring) and return its JSON data."""
    p = parser()
    args = parse(p, argv, check=lambda a: check_rounds(p, a))
    run = Run("benchmarks/scaling.py", argv)
    native = native_status()
    configs = configurations(args.paths, args.formulations, args.solvers)
    data = {"settings": {"ticks": args.ticks, "series": args.series, "rounds": args.rounds, "warmup": args.warmup, "solvers": args.solvers,
                         "formulations": args.formulations, "paths": args.paths}, "points": []}
    for series, line, x, prepared in points(args):
        progress(f"{series}: {prepared.spec['name']}")
        entry = run_case(prepared, configs, args.rounds, args.warmup, native)
        data["points"].append({"series": series, "line": line, "x": x, "name": prepared.spec["name"],
                               "problem": entry["problem"], "runs": entry["runs"]})
    run.finish()
    data = {**run.header(), **data}
    json_path, md_path = write(args.out, "scaling", data, markdown(run, data))
    plot(data, Path(args.out) / "scaling.png")
    print("\n".join(markdown(run, data)))
    progress(f"wrote {json_path}, {md_path} and {Path(args.out) / 'scaling.png'}")
    return data


if __name__ == "__main__":
    main()
