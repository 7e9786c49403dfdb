"""The whole command line of a contact scenario script (wall, incline, wipe, multicontact)."""

from __future__ import annotations

from scenarios.cli.flags import add_variant_flags, parse, scenario_parser, selected_controllers, variant_from
from scenarios.cli.output import blank_after_settle, progress, report_results, run_each, settle_reason
from scenarios.cli.plots import plot_scenario
from scenarios.cli.watch import hold_views, watch_factory
from wbc.hybrid import CONTROLLER_NAMES
from wbc.hybrid.scenario import COLUMNS, COUPLING_COLUMNS, ContactScenario


def main(scenario: ContactScenario, argv=None, *, doc: str | None = None,
         alternatives: dict[str, tuple[ContactScenario, str]] | None = None) -> dict:
    """Parse ``argv`` (the standard flags and the variant flags), run the selected controllers on ``scenario``,
    print the metrics table and write what the flags ask for; returns the metrics per controller (None where
    a metric is undefined).  ``doc`` is the script's docstring (its --help); ``alternatives`` maps a flag name
    to (another scenario, help): ``--NAME`` runs that one instead (e.g. wipe's ``--demanding``)."""
    alternatives = dict(alternatives or {})
    parser = scenario_parser(scenario.description, duration=scenario.duration, doc=doc, settle=scenario.settle)
    add_variant_flags(parser)
    if alternatives:
        group = parser.add_mutually_exclusive_group()
        for flag, (_, text) in alternatives.items():
            group.add_argument(f"--{flag}", action="store_true", help=f"{text} (default: off)")
    args = parse(parser, argv)
    if args.list:
        print("\n".join(CONTROLLER_NAMES))
        return {}
    for flag, (alternative, _) in alternatives.items():
        if getattr(args, flag.replace("-", "_")):
            scenario = alternative
    names = selected_controllers(args.controller)
    variant = variant_from(args)
    watchers: list = []
    short: set[str] = set()  # the controllers whose run has no tick after the settle

    def one(name):
        watch = watch_factory(args.view, args.record, name, len(names) > 1, watchers, host=args.view_host)
        result, log = scenario.simulate(name, variant, args.duration, args.solver, watch=watch)
        if args.coupling:
            progress("    decoupling pair ...")
            result.update(scenario.coupling(name, args.duration, args.solver, variant, nominal=log))
        if blank_after_settle(result, log, scenario.settle):
            short.add(name)
        return result, log

    results, logs = run_each(names, one)
    if args.law_friction:  # the laws' rows carry their friction-model names (khatib_friction, ...)
        label = {n: n if n == "qp" else f"{n}_friction" for n in names}
        results = {label[n]: r for n, r in results.items()}
        logs = {label[n]: lg for n, lg in logs.items()}
        short = {label[n] for n in short}
    columns = COLUMNS + (COUPLING_COLUMNS if args.coupling else ())
    extra_columns = {k for r in results.values() for k in r if k.endswith(("_force_rms_N", "_contact_loss"))}
    columns = columns + tuple(sorted(extra_columns - set(columns)))
    title = (f"{scenario.name}: {args.duration:g} s, profile {args.profile}, uncertainty {args.uncertainty}, "
             f"force {'feedback' if args.force_feedback else 'feed-forward'}"
             f"{', laws with the friction model' if args.law_friction else ''} (metrics after {scenario.settle} s)")
    report_results(args, title, results, logs, columns,
                   why=lambda path: settle_reason(args.duration, scenario.settle) if path[0] in short else None)
    if args.plot and logs:
        plot_scenario(scenario, logs, args.plot)
        progress(f"wrote {args.plot}")
    hold_views(watchers)
    return results
