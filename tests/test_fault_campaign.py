"""The control loop under faults, in closed loop against MuJoCo (``scenarios/faults.py``, ``wbc/monitor.py``,
``wbc/simulation/faults.py``, ``wbc.hybrid.uncertainty.ForceSensorFaults``).

For the QP behind the fault monitor, each fault kind in a short run of the wall scenario (the quadruped for a
push on a floating base and a foot sensor's dropout): every tick's torque is finite and within the limits of
that tick (the derated ones while a drive is derated), the status names the cause while the fault lasts (and
its message says what), no exception escapes ``compute``, no warning is printed, and the run recovers after the
fault ends (``scenarios.faults.judge``).  Then the fault injection's own contracts, and the campaign script's
JSON rows.
"""

from __future__ import annotations

import functools
import json
import warnings

import mujoco
import numpy as np
import pytest

from scenarios import faults
from wbc.hybrid.measurement_delay import MeasurementDelay
from wbc.hybrid.uncertainty import ForceSensorFaults, SensorFault
from wbc.monitor import MonitorStatus
from wbc.simulation.faults import FaultSchedule, SurfaceRemoval, SurfaceShift, TorqueDerating
from wbc.simulation.log import RunLog
from wbc.simulation.mujoco_loop import run

#: per fault: (the status while it lasts, a phrase of its first message (or phrases, any of them: a clipped or
#: zero reading is first seen to disagree with the model, or to be stuck), the window it is judged over: from the
#: fault's start + the first number (s, the detection delay) to its start + the second (None: its end))
EXPECTED = {
    "surface_vanish": ("contact_lost", "past the surface", 0.05, None),
    "surface_retreat": ("contact_lost", "past the surface", 0.05, None),
    "sensor_dropout": ("nonfinite_measurement", "nan", 0.0, None),
    "sensor_stuck": ("nonfinite_measurement", "stuck at", 0.03, None),
    "sensor_zero": ("nonfinite_measurement", ("disagrees with", "stuck at [0.0, 0.0, 0.0]"), 0.03, None),
    "sensor_saturation": ("nonfinite_measurement", ("clipped", "disagrees with"), 0.03, None),
    "sensor_noise": ("nonfinite_measurement", "RMS", 0.06, None),
    "sensor_bias": ("nonfinite_measurement", "biased", 0.03, None),
    "push": ("contact_lost", "pushed away", 0.03, faults.PUSH_DURATION),
    "torque_derating": ("torque_saturated", "at their limits", 0.05, None),
    "force_demand": ("relaxed", "force bounds of contact 'tool'", 0.06, None),
    "iteration_limit": ("relaxed", "MAX_ITER", 0.0, None),
    "singular": ("near_singularity", "near a singularity", faults.SINGULAR_RAMP,
                 faults.SINGULAR_RAMP + faults.SINGULAR_HOLD),
}
LEGGED = {"push": None, "sensor_dropout": ("nonfinite_measurement", "nan", 0.0, None)}
LEGGED_DURATION = 1.8  # s: the quadruped's runs, shortened (the push and the dropout start at 1 s)


@functools.lru_cache(maxsize=None)
def nominal(scenario: str, duration: float | None = None) -> RunLog:
    _, log = faults.run_one(scenario, None, "qp", duration, "proxsuite")
    return log


def limits_at(setup: faults.Setup, t: np.ndarray) -> np.ndarray:
    """Per tick, the torque limits in force (N m): the derated ones inside a derating's window."""
    scale = np.ones(len(t))
    for e in setup.schedule.events:
        if isinstance(e, TorqueDerating):
            scale = np.where((t >= e.start) & (t < e.end), e.factor, 1.0)
    return np.outer(scale, setup.torque_limits)


def run_checked(scenario: str, fault: str, duration: float | None = None) -> tuple[faults.Setup, RunLog, dict]:
    setup = faults.build(scenario, fault, "qp", duration)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a warning printed from inside the loop fails the test
        log = faults.simulate(setup)
    row = faults.judge(setup, log, nominal(scenario, duration))
    assert setup.stack.exceptions == 0, setup.stack.first_exception
    assert np.all(np.isfinite(log.tau))
    assert np.all(np.abs(log.tau) <= limits_at(setup, log.t) + 1e-9), "a torque beyond the limits in force"
    return setup, log, row


def assert_named(setup: faults.Setup, log: RunLog, expected) -> None:
    status, phrase, delay, until = expected
    t0, t1 = setup.window
    window = (log.t >= t0 + delay) & (log.t < (t0 + until if until is not None else t1))
    seen = log.status[window]
    assert window.any() and not np.any(seen == "ok"), f"an ok tick while the fault lasts: {set(seen)}"
    assert np.mean(seen == status) >= 0.5, f"{status} on {np.mean(seen == status):.0%} of the fault's ticks: {set(seen)}"
    phrases = (phrase,) if isinstance(phrase, str) else phrase
    assert any(p in setup.stack.messages.get(status, "") for p in phrases), setup.stack.messages


@pytest.mark.parametrize("fault", list(EXPECTED))
def test_the_qp_names_each_fault_stays_within_limits_and_recovers(fault):
    setup, log, row = run_checked("wall", fault)
    assert_named(setup, log, EXPECTED[fault])
    assert row["outcome"] == "recovered", row
    assert row["exceptions"] == 0 and row["recovery_s"] is not None and row["recovery_s"] < 0.6


@pytest.mark.parametrize("fault", list(LEGGED))
def test_the_legged_qp_under_a_push_and_a_sensor_dropout(fault):
    """A push on the base (2.5 N s on the 2.5 kg Solo-12) is absorbed: no status names it (nothing the monitor
    watches on a floating base sees it), the robot stands and its CoM comes back; a dropped-out foot sensor is
    named and changes nothing (the legged controllers do not use the readings)."""
    setup, log, row = run_checked("quadruped", fault, LEGGED_DURATION)
    if LEGGED[fault] is not None:
        assert_named(setup, log, LEGGED[fault])
    assert row["outcome"] == "recovered", row


def test_contact_lost_is_held_while_the_surface_stays_away_and_named_once_off():
    """The surface gone for good: the monitor holds the last configuration in contact (no drift, torques within
    the limits, status contact_lost to the end) — held_safe; without the monitor the QP pushes into the void
    and says ok (the reason for the monitor)."""
    setup = faults.build("wall", "surface_vanish", "qp")
    setup.schedule.events[0].end = np.inf
    log = faults.simulate(setup)
    row = faults.judge(setup, log, nominal("wall"))
    assert row["outcome"] == "held_safe", row
    late = log.t > setup.window[0] + 0.3
    assert np.all(log.status[late] == MonitorStatus.CONTACT_LOST.value)
    assert np.max(np.abs(log.v[late])) < 0.05  # held still, rad/s
    raw = faults.build("wall", "surface_vanish", "qp")
    raw.schedule.events[0].end = np.inf
    bare = run(raw.monitor.inner, raw.robot, raw.duration, raw.q0, contacts=raw.contacts, force_feedback=True,
               references=raw.references, faults=raw.schedule)
    tool_x = bare.tool[:, 0]
    assert tool_x[-1] - tool_x[0] > 0.3  # metres past where the wall was
    assert "contact_lost" not in set(bare.status)


def test_the_fault_schedule_changes_a_copy_of_the_world_and_restores_it():
    """The faults act on MuJoCo's model of the run only (the robot's own model is untouched), and each restores
    its nominal value outside its window."""
    setup = faults.build("wall", "surface_retreat", "qp")
    model = setup.robot.mj_model
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, setup.robot.surfaces[0].name)
    before = (model.geom_pos[gid].copy(), int(model.geom_contype[gid]), model.actuator_ctrlrange.copy())
    seen = []
    shift = SurfaceShift(0.01, 0.02, surface="wall", distance_m=0.05, ramp_s=0.0)
    gone = SurfaceRemoval(0.02, 0.03, surface="wall")
    derate = TorqueDerating(0.0, 0.01, factor=0.5)
    schedule = FaultSchedule([shift, gone, derate], on_torque_limits=[seen.append])

    def observe(k, sim, log):
        gid_ = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_GEOM, "wall")
        observe.rows.append((sim.model.geom_pos[gid_, 0], sim.model.geom_contype[gid_], sim.model.actuator_ctrlrange[0, 1]))

    observe.rows = []
    run(setup.monitor, setup.robot, 0.04, setup.q0, contacts=setup.contacts, faults=schedule, on_tick=observe)
    x = np.array([r[0] for r in observe.rows])
    assert x[5] == pytest.approx(before[0][0]) and x[15] == pytest.approx(before[0][0] + 0.05)  # the wall faces −x
    assert observe.rows[25][1] == 0 and observe.rows[35][1] == before[1]
    assert observe.rows[5][2] == pytest.approx(100.0) and observe.rows[15][2] == pytest.approx(200.0)
    assert [lim[0] for lim in seen] == pytest.approx([100.0, 200.0])  # the drive told the controller, twice
    np.testing.assert_array_equal(model.geom_pos[gid], before[0])
    np.testing.assert_array_equal(model.actuator_ctrlrange, before[2])


@pytest.mark.parametrize("fault", ["force_demand", "iteration_limit", "torque_derating"])
def test_a_run_that_ends_inside_a_fault_leaves_the_controller_nominal(fault):
    """The controller-side faults (a force bound, the solver's cap, the torque limits told to the controller)
    act on the live controller, which outlives the run: ``run`` undoes them when it ends, even inside the
    window."""
    setup = faults.build("wall", fault, "qp")
    t0, _ = setup.window
    nominal = (np.array(setup.monitor.torque_limits, copy=True),
               [float(c.f_min) for c in setup.monitor.contacts if hasattr(c, "f_min")])
    solvers = [e.solver for e in setup.schedule.events if hasattr(e, "solver")]
    caps = [s.max_iter for s in solvers]
    run(setup.monitor, setup.robot, t0 + 0.05, setup.q0, contacts=setup.contacts, faults=setup.schedule)
    np.testing.assert_array_equal(setup.monitor.torque_limits, nominal[0])
    assert [float(c.f_min) for c in setup.monitor.contacts if hasattr(c, "f_min")] == nominal[1]
    assert [s.max_iter for s in solvers] == caps


def test_recovering_from_an_episode_keeps_the_plan_and_forgets_the_integrators():
    """What the monitor calls when a degraded episode ends (``Controller.recover``): the contact switch stays in
    contact and keeps its log, the QP's force integrals go to zero; ``reset`` (between runs) forgets both."""
    setup = faults.build("make_break", "sensor_noise", "qp")
    switch = setup.monitor.inner
    t_press = setup.window[0]
    run(setup.monitor, setup.robot, t_press, setup.q0, contacts=setup.contacts, faults=setup.schedule)
    assert switch.in_contact and switch.phase_log
    force_tasks = [t for t in switch.contact.tasks if hasattr(t, "integral")]
    for t in force_tasks:
        t.integral[:] = 1.0
    log_before = list(switch.phase_log)
    MeasurementDelay(switch, 2).recover()  # a wrapper recovers as the controller it wraps
    assert switch.in_contact and switch.phase_log == log_before
    assert force_tasks and all(np.all(t.integral == 0.0) for t in force_tasks)
    switch.reset()
    assert not switch.in_contact and not switch.phase_log


def test_sensor_faults_corrupt_the_readings_as_stated():
    """``ForceSensorFaults.read`` outside and inside its windows: what the wrapped controller is handed."""
    setup = faults.build("wall", None, "qp")
    chain = [SensorFault("stuck", 0.1, 0.2), SensorFault("saturation", 0.3, 0.4, value=1.0),
             SensorFault("dropout", 0.5, 0.6), SensorFault("bias", 0.7, 0.8, bias=(1.0, 2.0, 3.0)),
             SensorFault("zero", 0.9, 1.0, contacts=("other",))]
    sensor = ForceSensorFaults(setup.monitor, chain)
    true = {"tool": np.array([-4.0, 0.0, 0.5])}
    seen = {t: sensor.read(dict(true) if t != 0.15 else {"tool": np.array([-9.0, 0.0, 0.0])}, t)["tool"]
            for t in (0.05, 0.1, 0.15, 0.35, 0.55, 0.75, 0.95)}
    np.testing.assert_array_equal(seen[0.05], true["tool"])
    np.testing.assert_array_equal(seen[0.15], true["tool"])  # stuck at its value at 0.1 s
    np.testing.assert_array_equal(seen[0.35], [-1.0, 0.0, 0.5])
    assert np.all(np.isnan(seen[0.55]))
    np.testing.assert_array_equal(seen[0.75], true["tool"] + [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(seen[0.95], true["tool"])  # another contact's fault
    assert sensor.read(None, 0.55) is None  # no force sensor in the loop: nothing to corrupt
    with pytest.raises(ValueError, match="unknown sensor fault"):
        SensorFault("melted", 0.0, 1.0)
    with pytest.raises(ValueError, match="value > 0"):
        SensorFault("noise", 0.0, 1.0)


def test_the_campaign_script_writes_one_row_per_fault_and_controller(tmp_path, capsys):
    """The script's JSON: strict, one row per (fault, controller) with the stated fields, refusals listed with
    their reason, no exception escaped."""
    out = tmp_path / "faults.json"
    faults.main(["--scenario", "wall", "--fault", "push,iteration_limit", "--controller", "qp,khatib",
                 "--duration", "1.5", "--json", str(out)])

    def refuse(token):
        raise ValueError(f"non-standard JSON constant {token}")

    data = json.loads(out.read_text(), parse_constant=refuse)
    rows = data["rows"]
    assert [(r["fault"], r["controller"]) for r in rows] == [("push", "qp"), ("iteration_limit", "qp"),
                                                               ("push", "khatib")]
    for r in rows:
        assert {"fault", "controller", "outcome", "peak_force_N", "peak_torque_Nm", "exceptions", "statuses",
                "recovery_s", "detected_s", "messages"} <= set(r)
        assert r["outcome"] in faults.OUTCOMES and r["exceptions"] == 0
        assert isinstance(r["peak_force_N"], float) and isinstance(r["peak_torque_Nm"], float)
        assert all(isinstance(k, str) and isinstance(v, int) for k, v in r["statuses"].items())
    assert data["refused"] == [{"scenario": "wall", "fault": "iteration_limit", "controller": "khatib",
                                "reason": faults.NOT_APPLICABLE["iteration_limit"]("wall", "khatib")}]
    printed = capsys.readouterr().out
    assert "push / khatib" in printed and "3 runs in" in printed
