"""Planar 3R arm pressing a frictionless vertical wall while sliding along it.

The wall is the plane x = 1.8 m, facing -x.  The tool (a 2 cm sphere) starts on the wall at z = -0.6 m
with its last link horizontal; it slides along z on a sine of 10 cm amplitude at 0.5 Hz, keeps its
orientation, and holds a normal force that steps between 5 N and 15 N every 1.25 s (so that force and
motion change independently).  Metrics come from MuJoCo's contact force and tool position after a
0.5 s settle.

    python scenarios/wall.py --controller qp
    python scenarios/wall.py --controller all --json wall.json --plot wall.png
"""

from __future__ import annotations

import numpy as np

import robots
from wbc import metrics, run
from wbc.experiment import (all_controller_names, format_table, make_controller, per_controller_path, plot_runs,
                            run_each, scenario_parser, selected_controllers, write_json)
from wbc.hybrid import HybridTask
from wbc.ik import solve_ik
from wbc.reference import sine_motion, step_profile

WALL_X = 1.8  # m
START = np.array([WALL_X, 0.0, -0.6])  # contact point on the wall (m); the tool centre is one radius off
AMPLITUDE, FREQUENCY = 0.1, 0.5  # m, Hz
FORCE_LOW, FORCE_HIGH, FORCE_PERIOD = 5.0, 15.0, 2.5  # N, N, s
SETTLE = 0.5  # s
COLUMNS = ("force_rms_N", "motion_rms_m", "effort_Nm2s", "peak_torque_Nm", "contact_loss", "failed_ticks",
           "mean_tick_us")


def force_profile(duration: float = 60.0):
    """Normal force on the robot (N): FORCE_LOW, FORCE_HIGH, ... switching every FORCE_PERIOD / 2."""
    times = np.arange(0.0, duration + FORCE_PERIOD, FORCE_PERIOD / 2)
    values = [FORCE_LOW if i % 2 == 0 else FORCE_HIGH for i in range(len(times))]
    return step_profile(times, values)


def build(duration: float = 60.0, masses=(1.0, 1.0, 1.0), wall_x: float = WALL_X):
    """The robot (with its wall), the hybrid task and the start configuration."""
    wall = robots.wall(x=wall_x)
    robot = robots.load("planar_3r", surfaces=(wall,), masses=masses)
    centre = START + np.array([wall_x - WALL_X - robot.tool_radius, 0.0, 0.0])
    q0 = solve_ik(robot.model, robot.tool_frame, centre, np.eye(3), q_init=robot.q0, rows=[0, 2, 4])
    task = HybridTask(robot=robot, surface=wall, motion=sine_motion(centre, [0, 0, 1], AMPLITUDE, FREQUENCY),
                      orientation=np.eye(3), normal_force=force_profile(duration), posture=q0)
    return robot, task, q0


def evaluate(log, task: HybridTask, settle: float = SETTLE) -> dict:
    """The wall metrics, from MuJoCo's data in ``log``."""
    m = log.t >= settle
    fn = metrics.normal_force(log, "tool", task.normal)
    z_ref = log.references["position"][:, 2]
    return {
        "force_rms_N": metrics.rms(fn[m] - log.references["force"][m, 0]),
        "motion_rms_m": metrics.rms(log.tool[m, 2] - z_ref[m]),
        "effort_Nm2s": metrics.effort(log, m),
        "peak_torque_Nm": metrics.peak_torque(log, m),
        "contact_loss": metrics.contact_loss(log, "tool", m),
        "failed_ticks": metrics.failure_ticks(log),
        "mean_tick_us": float(np.mean(log.total_time) * 1e6),
    }


def simulate(name: str, duration: float, solver: str = "proxsuite", on_tick=None):
    """Run controller ``name`` on the wall; returns (metrics, log)."""
    robot, task, q0 = build(duration)
    controller = make_controller(name, task, solver=solver)
    log = run(controller, robot, duration, q0, contacts={"tool": "tool_tip"}, on_tick=on_tick,
              references={"force": task.normal_force, "position": lambda t: task.motion(t)[0]})
    return evaluate(log, task), log


def main(argv=None) -> dict:
    args = scenario_parser(__doc__.splitlines()[0], duration=5.0).parse_args(argv)
    if args.list:
        print("\n".join(all_controller_names()))
        return {}
    names = selected_controllers(args.controller)
    results, logs = run_each(names, lambda n: simulate(n, args.duration, args.solver))
    print(format_table(f"wall: planar 3R, frictionless wall, {args.duration:g} s (metrics after {SETTLE} s)",
                       results, COLUMNS))
    if args.json:
        write_json(args.json, results)
    if args.log:
        for name, log in logs.items():
            log.save(per_controller_path(args.log, name, len(logs) > 1))
    if args.plot and logs:
        _, task, _ = build(args.duration)
        plot_runs(args.plot, logs, "wall",
                  force=lambda lg: (metrics.normal_force(lg, "tool", task.normal), lg.references["force"][:, 0]),
                  motion=lambda lg: (lg.tool[:, 2], lg.references["position"][:, 2]), motion_label="tool z (m)")
    return results


if __name__ == "__main__":
    main()
