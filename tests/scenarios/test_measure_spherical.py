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
    assert errors[1] < 1e-6  # h = 0.05: h⁴/384 ≈ 1.6e-8 times the bound's constant


def test_hermite_values_hit_the_samples():
    times = np.array([0.0, 0.5, 1.5, 2.0])  # unequal steps
    y, dy = np.array([1.0, -2.0, 0.25, 4.0]), np.array([0.0, 1.0, -3.0, 2.0])
    assert_allclose(measure.hermite_values(times, y, dy, times), y, rtol=0, atol=1e-15)
