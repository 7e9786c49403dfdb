"""What the peer tick scripts share: reading a wbc case file, rebuilding the robot, and writing the results.

Runs in a peer's own virtual environment (``benchmarks/peers/build_peers.sh``): numpy and that venv's
pinocchio only (PlaCo 0.10.2 brings pin 3.8, TSID 1.9.0 pin 3.9), no wbc.

A case file (``write_case_file`` in ``benchmarks/cases.py``) holds the problem as data: ``spec`` (JSON, the
pieces of wbc's controller and their arguments, see ``benchmarks/spec.py``), ``robot`` (JSON: the URDF text,
free flyer or not, the joints locked at neutral, the frames added on top of the URDF's, the torque limits),
the states ``t``, ``q``, ``v``, the reference tables ``table:NAME/value|velocity|acceleration`` and wbc's
``check:M0``, ``check:h0`` (M and h at the first state).  ``load_case`` rebuilds the pinocchio model from the
URDF text and refuses to go on unless its M and h match wbc's to 1e-9 (relative): the peers then simulate
nothing, they solve the same tick problems at the same states.

A peer translates each piece of the spec into its own terms and says what it could not pose
(``Translation``: ``unsupported`` stops the run, exit status 3; ``notes`` are differences it accepts, written
into the output's meta).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import tempfile
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

MODEL_TOL = 1e-9  # relative, on M and h at the first state
UNSUPPORTED = 3  # exit status of a peer that cannot pose the case's problem


class Unsupported(Exception):
    """The peer cannot pose a piece of the problem (the message says which and why)."""


@dataclass
class Case:
    """A case file's content (see the module docstring) and the rebuilt model."""

    name: str
    spec: dict
    robot: dict
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tables: dict[str, np.ndarray]
    model: pin.Model
    torque_limits: np.ndarray

    @property
    def n(self) -> int:
        return len(self.t)

    @property
    def dt(self) -> float:
        return float(self.spec["dt"])

    def index(self, t: float) -> int:
        k = round((t - float(self.t[0])) / self.dt)
        return min(max(k, 0), len(self.t) - 1)

    def table(self, ref: Any, part: str = "value") -> np.ndarray | None:
        """The ``part`` table of a spec argument ``{"table": NAME}`` (None if it has no such part)."""
        return self.tables.get(f"{ref['table']}/{part}")

    def pieces(self, section: str) -> list[dict]:
        return list(self.spec.get(section, []))


def is_table(value: Any) -> bool:
    """Whether a spec argument is a tabulated reference ``{"table": NAME}``."""
    return isinstance(value, dict) and set(value) == {"table"}


def reduced_model(robot: dict) -> pin.Model:
    """The pinocchio model of a robot description: the URDF (with a free flyer if floating), the locked joints
    removed at neutral, the extra frames added."""
    if robot.get("urdf") is None:
        raise Unsupported(f"robot {robot['name']!r} is not built from a URDF")
    if robot["floating_base"]:
        full = pin.buildModelFromXML(robot["urdf"], pin.JointModelFreeFlyer())
    else:
        full = pin.buildModelFromXML(robot["urdf"])
    locked = [full.getJointId(n) for n in robot["locked_joints"]]
    model = pin.buildReducedModel(full, locked, pin.neutral(full)) if locked else full
    for f in robot["frames"]:
        joint = model.getJointId(f["joint"])
        placement = pin.SE3(np.array(f["rotation"], dtype=float), np.array(f["translation"], dtype=float))
        model.addFrame(pin.Frame(f["name"], joint, placement, pin.FrameType.OP_FRAME))
    return model


def urdf_with_locked_joints_fixed(robot: dict) -> str:
    """The URDF text for a peer that loads a URDF file itself (PlaCo): the locked joints made ``fixed`` (the
    same as locking them at neutral 0), their mimic tags dropped, and every extra frame a massless link on a
    fixed joint from the link its parent joint moves."""
    text = robot["urdf"]
    for name in robot["locked_joints"]:
        text, n = re.subn(rf'(<joint[^>]*name="{re.escape(name)}"[^>]*type=")\w+(")', r"\1fixed\2", text)
        if n != 1:
            text, n = re.subn(rf'(<joint[^>]*type=")\w+("[^>]*name="{re.escape(name)}")', r"\1fixed\2", text)
        if n != 1:
            raise Unsupported(f"cannot find the locked joint {name!r} in the URDF")
    text = re.sub(r"\s*<mimic[^>]*/>", "", text)
    extra = []
    for f in robot["frames"]:
        child = re.search(rf'<joint[^>]*name="{re.escape(f["joint"])}".*?<child\s+link="([^"]+)"', text, re.DOTALL)
        if child is None:
            raise Unsupported(f"cannot find the child link of joint {f['joint']!r} in the URDF")
        x, y, z = f["translation"]
        r, p, yaw = pin.rpy.matrixToRpy(np.array(f["rotation"], dtype=float))
        extra.append(f'  <link name="{f["name"]}"/>\n  <joint name="{f["name"]}_joint" type="fixed">\n'
                     f'    <origin rpy="{r} {p} {yaw}" xyz="{x} {y} {z}"/>\n    <parent link="{child.group(1)}"/>\n'
                     f'    <child link="{f["name"]}"/>\n  </joint>\n')
    return text.replace("</robot>", "".join(extra) + "</robot>")


def load_case(path: str) -> Case:
    """Read a case file and rebuild its model (ValueError if its M, h differ from wbc's)."""
    z = np.load(path, allow_pickle=False)
    spec = json.loads(str(z["spec"]))
    robot = json.loads(str(z["robot"]))
    model = reduced_model(robot)
    q, v = z["q"], z["v"]
    if q.shape[1] != model.nq or v.shape[1] != model.nv:
        raise ValueError(f"{path}: states of {q.shape[1]}/{v.shape[1]} entries, the rebuilt model has nq={model.nq}, "
                         f"nv={model.nv}")
    data = model.createData()
    M = pin.crba(model, data, q[0])
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(model, data, q[0], v[0])
    for name, mine, theirs in (("M", M, z["check:M0"]), ("h", h, z["check:h0"])):
        err = float(np.abs(mine - theirs).max() / max(1.0, np.abs(theirs).max()))
        if err > MODEL_TOL:
            raise ValueError(f"{path}: the rebuilt model's {name} differs from wbc's by {err:.2e} (relative)")
    tables = {k[len("table:"):]: z[k] for k in z.files if k.startswith("table:")}
    return Case(spec["name"], spec, robot, z["t"], q, v, tables, model, np.asarray(z["torque_limits"], dtype=float))


@dataclass
class Translation:
    """How a peer posed the problem: the differences it accepts (``notes``) and the pieces it left out."""

    notes: list[str] = field(default_factory=list)
    left_out: list[str] = field(default_factory=list)


def uniform(values: Any, what: str) -> float:
    """The one value of a gain the peer takes as a scalar (Unsupported if they differ)."""
    a = np.atleast_1d(np.asarray(values, dtype=float))
    if not np.allclose(a, a[0]):
        raise Unsupported(f"{what}: per-axis values {a.tolist()} (this peer takes one value)")
    return float(a[0])


def temporary_urdf(text: str) -> str:
    """A temporary file holding ``text`` (the caller removes it)."""
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(text)
    return f.name


def remove(path: str) -> None:
    """Delete a file if it is there."""
    try:
        os.unlink(path)
    except OSError:
        pass


def whole_number(parser: Any, flag: str, text: str, minimum: int) -> int:
    """``int(text)`` if it is a whole number >= ``minimum``, else the parser's error naming ``flag`` (exit 2)."""
    try:
        value = int(text)
    except ValueError:
        value = minimum - 1
    if value < minimum:
        parser.error(f"argument {flag}: invalid value {text!r}: need a whole number >= {minimum}")
    return value


def peer_command_line(doc: str, argv: list[str] | None) -> tuple[argparse.Namespace, int, int | None]:
    """The command line every peer script takes, ``CASE OUTPUT.npz [--warmup N] [--ticks N]``, checked (a bad
    value exits 2 naming the flag): (args, warm-up ticks, timed ticks or None for every state)."""
    ap = argparse.ArgumentParser(description=doc.strip(), formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("case")
    ap.add_argument("output")
    ap.add_argument("--warmup", default="200", help="untimed ticks first, >= 0 (default: %(default)s)")
    ap.add_argument("--ticks", default=None, help="timed ticks, >= 1 (default: every state)")
    args = ap.parse_args(argv)
    warmup = whole_number(ap, "--warmup", args.warmup, 0)
    ticks = whole_number(ap, "--ticks", args.ticks, 1) if args.ticks is not None else None
    if not args.output.endswith(".npz"):
        ap.error(f"argument output: invalid value {args.output!r}: need a file name ending in .npz")
    return args, warmup, ticks


def timing_summary(seconds: np.ndarray) -> dict[str, float]:
    """p50, p95, p99, max and mean (µs) of per-tick times (s)."""
    a = np.asarray(seconds, dtype=float) * 1e6
    return {"p50": float(np.percentile(a, 50)), "p95": float(np.percentile(a, 95)), "p99": float(np.percentile(a, 99)),
            "max": float(a.max()), "mean": float(a.mean())}


def save(path: str, meta: dict, **arrays: np.ndarray) -> None:
    """The output npz: the arrays and ``meta`` as JSON text."""
    if not str(path).endswith(".npz"):
        raise ValueError(f"output {path!r}: need a file name ending in .npz")
    np.savez(path, meta=np.array(json.dumps(meta)), **arrays)


def clock() -> float:
    """The timer every peer uses (``time.perf_counter``, s)."""
    return time.perf_counter()
