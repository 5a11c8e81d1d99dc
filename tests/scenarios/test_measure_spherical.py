"""measure.hermite_values on exact samples: exact for cubics, O(dt⁴) for smooth functions."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mechval.scenarios import measure


def test_hermite_values_are_exact_for_a_cubic():
    # A cubic is its own Hermite interpolant: only rounding remains (values of order 10).
    times = np.linspace(0.0, 2.0, 11)
    cubic = np.polynomial.Polynomial([1.0, -2.0, 0.5, 3.0])
    at = np.array([0.0, 0.03, 0.77, 1.5, 1.999, 2.0])
    values = measure.hermite_values(times, cubic(times), cubic.deriv()(times), at)
    assert_allclose(values, cubic(at), rtol=0, atol=1e-13)


def test_hermite_values_converge_at_fourth_order():
    # sin on steps h and h/2: the largest error falls by 2⁴ = 16 (within 10%).
    at = np.linspace(0.05, 5.95, 97)
    errors = []
    for n in (61, 121):
        times = np.linspace(0.0, 6.0, n)
        values = measure.hermite_values(times, np.sin(times), np.cos(times), at)
        errors.append(np.max(np.abs(values - np.sin(at))))
    assert errors[0] / errors[1] == pytest.approx(16, rel=0.1)
    # h = 0.05: 1.63e-8 measured (h⁴/384 ≈ 1.6e-8 times sin's fourth derivative, at most
    # 1); the band is 2x the measured value.
    assert errors[1] < 3.2e-8


def test_hermite_values_hit_the_samples():
    times = np.array([0.0, 0.5, 1.5, 2.0])  # unequal steps
    y, dy = np.array([1.0, -2.0, 0.25, 4.0]), np.array([0.0, 1.0, -3.0, 2.0])
    assert_allclose(measure.hermite_values(times, y, dy, times), y, rtol=0, atol=1e-15)


def test_hermite_extrema_converge_at_fourth_order():
    # cos(5t) sampled on steps h and h/2, turning fast between samples: the values of its
    # extrema err by O(h⁴) (the time by O(h²) enters squared).
    errors = []
    for n in (101, 201):
        times = np.linspace(0.0, 4.0, n)
        y, dy = np.cos(5 * times + 0.3), -5 * np.sin(5 * times + 0.3)
        found = measure.hermite_extrema(times, y, dy, maxima=True)
        assert len(found) == 3
        errors.append(max(abs(e.value - 1.0) for e in found))
        minima = measure.hermite_extrema(times, y, dy, maxima=False)
        assert len(minima) == 3
        assert_allclose([e.time for e in minima], (np.pi * np.arange(1, 6, 2) - 0.3) / 5, atol=1e-3)
    assert errors[1] < errors[0] / 10  # 2⁴ = 16 for the leading term
    assert errors[1] < 1e-6  # 2.6e-7 at 5h = 0.1 rad of phase per step
