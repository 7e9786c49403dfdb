"""The compiled tick (``wbc._native``, C++ in native/): the Python side of ``QPController(path="native")``.

The Python formulation (``wbc.formulation``, ``tasks/``) stays the readable reference and the path for
pieces a user writes in Python.  For the built-in vocabulary the same QP, row for row, is built and solved
in C++: per tick only what is Python's is evaluated in Python (the task references, callables of t — a
``wbc.reference.SampledReference`` is sampled in C++ instead, a ``ConstantReference`` written once; the
task weights, which may change at run time; the contacts' ``active`` flags; the measured forces), those
numbers go into one preallocated buffer, and **one** call runs the pinocchio pass, the assembly, the solve
and the read-out, writing x = [q̈; τ; λ] into another preallocated buffer (no copies: the C++ side holds
views of these numpy arrays between ticks).  That call also reads the numbers (``InputWriter`` in
native/src/module.cpp), from lists of sources this module builds once per controller (``NativeQP``): it
runs the Python statements its comments name (``float(task.weight)``, ``ref(t)``, ``view[:] = value``, ...)
with their exceptions, copying a value itself only when it is a C-contiguous float64 array of the view's
shape and leaving every other assignment to numpy (numpy's floating-point errors silenced from the first
Python code it runs to the end of the inputs); then it checks that q, v and t are finite (else it runs
nothing: ``NONFINITE_STATE``) and keeps q as the last finite configuration (``q_last``).  It also writes M,
h and J_f into the Python formulation's own arrays, so that ``formulation.dynamics_residual`` holds on
either path, and the tick's timings into ``info``.

Which pieces have a native counterpart: the classes of ``tasks/`` listed in ``EXPORTERS``, matched by
their exact class (module and name: a user's subclass runs in Python).  Each exporter reads the bound
Python object's parameters once (``Params`` in native/src/params.hpp) and says which numbers it writes per
tick; each C++ class (native/src/tasks/, one file per piece) documents the same layout.  What the Python
piece reads anew each tick is read anew on the native path too: the weights, the ``active`` flags, the
references, and the numeric parameters a user may change at run time (gains, force bounds, limits; the
exporters' ``live`` lists).  An array parameter is copied when it is *replaced* (``task.kp = 2 * task.kp``);
changing one in place (``task.kp[0] = 5``) is not seen.  What fixes the shape of the problem (frames, masks,
bases, friction pyramids, joint subsets, surfaces) is read when the controller is built, as in Python.

The input buffer (float64): [t (s) | one weight per task | one active flag per contact | each piece's own
inputs]; the state buffer holds the pieces' internal state (a ``ContactForceTask``'s integral, which
becomes a view of it, so that its ``reset`` and reads see the C++ numbers).

Status codes of a tick (``TickStatus`` in native/src/tick.hpp): ``OK``, ``INVALID_WEIGHT``,
``NONFINITE_REFERENCE``, ``SOLVER_FAILED`` (after the solver's own cold retry), ``NONFINITE_SOLUTION``,
``NONFINITE_STATE`` (q, v or t holds a NaN or an inf: nothing run; the Python checks then say which), and
``UNUSUAL_MEASUREMENT`` from ``run_record`` only (a measured force that is not a C-contiguous float64 3-vector of
finite numbers in a dict: nothing written or run; the Python checks then say what it is).
``wbc.qp_controller`` maps them to ``wbc.Status`` and, on the rare failing tick, copies the native rows
into the Python formulation (``export``) and runs its Python fallbacks on them.

Solvers: ``"proxsuite"`` (dense ProxQP, the settings of ``wbc.solvers.ProxsuiteSolver``, workspace kept,
warm start, one cold retry) and ``"eiquadprog"`` (eiquadprog-fast, TSID's active-set solver, on H + 1e-10 I
like the Python back ends that need a definite H; the last solve's active set tried first through one KKT
solve; dependent equality rows handed to proxsuite: native/src/solvers.hpp).  ``EiquadprogSolver`` runs the
latter on the Python path.  τ eliminated + eiquadprog is the fastest configuration on every benchmark case
(benchmarks/results/tick.md, peers.md); the defaults stay proxsuite with τ kept: eiquadprog's ε picks one
optimum where H is only semidefinite (2e-8 N m off the gravity torques of a posture-only Panda at rest, where
proxsuite is exact to 1e-15), proxsuite reaches its iteration cap on an ill-conditioned stance problem in the
eliminated form (tests/test_legged.py), and either switch moves every committed result.  Name them where the
speed matters.

The extension is compiled against exact releases of libpinocchio, proxsuite, eiquadprog and cmeel-boost
(pyproject.toml); their shared libraries carry no version, so it is loaded only when the installed releases
are those (``BUILT_WITH``); otherwise ``AVAILABLE`` is False and ``UNAVAILABLE`` says why.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from importlib import metadata
from typing import Callable, Mapping

import numpy as np
import pinocchio as pin

from wbc.conditioning import STRUCTURAL_RANK
from wbc.controller import ControlResult, Status, restore_float_errors, silence_float_errors
from wbc.formulation import QPFormulation
from wbc.reference import ConstantReference, SampledReference
from wbc.solvers import ProxsuiteSolver, QPSolver, SolveOutput

try:
    from wbc._native_build_info import BUILT_WITH
except ImportError:  # a source tree without the built extension
    BUILT_WITH = {}


def _check_versions() -> str:
    """Why the extension cannot be loaded ('' when it can)."""
    if not BUILT_WITH:
        return "wbc._native is not built (install the package: pip install -e .)"
    mismatch = []
    for dist, built in BUILT_WITH.items():
        try:
            installed = metadata.version(dist)
        except metadata.PackageNotFoundError:
            installed = "not installed"
        if installed != built:
            mismatch.append(f"{dist}: built against {built}, installed {installed}")
    if mismatch:
        return ("wbc._native was built against other C++ libraries than the installed ones (" + "; ".join(mismatch)
                + "); reinstall wbc (pip install --force-reinstall --no-deps -e .)")
    return ""


UNAVAILABLE = _check_versions()
_native = None
if not UNAVAILABLE:
    try:
        from wbc import _native
    except ImportError as exc:  # a broken build must not take the Python path down with it
        UNAVAILABLE = f"wbc._native does not load: {exc}"
AVAILABLE = _native is not None

# the status codes of NativeTick.tick and .run_record (native/src/tick.hpp)
(OK, INVALID_WEIGHT, NONFINITE_REFERENCE, SOLVER_FAILED, NONFINITE_SOLUTION, NONFINITE_STATE,
 UNUSUAL_MEASUREMENT) = range(7)

#: the back ends the native tick runs (module docstring: why proxsuite stays the default)
SOLVERS = ("proxsuite", "eiquadprog")


class NotNative(Exception):
    """A piece (or a setting) that the native tick does not cover; the message says why."""


@dataclass(frozen=True)
class ReferenceInput:
    """Each tick: ``ref = piece.<attr>``; unless it is the ``ConstantReference`` last written, ``value = ref(t)``
    (sampled in C++ when ref is a ``SampledReference``) goes into ``views`` (one view: ``views[0][:] = value``;
    more: ``p, v, a = value`` and each part into its view, ``_assign_parts``)."""

    attr: str
    views: tuple[np.ndarray, ...]


@dataclass(frozen=True)
class MeasuredInput:
    """Each tick: ``m = measured.get(contact)``; ``flag[0] = 0.0`` if m is None, else ``force[:] = m`` (a WORLD
    force, N) and ``flag[0] = 1.0``."""

    contact: str
    force: np.ndarray
    flag: np.ndarray


@dataclass
class Exported:
    """One piece as the native tick takes it: its parameters; ``live``, the numeric attributes the Python
    piece reads anew each tick (name, 0 for a float or the size of an array), written first in its input
    block; then how many more numbers it reads per tick (``inputs(view)`` returns what fills ``view``, the
    rest of its block: ``ReferenceInput`` and ``MeasuredInput`` items, views into it) and the size of its
    state (``attach_state(view)``)."""

    params: dict
    live: tuple[tuple[str, int], ...] = ()
    n_inputs: int = 0
    inputs: Callable[[np.ndarray], list] | None = None
    n_states: int = 0
    attach_state: Callable[[np.ndarray], None] | None = None


def _kind(piece) -> str:
    return f"{type(piece).__module__}.{type(piece).__qualname__}"


def _floats(value) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(value, dtype=float))


def _surface(contact) -> tuple[bool, np.ndarray, np.ndarray]:
    """(has_surface, point, normal) of a contact's surface; only ``robots.scene.Surface`` (whose
    signed_distance is (p − point)·normal) has a native counterpart."""
    s = contact.surface
    if s is None:
        return False, np.zeros(3), np.zeros(3)
    if (type(s).__module__, type(s).__qualname__) != ("robots.scene", "Surface"):
        raise NotNative(f"contact {contact.name!r}: its surface is a {type(s).__qualname__}, not a robots.scene.Surface")
    return True, _floats(s.point), _floats(s.normal)


# ------------------------------------------------------------------------------------------------ exporters
# One per class of tasks/, each the Python half of the C++ file of the same name in native/src/tasks/.

def _assign_parts(views: tuple[np.ndarray, ...], value) -> None:
    """A reference's value that is not a tuple of ``len(views)`` parts, into its views, unpacked as the Python
    pieces unpack it (``p_ref, v_ref, a_ref = ref(t)``: the same ValueError when the count differs)."""
    if len(views) == 3:
        a, b, c = value
        parts = (a, b, c)
    elif len(views) == 2:
        a, b = value
        parts = (a, b)
    else:
        parts = tuple(value)
        if len(parts) != len(views):
            raise ValueError(f"a reference returned {len(parts)} parts, expected {len(views)}")
    for view, part in zip(views, parts):
        view[:] = part


def _frame_task(task, f: QPFormulation) -> Exported:
    """Inputs: p_ref, v_ref, a_ref (if a position reference), R_ref (row-major), ω_ref, ω̇_ref (if an
    orientation reference)."""
    has_p, has_o = task.position is not None, task.orientation is not None
    params = dict(frame=task.frame, rows=task.rows, axes=task.axes, has_position=float(has_p),
                  has_orientation=float(has_o))

    def inputs(buf: np.ndarray) -> list:
        out = [ReferenceInput("position", (buf[0:3], buf[3:6], buf[6:9]))] if has_p else []
        if has_o:
            i = 9 if has_p else 0
            out.append(ReferenceInput("orientation", (buf[i:i + 9].reshape(3, 3), buf[i + 9:i + 12], buf[i + 12:i + 15])))
        return out

    return Exported(params, (("kp", 6), ("kd", 6)), 9 * has_p + 15 * has_o, inputs)


def _swing_foot_task(task, f: QPFormulation) -> Exported:
    """FrameTask's rows, the reference computed on the C++ side from the swing's parameters; no reference
    inputs.  State: the task's ``capture`` (p₀, R₀ row-major, has p₀, has R₀), shared with the Python task."""
    frame = _frame_task(task, f)
    given = task._R_given is not None
    params = dict(frame.params, lift_off=task.lift_off, touch_down=task.touch_down, target=task.target,
                  apex_height=task.apex_height, has_given_orientation=float(given),
                  given_orientation=task._R_given if given else np.eye(3))

    def attach_state(view: np.ndarray) -> None:
        view[:] = task.capture
        task.capture = view  # the task's capture is now the numbers the C++ side writes

    return Exported(params, frame.live, 0, None, task.capture.size, attach_state)


def _posture_task(task, f: QPFormulation) -> Exported:
    """Inputs: q_ref (nq), v_ref (nv), a_ref (nv)."""
    nq, nv = f.state.nq, f.state.nv
    params = dict(dofs=task.dofs)

    def inputs(buf: np.ndarray) -> list:
        return [ReferenceInput("reference", (buf[:nq], buf[nq:nq + nv], buf[nq + nv:]))]

    return Exported(params, (("kp", task.dim), ("kd", task.dim)), nq + 2 * nv, inputs)


def _contact_force_task(task, f: QPFormulation) -> Exported:
    """Inputs: f_ref (dim), the measured WORLD force (3) and whether there is one (1).  State: the integral."""
    dim, name = task.dim, task.contact.name
    params = dict(contact=name)

    def inputs(buf: np.ndarray) -> list:
        return [ReferenceInput("reference", (buf[:dim],)), MeasuredInput(name, buf[dim:dim + 3], buf[dim + 3:dim + 4])]

    def attach_state(view: np.ndarray) -> None:
        view[:] = task.integral
        task.integral = view  # the task's integral is now the numbers the C++ side integrates

    return Exported(params, (("kp", 0), ("ki", 0), ("integral_limit", 0)), dim + 4, inputs, dim, attach_state)


def _regularization(task, f: QPFormulation) -> Exported:
    block = getattr(f.layout, task.block)
    return Exported(dict(start=block.start, size=block.stop - block.start))


def _point_contact(contact, f: QPFormulation) -> Exported:
    has_surface, point, normal = _surface(contact)
    n_in = contact.n_in
    C = np.zeros((n_in, contact.dim))  # the constant rows, as the Python contact writes them
    if n_in:
        contact.force_bounds(C, np.zeros(n_in), np.zeros(n_in))
    friction = C[1:] if n_in else np.zeros((0, contact.dim))
    return Exported(dict(frame=contact.frame, dim=contact.dim, basis=contact.basis, bilateral=float(contact.bilateral),
                         n_friction=friction.shape[0], friction=friction, has_surface=float(has_surface),
                         surface_point=point, surface_normal=normal),
                    tuple((name, 0) for name in ("f_min", "f_max", "kp", "kd", "offset", "sliding_mu", "slip_velocity")))


def _com_task(task, f: QPFormulation) -> Exported:
    """Inputs: c_ref, ċ_ref, c̈_ref (3 each, WORLD)."""
    def inputs(buf: np.ndarray) -> list:
        return [ReferenceInput("reference", (buf[0:3], buf[3:6], buf[6:9]))]

    return Exported(dict(rows=task.rows), (("kp", 3), ("kd", 3)), 9, inputs)


def _centroidal_momentum_task(task, f: QPFormulation) -> Exported:
    """Inputs: h_ref, ḣ_ref (6 each)."""
    def inputs(buf: np.ndarray) -> list:
        return [ReferenceInput("reference", (buf[0:6], buf[6:12]))]

    return Exported(dict(rows=task.rows), (("kd", 6),), 12, inputs)


def _surface_contact(contact, f: QPFormulation) -> Exported:
    has_surface, point, normal = _surface(contact)
    corner = contact._corner  # the PointContact whose rows every corner has (tasks/surface_contact.py)
    rows = np.zeros((corner.n_in, 3))
    corner.force_bounds(rows, np.zeros(corner.n_in), np.zeros(corner.n_in))
    return Exported(dict(frame=contact.frame, n_corners=contact.n_corners, corners=contact.corners, axes=contact.axes,
                         corner_rows=rows, has_surface=float(has_surface), surface_point=point, surface_normal=normal),
                    (("kp", 0), ("kd", 0), ("_corner.f_min", 0), ("_corner.f_max", 0)))


def _ramped_contact(contact, f: QPFormulation) -> Exported:
    """The wrapped contact's parameters (prefixed "inner.") and inputs, then the bound f̄ the schedule set."""
    inner = _export(contact.contact, f)
    if inner.inputs or inner.n_inputs:
        raise NotNative(f"contact {contact.name!r}: its wrapped contact reads per-tick inputs")
    params = {f"inner.{k}": v for k, v in inner.params.items()}
    params.update(normal_selector=contact.normal_selector,
                  n_inner_inputs=sum(max(size, 1) for _, size in inner.live))
    live = tuple((f"contact.{name}", size) for name, size in inner.live) + (("_bound", 0),)
    return Exported(params, live)


def _torque_limits(con, f: QPFormulation) -> Exported:
    na = f.layout.na
    return Exported(dict(na=na), (("limits", na),))


def _joint_position_limits(con, f: QPFormulation) -> Exported:
    na = f.layout.na
    return Exported(dict(na=na), (("q_min", na), ("q_max", na), ("braking", 0)))


def _joint_velocity_limits(con, f: QPFormulation) -> Exported:
    na = f.layout.na
    return Exported(dict(na=na), (("v_max", na),))


#: class (module.qualname) -> (the C++ kind, its exporter)
EXPORTERS: dict[str, tuple[str, Callable[[object, QPFormulation], Exported]]] = {
    "tasks.frame_task.FrameTask": ("FrameTask", _frame_task),
    "tasks.frame_task.FramePositionTask": ("FramePositionTask", _frame_task),
    "tasks.frame_task.FrameOrientationTask": ("FrameOrientationTask", _frame_task),
    "tasks.posture_task.PostureTask": ("PostureTask", _posture_task),
    "tasks.contact_force_task.ContactForceTask": ("ContactForceTask", _contact_force_task),
    "tasks.regularization.TorqueRegularization": ("TorqueRegularization", _regularization),
    "tasks.regularization.ForceRegularization": ("ForceRegularization", _regularization),
    "tasks.regularization.AccelerationRegularization": ("AccelerationRegularization", _regularization),
    "tasks.point_contact.PointContact": ("PointContact", _point_contact),
    "tasks.surface_contact.SurfaceContact": ("SurfaceContact", _surface_contact),
    "tasks.ramped_contact.RampedContact": ("RampedContact", _ramped_contact),
    "tasks.com_task.CoMTask": ("CoMTask", _com_task),
    "tasks.centroidal_momentum_task.CentroidalMomentumTask": ("CentroidalMomentumTask", _centroidal_momentum_task),
    "tasks.base_orientation_task.BaseOrientationTask": ("BaseOrientationTask", _frame_task),
    "tasks.swing_foot_task.SwingFootTask": ("SwingFootTask", _swing_foot_task),
    "tasks.torque_limits.TorqueLimits": ("TorqueLimits", _torque_limits),
    "tasks.joint_limits.JointPositionLimits": ("JointPositionLimits", _joint_position_limits),
    "tasks.joint_limits.JointVelocityLimits": ("JointVelocityLimits", _joint_velocity_limits),
}

#: methods a piece must not override on the instance to count as its class's
_OVERRIDABLE = ("fill", "motion_rows", "force_bounds", "force_jacobian", "errors", "acceleration_command",
                "commanded_force")


def _export(piece, f: QPFormulation) -> Exported:
    key = _kind(piece)
    if key not in EXPORTERS:
        raise NotNative(f"{piece.name!r} is a {key}, which has no native counterpart")
    patched = [m for m in _OVERRIDABLE if m in vars(piece)]
    if patched:
        raise NotNative(f"{piece.name!r} overrides {patched} on the instance")
    kind, exporter = EXPORTERS[key]
    out = exporter(piece, f)
    out.params = {"kind": kind, "name": piece.name, **out.params}
    return out


def unsupported(formulation: QPFormulation, solver: QPSolver) -> str:
    """Why this controller cannot run natively ('' when it can): the extension, the solver (a
    ``wbc.solvers.ProxsuiteSolver``, whose settings the native one takes, or an ``EiquadprogSolver``) or a
    piece."""
    if not AVAILABLE:
        return UNAVAILABLE
    if type(solver) not in (ProxsuiteSolver, EiquadprogSolver):
        return f"solver {solver.name!r} has no native counterpart (native solvers: {', '.join(SOLVERS)})"
    try:
        for piece in [*formulation.contacts, *formulation.tasks, *formulation.constraints]:
            _export(piece, formulation)
    except NotNative as exc:
        return str(exc)
    return ""


def _model_bytes(model: pin.Model) -> bytes:
    buf = pin.serialization.StreamBuffer()
    model.saveToBinary(buf)
    return bytes(buf.tobytes())


class NativeQP:
    """The compiled tick of one ``QPFormulation`` (its bound pieces, its regularisation and formulation).

    Args:
        formulation: the bound Python formulation (its arrays receive M, h, J_f each tick, and the whole
            problem on ``export``).
        solver: the controller's ``ProxsuiteSolver`` (the native one runs with its settings: eps_abs, max_iter,
            max_iter_in, eps_gap) or ``EiquadprogSolver``.
        dt: control period (s).
    """

    def __init__(self, formulation: QPFormulation, solver: QPSolver, dt: float):
        if not AVAILABLE:
            raise ValueError(UNAVAILABLE)
        f = formulation
        self.formulation = f
        contacts = [_export(c, f) for c in f.contacts]
        tasks = [_export(t, f) for t in f.tasks]
        constraints = [_export(c, f) for c in f.constraints]
        n_t, n_c = len(f.tasks), len(f.contacts)
        offset, state_offset = 1 + n_t + n_c, 0
        placed = []
        for piece, ex in zip([*f.contacts, *f.tasks, *f.constraints], [*contacts, *tasks, *constraints]):
            ex.params["input_offset"] = offset
            ex.params["state_offset"] = state_offset
            n_live = sum(max(size, 1) for _, size in ex.live)
            placed.append((piece, ex, offset, n_live, state_offset))
            offset += n_live + ex.n_inputs
            state_offset += ex.n_states
        self.inputs = np.zeros(offset)
        self.states = np.zeros(state_offset)
        self.x = np.zeros(f.nx)
        # the sources of the per-tick inputs (read in C++, module docstring), in the order they are read:
        # (piece, attribute, slot, truth): slot = 1.0 if value else 0.0 when truth, else float(value)
        scalars = [(task, "weight", i, False) for i, task in enumerate(f.tasks, start=1)]
        scalars += [(contact, "active", i, True) for i, contact in enumerate(f.contacts, start=1 + n_t)]
        arrays, references, measured = [], [], []  # (piece, attribute, view): copied when the array is replaced
        for piece, ex, o, n_live, _ in placed:
            for name, size in ex.live:
                if size == 0:
                    scalars.append((piece, name, o, False))
                    o += 1
                else:
                    arrays.append((piece, name, self.inputs[o:o + size]))
                    o += size
            if ex.inputs:
                for item in ex.inputs(self.inputs[o:o + ex.n_inputs]):
                    if isinstance(item, ReferenceInput):
                        references.append((piece, item.attr, item.views))
                    else:
                        measured.append((item.contact, item.force, item.flag))
        settings = {}
        if isinstance(solver, ProxsuiteSolver):
            settings = dict(eps_abs=float(solver.eps_abs), max_iter=int(solver.max_iter),
                            max_iter_in=int(solver.max_iter_in), eps_gap=float(solver.eps_gap))
        self._tick = _native.NativeTick(_model_bytes(f.state.model), [_params(e) for e in tasks],
                                        [_params(e) for e in contacts], [_params(e) for e in constraints],
                                        f.regularization, f.eliminate_torques, solver.name, settings, float(dt), 1,
                                        1 + n_t)
        for _, ex, _, _, so in placed:
            if ex.attach_state:
                ex.attach_state(self.states[so:so + ex.n_states])
        self.q_last = np.zeros(f.state.nq)  # each finite q the tick ran at (the safe torque's configuration)
        #: the last tick's update, assembly, solve (s), solver iterations, and the seconds spent writing its inputs
        self.info = np.zeros(5)
        self._tick.bind_buffers(self.inputs, self.states, self.x, f.state.M, f.state.h, f.Jf, self.q_last, self.info)
        self._tick.bind_inputs(scalars, arrays, references, measured, ConstantReference, SampledReference,
                               _assign_parts, silence_float_errors, restore_float_errors)
        # an OK tick's ControlResult, made in C++ by run_record (QPController.compute's fast lane)
        self._tick.bind_record(ControlResult, Status.OK, "native", *f.read_out)
        self._run = self._tick.run
        self._run_record = self._tick.run_record  # QPController.compute's fast lane
        #: the conditioning check's clock (``check_countdown``, ``near_singularity``: see QPController's
        #: ``CheckClock``), kept in C++ so that ``run_record`` counts its ticks off it
        self.check_clock = self._tick
        self.solver_name = self._tick.solver_name
        self.call_time = 0.0  # seconds of the last tick's call into C++ (inputs included)

    @property
    def input_time(self) -> float:
        """Seconds the last tick spent writing its inputs."""
        return float(self.info[4])

    def tick(self, q: np.ndarray, v: np.ndarray, t: float, measured: Mapping[str, np.ndarray]) -> int:
        """Write the tick's inputs and run it at (q [nq], v [nv], contiguous float64) and a finite time t (s);
        ``measured`` maps contact names to finite WORLD forces (N).  Returns a status code (module docstring);
        x is then in ``self.x``, q in ``self.q_last`` (unless NONFINITE_STATE), the timings in ``self.info``.
        The inputs are written before q and v are checked."""
        start = time.perf_counter()
        code = self._run(q, v, t, measured)
        self.call_time = time.perf_counter() - start
        return code

    def conditioning(self, weight_ratio: float) -> float:
        """ρ = σ_r/σ_max of the last tick's primary rows, computed in C++ exactly as
        ``QPController.conditioning`` computes its ``ratio`` (dimensionless; ``wbc.conditioning``); −1 when the
        tick has not been given the design rank r of these rows (``set_design_rank``)."""
        return self._tick.conditioning(weight_ratio, STRUCTURAL_RANK)

    def primary_pieces(self, weight_ratio: float) -> tuple[int, ...]:
        """The pieces whose rows are primary at the last tick, numbered as ``wbc.conditioning.primary_pieces``."""
        return tuple(self._tick.primary_pieces(weight_ratio))

    def set_design_rank(self, pieces: tuple[int, ...], rank: int | None) -> None:
        """Give the tick the design rank of the rows of ``pieces`` (None: unknown, see ``wbc.conditioning``)."""
        self._tick.set_design_rank(list(pieces), -1 if rank is None else int(rank))

    def timings(self) -> dict[str, float]:
        """Seconds of the last tick: 'update' (pinocchio), 'assembly', 'solve' and 'inputs' (reading the
        pieces' numbers into the input buffer)."""
        update, assembly, solve, _, inputs = self.info.tolist()
        return {"update": update, "assembly": assembly, "solve": solve, "inputs": inputs}

    @property
    def iterations(self) -> int:
        return self._tick.iterations

    @property
    def solver_status(self) -> str:
        return self._tick.solver_status

    def reset(self) -> None:
        """Cold start for the solver; integrators at zero."""
        self._tick.reset()

    def export(self) -> None:
        """Copy the last tick's rows and solver problem into the Python formulation's arrays, so that the
        Python fallbacks (``wbc.qp_controller``) run on exactly the native problem."""
        f, p = self.formulation, self._tick.problem()
        f.H[:] = p["H"]
        f.g[:] = p["g"]
        f.A[:] = p["A"]
        f.b[:] = p["b"]
        f.C[:] = p["C"]
        f.l[:] = p["l"]
        f.u[:] = p["u"]
        f.A_task[:] = p["A_task"]
        f.b_task[:] = p["b_task"]
        f.w_task[:] = p["w_task"]
        f.Jc[:] = p["Jc"]
        f.Jf[:] = p["Jf"]
        f.rc[:] = p["rc"]
        f.C_x[:] = p["C_x"]
        f._l_x[:] = p["l_x"]
        f._u_x[:] = p["u_x"]
        f.state.M[:] = p["M"]
        f.state.h[:] = p["h"]
        if f.eliminate_torques:
            f.T[:] = p["T"]
            f.t0[:] = p["t0"]


def _params(ex: Exported) -> dict:
    """The parameter dict the C++ side reads: strings as they are, everything else as float64 arrays."""
    return {k: (v if isinstance(v, str) else _floats(v)) for k, v in ex.params.items()}


class EiquadprogSolver(QPSolver):
    """eiquadprog-fast (wbc._native) as a ``QPSolver`` of the Python path: H + 1e-10 I (it needs a definite
    H), two-sided rows split in two (the sides with an infinite bound left out), 0 = 0 equality rows left out.
    Each solve first tries the last solve's active set through one KKT solve and keeps it when it is optimal
    (``iterations`` 0), else eiquadprog runs from scratch (native/src/solvers.hpp)."""

    name = "eiquadprog"

    def __init__(self):
        if not AVAILABLE:
            raise ValueError(UNAVAILABLE)
        self._solver = _native.Solver("eiquadprog")

    def solve(self, H, g, A, b, C, l, u, C_unchanged: bool = False) -> SolveOutput:
        start = time.perf_counter()
        ok, status, iterations, x = self._solver.solve(H, g, A, b, C, l, u, C_unchanged)
        return SolveOutput(x if ok else None, bool(ok), status, int(iterations), time.perf_counter() - start)

    def reset(self) -> None:
        """Forget the last active set (the next solve runs eiquadprog from scratch)."""
        self._solver.reset()
