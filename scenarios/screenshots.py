"""The README's pictures: one meshcat snapshot per scenario (one controller's run), rendered by headless Chromium.

One PNG per picture: wall, incline, wipe, multicontact, make_break, quadruped (a foot in the air) and
humanoid (on one foot) — the run at a fixed time of each — and kinematic_stability (Raibert–Craig diverging
from its most unstable configuration; always that law).  The pictures go to the untracked folder out/img unless --out says otherwise; --refresh-images writes the
committed docs/img instead (the README's pictures: every picture, with the qp controller).  Needs a
Chromium-family browser on PATH (Debian: apt-get install chromium); without one, exits with status 1 before
any work.  It runs fixed scenes: there is no --duration, --json, --log, --plot, --view or --record.

    python scenarios/screenshots.py                        # writes out/img/*.png
    python scenarios/screenshots.py --refresh-images       # rewrites docs/img/*.png
    python scenarios/screenshots.py --only wall,make_break --out /tmp/img
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import pinocchio as pin

import robots
import scenarios
from scenarios import humanoid, kinematic_stability, make_break, quadruped
from scenarios.cli.flags import check_value, controllers, output_folder, parse, scenario_list, script_parser, selected_controllers
from scenarios.cli.output import progress
from wbc.hybrid import COMPARED_NAMES, make_controller
from wbc.hybrid.scenario import Variant
from wbc.legged import RUNNABLE_NAMES
from wbc.view import Viewer, screenshot
from wbc.view.chromium import BROWSERS, chromium

SHOTS = {"wall": 1.6, "incline": 1.6, "wipe": 1.6, "multicontact": 1.6, "make_break": 3.0}  # scenario: time (s)
#: scenario, time (s), camera distance (in heights of the centre of mass)
LEGGED = {"quadruped": (quadruped.SCENARIO, 5.4, 3.0), "humanoid": (humanoid.SCENARIO, 5.0, 1.4)}
PICTURES = tuple(SHOTS) + tuple(LEGGED) + ("kinematic_stability",)
DEFAULT_OUT = "out/img"  # untracked (.gitignore)
DOCS_IMG = Path(__file__).resolve().parent.parent / "docs" / "img"  # the README's pictures (committed)


def parser():
    p = script_parser(__doc__)
    p.add_argument("--controller", type=controllers(COMPARED_NAMES, several=False), default="qp", metavar="NAME|list",
                   help=f"the controller whose runs the pictures show (not kinematic_stability's): one of "
                        f"{', '.join(COMPARED_NAMES)}, or 'list' to print the names and exit; a law that cannot "
                        "express a scenario skips its picture (default: %(default)s)")
    p.set_defaults(list=False)
    p.add_argument("--only", type=scenario_list(PICTURES), default=",".join(PICTURES), metavar="NAMES",
                   help=f"comma-separated pictures to take, among {', '.join(PICTURES)} (default: every one)")
    p.add_argument("--out", type=output_folder(), default=None, metavar="DIR",
                   help=f"folder for the pictures <name>.png (default: {DEFAULT_OUT}, untracked)")
    p.add_argument("--refresh-images", action="store_true",
                   help=f"write the committed {DOCS_IMG.parent.name}/{DOCS_IMG.name}/ instead of --out; only with "
                        "the default --controller qp and --only, and without --out (default: off)")
    return p


def main(argv=None) -> None:
    p = parser()

    def check(args):
        if args.list:
            return
        names = selected_controllers(args.controller)
        if args.refresh_images:
            if args.out is not None:
                p.error(f"argument --refresh-images: writes into {DOCS_IMG}; it does not go with --out")
            changed = [f for f, bad in (("--controller", names != ["qp"]), ("--only", tuple(args.only) != PICTURES)) if bad]
            if changed:
                p.error(f"argument --refresh-images: {DOCS_IMG} holds the README's pictures (--controller qp, every "
                        f"picture); refusing to overwrite them with a different {' and '.join(changed)}")
            args.out = str(DOCS_IMG)
        if args.out is None:
            args.out = check_value(p, "--out", output_folder(), DEFAULT_OUT)
        if chromium() is None:  # before any folder is made
            p.exit(1, f"{p.prog}: error: no Chromium-family browser on PATH (looked for {', '.join(BROWSERS)}); "
                      "install one, e.g. on Debian: apt-get install chromium\n")

    args = parse(p, argv, check)
    if args.list:
        print("\n".join(COMPARED_NAMES))
        return
    (name_,) = selected_controllers(args.controller)
    out = Path(args.out)
    for name in (n for n in args.only if n in SHOTS):
        t = SHOTS[name]
        progress(f"{name} ...")
        try:
            if name == "make_break":
                _, log = make_break.simulate(name_, t + 0.05)
                robot, _, task, q0, *_ = make_break.build()
                controller = make_controller(name_, task)
            else:
                scenario = scenarios.load(name)
                robot, task, q0 = scenario.build(Variant(), t + 0.05)
                controller = make_controller(name_, task)
                _, log = scenario.simulate(name_, Variant(), t + 0.05)
        except ValueError as exc:  # a law that cannot express the scenario
            progress(f"    skipped: {name_} cannot run {name}: {exc}")
            continue
        viewer = Viewer(robot, controller, targets={"target": "position"}, friction_cones=True, q0=q0, live=False,
                        meshes="visual")
        viewer.snapshot(log, out / f"{name}.png", t=t, tail=0.2)  # a short replay: quick to render
        progress(f"    {out / f'{name}.png'}")
    for name in (n for n in args.only if n in LEGGED):
        scenario, t, distance = LEGGED[name]
        progress(f"{name} ...")
        legged = name_ if name_ in RUNNABLE_NAMES else "qp"
        if legged != name_:
            progress(f"    {name_} cannot run {name}: the picture shows qp")
        robot, task = scenario.build()
        controller = scenario.controller(legged, task)
        _, log = scenario.simulate(legged, t + 0.05)
        # forces drawn so that the robot's weight is 0.4 m long; no friction cones (at the arms' scale they hide
        # the robot); the camera ``distance`` heights away, looking at the centre of mass
        weight = 9.81 * pin.computeTotalMass(robot.model)
        height = float(pin.centerOfMass(robot.model, robot.model.createData(), robot.q0)[2])
        camera = {"target": [0.0, 0.0, height],
                  "position": [distance * height, -distance * height, (distance - 0.8) * height]}
        viewer = Viewer(robot, controller, targets={"com": "com"}, friction_cones=False, q0=robot.q0, live=False,
                        meshes="visual", force_scale=0.4 / weight, camera=camera)
        viewer.snapshot(log, out / f"{name}.png", t=t, tail=0.2)
        progress(f"    {out / f'{name}.png'}")
    if "kinematic_stability" in args.only:
        progress("kinematic_stability ...")  # Raibert–Craig diverging from its worst configuration
        with tempfile.TemporaryDirectory() as tmp:
            arm = robots.load("planar_2r", gravity=False)
            first = kinematic_stability.LAWS[0]
            worst = kinematic_stability.stability_map(arm, 100.0, 20.0)[first]["at_q"]
            kinematic_stability.simulate(arm, worst, 100.0, 20.0, record=f"{tmp}/ks.html")
            screenshot(f"{tmp}/ks_{first}.html", out / "kinematic_stability.png", budget_ms=400)
        progress(f"    {out / 'kinematic_stability.png'}")


if __name__ == "__main__":
    main()
