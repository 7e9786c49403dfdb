"""The whole command line of a legged scenario script (quadruped, humanoid), and its plot.

The standard flags (``--controller --duration --json --log --plot --view --view-host --record --solver
--list``, checked by ``scenarios.cli.flags``) plus the push's size: ``--push-force`` (N) and
``--push-duration`` (s).  The controllers are the comparison's names; the laws that cannot express a legged
task are reported as refusals with their reason (``wbc.legged.REFUSALS``).
"""

from __future__ import annotations

import matplotlib
import numpy as np
import pinocchio as pin

from scenarios.cli.flags import nonnegative_float, parse, positive_float, scenario_parser, selected_controllers
from scenarios.cli.output import progress, report_results, run_each, settle_reason
from scenarios.cli.watch import hold_views, watch_factory
from wbc.legged import LEGGED_COMPARED_NAMES, LEGGED_CONTROLLER_NAMES
from wbc.legged.scenario import COLUMNS, LeggedScenario
from wbc.simulation.log import RunLog

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (after the backend is chosen)


def main(scenario: LeggedScenario, doc: str | None = None, argv=None) -> dict:
    """Parse ``argv``, run the selected controllers on ``scenario``, print the metrics table and write what the
    flags ask for; returns the metrics per controller (None where a metric is undefined)."""
    parser = scenario_parser(scenario.description, duration=scenario.duration, doc=doc, settle=scenario.settle,
                             controllers=LEGGED_CONTROLLER_NAMES, compared=LEGGED_COMPARED_NAMES)
    parser.add_argument("--push-force", type=nonnegative_float("N"), default=scenario.push_force, metavar="N",
                        help="size of the push on the base (N; 0: no push)" + (" (default: %(default)s)"
                             if scenario.push is not None else "; this scenario has no push"))
    parser.add_argument("--push-duration", type=positive_float("s"), default=scenario.push_duration, metavar="S",
                        help="how long the push lasts (s): the impulse is force x duration (default: %(default)s)")
    args = parse(parser, argv)
    if args.list:
        print("\n".join(LEGGED_CONTROLLER_NAMES))
        return {}
    names = selected_controllers(args.controller, LEGGED_CONTROLLER_NAMES, LEGGED_COMPARED_NAMES)
    watchers: list = []
    short: set[str] = set()

    def one(name):
        watch = watch_factory(args.view, args.record, name, len(names) > 1, watchers, targets={"com": "com"},
                              host=args.view_host)
        result, log = scenario.simulate(name, args.duration, args.solver, push_force=args.push_force,
                                        push_duration=args.push_duration, watch=watch)
        if not np.any(log.t >= scenario.settle):
            short.add(name)
        return result, log

    results, logs = run_each(names, one)
    impulse = args.push_force * args.push_duration if scenario.push is not None else 0.0
    title = (f"{scenario.name} ({scenario.robot_name}): {args.duration:g} s, push {args.push_force:g} N x "
             f"{args.push_duration:g} s = {impulse:g} N s (metrics after {scenario.settle} s unless whole-run)")
    report_results(args, title, results, logs, COLUMNS, describe=_describe,
                   why=lambda path: _why_undefined(path, results, short, args.duration, scenario.settle))
    if args.plot and logs:
        plot_legged(scenario, logs, args.plot)
        progress(f"wrote {args.plot}")
    hold_views(watchers)
    return results


def _why_undefined(path: tuple, results: dict, short: set[str], duration: float, settle: float) -> str | None:
    """Why the metric at ``path`` is undefined: a run no longer than the settle, or a torque jump through contact
    changes the run ends before (None: the default reason)."""
    if path[0] in short:
        return settle_reason(duration, settle)
    if str(path[-1]) in ("torque_jump_Nm", "torque_jump_rel"):  # NaN: no tick in a contact change's window
        changes = results[path[0]].get("contact_changes") or []
        if len(path) > 2 and path[1] == "contact_changes":  # that change; else the run's largest: its first change
            changes = [changes[path[2]]]
        if changes and duration <= min(c["start_s"] for c in changes):
            return f"the run ({duration:g} s) ends before the contact change"
    return None


def _describe(name: str, r: dict) -> str:
    """One line per controller that ran: stood or fell, and its torque jump through each contact change."""
    jumps = ", ".join(f"{c['foot']} {c['kind']} {c['torque_jump_Nm']:.3g}" for c in r.get("contact_changes", [])
                      if c.get("torque_jump_Nm") is not None)
    height, tilt = r.get("min_base_height_m"), r.get("max_tilt_deg")
    extremes = (f"min base height {height:.3f} m, max tilt {tilt:.1f} deg" if height is not None and tilt is not None
                else "no tick")
    return f"{'FELL' if r.get('fell') else 'stood'}; {extremes}; torque jumps (N m) {jumps or 'none'}"


def plot_legged(scenario: LeggedScenario, logs: dict[str, RunLog], path: str) -> None:
    """Four stacked panels: the CoM (x, y) against its reference, each foot's measured normal force (solid)
    and the controller's (dotted), the largest tick-to-tick torque change, and the base height."""
    fig, axes = plt.subplots(4, 1, figsize=(10, 12), sharex=True)
    ref_drawn = False
    robot, task = scenario.build()
    data = robot.model.createData()
    for name, log in logs.items():
        com = np.array([pin.centerOfMass(robot.model, data, q).copy() for q in log.q])
        if not ref_drawn:
            axes[0].plot(log.t, log.references["com"][:, 0], "k--", lw=1, label="reference x")
            axes[0].plot(log.t, log.references["com"][:, 1], "k:", lw=1, label="reference y")
            ref_drawn = True
        axes[0].plot(log.t, com[:, 0], lw=0.8, label=f"{name} x")
        axes[0].plot(log.t, com[:, 1], lw=0.8, label=f"{name} y")
        n = np.asarray(task.floor.normal)
        for c in task.contacts():
            line, = axes[1].plot(log.t, log.measured[c.name] @ n, lw=0.8, label=f"{name} {c.name}")
            if c.name in log.commanded:
                axes[1].plot(log.t, np.nan_to_num(log.commanded[c.name]) @ np.asarray(c.basis).T @ n, ":",
                             color=line.get_color(), lw=0.8)
        if len(log.t) > 1:
            axes[2].semilogy(log.t[1:], np.abs(np.diff(log.tau, axis=0)).max(axis=1) + 1e-9, lw=0.6, label=name)
        axes[3].plot(log.t, log.q[:, 2], lw=0.8, label=name)
    axes[0].set_ylabel("CoM (m)")
    axes[1].set_ylabel("normal force (N)\nsolid MuJoCo, dotted controller")
    axes[2].set_ylabel("max |Δτ| per tick (N m)")
    axes[3].set_ylabel("base height (m)")
    axes[3].set_xlabel("time (s)")
    axes[0].set_title(f"{scenario.name} ({scenario.robot_name})")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, ncol=4)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
