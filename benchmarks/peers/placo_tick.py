"""PlaCo 0.10.2 peer: one ``DynamicsSolver`` QP (qpmad) per tick on a wbc case file (fixed-base robots).

    <placo venv>/bin/python benchmarks/peers/placo_tick.py CASE.npz OUT.npz [--warmup 200] [--ticks N]

The case file is written by ``benchmarks/cases.py`` (``write_case_file``); ``peer_problem.load_case`` rebuilds
the model and checks it against wbc's.  PlaCo loads a URDF file itself: it gets the case's URDF with the
locked joints made ``fixed`` and the extra frames as massless links (``urdf_with_locked_joints_fixed``); its
M, h and frame Jacobians then equal wbc's.  Each tick takes the recorded state as it is (no integration),
sets the tick's references and solves.

How wbc's pieces are posed (every difference is listed in ``benchmarks/results/PEERS.md``):

  floating base       PlaCo always adds one: ``mask_fbase(True)`` makes its acceleration a hard zero and leaves
                      its six wrench rows free (the base is welded to the world at identity), so the joint rows
                      are those of wbc's fixed-base arm.  Floating-base cases are not posed here (exit 3).
  FrameTask           ``add_frame_task`` (a PositionTask and an OrientationTask, errors p_ref − p and
                      log3(R_ref Rᵀ) in WORLD, drift J̇v), soft, both weights the spec's, one kp and one kd
                      (the spec's must be uniform); position-only / orientation-only masks use the single task.
  PostureTask         a JointsTask on every joint, one kp, one kd, soft.
  TorqueRegularization  ``torque_cost`` (PlaCo's ‖τ_joints‖²).
  TorqueLimits        ``enable_torque_limits(True)`` with ``set_torque_limit`` per joint.
  PointContact        a hard PositionTask on the frame (kp 0, kd as wbc's: J q̈ + J̇v = −kd v, wbc's rows)
                      carrying ``add_unilateral_point_contact``, ``R_world_surface`` = wbc's basis,
                      μ' = μ cos(π/4) (PlaCo's pyramid is axis-aligned in the surface frame: wbc's 4 facets).
  ContactForceTask + ForceRegularization: PlaCo has no force reference.  ``extra_force = −J_linᵀ f*`` puts
                      f* = w_task f_ref / W (W = w_task + w_reg) into the dynamics as a known force; the contact
                      variable becomes f′ = f − f*, and ``weight_forces = W`` gives W‖f − f*‖², wbc's cost up
                      to a constant.  But PlaCo's unilateral and pyramid rows then act on f′: the cone's apex
                      moves to f* (f_n ≥ f*_n, |f_t| ≤ μ'(f_n − f*_n)).  No f_max.
Anything else stops the run with exit status 3, saying why.

OUT.npz: ``tau`` (N x na), ``qdd`` (N x nv), ``forces`` (N x nλ, each contact's components in wbc's basis),
``ok`` (N), the timings ``total``, ``kin`` (state in, kinematics), ``build`` (references, extra force),
``solve`` (PlaCo's ``solve``: task rows, M, h, the QP, qpmad), ``decode`` (τ and q̈ read out of PlaCo's result
as numpy arrays, as wbc's and TSID's timed ticks end) (N, s) and ``meta`` (JSON).
"""

from __future__ import annotations

import platform
import sys

import numpy as np
import pinocchio as pin  # PlaCo's venv: pin 3.8
import placo

from peer_problem import (UNSUPPORTED, Case, Translation, Unsupported, clock, is_table, load_case, peer_command_line,
                          remove, save, temporary_urdf, timing_summary, uniform, urdf_with_locked_joints_fixed)

PLACO_VERSION = "0.10.2"


class PlacoPeer:
    """The case's problem in PlaCo's terms (see the module docstring)."""

    def __init__(self, case: Case):
        self.case = case
        if case.robot["floating_base"]:
            raise Unsupported("floating-base cases are compared with TSID only (not set up for PlaCo here)")
        if float(case.spec.get("regularization", 0.0)):
            raise Unsupported("wbc's ε‖x‖² regularisation")
        self.tr = Translation()
        path = temporary_urdf(urdf_with_locked_joints_fixed(case.robot))
        try:
            self.robot = placo.RobotWrapper(path, placo.Flags.ignore_collisions)
        finally:
            remove(path)
        r = self.robot
        names = list(r.joint_names())
        if names != list(case.robot["joint_names"]):
            raise Unsupported(f"PlaCo's joints {names} are not wbc's {case.robot['joint_names']}")
        self.nj = len(names)
        self.solver = s = placo.DynamicsSolver(r)
        s.mask_fbase(True)
        s.enable_joint_limits(False)
        s.enable_velocity_limits(False)
        s.damping = 0.0
        s.gravity_only = False
        s.dt = case.dt
        s.torque_cost = 0.0
        self.hidden = float(case.spec.get("hidden_regularization", 0.0))
        self.frame_tasks: list = []  # (position task or None, its rows, orientation task or None, its rows)
        self.keep: list = []  # PlaCo objects kept alive beside the solver
        self.contacts: list = []  # (args, contact, B, force reference or None)
        force_tasks, force_reg = {}, 0.0
        for p in case.pieces("tasks"):
            kind, a = p["kind"], p["args"]
            if kind == "FrameTask":
                self._frame_task(a)
            elif kind == "PostureTask":
                self._posture(a)
            elif kind == "TorqueRegularization":
                s.torque_cost = float(a["weight"])
            elif kind == "ContactForceTask":
                if a["kp"] or a["ki"]:
                    raise Unsupported(f"{a['name']}: force feedback (kp, ki) needs a measured force")
                force_tasks[a["contact"]["contact"]] = a
            elif kind == "ForceRegularization":
                force_reg += float(a["weight"])
            elif kind == "AccelerationRegularization" and self.hidden and abs(float(a["weight"]) - self.hidden) < 1e-15:
                self.tr.notes.append("AccelerationRegularization: posed by PlaCo's own problem.regularization")
            else:
                raise Unsupported(f"task kind {kind}")
        if self.hidden:
            force_reg -= self.hidden  # stands for PlaCo's own regularisation (which acts on f′, see PEERS.md)
        for p in case.pieces("contacts"):
            kind, a = p["kind"], p["args"]
            if kind != "PointContact":
                raise Unsupported(f"contact kind {kind}")
            self._point_contact(a, force_tasks.get(a["name"]), max(force_reg, 0.0))
        self.force_rows = self.force_targets()  # each contact's f* per tick (target_force)
        for p in case.pieces("constraints"):
            kind, a = p["kind"], p["args"]
            if kind != "TorqueLimits":
                raise Unsupported(f"constraint kind {kind} (PlaCo's joint limits are not wbc's braking rows)")
            s.enable_torque_limits(True)
            for name, limit in zip(names, np.asarray(a["limits"], dtype=float)):
                r.set_torque_limit(name, float(limit))
        self.tr.notes.append(f"PlaCo adds problem.regularization = {s.problem.regularization:g} to its Hessian")
        self.q_full = np.zeros(7 + self.nj)
        self.q_full[6] = 1.0  # the masked floating base at identity
        self.v_full = np.zeros(6 + self.nj)

    # ---------------------------------------------------------------- building
    def _frame_task(self, a: dict) -> None:
        if not np.allclose(np.asarray(a["axes"], dtype=float), np.eye(3)):
            raise Unsupported(f"{a['name']}: task axes other than WORLD's")
        mask = np.asarray(a["mask"], dtype=int)
        kp, kd, w = uniform(a["kp"], f"{a['name']} kp"), uniform(a["kd"], f"{a['name']} kd"), float(a["weight"])
        k = 0
        T = np.eye(4)
        if "position" in a:
            T[:3, 3] = self.case.table(a["position"])[k]
        if "orientation" in a:
            T[:3, :3] = self.case.table(a["orientation"])[k]
        s = self.solver
        if mask.all():
            task = s.add_frame_task(a["frame"], T)
            task.configure(a["name"], "soft", w, w)
            pos, ori = task.position(), task.orientation()
            self.keep.append(task)
        elif mask[:3].all() and not mask[3:].any():
            pos, ori = s.add_position_task(a["frame"], T[:3, 3]), None
            pos.configure(a["name"], "soft", w)
        elif mask[3:].all() and not mask[:3].any():
            pos, ori = None, s.add_orientation_task(a["frame"], T[:3, :3])
            ori.configure(a["name"], "soft", w)
        else:
            raise Unsupported(f"{a['name']}: a partial mask {mask.tolist()}")
        for task in (pos, ori):
            if task is not None:
                task.kp, task.kd = kp, kd
        # each tick's targets, made once (the tick only looks them up, as wbc's tabulated references do)
        pos_rows = self.rows(a["position"]) if pos is not None else (None, None, None)
        ori_rows = self.rows(a["orientation"]) if ori is not None else (None, None, None)
        self.frame_tasks.append((pos, pos_rows, ori, ori_rows))

    def rows(self, ref: dict) -> tuple[list, list, list]:
        """A tabulated reference's value, velocity and acceleration rows of the case's ticks."""
        n = self.case.n
        return tuple(list(np.ascontiguousarray(self.case.table(ref, part)[:n], dtype=float))
                     for part in ("value", "velocity", "acceleration"))

    def _posture(self, a: dict) -> None:
        if a.get("joints") is not None or is_table(a["reference"]):
            raise Unsupported(f"{a['name']}: a posture on some joints or with a moving reference")
        task = self.solver.add_joints_task()
        for name, q in zip(self.robot.joint_names(), np.asarray(a["reference"], dtype=float)):
            task.set_joint(name, float(q))
        task.configure(a["name"], "soft", float(a["weight"]))
        task.kp, task.kd = uniform(a["kp"], f"{a['name']} kp"), uniform(a["kd"], f"{a['name']} kd")
        self.posture = task

    def _point_contact(self, a: dict, force_task: dict | None, force_reg: float) -> None:
        B = np.asarray(a["basis"], dtype=float)
        if B.shape != (3, 3) or a["bilateral"] or float(a["sliding_mu"]) or int(a["n_facets"]) != 4:
            raise Unsupported(f"contact {a['name']!r}: PlaCo's unilateral point contact is 3-D with a 4-facet "
                              "pyramid (this one is planar, frictionless, bilateral, sliding or has other facets)")
        task = self.solver.add_position_task(a["frame"], np.zeros(3))
        task.configure(f"{a['name']}_rows", "hard", 1.0)
        task.kp, task.kd = 0.0, float(a["kd"])
        c = self.solver.add_unilateral_point_contact(task)
        c.R_world_surface = B
        c.mu = float(a["mu"]) * np.cos(np.pi / 4)
        w_task = float(force_task["weight"]) if force_task else 0.0
        weight = w_task + force_reg
        c.weight_forces = weight
        c.weight_tangentials = 0.0
        reference = (force_task, w_task / weight) if force_task is not None and weight > 0 else None
        if reference is not None:
            self.tr.notes.append(f"{a['name']}: the force target enters as extra_force; the cone's apex moves to it")
        self.contacts.append((a, c, B, task, reference))

    # ---------------------------------------------------------------- one tick
    def force_targets(self) -> list[list[np.ndarray]]:
        """f* (WORLD) of each contact at every tick of the case (zeros without a force task), made once."""
        rows = []
        for a, c, B, _, reference in self.contacts:
            if reference is None:
                rows.append([np.zeros(3)] * self.case.n)
            else:
                force_task, share = reference
                rows.append([B @ (f * share) for f in self.case.table(force_task["reference"])[:self.case.n]])
        return rows

    def target_force(self, k: int) -> list[np.ndarray]:
        """f* (WORLD) of each contact at tick k (``force_targets``' rows)."""
        return [rows[k] for rows in self.force_rows]

    def tick(self, k: int) -> tuple:
        """One tick at state k: (PlaCo's result, τ, q̈ (with the base's six rows), the force targets,
        (total, kin, build, solve, decode) s)."""
        case, r, s = self.case, self.robot, self.solver
        t0 = clock()
        self.q_full[7:] = case.q[k]
        self.v_full[6:] = case.v[k]
        r.state.q = self.q_full
        r.state.qd = self.v_full
        r.update_kinematics()
        t1 = clock()
        for pos, (p, dp, ddp), ori, (R, w, dw) in self.frame_tasks:
            if pos is not None:
                pos.target_world, pos.dtarget_world, pos.ddtarget_world = p[k], dp[k], ddp[k]
            if ori is not None:
                ori.R_world_frame, ori.omega_world, ori.domega_world = R[k], w[k], dw[k]
        targets = self.target_force(k)
        if self.contacts:
            extra = np.zeros(6 + self.nj)
            for (a, _, _, _, reference), f in zip(self.contacts, targets):
                if reference is not None:
                    extra -= r.frame_jacobian(a["frame"], "local_world_aligned")[:3].T @ f
            s.extra_force = extra
        t2 = clock()
        res = s.solve(False)
        t3 = clock()
        tau, qdd = np.array(res.tau), np.array(res.qdd)
        t4 = clock()
        return res, tau, qdd, targets, (t4 - t0, t1 - t0, t2 - t1, t3 - t2, t4 - t3)

    def wbc_forces(self, targets: list[np.ndarray]) -> np.ndarray:
        """The contact forces in wbc's layout (each contact's basis components)."""
        out = [B.T @ (np.array(c.wrench[:3]) + f) for (_, c, B, _, _), f in zip(self.contacts, targets)]
        return np.concatenate(out) if out else np.zeros(0)


def main(argv: list[str] | None = None) -> int:
    """Run (see the module docstring); returns the exit status."""
    args, warmup, ticks = peer_command_line(__doc__, argv)
    try:
        case = load_case(args.case)
        peer = PlacoPeer(case)
    except Unsupported as exc:
        print(f"skipped: PlaCo cannot pose this case: {exc}", file=sys.stderr)
        return UNSUPPORTED
    n = case.n if ticks is None else min(ticks, case.n)
    for k in range(min(warmup, n)):
        peer.tick(k)
    nf = 3 * len(peer.contacts)
    out = {"tau": np.zeros((n, peer.nj)), "qdd": np.zeros((n, peer.nj)), "forces": np.zeros((n, nf)),
           "ok": np.zeros(n, dtype=bool), "base_qdd": np.zeros(n)}
    timings = {p: np.zeros(n) for p in ("total", "kin", "build", "solve", "decode")}
    for k in range(n):
        res, tau, qdd, targets, tt = peer.tick(k)
        for part, value in zip(timings, tt):
            timings[part][k] = value
        out["ok"][k] = bool(res.success)
        out["tau"][k], out["qdd"][k] = tau[6:], qdd[6:]
        out["base_qdd"][k] = float(np.abs(qdd[:6]).max())
        if nf:
            out["forces"][k] = peer.wbc_forces(targets)
    meta = {"peer": "placo", "placo": PLACO_VERSION, "pinocchio": pin.__version__, "python": platform.python_version(),
            "case": case.name, "warmup": warmup, "ticks": n, "notes": peer.tr.notes, "left_out": peer.tr.left_out,
            "failed_ticks": int((~out["ok"]).sum()), "summary_us": {p: timing_summary(v) for p, v in timings.items()}}
    save(args.output, meta, **out, **timings)
    return 0



if __name__ == "__main__":
    sys.exit(main())
