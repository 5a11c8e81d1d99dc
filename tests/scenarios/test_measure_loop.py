"""The loop's measurements in scenarios/measure.py on exact samples.

Expected values are closed forms of the sampled functions (no engine): a parabola is
located exactly by the parabola through three of its samples, and a constant
acceleration is advanced exactly by its own Taylor polynomial, so those tolerances are
rounding; for a smooth non-polynomial function the error is the extrapolation's, O(dt³).
"""

import math

import numpy as np
import pytest

from mechval.scenarios import measure

DT = 1e-3
TIMES = np.arange(0.0, 1.0, DT)
ROOT = 0.4567  # s: no multiple of DT, so the fall lies inside a step


def test_first_fall_is_the_first_step_through_the_level():
    values = np.array([3.0, 2.0, 0.5, -1.0, 2.0, -2.0])
    assert measure.first_fall(values) == 2
    assert measure.first_fall(values, level=1.0) == 1
    assert measure.first_fall(np.array([1.0, 2.0, 3.0])) is None
    # Touching the level counts as falling to it (a stop at exactly θ̇ = 0).
    assert measure.first_fall(np.array([1.0, 0.0, 1.0])) == 0


def test_fall_of_a_parabola_is_located_exactly():
    values = (ROOT - TIMES) * (2.0 + 3.0 * TIMES)  # a parabola with its root at ROOT
    # After the event the samples are another motion: they must not enter.
    values[TIMES > ROOT] = -50.0
    k = measure.first_fall(values)
    assert TIMES[k] < ROOT <= TIMES[k + 1]
    assert measure.extrapolated_fall_time(TIMES, values, k) == pytest.approx(ROOT, abs=1e-13)


def test_fall_of_a_smooth_function_is_third_order():
    # cos has no polynomial form: the parabola through the three samples before the root
    # misses it by ~ dt³ |y'''| / |y'| ~ 1e-9 s here.
    values = np.cos(TIMES - ROOT + math.pi / 2)  # = sin(ROOT − t): falls through 0 at ROOT
    k = measure.first_fall(values)
    assert measure.extrapolated_fall_time(TIMES, values, k) == pytest.approx(ROOT, abs=2e-9)


def test_fall_falls_back_to_the_chord():
    # At the first step (no samples before it) and where the parabola has no root in the
    # step, the chord between the samples either side is used.
    assert measure.extrapolated_fall_time([0.0, 1.0], [1.0, -3.0], 0) == pytest.approx(0.25)
    # 10, 4, 1 lie on 1.5 s² − 1.5 s + 1 (s = t − 2), which has no real root.
    values = [10.0, 4.0, 1.0, -1.0]
    assert measure.extrapolated_fall_time([0.0, 1.0, 2.0, 3.0], values, 2) == pytest.approx(2.5)


def test_advanced_value_is_exact_for_constant_acceleration():
    # θ = 0.3 + 2 t − 2.5 t², θ̇ = 2 − 5 t: a slide at constant deceleration.
    theta, rate = 0.3 + 2 * TIMES - 2.5 * TIMES**2, 2 - 5 * TIMES
    k = 400
    t = TIMES[k] + 0.37 * DT
    expected = 0.3 + 2 * t - 2.5 * t * t
    assert measure.advanced_value(TIMES, theta, rate, k, t) == pytest.approx(expected, abs=1e-15)
    # At the first sample there is no backward difference: the rate alone.
    assert measure.advanced_value(TIMES, theta, rate, 0, 0.5 * DT) == pytest.approx(
        0.3 + 2 * 0.5 * DT, abs=1e-15
    )


def test_binned_means_average_each_bin():
    positions = np.array([0.05, 0.15, 0.25, 0.35, 0.95, 1.05])
    values = np.array([1.0, 3.0, 5.0, 7.0, 9.0, 11.0])
    keys, means = measure.binned_means(positions, values, 0.2)
    assert keys.tolist() == [0, 1, 4, 5]
    assert means.tolist() == [2.0, 6.0, 9.0, 11.0]
    # An offset moves the bin edges: [−0.1, 0.1), [0.1, 0.3), ...
    keys, means = measure.binned_means(positions, values, 0.2, offset=-0.1)
    assert keys.tolist() == [0, 1, 2, 5]
    assert means.tolist() == [1.0, 4.0, 7.0, 10.0]
