"""The force-measurement delay (``wbc.hybrid.measurement_delay``): k = ceil(δ / T) ticks, and a controller behind it
gets exactly the reading of k ticks ago — checked through a real law whose commanded force is linear in the
reading (aghili_force with a proportional force gain of 1: λ_cmd = λ_d + (λ_d − nᵀ f_meas)), alone and in the
MuJoCo loop (the log holds MuJoCo's readings and the law's commanded forces, tick by tick).
"""

from __future__ import annotations

import numpy as np
import pytest

import scenarios
from wbc.hybrid import make_controller
from wbc.hybrid.measurement_delay import MeasurementDelay, delay_ticks
from wbc.hybrid.scenario import Variant
from wbc.simulation import run


def test_delay_ticks():
    assert delay_ticks(0.0, 1e-3) == 0
    assert delay_ticks(1e-3, 1e-3) == 1
    assert delay_ticks(3e-3, 1e-3) == 3  # 3e-3 / 1e-3 = 2.9999999999999996 in floating point
    assert delay_ticks(1e-3, 2e-3) == 1  # a reading 1 ms late misses the tick and is used at the next one
    assert delay_ticks(5e-3, 2e-3) == 3
    assert delay_ticks(10e-3, 10e-3) == 1
    assert delay_ticks(0.0105, 1e-3) == 11
    for bad in ((-1e-3, 1e-3), (float("nan"), 1e-3), (1e-3, 0.0), (1e-3, float("inf"))):
        with pytest.raises(ValueError):
            delay_ticks(*bad)
    with pytest.raises(ValueError):
        MeasurementDelay(make_controller("khatib", wall_task()), 1.5)


def wall_task():
    _, task, _ = scenarios.load("wall").build(Variant(gains={"force_kp": 1.0, "force_ki": 0.0}), 1.0)
    return task


@pytest.mark.parametrize("k", [0, 1, 3])
def test_the_controller_gets_the_reading_of_k_ticks_ago(k):
    task = wall_task()
    _, _, q0 = scenarios.load("wall").build(Variant(), 1.0)
    law = MeasurementDelay(make_controller("aghili_force", task), k)
    n = task.normal
    v = np.zeros(task.robot.nv)
    for i in range(8):
        t = 0.4 + 1e-3 * i
        reading = {"tool": -(10.0 + i) * n + np.array([0.0, 0.0, 0.1 * i])}  # the tangential part is projected out
        r = law.compute(q0, v, t, reading)
        seen = 10.0 + max(i - k, 0)  # before k readings exist, the first one is held
        ref = task.normal_force(t)[0]
        assert r.ok
        np.testing.assert_allclose(r.forces["tool"], [ref + (ref + seen)], rtol=0, atol=1e-12)
    assert law.compute(q0, v, 0.5, None).forces["tool"][0] == pytest.approx(task.normal_force(0.5)[0])  # no sensor
    law.reset()
    r = law.compute(q0, v, 0.4, {"tool": -3.0 * n})
    np.testing.assert_allclose(r.forces["tool"], [2 * task.normal_force(0.4)[0] + 3.0], atol=1e-12)


def test_in_the_mujoco_loop():
    """50 ticks on the wall: the law's commanded force at tick i is 2 λ_d − nᵀ f_{i−k}, f the force MuJoCo measured
    (and the log recorded) at tick i − k."""
    k = 4
    scenario = scenarios.load("wall")
    sim_robot, task, q0 = scenario.build(Variant(gains={"force_kp": 1.0, "force_ki": 0.0}), 0.05)
    law = MeasurementDelay(make_controller("aghili_force", task), k)
    log = run(law, sim_robot, 0.05, q0, contacts=task.contact_geoms, force_feedback=True,
              references={"force": task.normal_force})
    measured = log.measured["tool"] @ task.normal
    held = np.concatenate([np.full(k, measured[0]), measured[:-k]])
    expected = 2.0 * log.references["force"][:, 0] - held
    np.testing.assert_allclose(log.commanded["tool"][:, 0], expected, rtol=0, atol=1e-9)
    for wrong in (k - 1, k + 1):  # the readings change from tick to tick: another delay would not match
        other = np.concatenate([np.full(wrong, measured[0]), measured[:len(measured) - wrong]])
        assert np.abs(2.0 * log.references["force"][:, 0] - other - log.commanded["tool"][:, 0]).max() > 1e-5
