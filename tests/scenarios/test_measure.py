"""scenarios/measure.py on exact samples: each measurement recovers what the samples hold.

Every expected value here is a closed form of the sampled function (no engine), so the
tolerance is the measurement's own error: O(dt⁴) for Hermite crossings, exact (rounding)
for the constant-acceleration apex and for least-squares fits of exact data.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mechval.scenarios import measure

OMEGA = 2.7  # rad/s: no multiple of the sample step, so crossings fall between samples


def test_hermite_crossings_of_a_sine_are_exact_to_dt4():
    dt = 0.01
    times = np.arange(0, 10, dt)
    y, dy = np.sin(OMEGA * times), OMEGA * np.cos(OMEGA * times)
    upward = measure.crossing_times(times, y, dy)
    expected = 2 * np.pi * np.arange(1, len(upward) + 1) / OMEGA
    # The cubic Hermite error is ~ (ω dt)⁴/384 of a period: 3e-9 s here.
    assert_allclose(upward, expected, rtol=0, atol=1e-9)
    downward = measure.crossing_times(times, y, dy, upward=False)
    odd = (2 * np.arange(1, len(downward) + 1) - 1) * np.pi / OMEGA
    assert_allclose(downward, odd, rtol=0, atol=1e-9)


def test_oscillation_period_over_whole_periods():
    dt = 1e-3
    times = np.arange(0, 20, dt)
    centre = 0.4
    y = centre + 0.3 * np.cos(OMEGA * times)
    period = measure.oscillation_period(times, y, -0.3 * OMEGA * np.sin(OMEGA * times), centre)
    assert period == pytest.approx(2 * np.pi / OMEGA, rel=1e-13)


def test_too_few_crossings_give_no_period():
    times = np.linspace(0, 1, 100)
    assert measure.oscillation_period(times, times - 0.5, np.ones_like(times)) is None


@pytest.mark.parametrize("sense", [1.0, -1.0], ids=["forwards", "backwards"])
def test_turn_times_of_a_uniform_rotation(sense):
    rate = sense * 5.0
    times = np.arange(0, 10, 0.01)
    angle = 0.1 + rate * times
    turns = measure.turn_times(times, angle, np.full_like(times, rate), centre=0.1)
    assert measure.mean_period(turns) == pytest.approx(2 * np.pi / 5.0, rel=1e-12)


def test_apex_of_ballistic_flight_is_exact_between_samples():
    # z = v0 t − g t²/2 sampled at a coarse step: the apex v0²/(2g) at v0/g lies between
    # samples, and the step's constant-acceleration parabola recovers it to rounding.
    g, v0, dt = 9.81, 3.0, 0.013
    times = np.arange(0, 0.6, dt)
    z, vz = v0 * times - 0.5 * g * times**2, v0 - g * times
    (apex,) = measure.apexes(times, z, vz)
    assert apex.time == pytest.approx(v0 / g, rel=1e-13)
    assert apex.value == pytest.approx(v0**2 / (2 * g), rel=1e-13)


def test_impacts_are_where_the_normal_velocity_turns_to_separation():
    times = np.arange(0, 1, 0.01)
    velocity = np.where(times < 0.505, -1.0, 1.0)  # reverses between 0.50 and 0.51
    assert_allclose(measure.impact_times(times, velocity), [0.505], rtol=0, atol=1e-12)


def test_extrema_of_a_cosine_by_parabola():
    dt = 1e-3
    times = np.arange(0, 5, dt)
    maxima = measure.extrema(times, np.cos(OMEGA * times))
    expected = 2 * np.pi * np.arange(1, len(maxima) + 1) / OMEGA
    # The parabola through three samples errs by O(dt³) in time, O(dt⁴) in value.
    assert_allclose([m.time for m in maxima], expected, rtol=0, atol=1e-7)
    assert_allclose([m.value for m in maxima], 1.0, rtol=0, atol=1e-10)
    minima = measure.extrema(times, np.cos(OMEGA * times), maxima=False)
    assert_allclose([m.value for m in minima], -1.0, rtol=0, atol=1e-10)


def test_line_fit_of_a_line_is_exact():
    times = np.linspace(0, 2, 50)
    fit = measure.fit_line(times, 1.5 - 0.8 * times)
    assert fit.slope == pytest.approx(-0.8, rel=1e-12)
    assert fit.intercept == pytest.approx(1.5, rel=1e-12)
    assert fit.residual < 1e-12
    with pytest.raises(ValueError, match="at least 2 points"):
        measure.fit_line([0.0], [1.0])


def test_decay_rate_from_the_extrema_of_a_damped_cosine():
    beta = 0.3
    times = np.arange(0, 15, 1e-3)
    y = np.exp(-beta * times) * np.cos(OMEGA * times)
    peaks = measure.extrema(times, np.abs(y))
    rate = measure.decay_rate([p.time for p in peaks], [p.value for p in peaks])
    # |y|'s peaks sit slightly off the envelope's (atan(β/ω) earlier), by the same factor at
    # every peak: the fitted rate is β exactly, to the parabola's O(dt³) error.
    assert rate == pytest.approx(beta, rel=1e-6)
    assert measure.decay_rate([1.0], [0.5]) is None


def test_sinusoid_fit_recovers_amplitude_lag_and_offset():
    drive = 1.7
    times = np.arange(0, 10 * 2 * np.pi / drive, 1e-3)
    y = 0.02 + 0.66 * np.cos(drive * times - 1.1)
    fit = measure.fit_sinusoid(times, y, drive)
    assert fit.amplitude == pytest.approx(0.66, rel=1e-10)
    assert fit.lag == pytest.approx(1.1, rel=1e-10)
    assert fit.offset == pytest.approx(0.02, rel=1e-8)
    assert fit.residual < 1e-12


def test_rest_time_is_where_the_speed_last_falls_through_the_threshold():
    times = np.linspace(0, 2, 201)
    speed = np.maximum(1.0 - times, 0.0)  # stops at t = 1
    assert measure.rest_time(times, speed, 1e-12) == pytest.approx(1.0, abs=1e-9)
    assert measure.rest_time(times, np.ones_like(times), 1e-3) is None
    assert measure.rest_time(times, np.zeros_like(times), 1e-3) == 0.0


def test_comparisons_are_formed_by_kind():
    assert measure.relative(2.0, 2.5).rel_error == pytest.approx(0.2)
    wrapped = measure.angle(3.0, -3.0)
    assert wrapped.abs_error == pytest.approx(2 * math.pi - 6.0)
    assert wrapped.rel_error is None
    assert measure.flag(1.0, 1.0).abs_error == 0.0
    assert measure.flag(0.0, 1.0).abs_error == 1.0
    times = np.array([0.0, 1.0, 2.0])
    largest = measure.deviation(times, np.array([0.1, 0.3, 0.2]))
    assert (largest.measured, largest.reference, largest.rel_error) == (0.3, 0.0, None)
    assert "largest at t = 1 s" in largest.note and "median 0.2" in largest.note


def test_unwrapped_keeps_an_angle_continuous_through_its_turns():
    # atan2 of a uniform rotation jumps by 2π each turn; unwrapped step by step it is the
    # rotation itself, to rounding.
    angles = 0.3 + 0.9 * np.arange(40)
    continuous = [angles[0]]
    for angle in np.arctan2(np.sin(angles[1:]), np.cos(angles[1:])):
        continuous.append(measure.unwrapped(continuous[-1], angle))
    assert_allclose(continuous, angles, rtol=0, atol=1e-12)


def test_unwrapped_series_agrees_with_the_step_by_step_unwrap():
    # 200 readings of an angle turning 0.9 rad a step (about 29 turns), as atan2 gives them:
    # the vectorised unwrap counts the same turns as the recurrence, and its values agree
    # with the recurrence's and with the true angle to a few ulps of the largest (~180 rad,
    # ulp 2.8e-14; the recurrence's accumulated rounding is the larger part).
    angles = 0.3 + 0.9 * np.arange(200)
    wrapped = np.arctan2(np.sin(angles), np.cos(angles))
    step_by_step, previous = [], 0.1
    for angle in wrapped:
        previous = measure.unwrapped(previous, float(angle))
        step_by_step.append(previous)
    series = measure.unwrapped_series(0.1, wrapped)
    assert_allclose(series, step_by_step, rtol=0, atol=1e-12)
    assert_allclose(series, angles, rtol=0, atol=1e-12)
    # Continuing from an unwrapped angle several turns out, and backwards turns.
    backwards = measure.unwrapped_series(angles[-1], wrapped[::-1])
    assert_allclose(backwards, angles[::-1], rtol=0, atol=1e-12)
    assert measure.unwrapped_series(0.1, []).size == 0
