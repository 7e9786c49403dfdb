"""The headline ratios of the last benchmark runs, against issue 11's targets, as a paragraph for the README.

    python benchmarks/headline.py [--results benchmarks/results]

Reads ``tick.json``, ``old_vs_new.json``, ``peers.json`` and ``scenario_time.json`` from ``--results``
(whichever exist), prints one markdown section and writes it to ``headline.md`` there.  Targets: the wbc tick
<= 0.67 x TSID's and <= 0.5 x PlaCo's on the Panda (with and without a contact), <= 0.67 x TSID's on the
quadruped and the humanoid; the pure-Python path >= 3x faster than at commit 884ef99.
"""

from __future__ import annotations

from pathlib import Path

from scenarios.cli.flags import existing_folder, parse, script_parser

from report import RESULTS, read_json


def fmt(x: float | None, digits: int = 4) -> str:
    """A number with ``digits`` significant digits ("n/a" for None)."""
    return "n/a" if x is None else f"{x:.{digits}g}"


def peers_lines(data: dict) -> list[str]:
    """The peers' headline: the fastest wbc participant of each case against PlaCo and TSID."""
    out = ["**Against the peers** (same robot, tasks and states, separate processes; p50 per tick):", ""]
    for case, r in data["cases"].items():
        parts = r["participants"]
        wbc = {k: v for k, v in parts.items() if k.startswith("wbc") and v["status"] == "ok"}
        if not wbc:
            continue
        best = min(wbc, key=lambda k: wbc[k]["p50_us"])
        e = wbc[best]
        peers = [f"{p} {fmt(parts[p]['p50_us'])} µs" for p in ("placo", "tsid") if parts.get(p, {}).get("status") == "ok"]
        ratios = [f"{fmt(e.get(f'ratio_to_{p}'))} x {name} (paired per round {fmt(e.get(f'paired_ratio_to_{p}'))}, "
                  f"best rounds {fmt(e.get(f'best_ratio_to_{p}'))}; target {t})" for p, name, t in
                  (("placo", "PlaCo", "≤ 0.5"), ("tsid", "TSID", "≤ 0.67")) if e.get(f"ratio_to_{p}") is not None]
        out.append(f"- {case}: {best} {fmt(e['p50_us'])} µs; {', '.join(peers) or 'no peer ran'}"
                   f"{': ' + ', '.join(ratios) if ratios else ''}.")
    return out + [""]


def old_new_lines(data: dict) -> list[str]:
    """The old-vs-new headline: old / new per case and configuration."""
    s = data["settings"]
    out = [f"**Pure-Python path against commit {str(s['old_commit'])[:7]}** (old / new, target ≥ 3):", ""]
    for case, r in data["cases"].items():
        if r["status"] != "ok":
            out.append(f"- {case}: {r['reason']}")
            continue
        parts = r["participants"]
        old = parts.get("old", {})
        news = [f"{k[4:]} {fmt(v.get('ratio_old_over_new'))} (best rounds {fmt(v.get('best_ratio_old_over_new'))})"
                for k, v in parts.items() if k != "old" and v.get("status") == "ok"]
        out.append(f"- {case}: old {fmt(old.get('p50_us'))} µs; {', '.join(news)}.")
    return out + [""]


def tick_lines(data: dict) -> list[str]:
    """The per-tick headline: the baseline and the fastest configuration of each path."""
    out = ["**Per tick** (p50, the fastest configuration of each path against python/full/proxsuite):", ""]
    for case, r in data["cases"].items():
        ok = [e for e in r["runs"] if e["status"] == "ok"]
        if not ok:
            continue
        base = next((e for e in ok if (e["path"], e["formulation"], e["solver"]) == ("python", "full", "proxsuite")), ok[0])
        items = []
        for path in ("python", "native"):
            runs = [e for e in ok if e["path"] == path]
            if runs:
                b = min(runs, key=lambda e: e["us"]["total"]["p50"])
                items.append(f"{path} best {b['formulation']}/{b['solver']} {fmt(b['us']['total']['p50'])} µs "
                             f"({fmt(b.get('ratio_to_baseline'))} x)")
        out.append(f"- {case}: baseline {fmt(base['us']['total']['p50'])} µs; {'; '.join(items)}.")
    return out + [""]


def scenario_lines(data: dict) -> list[str]:
    """The whole-scenario headline: compare.py's wall time in both trees."""
    s, m = data["settings"], data["median_s"]
    out = [f"**A whole scenario run** (`scenarios/compare.py`, {s['scenarios']}, {s['duration_s']:g} s each, the ten "
           f"controllers both trees have; median wall time over {s['rounds']} interleaved rounds):", ""]
    if m.get("old") and m.get("new"):
        out.append(f"- commit {str(s['old_commit'])[:7]}: {m['old']:.1f} s; this tree: {m['new']:.1f} s; "
                   f"old / new {fmt(data.get('old_over_new'), 3)}.")
    out += [f"- {tree} failed: {why}" for tree, why in data.get("failed", {}).items()]
    return out + [""]


def main(argv: list[str] | None = None) -> str:
    """Print the headlines, write headline.md, and return the text."""
    p = script_parser(__doc__)
    p.add_argument("--results", type=existing_folder, default=str(RESULTS), metavar="DIR",
                   help="the folder of the benchmarks' JSON results (default: %(default)s)")
    args = parse(p, argv)
    folder = Path(args.results)
    lines = ["## Benchmark headlines", ""]
    found = False
    for stem, make in (("peers", peers_lines), ("old_vs_new", old_new_lines), ("tick", tick_lines),
                       ("scenario_time", scenario_lines)):
        path = folder / f"{stem}.json"
        if path.is_file():
            data = read_json(path)
            found = True
            lines += make(data)
            m = data.get("machine", {})
            lines += [f"({stem}.json: {m.get('cpu')}, load {m.get('load_average_start')} → "
                      f"{m.get('load_average_end')}, `{data.get('command')}`)", ""]
    if not found:
        p.error(f"argument --results: invalid value {args.results!r}: no tick.json, old_vs_new.json or peers.json in it")
    text = "\n".join(lines)
    (folder / "headline.md").write_text(text + "\n")
    print(text)
    return text


if __name__ == "__main__":
    main()
