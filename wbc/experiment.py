"""What every scenario script shares: the standard flags, building controllers by name, the metrics
table, JSON output and plots.  Scenarios stay short scripts that compose a task and call these."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from wbc.controller import Controller
from wbc.hybrid import HybridTask
from wbc.laws import CONTROLLER_NAMES
from wbc.laws import make_controller as make_law
from wbc.log import RunLog


def scenario_parser(description: str, duration: float) -> argparse.ArgumentParser:
    """The flags every scenario takes."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--controller", default="qp",
                   help="controller name (qp or a closed-form law; see --list), or 'all'")
    p.add_argument("--duration", type=float, default=duration, help="simulated seconds (default %(default)s)")
    p.add_argument("--json", metavar="PATH", help="write the metrics of every controller to PATH")
    p.add_argument("--log", metavar="PATH.npz", help="save the per-tick log (one file per controller if several)")
    p.add_argument("--plot", metavar="PATH.png", help="plot force, motion and torque against the references")
    p.add_argument("--view", action="store_true",
                   help="watch the run live in meshcat (prints the local address; no display needed)")
    p.add_argument("--record", metavar="PATH.html",
                   help="write a self-contained HTML replay (one file per controller if several)")
    p.add_argument("--solver", default="proxsuite", help="QP back end for the qp controller (default proxsuite)")
    p.add_argument("--list", action="store_true", help="list the controller names and exit")
    return p


def all_controller_names() -> list[str]:
    """``qp`` followed by the closed-form laws, in the order the comparison tables use."""
    return list(CONTROLLER_NAMES)


def selected_controllers(arg: str) -> list[str]:
    """Expand --controller: 'all', one name, or a comma-separated list; raises on unknown names."""
    known = all_controller_names()
    names = known if arg == "all" else [n.strip() for n in arg.split(",") if n.strip()]
    unknown = [n for n in names if n not in known]
    if unknown:
        raise SystemExit(f"unknown controller(s) {unknown}; choose from {known} or 'all'")
    return names


def make_controller(name: str, task: HybridTask, dt: float = 1e-3, solver: str = "proxsuite") -> Controller:
    """Build controller ``name`` for ``task`` (``wbc.laws.make_controller``; ``solver`` is the QP's back end)."""
    return make_law(name, task, dt=dt, **({"solver": solver} if name == "qp" else {}))


class RunWatcher:
    """The ``--view`` / ``--record`` side of one run: a live meshcat view fed by ``on_tick`` (decimated,
    read-only: the run's numbers do not change) and/or an HTML replay written by ``finish``."""

    def __init__(self, robot, controller, q0, view: bool = False, record_path: str | None = None,
                 targets: dict | None = None):
        self.robot, self.controller, self.q0 = robot, controller, q0
        self.record_path = record_path
        self.targets = {"target": "position"} if targets is None else targets
        self.viewer = None
        if view:
            from wbc.view import Viewer

            self.viewer = Viewer(robot, controller, targets=self.targets, friction_cones=True, q0=q0)

    @property
    def on_tick(self):
        return None if self.viewer is None else self.viewer.on_tick

    def finish(self, log) -> None:
        """Write the replay (if asked) and push the last tick to the live view."""
        if self.record_path:
            if self.viewer is not None:
                self.viewer.record(log, self.record_path)
            else:
                from wbc.view import record

                record(self.robot, log, self.record_path, controller=self.controller, targets=self.targets,
                       friction_cones=True, q0=self.q0)
            progress(f"    replay written to {self.record_path}")
        if self.viewer is not None:
            self.viewer.flush()


def hold_views(watchers: list) -> None:
    """Keep live views open until Enter (interactive terminals only), then close them."""
    live = [w.viewer for w in watchers if w.viewer is not None]
    if live and sys.stdin is not None and sys.stdin.isatty():
        input("Live views: " + ", ".join(v.url for v in live) + "  -- press Enter to close them. ")
    for v in live:
        v.close()


def per_controller_path(path: str, name: str, several: bool) -> str:
    """``out.npz`` -> ``out_<name>.npz`` when several controllers write files."""
    if not several:
        return path
    p = Path(path)
    return str(p.with_name(f"{p.stem}_{name}{p.suffix}"))


def format_table(title: str, rows: dict[str, dict[str, float]], columns: Iterable[str]) -> str:
    """A plain-text table: one row per controller, one column per metric."""
    columns = list(columns)
    width = max([len("controller")] + [len(n) for n in rows]) + 2
    colw = [max(len(c), 10) + 2 for c in columns]
    lines = [title, "controller".ljust(width) + "".join(c.rjust(w) for c, w in zip(columns, colw))]
    for name, metrics in rows.items():
        cells = []
        for c, w in zip(columns, colw):
            value = metrics.get(c, float("nan"))
            if isinstance(value, str):
                cells.append(value.rjust(w))
            elif isinstance(value, (int, np.integer)):
                cells.append(f"{value:d}".rjust(w))
            else:
                cells.append(f"{value:.4g}".rjust(w))
        lines.append(name.ljust(width) + "".join(cells))
    return "\n".join(lines)


def print_results(title: str, results: dict, columns, describe=None) -> None:
    """Print the table of the controllers that ran, then one line per refusal; ``describe``
    (name, result) -> str adds a line per controller that ran."""
    print(format_table(title, {k: v for k, v in results.items() if "refused" not in v}, columns))
    for name, r in results.items():
        if "refused" in r:
            print(f"{name}: refused: {r['refused']}")
        elif describe is not None:
            print(f"{name}: {describe(name, r)}")


def report_results(args, title: str, results: dict, logs: dict, columns, describe=None) -> None:
    """``print_results``, then write --json and --log as the standard flags ask."""
    print_results(title, results, columns, describe)
    if args.json:
        write_json(args.json, results)
    if args.log:
        for name, log in logs.items():
            log.save(per_controller_path(args.log, name, len(logs) > 1))


def write_json(path: str, data: dict) -> None:
    Path(path).write_text(json.dumps(data, indent=2, default=_json_default) + "\n")


def _json_default(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(type(value))


def progress(message: str) -> None:
    """One line of progress on stderr (keeps stdout for the tables)."""
    print(message, file=sys.stderr, flush=True)


def run_each(names: list[str], run_one: Callable[[str], tuple[dict, RunLog]]) -> tuple[dict, dict]:
    """Run ``run_one(name)`` for every controller, timing it and reporting progress."""
    results, logs = {}, {}
    for i, name in enumerate(names, 1):
        start = time.perf_counter()
        progress(f"[{i}/{len(names)}] {name} ...")
        try:
            metrics, log = run_one(name)
        except ValueError as exc:  # a law that cannot express the scenario says so at construction
            progress(f"    {name}: cannot run here: {exc}")
            results[name] = {"refused": str(exc)}
            continue
        progress(f"    done in {time.perf_counter() - start:.1f} s")
        results[name], logs[name] = metrics, log
    return results, logs


def plot_runs(path: str, logs: dict[str, RunLog], title: str, force: Callable[[RunLog], tuple[np.ndarray, np.ndarray]],
              motion: Callable[[RunLog], tuple[np.ndarray, np.ndarray]], motion_label: str = "tangential position (m)") -> None:
    """Three stacked panels: normal force vs reference, motion vs reference, ‖τ‖ per controller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    ref_drawn = False
    for name, log in logs.items():
        f, f_ref = force(log)
        m, m_ref = motion(log)
        if not ref_drawn:
            axes[0].plot(log.t, f_ref, "k--", lw=1.5, label="reference")
            axes[1].plot(log.t, m_ref, "k--", lw=1.5, label="reference")
            ref_drawn = True
        axes[0].plot(log.t, f, lw=0.8, label=name)
        axes[1].plot(log.t, m, lw=0.8, label=name)
        axes[2].plot(log.t, np.linalg.norm(log.tau_applied, axis=1), lw=0.8, label=name)
    axes[0].set_ylabel("normal force (N)")
    axes[1].set_ylabel(motion_label)
    axes[2].set_ylabel("‖τ‖ (N m)")
    axes[2].set_xlabel("time (s)")
    axes[0].set_title(title)
    axes[0].legend(fontsize=7, ncol=4)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
