"""Planar 3R arm pressing a frictionless vertical wall while sliding along it.

The wall is the plane x = 1.8 m, facing -x.  The tool (a 2 cm sphere) starts on the wall at z = 0.3 m
with its last link horizontal, the elbow below the shoulder-tool line: a posture in which the arm's own
weight presses the tool on the wall (with no force term, the wall carries 11.8 N of it at rest).  The
tool slides along z on a sine of 10 cm amplitude at 0.5 Hz, keeps its orientation, and holds a normal
force that steps between 5 N and 15 N every 1.25 s (force and motion change independently).  Metrics come
from MuJoCo's contact force and tool position after a 0.5 s settle.

    python scenarios/wall.py --controller qp
    python scenarios/wall.py --controller all --coupling --json wall.json --plot wall.png
    python scenarios/wall.py --controller all --profile motion_only
"""

from __future__ import annotations

import numpy as np

import robots
from wbc.reference import sine_motion, step_profile
from wbc.scenario import ContactScenario, main as scenario_main

WALL_X = 1.8  # m
AMPLITUDE, FREQUENCY = 0.1, 0.5  # m, Hz
FORCE_LOW, FORCE_HIGH, FORCE_PERIOD = 5.0, 15.0, 2.5  # N, N, s


def force_profile(duration: float):
    """Normal force on the robot (N): FORCE_LOW, FORCE_HIGH, ... switching every FORCE_PERIOD / 2."""
    times = np.arange(0.0, duration + FORCE_PERIOD, FORCE_PERIOD / 2)
    return step_profile(times, [FORCE_LOW if i % 2 == 0 else FORCE_HIGH for i in range(len(times))])


SCENARIO = ContactScenario(
    name="wall",
    description=__doc__.splitlines()[0],
    robot_name="planar_3r",
    surface=lambda offset: robots.wall(x=WALL_X + offset),
    contact_point=np.array([WALL_X, 0.0, 0.3]),
    orientation=np.eye(3),
    ik_guess=np.array([0.8, -2.3, 1.5]),
    ik_rows=(0, 2, 4),
    motion=lambda centre, rate: sine_motion(centre, [0, 0, 1], AMPLITUDE, FREQUENCY * rate),
    force=force_profile,
)


def main(argv=None) -> dict:
    return scenario_main(SCENARIO, argv)


if __name__ == "__main__":
    main()
