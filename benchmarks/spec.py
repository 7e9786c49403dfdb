"""A benchmark problem as data: the pieces of one QP controller, their parameters and tabulated references.

Every benchmark poses its problems through this module so that the same problem can be built

  - in this tree (``benchmarks/tick.py``, ``benchmarks/scaling.py``, ``benchmarks/export_qps.py``),
  - in a separate process on *another* checkout of wbc (``benchmarks/old_vs_new.py`` runs
    ``benchmarks/tick_worker.py`` with ``PYTHONPATH`` at an old commit's worktree), and
  - by the peers (``benchmarks/peers/*_tick.py`` read the same JSON and translate each piece into PlaCo's or
    TSID's own terms).

So this module imports nothing of wbc but ``tasks`` and ``wbc.QPController``, by name, at call time through
the modules it is handed (``build_controller(..., tasks_module, controller_class)``), and only the pieces
that wbc at commit 884ef99 already had are used by the cases that run there (``OLD_KINDS``).

A spec is a JSON-able dict::

    {"name": ..., "dt": 0.001, "regularization": 0.0,
     "tasks":       [{"kind": "FrameTask", "args": {...}}, ...],
     "contacts":    [{"kind": "PointContact", "args": {...}}, ...],
     "constraints": [{"kind": "TorqueLimits", "args": {...}}, ...]}

``args`` are the keyword arguments of the ``tasks`` class named by ``kind``, with two special values:
``{"table": NAME}`` stands for a reference tabulated per tick (over the arrays ``NAME/value``,
``NAME/velocity``, ``NAME/acceleration`` of the case's tables: the tree's ``wbc.reference.SampledReference``,
which the compiled tick samples in C++, or ``TabulatedReference`` here, the same rule, on a tree without it)
and ``{"contact": NAME}`` for the contact object of that name (a ``ContactForceTask``'s contact).  A
contact's ``surface`` is never passed: the cases use ``kp = 0`` on their contacts, so the gap term (the only
use of the surface) is zero.
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

#: the kinds a spec may name, and the ones wbc's tree at the session's start (884ef99) already had
KINDS = ("FrameTask", "PostureTask", "ContactForceTask", "TorqueRegularization", "ForceRegularization",
         "AccelerationRegularization", "CoMTask", "BaseOrientationTask", "PointContact", "SurfaceContact",
         "TorqueLimits", "JointPositionLimits")
OLD_KINDS = ("FrameTask", "PostureTask", "ContactForceTask", "TorqueRegularization", "ForceRegularization",
             "AccelerationRegularization", "PointContact", "TorqueLimits", "JointPositionLimits")
SECTIONS = ("tasks", "contacts", "constraints")


class TabulatedReference:
    """A reference known at the ticks of a recorded run: ``ref(t)`` is the row of the tick nearest to t
    (``wbc.reference.SampledReference``'s rule, for the trees that do not have it: 884ef99).

    With a velocity and an acceleration table it returns (value, velocity, acceleration) (a motion or an
    orientation reference, as ``tasks`` expects); with the value table only it returns the value (a force
    reference).  t outside the recorded span takes the first or the last row."""

    def __init__(self, t0: float, dt: float, value: np.ndarray, velocity: np.ndarray | None = None,
                 acceleration: np.ndarray | None = None):
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"tabulated reference: dt must be > 0, got {dt}")
        self.t0, self.dt = float(t0), float(dt)
        self.value = np.asarray(value, dtype=float)
        self.velocity = None if velocity is None else np.asarray(velocity, dtype=float)
        self.acceleration = None if acceleration is None else np.asarray(acceleration, dtype=float)
        self.n = self.value.shape[0]
        for name, table in (("velocity", self.velocity), ("acceleration", self.acceleration)):
            if table is not None and table.shape[0] != self.n:
                raise ValueError(f"tabulated reference: {name} has {table.shape[0]} rows, value has {self.n}")

        # what each tick returns, made once (a reference is read every tick: the lookup is all it costs)
        if self.velocity is None:
            self._rows = list(self.value)
        else:
            self._rows = list(zip(self.value, self.velocity, self.acceleration))

    def index(self, t: float) -> int:
        """The row of the tick nearest to t (clipped to the table)."""
        k = round((t - self.t0) / self.dt)
        return 0 if k < 0 else (self.n - 1 if k >= self.n else k)

    def __call__(self, t: float) -> np.ndarray | tuple[np.ndarray, np.ndarray, np.ndarray]:
        k = round((t - self.t0) / self.dt)  # self.index(t), inlined
        return self._rows[0 if k < 0 else (self.n - 1 if k >= self.n else k)]


def tables_of(arrays: Mapping[str, np.ndarray], prefix: str = "table:") -> dict[str, np.ndarray]:
    """The reference tables among a case file's arrays (keys ``table:NAME/part``), keyed ``NAME/part``."""
    return {k[len(prefix):]: np.asarray(v) for k, v in arrays.items() if k.startswith(prefix)}


def reference_class() -> type:
    """The imported tree's ``wbc.reference.SampledReference``, else ``TabulatedReference`` (same calls)."""
    return getattr(importlib.import_module("wbc.reference"), "SampledReference", TabulatedReference)


def reference(name: str, tables: Mapping[str, np.ndarray], t0: float, dt: float) -> Any:
    """The tabulated reference (``reference_class``) over ``tables[name + '/value']`` (and its velocity and
    acceleration tables when the case has them)."""
    key = f"{name}/value"
    if key not in tables:
        raise KeyError(f"reference table {name!r} is missing (have: {sorted({k.split('/')[0] for k in tables})})")
    parts = [tables[key]] + [tables[f"{name}/{p}"] for p in ("velocity", "acceleration") if f"{name}/{p}" in tables]
    return reference_class()(t0, dt, *parts)


def _resolve(value: Any, tables: Mapping[str, np.ndarray], t0: float, dt: float, contacts: Mapping[str, Any]
             ) -> Any:
    """An argument of a spec with its special values replaced (see the module docstring)."""
    if isinstance(value, dict) and set(value) == {"table"}:
        return reference(value["table"], tables, t0, dt)
    if isinstance(value, dict) and set(value) == {"contact"}:
        if value["contact"] not in contacts:
            raise KeyError(f"the spec names contact {value['contact']!r}, which it does not define")
        return contacts[value["contact"]]
    if isinstance(value, list):
        array = np.asarray(value)
        return array.astype(float) if array.dtype.kind in "biuf" else value
    return value


def check_spec(spec: Mapping[str, Any], kinds: tuple[str, ...] = KINDS) -> None:
    """ValueError naming the first piece whose kind is not among ``kinds``, or a malformed section."""
    for section in SECTIONS:
        for piece in spec.get(section, []):
            if not isinstance(piece, Mapping) or "kind" not in piece or "args" not in piece:
                raise ValueError(f"spec {spec.get('name')!r}: each entry of {section!r} needs a kind and args")
            if piece["kind"] not in kinds:
                raise ValueError(f"spec {spec.get('name')!r}: piece kind {piece['kind']!r} is not one of {kinds}")


def build_pieces(spec: Mapping[str, Any], tables: Mapping[str, np.ndarray], t0: float, tasks_module: Any
                 ) -> tuple[list, list, list]:
    """(tasks, contacts, constraints): the spec's pieces made from ``tasks_module`` (the ``tasks`` package of
    whichever tree runs).  Contacts are made first, so that force tasks can name them."""
    check_spec(spec)
    dt = float(spec["dt"])
    made: dict[str, list] = {}
    contacts: dict[str, Any] = {}
    for section in ("contacts", "tasks", "constraints"):
        made[section] = []
        for piece in spec.get(section, []):
            cls: Callable | None = getattr(tasks_module, piece["kind"], None)
            if cls is None:
                raise ValueError(f"this tree's tasks package has no {piece['kind']} (spec {spec.get('name')!r})")
            args = {k: _resolve(v, tables, t0, dt, contacts) for k, v in piece["args"].items()}
            obj = cls(**args)
            made[section].append(obj)
            if section == "contacts":
                contacts[obj.name] = obj
    return made["tasks"], made["contacts"], made["constraints"]


def build_controller(spec: Mapping[str, Any], tables: Mapping[str, np.ndarray], t0: float, model,
                     torque_limits: np.ndarray, tasks_module: Any, controller_class: type, solver: str = "proxsuite",
                     **options: Any) -> Any:
    """A ``QPController`` (``controller_class``) of the spec on the pinocchio ``model``; ``options`` are passed
    only when given (``eliminate_torques``, ``path``), so that a tree without them still builds the default."""
    tasks, contacts, constraints = build_pieces(spec, tables, t0, tasks_module)
    return controller_class(model, tasks, contacts, constraints, solver=solver, dt=float(spec["dt"]),
                            torque_limits=np.asarray(torque_limits, dtype=float),
                            regularization=float(spec.get("regularization", 0.0)), name=spec["name"], **options)


def dumps(spec: Mapping[str, Any]) -> str:
    """The spec as JSON text (numpy arrays as lists)."""
    return json.dumps(spec, default=_json_default, sort_keys=True)


def loads(text: str) -> dict:
    """A spec from its JSON text."""
    return json.loads(text)


def _json_default(value: object) -> object:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    raise TypeError(f"not JSON-able in a spec: {type(value).__name__}")


def piece(kind: str, **args) -> dict:
    """One entry of a spec section: ``{"kind": kind, "args": args}`` (arrays made lists)."""
    return {"kind": kind, "args": json.loads(json.dumps(args, default=_json_default))}


def table(name: str) -> dict:
    """The special argument value of a tabulated reference."""
    return {"table": name}


def contact_ref(name: str) -> dict:
    """The special argument value naming a contact."""
    return {"contact": name}


def kinds_used(spec: Mapping[str, Any]) -> list[str]:
    """The kind of every piece of a spec."""
    return [p["kind"] for s in SECTIONS for p in spec.get(s, [])]
