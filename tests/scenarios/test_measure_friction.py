"""The friction measurements of scenarios/measure.py on exact samples.

Each expected value is a closed form of the sampled function (no engine): a constant
deceleration to rest, a uniform creep, points on and off a line. The tolerances are the
measurement's own error, which for these polynomial samples is rounding.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mechval.scenarios import measure

DT = 1e-3


def _deceleration_to_rest(v0: float, deceleration: float, duration: float = 1.0):
    times = np.arange(0, duration + DT / 2, DT)
    return times, np.maximum(v0 - deceleration * times, 0.0)


@pytest.mark.parametrize(("v0", "deceleration"), [(2.0, 4.905), (0.7, 9.81), (3.0, 1.3)])
def test_stop_time_of_a_constant_deceleration_is_exact(v0, deceleration):
    # v0/a falls between samples (none of these is a multiple of 1 ms): rest_time alone
    # would be early by threshold/a; the fitted line's root is exact to rounding.
    times, speed = _deceleration_to_rest(v0, deceleration, duration=3.0)
    stopped = measure.stop_time(times, speed, threshold=0.01 * v0)
    assert stopped == pytest.approx(v0 / deceleration, rel=1e-12, abs=0)


def test_stop_time_ignores_chatter_below_the_threshold():
    # A first-order integrator that overshoots v = 0 chatters there below one step's speed
    # change a dt; the samples at rest are left out of the fit, so the stop is still exact.
    v0, a = 2.0, 4.905
    times, speed = _deceleration_to_rest(v0, a)
    resting = times > v0 / a
    speed[resting] = 0.5 * a * DT * (1 + np.cos(1e3 * times[resting])) / 2
    assert measure.stop_time(times, speed, threshold=2 * a * DT) == pytest.approx(
        v0 / a, rel=1e-12, abs=0
    )


def test_stop_time_when_it_never_rests_or_never_moved():
    times = np.arange(0, 1, DT)
    assert measure.stop_time(times, 1.0 + 0 * times, threshold=0.01) is None
    assert measure.stop_time(times, 0 * times, threshold=0.01) == 0.0


def test_mean_rate_of_a_uniform_creep_from_a_time_on():
    times = np.arange(0, 2 + DT / 2, DT)
    position = np.where(times < 1, 0.3 * times**2, 0.3 + 2.5e-3 * (times - 1))
    assert measure.mean_rate(times, position, since=1.0) == pytest.approx(2.5e-3, rel=1e-9)
    with pytest.raises(ValueError, match="two samples"):
        measure.mean_rate(times, position, since=5.0)


def test_line_offsets_along_and_across_a_heading():
    heading = math.pi / 6
    along = np.array([0.0, 0.5, 1.0, 2.0])
    across = np.array([0.0, 0.1, -0.2, 0.3])  # signed offsets to the left of the line
    origin = (0.4, -1.2)
    x = origin[0] + along * math.cos(heading) - across * math.sin(heading)
    y = origin[1] + along * math.sin(heading) + across * math.cos(heading)
    offsets = measure.line_offsets(x, y, origin, heading)
    assert_allclose(offsets.along, along, rtol=0, atol=1e-15)
    assert_allclose(offsets.across, np.abs(across), rtol=0, atol=1e-15)


# --- net_window_force: a contact force's mean net of the body's momentum change ---------


def _bouncing_box(duration: float = 2.0, mass: float = 1.3, g: float = 9.81):
    """Symplectic Euler of a box on a stiff damped penalty spring under gravity, released
    from 1 cm up: it lands, bounces and settles, so its vertical velocity at a window's ends
    is whatever the bounce leaves. Row k's force is the one of the step from t_k to
    t_{k+1}, as the engines record it; the discrete momentum balance holds exactly."""
    stiffness, damping = 2e4, 15.0
    n = round(duration / DT)
    times = DT * np.arange(n + 1)
    z, v = np.empty(n + 1), np.empty(n + 1)
    force = np.zeros(n + 1)
    z[0], v[0] = 0.01, 0.0
    for k in range(n):
        force[k] = max(0.0, -stiffness * z[k] - damping * v[k]) if z[k] < 0 else 0.0
        v[k + 1] = v[k] + DT * (force[k] / mass - g)
        z[k + 1] = z[k] + DT * v[k + 1]
    return times, force, v, mass * g


def test_net_window_force_of_a_steady_load_is_exact():
    times = np.arange(0, 2 + DT / 2, DT)
    load = 8.849560964
    window = measure.net_window_force(times, np.full_like(times, load), 0 * times, 1.0, 1.0)
    assert window.mean == pytest.approx(load, rel=1e-14, abs=0)
    assert window.raw_mean == pytest.approx(load, rel=1e-14, abs=0)
    assert window.momentum_term == 0.0
    assert times[window.start] == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("since", [0.0, 0.046, 0.0137, 0.5, 1.2])
def test_net_window_force_takes_out_a_bouncing_box_momentum(since):
    # The run's own balance: m (v_end − v_start) = Σ (F_k − m g) Δt exactly, so the net mean
    # is m g to rounding wherever the window starts, mid-bounce or not, while the plain mean
    # carries m Δv / T (its known error: the box's momentum at the window's ends).
    times, force, velocity, weight = _bouncing_box()
    window = measure.net_window_force(times, force, velocity, 1.3, since)
    assert window.mean == pytest.approx(weight, rel=1e-12, abs=0)
    assert window.raw_mean - weight == pytest.approx(window.momentum_term, rel=1e-9, abs=1e-12)
    if since == 0.046:  # the window opens as the box lands at 0.44 m/s: the plain mean is off
        assert abs(window.raw_mean - weight) > 1e-2 * weight


def test_net_window_force_reads_a_sensor_error_and_nothing_else():
    # A sensor reporting (1 + ε) of the force that moved the box: the net mean is off by ε
    # times the plain mean of the true force, the error the estimator exists to show.
    times, force, velocity, weight = _bouncing_box()
    error = 3e-7
    true = measure.net_window_force(times, force, velocity, 1.3, 0.4)
    scaled = measure.net_window_force(times, force * (1 + error), velocity, 1.3, 0.4)
    assert scaled.mean - weight == pytest.approx(error * true.raw_mean, rel=1e-5)


def test_net_window_force_needs_two_samples():
    times = np.arange(0, 1, DT)
    with pytest.raises(ValueError, match="two samples"):
        measure.net_window_force(times, 0 * times, 0 * times, 1.0, 5.0)


# --- linear_stop and tail_time: the stop without a threshold near rest, then the tail ---


def _regularised_stop(v0: float, deceleration: float, tau: float, duration: float = 1.0):
    """Euler on dv/dt = −min(a, v/τ): a constant deceleration down to the speed a τ, then an
    exponential approach to rest (a regularised friction's, as MuJoCo's). Its linear phase
    is exact, so the decelerating line's zero is v0/a exactly."""
    n = round(duration / DT)
    speed = np.empty(n + 1)
    speed[0] = v0
    for k in range(n):
        speed[k + 1] = speed[k] - DT * min(deceleration, speed[k] / tau)
    return DT * np.arange(n + 1), speed


@pytest.mark.parametrize("fraction", [0.25, 0.5, 0.75])
@pytest.mark.parametrize(("v0", "deceleration"), [(2.0, 4.905), (0.7, 9.81), (3.0, 1.3)])
def test_linear_stop_of_exact_samples_is_exact_whatever_the_window(v0, deceleration, fraction):
    times, speed = _deceleration_to_rest(v0, deceleration, duration=3.0)
    stop = measure.linear_stop(times, speed, fraction)
    assert stop.stop == pytest.approx(v0 / deceleration, rel=1e-13, abs=0)
    assert stop.deceleration == pytest.approx(deceleration, rel=1e-12)
    assert speed[stop.end] >= fraction * v0 > speed[stop.end + 1]


def test_linear_stop_ignores_a_regularised_tail():
    # The threshold rule of stop_time reads the tail: its answer moves with the threshold
    # (the finding this estimator replaces); the line fitted far above the tail does not.
    v0, a, tau = 2.0, 4.905, 0.0105
    times, speed = _regularised_stop(v0, a, tau)
    for fraction in (0.25, 0.5, 0.75):
        assert measure.linear_stop(times, speed, fraction).stop == pytest.approx(
            v0 / a, rel=1e-13, abs=0
        )
    by_threshold = [measure.stop_time(times, speed, f * v0) for f in (1e-3, 1e-2, 3e-2)]
    assert max(by_threshold) - min(by_threshold) > 1e-3


def test_linear_stop_when_the_speed_never_halves():
    times = np.arange(0, 1, DT)
    assert measure.linear_stop(times, 2.0 - 0.1 * times) is None


def test_tail_time_of_a_dead_stop_is_zero_wherever_it_falls_between_samples():
    for v0 in (2.0, 1.9993, 0.70011):
        times, speed = _deceleration_to_rest(v0, 4.905)
        stop = measure.linear_stop(times, speed)
        assert abs(measure.tail_time(times, speed, stop, 1e-3 * v0)) < 1e-14


def _line_rest_time(v0, a, level):
    """When the line v0 − a t, sampled and clipped at zero as a dead stop would be, stays
    below ``level``, interpolated linearly between the samples about it (closed form)."""
    last = math.ceil((v0 - level) / (a * DT)) - 1  # last k with v0 − k a dt > level
    before, after = v0 - last * a * DT, max(v0 - (last + 1) * a * DT, 0.0)
    return DT * last + DT * (before - level) / (before - after)


def _discrete_rest_time(v0, a, tau, level):
    """When the speed of :func:`_regularised_stop` stays below ``level``, from its closed
    form (not from the samples): v_k = v0 − k a dt down to the first v_k < a τ, then
    geometric with ratio 1 − dt/τ; interpolated linearly between the samples about it."""
    knee = math.floor((v0 - a * tau) / (a * DT)) + 1  # first k with v0 − k a dt < a τ
    start = v0 - knee * a * DT
    ratio = 1 - DT / tau
    below = knee + math.ceil(math.log(level / start) / math.log(ratio))
    before, after = start * ratio ** (below - 1 - knee), start * ratio ** (below - knee)
    return DT * (below - 1) + DT * (before - level) / (before - after)


@pytest.mark.parametrize("level", [2e-3, 5e-4])
def test_tail_time_of_a_regularised_approach_to_rest(level):
    # A run of known discrete error: the exact discrete rest time, less the sampled line's,
    # against the estimator; and the continuous formula of its docstring to within the
    # sampling (the geometric decay's e-folding −dt/ln(1 − dt/τ)).
    v0, a, tau = 2.0, 4.905, 0.0105
    times, speed = _regularised_stop(v0, a, tau)
    stop = measure.linear_stop(times, speed)
    lag = measure.tail_time(times, speed, stop, level)
    expected = _discrete_rest_time(v0, a, tau, level) - _line_rest_time(v0, a, level)
    assert lag == pytest.approx(expected, rel=1e-9)
    tau_d = -DT / math.log(1 - DT / tau)
    formula = tau_d * math.log(a * tau / level) - tau + level / a
    assert lag == pytest.approx(formula, abs=2 * DT)


def test_tail_time_of_a_chatter_above_the_level():
    # A first-order integrator's chatter about v = 0 at 3.7 mm/s never rests below 2 mm/s.
    times, speed = _deceleration_to_rest(2.0, 4.905)
    after = times > 2.0 / 4.905
    speed[after] = np.where(np.arange(after.sum()) % 2 == 0, 3.7e-3, 1.2e-3)
    stop = measure.linear_stop(times, speed)
    assert measure.tail_time(times, speed, stop, 2e-3) is None
