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
