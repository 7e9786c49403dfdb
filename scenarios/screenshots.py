"""The README's pictures: one meshcat snapshot per scenario (the QP's run), rendered by headless Chromium.

    python scenarios/screenshots.py --out docs/img       # needs Debian's chromium
"""

from __future__ import annotations

import argparse
from pathlib import Path

from wbc.experiment import make_controller, progress
from wbc.scenario import Variant
from wbc.view import Viewer

from scenario_lookup import load_module

SHOTS = {"wall": 1.6, "incline": 1.6, "wipe": 1.6, "multicontact": 1.6, "make_break": 3.0}  # scenario: time (s)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/img")
    parser.add_argument("--controller", default="qp")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, t in SHOTS.items():
        progress(f"{name} ...")
        module = load_module(name)
        if name == "make_break":
            result, log = module.simulate(args.controller, t + 0.05)
            robot, _, task, q0, *_ = module.build()
            controller = make_controller(args.controller, task)
        else:
            scenario = module.SCENARIO
            robot, task, q0 = scenario.build(Variant(), t + 0.05)
            controller = make_controller(args.controller, task)
            _, log = scenario.simulate(args.controller, Variant(), t + 0.05)
        viewer = Viewer(robot, controller, targets={"target": "position"}, friction_cones=True, q0=q0, live=False,
                        meshes="visual")
        viewer.snapshot(log, out / f"{name}.png", t=t)
        progress(f"    {out / f'{name}.png'}")
    progress("kinematic_stability ...")  # Raibert–Craig diverging from its worst configuration
    import tempfile

    import robots
    from wbc.view import screenshot

    ks = load_module("kinematic_stability")
    with tempfile.TemporaryDirectory() as tmp:
        arm = robots.load("planar_2r")
        worst = ks.stability_map(arm, 100.0, 20.0)["raibert_craig"]["at_q"]
        ks.simulate(arm, worst, 100.0, 20.0, record=f"{tmp}/ks.html")
        screenshot(f"{tmp}/ks_raibert_craig.html", out / "kinematic_stability.png", budget_ms=400)
    progress(f"    {out / 'kinematic_stability.png'}")


if __name__ == "__main__":
    main()
