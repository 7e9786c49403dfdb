"""Franka Panda wiping a table: a 5 cm circle at 0.5 Hz in the table plane while pressing 15 N.

The table top is the plane z = 0.2 m (μ = 0.3); the circle is centred at (0.55, 0, 0.2) m.  The tool (a
1.5 cm sphere 22 cm beyond the flange) points straight down and keeps that orientation.  The Panda's
real torque limits apply (87 N m on joints 1-4, 12 N m on joints 5-7; MuJoCo clamps what exceeds them).
Kinetic friction μ f_n opposes the wiping; the QP models it (sliding contact), the closed-form laws see it
as a disturbance.

    python scenarios/wipe.py --controller all --coupling
"""

from __future__ import annotations

import numpy as np

import robots
from wbc.reference import circle_motion
from wbc.scenario import RAMP, ContactScenario, main as scenario_main

TABLE_Z, MU = 0.2, 0.3  # m, -
CENTRE = np.array([0.55, 0.0, TABLE_Z])  # m, on the table
RADIUS, FREQUENCY = 0.05, 0.5  # m, Hz
FORCE = 15.0  # N
DOWN = np.diag([1.0, -1.0, -1.0])  # tool z axis along -z


SCENARIO = ContactScenario(
    name="wipe",
    description=__doc__.splitlines()[0],
    robot_name="panda",
    surface=lambda offset: robots.table(height=TABLE_Z - offset, center_xy=CENTRE[:2], mu=MU),
    contact_point=CENTRE,
    orientation=DOWN,
    ik_guess=np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, np.pi / 4]),
    motion=lambda centre, rate: circle_motion(centre, [1, 0, 0], [0, 1, 0], RADIUS, FREQUENCY * rate, ramp=RAMP),
    force=lambda duration: (lambda t: np.array([FORCE])),
)


def main(argv=None) -> dict:
    return scenario_main(SCENARIO, argv)


if __name__ == "__main__":
    main()
