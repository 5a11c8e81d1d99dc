"""The oscillator's measurements on exact samples: whole-period windows, the energy balance
by Simpson's rule, and the peak of sampled values."""

import math

import numpy as np
import pytest

from mechval.scenarios import measure


@pytest.mark.parametrize(
    ("since", "period", "expected"),
    [
        # 10 s at dt = 0.01: after t = 2.5 s, 6 whole periods of 1.1 s (6.8 fit) end at
        # 10 s, from 10 − 6.6 = 3.4 s (sample 340).
        (2.5, 1.1, (340, 6)),
        (0.0, 2.0, (0, 5)),  # the whole run, exactly five periods from sample 0
        (9.5, 1.0, (1000, 0)),  # no whole period after 9.5 s
    ],
    ids=["inside", "whole-run", "none"],
)
def test_whole_periods_end_at_the_last_sample(since, period, expected):
    times = 0.01 * np.arange(1001)
    assert measure.whole_periods(times, since, period) == expected


def test_whole_periods_never_start_before_since():
    # (10 − 3 · 2.999)/0.01 = 100.3 rounds down to sample 100 at t = 1.0 < since 1.002.
    times = 0.01 * np.arange(1001)
    start, count = measure.whole_periods(times, 1.002, 2.999)
    assert count == 3 and times[start] >= 1.002


def test_whole_periods_refuses_a_period_that_is_not_positive():
    with pytest.raises(ValueError, match="period"):
        measure.whole_periods(np.arange(10.0), 0.0, 0.0)


def test_energy_balance_of_an_exact_driven_damped_motion_is_near_rounding():
    # x = sin t driven as m ẍ + c ẋ + k x = F(t) with m = k = 1, c = 0.5: F = 0.5 cos t,
    # E = ½(ẋ² + x²) = ½: the drive's work equals the damper's exactly at every sample.
    times = 1e-3 * np.arange(6001)
    x, v = np.sin(times), np.cos(times)
    balance = measure.energy_balance(
        times, 0.5 * np.cos(times) * v, 0.5 * v * v, 0.5 * (v**2 + x**2)
    )
    # Simpson's error on 6 s at h = 1 ms: h⁴ f⁗/180 · 6 s ~ 1e-13 J, beside works of ~1.5 J.
    assert np.max(np.abs(balance.residual)) < 1e-11
    assert balance.supplied[-1] == pytest.approx(0.25 * (6 + math.sin(12) / 2), rel=1e-12)
    assert balance.change[0] == 0.0 and balance.supplied[0] == 0.0


def test_energy_balance_needs_three_samples():
    with pytest.raises(ValueError, match="3 samples"):
        measure.energy_balance([0.0, 1.0], [1.0, 1.0], [0.0, 0.0], [0.0, 1.0])


def test_sample_peak_is_exact_for_a_parabola_on_uneven_points():
    xs = np.array([0.0, 0.7, 1.3, 2.2, 3.0])
    ys = 2.0 - 0.8 * (xs - 1.1) ** 2
    peak = measure.sample_peak(xs[::-1], ys[::-1])  # any order
    assert peak == pytest.approx((1.1, 2.0), rel=1e-14, abs=1e-14)


def test_sample_peak_has_no_peak_at_an_end():
    assert measure.sample_peak([0.0, 1.0, 2.0], [3.0, 2.0, 1.0]) is None
    assert measure.sample_peak([0.0, 1.0, 2.0], [1.0, 2.0, 3.0]) is None


def test_sample_peak_of_a_lorentzian_converges_as_the_spacing_squared():
    # The cubic term of a smooth peak biases the three-point vertex by O(h²): halving the
    # spacing divides the location's error by about 4.
    def errors(h):
        xs = 1.0 + h * np.array([-1.3, -0.3, 0.7, 1.7])
        ys = 1.0 / (1.0 + (xs - 1.0) ** 2 + 0.3 * (xs - 1.0) ** 3)
        location, value = measure.sample_peak(xs, ys)
        return abs(location - 1.0), abs(value - 1.0)

    coarse, fine = errors(0.2), errors(0.1)
    assert 3.0 < coarse[0] / fine[0] < 5.0
