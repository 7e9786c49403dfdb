"""TSID 1.9.0 peer: one ``InverseDynamicsFormulationAccForce`` + ``SolverHQuadProgFast`` (eiquadprog) QP per tick
on a wbc case file.

    LD_LIBRARY_PATH=<tsid venv>/lib/python3.11/site-packages/cmeel.prefix/lib \\
        <tsid venv>/bin/python benchmarks/peers/tsid_tick.py CASE.npz OUT.npz [--warmup 200] [--ticks N]

(``benchmarks/peers_compare.py`` sets LD_LIBRARY_PATH; see ``build_peers.sh`` for why it is needed.)  The case
file is written by ``benchmarks/cases.py`` (``write_case_file``); ``peer_problem.load_case`` rebuilds the model
and checks it against wbc's.  Each tick takes the recorded state as it is (no integration, no simulator),
sets the references of the tick, computes the problem data, solves and reads τ, q̈ and the contact forces.

How wbc's pieces are posed (every difference is listed in ``benchmarks/results/PEERS.md``):

  FrameTask           TaskSE3Equality, ``useLocalFrame(False)``, the spec's mask, Kp, Kd, weight, level 1; the
                      reference a ``TrajectorySample(12, 6)`` ([p; vec(R) column-major], 6-D velocity and
                      acceleration in WORLD axes).  TSID 1.9's SE3 error is (Rᵀ(p_ref − p), log3(Rᵀ R_ref)) in
                      the local frame, i.e. wbc's decoupled (p_ref − p, log3(R_ref Rᵀ)) in WORLD axes.
  CoMTask             TaskComEquality (Kp, Kd, mask), level 1.
  PostureTask         TaskJointPosture on the actuated joints (Kp, Kd), level 1.
  PointContact        ContactPoint (3-D, WORLD axes with ``useLocalFrame(False)``), normal = the basis's last
                      column, μ' = μ cos(π/4) (TSID's pyramid is axis-aligned on t1 = n × x̂, t2 = n × t1: the
                      same 4 facets as wbc's when wbc's tangents are ±t1, ±t2, which is checked), f_min, f_max,
                      Kp 0, Kd as wbc's, a hard constraint (level 0).
  SurfaceContact      Contact6d on the sole frame with the 4 corners, normal in the sole frame, μ' = μ cos(π/4),
                      the bound on the *summed* normal force [f_min, 4 f_max], Kp 0, Kd as wbc's, level 0.
  ContactForceTask + ForceRegularization on a point contact: one force regularisation of weight
                      W = w_task + w_reg towards f* = w_task f_ref / W (weight vector (1, 1, 1)): the same
                      quadratic in f up to a constant.
  ForceRegularization on a sole: TSID regularises the sole's *wrench* G λ, ‖A G λ‖², with A diagonal; A² =
                      (G Gᵀ)⁻¹ (diagonal for a rectangle centred on the frame) makes it the wrench cost that
                      wbc's per-corner ‖λ‖² induces when the minimum-norm corner forces are inside their cones.
  TorqueLimits        TaskActuationBounds ±limits, level 0.
  TorqueRegularization, AccelerationRegularization: not available in TSID 1.9's Python (addActuationTask
                      accepts only TaskActuationBounds): left out, recorded in meta["left_out"].
Anything else (joint-limit braking, a contact position term, a planar or frictionless contact, tilted task
axes, ...) stops the run with exit status 3, saying why.

OUT.npz: ``tau`` (N x na), ``qdd`` (N x nv), ``forces`` (N x nλ, in wbc's contact layout: a point contact's
basis components; a sole's corner forces in the sole frame), ``ok`` (N), the timings ``total``, ``ref``,
``data``, ``solve``, ``decode`` (N, s) and ``meta`` (JSON).
"""

from __future__ import annotations

import platform
import sys
import warnings

import numpy as np

from peer_problem import (UNSUPPORTED, Case, Translation, Unsupported, clock, is_table, load_case, peer_command_line,
                          save, timing_summary)

warnings.filterwarnings("ignore", category=RuntimeWarning)  # boost.python: "to-Python converter already registered"
import pinocchio as pin  # noqa: E402 (after the warning filter)
import tsid  # noqa: E402

TSID_VERSION = "1.9.0"


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def tsid_tangents(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """TSID's pyramid directions for normal n (contact-point.cpp): t1 = n × x̂ (n × ŷ if tiny), t2 = n × t1."""
    t1 = np.cross(n, [1.0, 0.0, 0.0])
    if np.linalg.norm(t1) < 1e-5:
        t1 = np.cross(n, [0.0, 1.0, 0.0])
    t2 = np.cross(n, t1)
    return t1 / np.linalg.norm(t1), t2 / np.linalg.norm(t2)


class TsidPeer:
    """The case's problem in TSID's terms (see the module docstring)."""

    def __init__(self, case: Case):
        self.case = case
        spec = case.spec
        if float(spec.get("regularization", 0.0)):
            raise Unsupported("wbc's ε‖x‖² regularisation (TSID adds its own 1e-8 I, fixed)")
        self.tr = Translation()
        floating = bool(case.robot["floating_base"])
        self.robot = tsid.RobotWrapper(case.model, tsid.FLOATING_BASE_SYSTEM if floating else tsid.FIXED_BASE_SYSTEM,
                                       False)
        self.na = self.robot.na
        self.form = tsid.InverseDynamicsFormulationAccForce("tsid", self.robot, False)
        self.form.computeProblemData(float(case.t[0]), case.q[0], case.v[0])
        data = self.form.data()
        self.motion: list = []  # (kind, task, sample, args) updated each tick
        self.keep: list = []  # every TSID object the formulation refers to (it holds C++ references, not owners)
        self.contacts: list = []  # (spec args, kind, tsid contact, force reference or None)
        force_tasks = {}
        force_reg = 0.0
        # "hidden_regularization" h: the spec's AccelerationRegularization(h) and h of its ForceRegularization
        # stand for TSID's own 1e-8 I on [q̈; f] (benchmarks/peers_compare.py's equal-problem check)
        hidden = float(spec.get("hidden_regularization", 0.0))
        for p in case.pieces("tasks"):
            kind, a = p["kind"], p["args"]
            if kind == "ContactForceTask":
                if a["kp"] or a["ki"]:
                    raise Unsupported(f"{a['name']}: force feedback (kp, ki) needs a measured force")
                force_tasks[a["contact"]["contact"]] = a
            elif kind == "ForceRegularization":
                force_reg += float(a["weight"])
            elif kind == "AccelerationRegularization" and hidden and abs(float(a["weight"]) - hidden) < 1e-15:
                self.tr.notes.append("AccelerationRegularization: posed by TSID's own Hessian regularisation")
            elif kind in ("TorqueRegularization", "AccelerationRegularization"):
                if float(a["weight"]):
                    self.tr.left_out.append(f"{kind} (weight {a['weight']:g}): not available in TSID 1.9's Python")
            elif kind == "FrameTask":
                self._frame_task(a)
            elif kind == "CoMTask":
                self._com_task(a)
            elif kind == "PostureTask":
                self._posture_task(a, floating)
            else:
                raise Unsupported(f"task kind {kind}")
        force_reg = max(force_reg - hidden, 0.0)
        for p in case.pieces("contacts"):
            kind, a = p["kind"], p["args"]
            if kind == "PointContact":
                self._point_contact(a, force_tasks.get(a["name"]), force_reg)
            elif kind == "SurfaceContact":
                if a["name"] in force_tasks:
                    raise Unsupported(f"a force task on the sole {a['name']!r}")
                self._surface_contact(a, force_reg, data)
            else:
                raise Unsupported(f"contact kind {kind}")
        for p in case.pieces("constraints"):
            kind, a = p["kind"], p["args"]
            if kind != "TorqueLimits":
                raise Unsupported(f"constraint kind {kind} (TSID has no joint-limit braking like wbc's)")
            limits = np.asarray(a["limits"], dtype=float)
            bounds = tsid.TaskActuationBounds(a["name"], self.robot)
            bounds.setBounds(-limits, limits)
            self.form.addActuationTask(bounds, 1.0, 0, 0.0)
            self.keep.append(bounds)
        self.tr.notes.append("TSID adds 1e-8 I to its Hessian over [q̈; f] (DEFAULT_HESSIAN_REGULARIZATION, fixed)")
        self.solver = tsid.SolverHQuadProgFast("eiquadprog")
        self.solver.resize(self.form.nVar, self.form.nEq, self.form.nIn)
        self.tabulate_references()

    # ---------------------------------------------------------------- building
    def _frame_task(self, a: dict) -> None:
        if not np.allclose(np.asarray(a["axes"], dtype=float), np.eye(3)):
            raise Unsupported(f"{a['name']}: task axes other than WORLD's")
        task = tsid.TaskSE3Equality(a["name"], self.robot, a["frame"])
        task.setKp(np.asarray(a["kp"], dtype=float) * np.ones(6))
        task.setKd(np.asarray(a["kd"], dtype=float) * np.ones(6))
        task.useLocalFrame(False)
        mask = np.asarray(a["mask"], dtype=float)
        if not mask.all():
            task.setMask(mask)
        self.form.addMotionTask(task, float(a["weight"]), 1, 0.0)
        self.motion.append(("se3", task, tsid.TrajectorySample(12, 6), a))

    def _com_task(self, a: dict) -> None:
        task = tsid.TaskComEquality(a["name"], self.robot)
        task.setKp(np.asarray(a["kp"], dtype=float) * np.ones(3))
        task.setKd(np.asarray(a["kd"], dtype=float) * np.ones(3))
        mask = np.asarray(a["mask"], dtype=float)
        if not mask.all():
            task.setMask(mask)
        self.form.addMotionTask(task, float(a["weight"]), 1, 0.0)
        self.motion.append(("com", task, tsid.TrajectorySample(3), a))

    def _posture_task(self, a: dict, floating: bool) -> None:
        if a.get("joints") is not None:
            raise Unsupported(f"{a['name']}: a posture on some joints only")
        task = tsid.TaskJointPosture(a["name"], self.robot)
        task.setKp(np.asarray(a["kp"], dtype=float) * np.ones(self.na))
        task.setKd(np.asarray(a["kd"], dtype=float) * np.ones(self.na))
        self.form.addMotionTask(task, float(a["weight"]), 1, 0.0)
        skip_q, skip_v = (7, 6) if floating else (0, 0)
        if self.case.model.nq - skip_q != self.na:
            raise Unsupported(f"{a['name']}: joints with nq != nv (TSID's posture error is q_ref − q)")
        sample = tsid.TrajectorySample(self.na)
        if is_table(a["reference"]):
            self.motion.append(("posture", task, sample, dict(a, skip_q=skip_q, skip_v=skip_v)))
        else:
            sample.value(np.asarray(a["reference"], dtype=float)[skip_q:])
            sample.derivative(np.zeros(self.na))
            sample.second_derivative(np.zeros(self.na))
            task.setReference(sample)
            self.keep += [task, sample]

    def _point_contact(self, a: dict, force_task: dict | None, force_reg: float) -> None:
        B = np.asarray(a["basis"], dtype=float)
        if B.shape != (3, 3) or a["bilateral"] or float(a["sliding_mu"]) or int(a["n_facets"]) != 4:
            raise Unsupported(f"contact {a['name']!r}: TSID's ContactPoint is a unilateral 3-D contact with a "
                              "4-facet pyramid (this one is planar, frictionless, bilateral, sliding or has "
                              f"{a['n_facets']} facets)")
        n = B[:, 2]
        t1, t2 = tsid_tangents(n)
        overlap = np.abs(np.array([t1, t2]) @ B[:, :2])
        if not (np.allclose(np.sort(overlap.max(axis=0)), 1.0) and np.allclose(np.sort(overlap.max(axis=1)), 1.0)):
            raise Unsupported(f"contact {a['name']!r}: wbc's pyramid facets are not TSID's (tangents rotated)")
        mu = float(a["mu"]) * np.cos(np.pi / 4)
        c = tsid.ContactPoint(a["name"], self.robot, a["frame"], n, mu, float(a["f_min"]), float(a["f_max"]))
        c.useLocalFrame(False)
        c.setKp(np.zeros(3))
        c.setKd(float(a["kd"]) * np.ones(3))
        c.setReference(pin.SE3.Identity())  # Kp = 0: the reference pose does not enter
        c.setRegularizationTaskWeightVector(np.ones(3))
        w_task = float(force_task["weight"]) if force_task else 0.0
        weight = w_task + force_reg
        reference = None
        if force_task is not None and weight > 0:
            reference = (force_task, B, w_task / weight)
            c.setForceReference(B @ (self.case.table(force_task["reference"])[0] * w_task / weight))
        else:
            c.setForceReference(np.zeros(3))
        self.form.addRigidContact(c, weight, 1.0, 0)
        self.contacts.append((a, "point", c, reference))

    def _surface_contact(self, a: dict, force_reg: float, data: pin.Data) -> None:
        corners = np.asarray(a["corners"], dtype=float)
        if corners.shape != (4, 3) or int(a["n_facets"]) != 4:
            raise Unsupported(f"contact {a['name']!r}: Contact6d has 4 corners and a 4-facet pyramid per corner")
        G = np.zeros((6, 12))
        for i, r in enumerate(corners):
            G[:3, 3 * i:3 * i + 3] = np.eye(3)
            G[3:, 3 * i:3 * i + 3] = _skew(r)
        GG = G @ G.T
        if np.abs(GG - np.diag(np.diag(GG))).max() > 1e-12:
            raise Unsupported(f"contact {a['name']!r}: corners not centred on the frame (G Gᵀ not diagonal)")
        frame = self.case.model.getFrameId(a["frame"])
        R_sole = self.robot.framePosition(data, frame).rotation
        n_local = R_sole.T @ np.asarray(a["axes"], dtype=float)[:, 2]
        mu = float(a["mu"]) * np.cos(np.pi / 4)
        c = tsid.Contact6d(a["name"], self.robot, a["frame"], corners.T.copy(), n_local, mu,
                           max(float(a["f_min"]), 0.0), 4.0 * float(a["f_max"]))
        c.setKp(np.zeros(6))
        c.setKd(float(a["kd"]) * np.ones(6))
        c.setReference(self.robot.framePosition(data, frame))
        c.setRegularizationTaskWeightVector(np.sqrt(1.0 / np.diag(GG)))
        c.setForceReference(np.zeros(6))
        self.form.addRigidContact(c, force_reg, 1.0, 0)
        self.contacts.append((a, "sole", c, None))
        self.tr.notes.append(f"{a['name']}: Contact6d's normal and forces in the sole frame at the first state "
                             "(wbc: WORLD axes); its bound is on the summed normal force")

    # ---------------------------------------------------------------- one tick
    def tabulate_references(self) -> None:
        """Each tick's reference arrays in TSID's layout, made once (``set_references`` then only looks them up,
        as wbc's tabulated references do): an SE3 sample's 12-vector (p, R column-major) and 6-vector rates, a
        CoM's or a posture's rows, a contact's WORLD force target."""
        case = self.case
        self.rows = []
        for kind, task, sample, a in self.motion:
            if kind == "se3":
                pos12, vel6, acc6 = np.zeros((case.n, 12)), np.zeros((case.n, 6)), np.zeros((case.n, 6))
                pos12[:, 3:] = np.eye(3).reshape(9, order="F")
                if "position" in a:
                    p = a["position"]
                    pos12[:, :3], vel6[:, :3], acc6[:, :3] = (case.table(p, x)[:case.n] for x in
                                                              ("value", "velocity", "acceleration"))
                if "orientation" in a:
                    o = a["orientation"]
                    pos12[:, 3:] = [R.reshape(9, order="F") for R in case.table(o)[:case.n]]
                    vel6[:, 3:] = case.table(o, "velocity")[:case.n]
                    acc6[:, 3:] = case.table(o, "acceleration")[:case.n]
                parts = (pos12, vel6, acc6)
            elif kind == "com":
                parts = tuple(case.table(a["reference"], x)[:case.n] for x in ("value", "velocity", "acceleration"))
            else:  # a tabulated posture
                r = a["reference"]
                parts = (case.table(r)[:case.n, a["skip_q"]:], case.table(r, "velocity")[:case.n, a["skip_v"]:],
                         case.table(r, "acceleration")[:case.n, a["skip_v"]:])
            self.rows.append((task, sample, *[list(np.ascontiguousarray(x, dtype=float)) for x in parts]))
        self.force_rows = []
        for a, kind, c, reference in self.contacts:
            if reference is not None:
                force_task, B, share = reference
                self.force_rows.append((c, [B @ (f * share) for f in case.table(force_task["reference"])[:case.n]]))

    def set_references(self, k: int) -> None:
        """The references of tick k into the tasks and contacts (``tabulate_references``' rows)."""
        for task, sample, value, rate, rate2 in self.rows:
            sample.value(value[k])
            sample.derivative(rate[k])
            sample.second_derivative(rate2[k])
            task.setReference(sample)
        for c, force in self.force_rows:
            c.setForceReference(force[k])

    def tick(self, k: int) -> tuple:
        """One tick at state k: (solution, τ, q̈, forces, (total, ref, data, solve, decode) s)."""
        case = self.case
        t0 = clock()
        self.set_references(k)
        t1 = clock()
        hqp = self.form.computeProblemData(float(case.t[k]), case.q[k], case.v[k])
        t2 = clock()
        sol = self.solver.solve(hqp)
        t3 = clock()
        tau = self.form.getActuatorForces(sol)
        qdd = self.form.getAccelerations(sol)
        forces = [self.form.getContactForce(a["name"], sol) for a, _, _, _ in self.contacts]
        t4 = clock()
        return sol, tau, qdd, forces, (t4 - t0, t1 - t0, t2 - t1, t3 - t2, t4 - t3)

    def wbc_forces(self, forces: list) -> np.ndarray:
        """The forces in wbc's layout (a point contact's basis components, a sole's corner forces)."""
        out = []
        for (a, kind, _, _), f in zip(self.contacts, forces):
            f = np.asarray(f, dtype=float)
            out.append(np.asarray(a["basis"], dtype=float).T @ f if kind == "point" else f)
        return np.concatenate(out) if out else np.zeros(0)


def main(argv: list[str] | None = None) -> int:
    """Run (see the module docstring); returns the exit status."""
    args, warmup, ticks = peer_command_line(__doc__, argv)
    try:
        case = load_case(args.case)
        peer = TsidPeer(case)
    except Unsupported as exc:
        print(f"skipped: TSID cannot pose this case: {exc}", file=sys.stderr)
        return UNSUPPORTED
    n = case.n if ticks is None else min(ticks, case.n)
    for k in range(min(warmup, n)):
        peer.tick(k)
    nv, n_forces = case.model.nv, sum(int(c.n_force) for _, _, c, _ in peer.contacts)
    out = {"tau": np.zeros((n, peer.na)), "qdd": np.zeros((n, nv)), "forces": np.zeros((n, n_forces)),
           "ok": np.zeros(n, dtype=bool)}
    timings = {p: np.zeros(n) for p in ("total", "ref", "data", "solve", "decode")}
    for k in range(n):
        sol, tau, qdd, forces, tt = peer.tick(k)
        for part, value in zip(timings, tt):
            timings[part][k] = value
        out["ok"][k] = sol.status == 0
        out["tau"][k], out["qdd"][k] = tau, qdd
        if n_forces:
            out["forces"][k] = peer.wbc_forces(forces)
    meta = {"peer": "tsid", "tsid": TSID_VERSION, "pinocchio": pin.__version__, "python": platform.python_version(),
            "case": case.name, "warmup": warmup, "ticks": n, "nVar": peer.form.nVar, "nEq": peer.form.nEq,
            "nIn": peer.form.nIn, "notes": peer.tr.notes, "left_out": peer.tr.left_out,
            "failed_ticks": int((~out["ok"]).sum()), "summary_us": {p: timing_summary(v) for p, v in timings.items()}}
    save(args.output, meta, **out, **timings)
    return 0



if __name__ == "__main__":
    sys.exit(main())
