"""The oscillator's measurements: whole-period windows, the energy balance by Simpson's rule,
the peak of sampled values, and the whole-run fits of the linear response, each on exact
samples and the fits also on runs of known discrete error."""

import math

import numpy as np
import pytest

from mechval.analytic import oscillator
from mechval.runner import OK, execute, make_spec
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


# --- the whole-run fits of the linear response, and their resolution ------------------
#
# Their resolution (measure.LINEAR_FIT_RESOLUTION) is shown twice: on exact samples of the
# continuous motion (analytic/oscillator.py), and on runs of known discrete error, RK4's
# and symplectic Euler's on the linear ODE, whose own frequency, decay rate, amplitude and
# lag follow in closed form from their one-step maps (analytic.oscillator.step_map: the
# eigenvalues of M, and (e^{iΩh} I − M)⁻¹ g), computed there and not fitted.

RESOLUTION = measure.LINEAR_FIT_RESOLUTION
OMEGA, BETA, MASS, FORCE = 10.0, 1.0, 1.0, 10.0  # the report's oscillator: ζ = 0.1
OMEGA_D = math.sqrt(OMEGA**2 - BETA**2)
RESONANCE = math.sqrt(OMEGA**2 - 2 * BETA**2)


def _times(dt: float, duration: float = 12.0) -> np.ndarray:
    return dt * np.arange(round(duration / dt) + 1)


@pytest.mark.parametrize("dt", [2e-3, 8e-3], ids=["2ms", "8ms"])
def test_damped_fit_of_exact_samples_is_exact_to_its_resolution(dt):
    times = _times(dt)
    x = oscillator.free_response(times, OMEGA, BETA, 1.0, 0.0).x
    # Started off the exact values (1e-3 and 5e-2 relative), as a first-order engine's are.
    fit = measure.fit_damped_oscillation(times, x, 1.05 * BETA, 1.001 * OMEGA_D)
    assert fit.frequency == pytest.approx(OMEGA_D, rel=RESOLUTION["frequency"])
    assert fit.decay_rate == pytest.approx(BETA, rel=RESOLUTION["decay_rate"])
    assert fit.residual < 1e-14


@pytest.mark.parametrize("drive", [6.0, RESONANCE, 14.0], ids=["below", "resonance", "above"])
@pytest.mark.parametrize(("x0", "v0"), [(0.0, 0.0), (1.0, -3.0)], ids=["rest", "moving"])
def test_forced_fit_of_exact_samples_is_exact_to_its_resolution(drive, x0, v0):
    # The whole run from t = 0, transient and all: no window, no threshold.
    times = _times(2e-3)
    motion = oscillator.forced_response(
        times, OMEGA, BETA, x0, v0, drive_frequency=drive, force_amplitude=FORCE, mass=MASS
    )
    steady = oscillator.steady_response(OMEGA, BETA, drive, force_amplitude=FORCE, mass=MASS)
    fit = measure.fit_linear_response(times, motion.x, [complex(-BETA, OMEGA_D)], drive)
    assert fit.amplitude == pytest.approx(steady.amplitude, rel=RESOLUTION["amplitude"])
    assert fit.lag == pytest.approx(steady.phase_lag, abs=RESOLUTION["lag"])
    (pole,) = fit.poles
    assert pole == pytest.approx(complex(-BETA, OMEGA_D), rel=1e-11)


@pytest.mark.parametrize("beta", [OMEGA, 2.5 * OMEGA], ids=["critical", "overdamped"])
def test_forced_fit_takes_real_transient_modes(beta):
    # Critical damping: e^(−βt) and t e^(−βt) (the pole given twice); overdamped: two real
    # rates −β ± κ. Both fitted, from the exact values.
    times = _times(2e-3, 4.0)
    motion = oscillator.forced_response(
        times, OMEGA, beta, 1.0, 0.0, drive_frequency=7.0, force_amplitude=FORCE, mass=MASS
    )
    if beta == OMEGA:
        poles = [complex(-beta), complex(-beta)]
    else:
        kappa = math.sqrt(beta**2 - OMEGA**2)
        poles = [complex(-beta + kappa), complex(-beta - kappa)]
    steady = oscillator.steady_response(OMEGA, beta, 7.0, force_amplitude=FORCE, mass=MASS)
    fit = measure.fit_linear_response(times, motion.x, poles, 7.0)
    assert fit.amplitude == pytest.approx(steady.amplitude, rel=RESOLUTION["amplitude"])
    assert fit.lag == pytest.approx(steady.phase_lag, abs=RESOLUTION["lag"])
    assert len(fit.poles) == len(set(poles))


def test_fit_refuses_a_conjugate_pole_given_twice():
    with pytest.raises(ValueError, match="Im p > 0"):
        measure.fit_linear_response(_times(0.1, 2.0), np.zeros(21), [complex(-1.0, -2.0)])


def _textbook_run(method: str, params: dict, dt: float = 2e-3, duration: float = 12.0):
    spec = make_spec(
        "oscillator",
        "textbook",
        dt=dt,
        duration=duration,
        params=params,
        options={"method": method},
    )
    record = execute(spec, keep_trajectory=True)
    assert record.status == OK, record.message
    return record.trajectory


FREE = {"mass": MASS, "stiffness": MASS * OMEGA**2, "damping": 2 * MASS * BETA, "x0": 1.0}
DRIVEN = {**FREE, "x0": 0.0, "force": FORCE, "drive": RESONANCE}


@pytest.mark.parametrize("method", ["rk4", "symplectic_euler"])
@pytest.mark.parametrize("dt", [2e-3, 8e-3], ids=["2ms", "8ms"])
def test_damped_fit_recovers_a_discrete_run_to_its_resolution(method, dt):
    """The textbook method's run against its map's eigenvalue pair, computed."""
    trajectory = _textbook_run(method, FREE, dt)
    truth = oscillator.discrete_free(oscillator.step_map(method, dt, OMEGA, BETA, mass=MASS))
    fit = measure.fit_damped_oscillation(trajectory.times, trajectory["x"], BETA, OMEGA_D)
    assert fit.frequency == pytest.approx(truth.frequency, rel=RESOLUTION["frequency"])
    assert fit.decay_rate == pytest.approx(truth.decay_rate, rel=RESOLUTION["decay_rate"])
    # The discrete error the fit recovers is far above its resolution (RK4's least, 1e-9).
    assert abs(truth.decay_rate / BETA - 1) > 1e3 * RESOLUTION["decay_rate"]


def test_extrema_decay_rate_stops_at_its_floor_where_the_fit_does_not():
    # Why the fit replaced the parabolic extrema: on RK4's run at 2 ms their vertices' O(dt³)
    # bias is a noticeable share of RK4's own decay-rate error; the fit has none.
    trajectory = _textbook_run("rk4", FREE)
    truth = oscillator.discrete_free(oscillator.step_map("rk4", 2e-3, OMEGA, BETA, mass=MASS))
    times, x = trajectory.times, trajectory["x"]
    found = sorted(measure.extrema(times, x, maxima=True) + measure.extrema(times, x, maxima=False))
    extrema_rate = measure.decay_rate([e.time for e in found], [e.value for e in found])
    own_error = abs(truth.decay_rate - BETA)
    assert abs(extrema_rate - truth.decay_rate) > 0.1 * own_error
    fit = measure.fit_damped_oscillation(times, x, BETA, OMEGA_D)
    assert abs(fit.decay_rate - truth.decay_rate) < 1e-4 * own_error


@pytest.mark.parametrize("method", ["rk4", "symplectic_euler"])
def test_forced_fit_recovers_a_discrete_run_to_its_resolution(method):
    """The textbook method's run from rest at resonance against its map's steady response
    S = F0 (e^{iΩh} I − M)⁻¹ g, computed."""
    trajectory = _textbook_run(method, DRIVEN)
    one_step = oscillator.step_map(method, 2e-3, OMEGA, BETA, mass=MASS, drive_frequency=RESONANCE)
    truth = oscillator.discrete_steady(one_step, force_amplitude=FORCE, drive_frequency=RESONANCE)
    fit = measure.fit_linear_response(
        trajectory.times, trajectory["x"], [complex(-BETA, OMEGA_D)], RESONANCE
    )
    assert fit.amplitude == pytest.approx(truth.amplitude, rel=RESOLUTION["amplitude"])
    # The textbook carries time as a coordinate, t += h each step: its rounding over 6000
    # steps moves the drive's phase by ~3e-12 rad against t_k = k h, which the map assumes.
    assert fit.lag == pytest.approx(truth.phase_lag, abs=10 * RESOLUTION["lag"])
    (pole,) = fit.poles
    free = oscillator.discrete_free(one_step)
    assert -pole.real == pytest.approx(free.decay_rate, rel=1e-9)
    assert pole.imag == pytest.approx(free.frequency, rel=1e-11)
    assert fit.residual < 1e-11
    # RK4's amplitude error is 4e-9 relative, symplectic Euler's 1e-3: both resolved.
    steady = oscillator.steady_response(OMEGA, BETA, RESONANCE, force_amplitude=FORCE, mass=MASS)
    assert abs(truth.amplitude / steady.amplitude - 1) > 1e3 * RESOLUTION["amplitude"]


def test_forced_fit_recovers_mujoco_rk4s_held_drive_to_its_resolution():
    # MuJoCo's RK4 holds the control over the step and keeps t_k = k h exactly: the lag to
    # the fit's resolution against its map (rk4_held_drive).
    spec = make_spec(
        "oscillator", "mujoco", dt=2e-3, duration=12.0, params=DRIVEN, options={"integrator": "RK4"}
    )
    record = execute(spec, keep_trajectory=True)
    trajectory = record.trajectory
    one_step = oscillator.step_map(
        "rk4_held_drive", 2e-3, OMEGA, BETA, mass=MASS, drive_frequency=RESONANCE
    )
    truth = oscillator.discrete_steady(one_step, force_amplitude=FORCE, drive_frequency=RESONANCE)
    fit = measure.fit_linear_response(
        trajectory.times, trajectory["x"], [complex(-BETA, OMEGA_D)], RESONANCE
    )
    assert fit.amplitude == pytest.approx(truth.amplitude, rel=RESOLUTION["amplitude"])
    assert fit.lag == pytest.approx(truth.phase_lag, abs=RESOLUTION["lag"])
