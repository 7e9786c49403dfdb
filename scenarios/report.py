"""Markdown tables of the numbers in results/ (written by the commands listed in docs/RESULTS.md).

    python scenarios/report.py [--results results] > tables.md
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

COMPARE = [("force_rms_N", "force RMS (N)", 1, "{:.3g}"), ("motion_rms_m", "motion RMS (mm)", 1e3, "{:.3g}"),
           ("effort_Nm2s", "effort ∫‖τ‖² (N²m²s)", 1, "{:.4g}"), ("peak_torque_Nm", "peak τ (N m)", 1, "{:.3g}"),
           ("torque_violation", "τ > limit (% ticks)", 100, "{:.3g}"), ("contact_loss", "no contact (% ticks)", 100, "{:.3g}"),
           ("coupling_force_to_motion_m", "force→motion (mm)", 1e3, "{:.2g}"),
           ("coupling_motion_to_force_N", "motion→force (N)", 1, "{:.3g}"),
           ("motion_only_effort_Nm2s", "motion-only effort", 1, "{:.4g}")]


def table(rows: dict, columns) -> str:
    head = "| controller | " + " | ".join(c[1] for c in columns) + " |"
    sep = "|---|" + "---:|" * len(columns)
    lines = [head, sep]
    for name, r in rows.items():
        if "refused" in r:
            lines.append(f"| {name} | refused: {r['refused'].split(': ', 1)[-1]} |" + " |" * (len(columns) - 1))
            continue
        cells = [c[3].format(r[c[0]] * c[2]) if c[0] in r else "" for c in columns]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default="results")
    args = parser.parse_args(argv)
    res = Path(args.results)

    def load(name):
        p = res / name
        return json.loads(p.read_text()) if p.exists() else None

    compare = load("compare.json") or {}
    for scenario, rows in compare.items():
        print(f"\n#### {scenario}\n\n" + table(rows, COMPARE))
    for name, cols in (("incline.json", COMPARE[:8]), ("incline_motion_only.json", COMPARE[:4]),
                       ("multicontact.json", COMPARE[:6] + [("forearm_force_rms_N", "forearm force RMS (N)", 1, "{:.3g}"),
                                                           ("forearm_contact_loss", "forearm no contact (%)", 100, "{:.3g}")])):
        data = load(name)
        if data:
            print(f"\n#### {name[:-5]}\n\n" + table(data, cols))
    for mode in ("schedule", "detection"):
        data = load(f"make_break_{mode}.json")
        if data:
            cols = [("impact_peak_N", "impact peak (N)", 1, "{:.3g}"), ("press_force_rms_N", "press force RMS (N)", 1, "{:.2g}"),
                    ("slide_motion_rms_m", "slide RMS (mm)", 1e3, "{:.2g}"), ("free_motion_rms_m", "free RMS (mm)", 1e3, "{:.2g}"),
                    ("liftoff_s", "lift-off (s)", 1, "{:.3g}"), ("effort_Nm2s", "effort", 1, "{:.4g}")]
            print(f"\n#### make_break, switching on {mode}\n\n" + table(data, cols))
    robust = load("robustness.json")
    if robust:
        for scenario, rows in robust.items():
            labels = list(next(iter(rows.values())))
            for metric, title, scale in (("force_rms_N", "force RMS (N)", 1), ("motion_rms_m", "motion RMS (mm)", 1e3)):
                cols = [(lab, lab, scale, "{:.3g}") for lab in labels]
                flat = {n: {lab: r[lab][metric] for lab in labels} for n, r in rows.items()}
                print(f"\n#### robustness, {scenario}: {title}\n\n" + table(flat, cols))
    solvers = load("solvers.json")
    if solvers:
        for case, rows in solvers.items():
            cols = [("update", "update (µs)", 1, "{:.1f}"), ("assembly", "assembly (µs)", 1, "{:.1f}"),
                    ("solve", "solve (µs)", 1, "{:.1f}"), ("total", "total (µs)", 1, "{:.1f}"),
                    ("ratio_to_proxsuite", "ratio", 1, "{:.2f}"), ("max_tau_deviation_Nm", "max Δτ (N m)", 1, "{:.1e}")]
            print(f"\n#### solvers, {case} (median per tick)\n\n" + table(rows, cols))


if __name__ == "__main__":
    main()
