"""Reference trajectories: their velocities and accelerations are the derivatives of their positions."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.reference import alternating_steps, circle_motion, sine_motion, smooth_step_profile, step_profile


@pytest.mark.parametrize("ref", [
    sine_motion([0.1, 0, 0.3], [0, 0, 1], 0.1, 0.5),
    sine_motion([0.1, 0, 0.3], [1, 0, 1], 0.1, 0.5, ramp=0.3),
    circle_motion([0.5, 0, 0.2], [1, 0, 0], [0, 1, 0], 0.05, 0.5, ramp=0.3),
])
def test_derivatives_match_finite_differences(ref):
    eps = 1e-6
    for t in np.linspace(0.0, 2.0, 41)[1:] + 0.013:  # off the ramp end, where the jerk jumps
        p1, v1, _ = ref(t + eps)
        p0, v0, _ = ref(t - eps)
        _, v, a = ref(t)
        np.testing.assert_allclose((p1 - p0) / (2 * eps), v, atol=1e-7)
        np.testing.assert_allclose((v1 - v0) / (2 * eps), a, atol=1e-6)


def test_ramped_motions_start_at_rest():
    for ref in (sine_motion([0, 0, 0], [1, 0, 0], 0.1, 0.5, ramp=0.3),
                circle_motion([0, 0, 0], [1, 0, 0], [0, 1, 0], 0.05, 0.5, ramp=0.3)):
        _, v, a = ref(0.0)
        np.testing.assert_allclose(v, 0.0, atol=1e-15)
        np.testing.assert_allclose(a, 0.0, atol=1e-15)


def test_step_profiles():
    steps = alternating_steps(5.0, 15.0, 2.5, 5.0)
    assert steps(0.0)[0] == 5.0 and steps(1.3)[0] == 15.0 and steps(2.6)[0] == 5.0
    assert step_profile([0.0, 1.0], [1.0, 2.0])(0.999)[0] == 1.0
    smooth = smooth_step_profile([0.0, 1.0], [0.0, 10.0], ramp=0.2)
    assert smooth(1.0)[0] == 0.0 and smooth(1.1)[0] == pytest.approx(5.0) and smooth(1.3)[0] == 10.0


def test_smooth_steps_need_a_ramp_and_one_value_per_time():
    with pytest.raises(ValueError, match="ramp must be > 0"):
        smooth_step_profile([0.0, 1.0], [0.0, 1.0], ramp=0.0)
    with pytest.raises(ValueError, match="one value per switching time"):
        smooth_step_profile([0.0, 1.0, 2.0], [0.0, 1.0])


def test_sampled_reference_rule_and_checks():
    """``SampledReference``: the nearest sample (halves to even, as Python's round), clipped to the span; one
    table gives a row, several a tuple of rows; read-only copies; bad tables and a non-finite t refused, naming
    what is wrong."""
    from wbc.reference import SampledReference

    values = np.arange(12.0).reshape(4, 3)
    rates = -values
    ref = SampledReference(1.0, 0.5, values, rates)
    assert [ref.index(t) for t in (-1.0, 1.0, 1.24, 1.25, 1.26, 1.75, 2.25, 2.5, 99.0)] == [0, 0, 0, 0, 1, 2, 2, 3, 3]
    p, dp = ref(1.6)
    np.testing.assert_array_equal(p, values[1])
    np.testing.assert_array_equal(dp, rates[1])
    values[1] = 100.0  # the reference holds its own copy
    assert ref(1.6)[0][0] == 3.0
    with pytest.raises(ValueError, match="read-only"):
        ref.tables[0][0, 0] = 1.0
    with pytest.raises(AttributeError):
        ref.dt = 1.0
    force = SampledReference(0.0, 0.1, [[1.0], [2.0]])
    np.testing.assert_array_equal(force(0.1), [2.0])
    for args, match in [((0.0, 0.0, values), "dt > 0"), ((np.nan, 0.1, values), "t0 must be finite"),
                        ((0.0, 0.1), "at least one table"), ((0.0, 0.1, np.zeros(3)), "table 0 must be"),
                        ((0.0, 0.1, values, np.zeros((3, 3))), "table 1 has 3 rows"),
                        ((0.0, 0.1, [[np.inf]]), "NaN or inf")]:
        with pytest.raises(ValueError, match=match):
            SampledReference(*args)
    with pytest.raises(ValueError, match="t must be finite"):
        ref(float("nan"))
