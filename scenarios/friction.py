"""A fair friction comparison: the closed-form laws with and without the QP's model of kinetic friction, on the
wipe (review §4.1: "the impact of unmodelled sliding friction"; docs/REFERENCES.md §4).

On the wipe (μ = 0.3) the QP's tool contact models kinetic friction — a sliding contact whose force on the robot is
f_n (n − μ ŝ), ŝ the smoothed direction of the tool's tangential velocity — and the closed-form laws, by default,
do not (their contact is frictionless: friction is a disturbance).  So the comparison table mixes a better model
with a better formulation.  With ``friction=True`` (``<law>_friction``; ``Variant.law_friction``; the contact
scripts' ``--law-friction``) every law gets the same model from the same object, the task's sliding
``PointContact``: the projector family uses its force Jacobian J_f = (n − μŝ)ᵀJ_lin in the dynamics
M q̈ + h = τ + J_fᵀλ (P_f = I − J_f⁺J_f where P acted on torques), the selection family adds the friction force as
a feed-forward, (J_c − J_f)ᵀλ_cmd = μ λ_cmd J_linᵀŝ (``wbc.hybrid.laws.base``).

Every law runs both ways (the QP once), each with the review's paired decoupling runs (force reference +5 N only;
motion 1.5 x faster only; ``ContactScenario.coupling``).  For each law and metric the QP's advantage splits as

    law − qp  =  (law − law_friction)  +  (law_friction − qp)
                  from the friction model   from the formulation

(a positive part: that much of the law's excess error is explained by it).

    python scenarios/friction.py --json out/friction.json
    python scenarios/friction.py --controller qp,khatib,aghili_force --duration 2
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Mapping

import scenarios
from scenarios.cli.flags import parse, positive_int, scenario_list, scenario_parser, selected_controllers
from scenarios.cli.output import format_table, mark_undefined, progress, quiet_empty_means, write_json
from scenarios.cli.runs import StudyPlan, execute, refusals
from wbc.campaign import Job, default_workers
from wbc.hybrid import CONTROLLER_NAMES
from wbc.hybrid.scenario import COUPLING_COLUMNS, Variant

METRICS = ("force_rms_N", "motion_rms_m", "effort_Nm2s", "peak_torque_Nm", "contact_loss", "failed_ticks")
SPLIT = ("force_rms_N", "motion_rms_m", "coupling_motion_to_force_N", "coupling_force_to_motion_m")
RUNS = {"nominal": {}, "force": {"force_offset": 5.0}, "motion": {"motion_rate": 1.5}}
REFUSED_FLAGS = ("log", "plot", "record", "view", "view_host")  # standard flags it refuses: hidden from --help


@dataclass(frozen=True)
class FrictionRun:
    """One run (a ``wbc.campaign.Job``: params law_friction, run in ``RUNS``): (metrics, the log's arrays the
    coupling needs)."""

    scenario: str
    duration: float
    solver: str = "proxsuite"

    def __call__(self, job: Job):
        scenario = scenarios.load(self.scenario)
        variant = Variant(law_friction=job.params["law_friction"], **RUNS[job.params["run"]])
        with quiet_empty_means():
            m, log = scenario.simulate(job.controller, variant, self.duration, self.solver)
        return {k: m[k] for k in METRICS}, log


def split(law: dict, law_friction: dict, qp: dict) -> dict:
    """Per metric of ``SPLIT``: the QP's advantage law − qp, and its parts law − law_friction (model) and
    law_friction − qp (formulation)."""
    out = {}
    for k in SPLIT:
        a, b, c = law.get(k), law_friction.get(k), qp.get(k)
        if None in (a, b, c):
            continue
        out[k] = {"advantage": a - c, "model": a - b, "formulation": b - c}
    return out


def plan(names, scenario_name: str = "wipe", duration: float = 5.0, solver: str = "proxsuite") -> StudyPlan:
    """The runs (every controller both ways, each with its paired decoupling runs; the QP once) and how to assemble
    them into both tables and the split (what --json writes)."""
    scenario = scenarios.load(scenario_name)
    _, task, _ = scenario.build(Variant(), duration)
    refused = refusals(names, task, solver)
    ran = [n for n in names if n not in refused]
    ways = [(n, False) for n in ran] + [(n, True) for n in ran if n != "qp"]
    jobs = [Job(scenario_name, n, f"{'friction' if fr else 'frictionless'}_{run}", i, 0, {"law_friction": fr, "run": run})
            for i, (n, fr) in enumerate(ways) for run in RUNS]
    sample = {w: i for i, w in enumerate(ways)}

    def assemble(outcomes: Mapping) -> dict:
        def get(n, fr, run):
            return outcomes[(scenario_name, n, f"{'friction' if fr else 'frictionless'}_{run}", sample[(n, fr)])]

        tables: dict = {"frictionless": {}, "friction": {}}
        for n, fr in ways:
            m, nominal = get(n, fr, "nominal")
            row = dict(m)
            row.update(scenario.coupling_of(nominal, get(n, fr, "force")[1], get(n, fr, "motion")[1]))
            tables["friction" if fr else "frictionless"][n if not fr else f"{n}_friction"] = row
        if "qp" in tables["frictionless"]:
            tables["friction"] = {"qp": tables["frictionless"]["qp"]} | tables["friction"]
        results = {"settings": {"scenario": scenario_name, "duration_s": duration, "solver": solver,
                                "mu": scenario.surface(0.0).mu},
                   "tables": tables, "refused": refused, "split": {}}
        qp = tables["frictionless"].get("qp")
        if qp is not None:
            for n in ran:
                if n != "qp":
                    results["split"][n] = split(tables["frictionless"][n], tables["friction"][f"{n}_friction"], qp)
        return mark_undefined(results)

    return StudyPlan("friction", jobs, FrictionRun(scenario_name, duration, solver), assemble)


def run_study(names, scenario_name: str = "wipe", duration: float = 5.0, solver: str = "proxsuite",
              workers: int | None = None, json_path: str | None = None, quiet: bool = False) -> dict:
    """Both tables and the split; returns what --json writes."""
    (results,) = execute([plan(names, scenario_name, duration, solver)], workers, quiet=quiet)
    tables, refused = results["tables"], results["refused"]
    if not quiet:
        columns = METRICS + COUPLING_COLUMNS
        print(format_table(f"\n{scenario_name}: the laws as compared so far (frictionless contact model), {duration:g} s",
                           tables["frictionless"], columns))
        print(format_table(f"\n{scenario_name}: every law with the QP's kinetic-friction model (<law>_friction)",
                           tables["friction"], columns))
        rows = {}
        for n, parts in results["split"].items():
            for k, p in parts.items():
                rows[f"{n}: {k}"] = p
        print(format_table("\nthe QP's advantage (law − qp) = from the model (law − law_friction) + from the formulation "
                           "(law_friction − qp)", rows, ("advantage", "model", "formulation")))
        for n, why in refused.items():
            print(f"{n}: refused: {why}")
    if json_path:
        write_json(json_path, results)
        progress(f"wrote {json_path}")
    return results


def parser() -> argparse.ArgumentParser:
    ap = scenario_parser(__doc__.splitlines()[0], 5.0, doc=__doc__, settle=0.5, default_controller="all")
    for action in ap._actions:  # refused in main (tables only): not offered in --help
        if action.dest in REFUSED_FLAGS:
            action.help = argparse.SUPPRESS
    ap.add_argument("--scenario", type=scenario_list(scenarios.names()), default=["wipe"], metavar="NAME",
                    help=f"the contact scenario, one of {', '.join(scenarios.names())} (default: wipe)")
    ap.add_argument("--workers", type=positive_int, default=None, metavar="N",
                    help=f"processes (1: this process) (default: every core, here {default_workers()})")
    return ap


def main(argv=None) -> dict:
    ap = parser()

    def check(args):
        if len(args.scenario) != 1:
            ap.error("argument --scenario: give one scenario")
        for flag in ("log", "plot", "record", "view"):  # --view-host needs --view
            if getattr(args, flag):
                ap.error(f"argument --{flag}: this script writes tables only (--json); run the scenario script with "
                         "--law-friction for logs, plots, replays or a live view")

    args = parse(ap, argv, check)
    if args.list:
        print("\n".join(CONTROLLER_NAMES))
        return {}
    return run_study(selected_controllers(args.controller), args.scenario[0], args.duration, args.solver, args.workers,
                     args.json)


if __name__ == "__main__":
    main()
