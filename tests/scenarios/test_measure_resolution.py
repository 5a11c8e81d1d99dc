"""The stated resolution of the general estimators of scenarios/measure.py, shown twice: on
exact samples (a sinusoid, a damped oscillation, the exact pendulum of analytic/pendulum.py)
and on runs of known discrete error (RK4, symplectic and explicit Euler on ẍ + 2βẋ + ω²x =
0, whose samples are exactly s_n = M^n s_0: analytic.oscillator.discrete_motion, and whose
own period 2πh/arg λ and energy follow from the one-step map M, computed, not fitted).

Each discrete case also checks that the method's own error is far above the resolution, so
that recovering the discrete value (not the continuous one) is what the test shows.
"""

import math

import numpy as np
import pytest

from mechval.analytic import oscillator, pendulum
from mechval.scenarios import measure

EPSILON = np.finfo(float).eps
SAMPLES_PER_PERIOD = (20, 50, 100, 300, 1000)


# --- crossings and periods on exact samples ------------------------------------------


class Signal:
    """An exact signal y(t), its rate, its period and the level its crossings are read at."""

    def __init__(self, name, value, rate, period, centre=0.0, rotation=False, top=False, q=0.0):
        self.name, self.value, self.rate, self.period = name, value, rate, period
        # q = |y⁗|/(ω³|ẏ|) at the crossings: 0 at an inflection (measure.crossing_resolution)
        self.centre, self.rotation, self.top, self.quartic = centre, rotation, top, q

    def crossings(self, times):
        y, dy = self.value(times), self.rate(times)
        if self.rotation:
            return measure.turn_times(times, y, dy, self.centre)
        return measure.crossing_times(times, y - self.centre, dy)

    def exact(self, guesses):
        """The true crossings next to ``guesses``, by Newton on the exact function itself
        (quadratic convergence: six steps from 1e-6 leave rounding)."""
        t = np.array(guesses, dtype=float)
        for _ in range(6):
            offset = self.value(t) - self.centre
            if self.rotation:
                offset = offset - 2 * np.pi * np.round(offset / (2 * np.pi))
            t = t - offset / self.rate(t)
        return t


def _sinusoid():
    w = 2.7
    return Signal(
        "sinusoid", lambda t: np.sin(w * t + 0.3), lambda t: w * np.cos(w * t + 0.3), 2 * np.pi / w
    )


def _damped():
    # ζ = 0.1, as the report's oscillator: the crossings are not at inflections.
    w, beta = 10.0, 1.0
    wd = math.sqrt(w * w - beta * beta)
    return Signal(
        "damped",
        lambda t: oscillator.free_response(t, w, beta, 1.0, 0.0).x,
        lambda t: oscillator.free_response(t, w, beta, 1.0, 0.0).v,
        2 * np.pi / wd,
        q=4 * beta / w,
    )


def _sinusoid_at(level):
    # Crossings of c times the amplitude: no inflection, q = c/√(1 − c²).
    w = 2.7
    return Signal(
        f"sinusoid-at-{level:g}",
        lambda t: np.sin(w * t + 0.3),
        lambda t: w * np.cos(w * t + 0.3),
        2 * np.pi / w,
        centre=level,
        q=level / math.sqrt(1 - level * level),
    )


def _pendulum(theta0, omega0=0.0):
    m = pendulum.motion(theta0, omega0, length=1.0, g=9.81)
    rotation = m.regime is pendulum.PendulumRegime.ROTATION
    name = f"pendulum-{theta0:g}-{omega0:g}"
    return Signal(name, m.theta, m.theta_dot, m.period, m.centre, rotation, top=theta0 > 2.0)


SIGNALS = {
    "sinusoid": _sinusoid,
    "damped": _damped,
    "sinusoid-at-0.5": lambda: _sinusoid_at(0.5),
    "sinusoid-at-0.9": lambda: _sinusoid_at(0.9),
    "swing-1rad": lambda: _pendulum(1.0),
    "swing-2rad": lambda: _pendulum(2.0),
    "swing-3rad": lambda: _pendulum(3.0),
    "rotation": lambda: _pendulum(0.5, 7.0),
}


def _sampled(signal, samples_per_period, periods=10.3):
    # The step is no divisor of the period, so the crossings fall anywhere in their steps.
    h = signal.period / samples_per_period * 1.0007
    return h * np.arange(int(periods * signal.period / h) + 1)


@pytest.mark.parametrize("samples", SAMPLES_PER_PERIOD)
@pytest.mark.parametrize("name", list(SIGNALS))
def test_crossings_and_period_of_exact_samples_within_their_resolution(name, samples):
    signal = SIGNALS[name]()
    times = _sampled(signal, samples)
    found = signal.crossings(times)
    error = np.max(np.abs(found - signal.exact(found))) / signal.period
    shape = {"swing_to_top": signal.top, "quartic": signal.quartic}
    assert error <= measure.crossing_resolution(samples, **shape)
    periods = len(found) - 1
    period_error = abs(measure.mean_period(found) / signal.period - 1)
    bound = measure.period_resolution(samples, periods, **shape)
    assert period_error <= bound


def test_crossing_resolution_is_what_is_measured_not_a_loose_guess():
    # At 100 samples a period the 2 rad swing's crossings reach half the stated figure, the
    # 3 rad swing's a third of its bound: the statement is the measurement's envelope.
    for name, share in (("swing-2rad", 0.3), ("swing-3rad", 0.1)):
        signal = SIGNALS[name]()
        found = signal.crossings(_sampled(signal, 100))
        error = np.max(np.abs(found - signal.exact(found))) / signal.period
        assert error > share * measure.crossing_resolution(100, swing_to_top=signal.top)


def test_oscillation_period_reads_the_exact_pendulum_about_its_centre():
    # oscillation_period (crossings of θ − centre) on a swing about 2π: the period to the
    # resolution at 300 samples a period.
    m = pendulum.motion(1.5 + 2 * np.pi, 0.0, length=0.8, g=9.81)
    times = _sampled(Signal("", m.theta, m.theta_dot, m.period), 300)
    period = measure.oscillation_period(times, m.theta(times), m.theta_dot(times), m.centre)
    periods = math.floor(times[-1] / m.period) - 1
    assert abs(period / m.period - 1) <= measure.period_resolution(300, periods)


# --- periods of runs of known discrete error -----------------------------------------

OMEGA = 10.0


def _discrete_run(method, h, beta, duration):
    one_step = oscillator.step_map(method, h, OMEGA, beta, mass=1.0)
    samples = round(duration / h) + 1
    states = oscillator.discrete_motion(one_step, samples, [1.0, 0.0])
    return one_step, h * np.arange(samples), states


@pytest.mark.parametrize("duration", [3.0, 12.0, 48.0], ids=["3s", "12s", "48s"])
@pytest.mark.parametrize("beta", [0.0, 1.0], ids=["undamped", "damped"])
@pytest.mark.parametrize("h", [1e-3, 5e-3, 2e-2], ids=["1ms", "5ms", "20ms"])
@pytest.mark.parametrize("method", ["rk4", "symplectic_euler", "explicit_euler"])
def test_period_of_a_discrete_run_is_its_map_period_to_the_resolution(method, h, beta, duration):
    one_step, times, states = _discrete_run(method, h, beta, duration)
    truth = 2 * np.pi / oscillator.discrete_free(one_step).frequency  # 2πh / arg λ
    crossings = measure.crossing_times(times, states[:, 0], states[:, 1])
    error = abs(measure.mean_period(crossings) / truth - 1)
    # RK4's rate is its position's derivative to fourth order: consistent samples. The
    # Eulers' rates are one-sided differences of x: the staggered term.
    staggered = None if method == "rk4" else (OMEGA * h, beta * h)
    bound = measure.period_resolution(
        truth / h, len(crossings) - 1, quartic=4 * beta / OMEGA, staggered=staggered
    )
    assert error <= bound
    # The method's own period error is well above what the estimator may leave (20 times,
    # at the least: symplectic Euler at ωh = 0.2 over 4 periods).
    continuous = 2 * np.pi / math.sqrt(OMEGA**2 - beta**2)
    assert abs(truth / continuous - 1) > 10 * bound


def test_staggered_share_is_the_envelope_of_what_is_measured():
    # The largest measured error of the Eulers' runs reaches half the bound (0.7 of it:
    # explicit Euler at ωh = 0.2 over 4 periods): it is their envelope, not a loose guess.
    ratios = []
    for method in ("symplectic_euler", "explicit_euler"):
        for beta in (0.0, 1.0):
            one_step, times, states = _discrete_run(method, 2e-2, beta, 3.0)
            truth = 2 * np.pi / oscillator.discrete_free(one_step).frequency
            crossings = measure.crossing_times(times, states[:, 0], states[:, 1])
            error = abs(measure.mean_period(crossings) / truth - 1)
            bound = measure.period_resolution(
                truth / 2e-2,
                len(crossings) - 1,
                quartic=4 * beta / OMEGA,
                staggered=(OMEGA * 2e-2, beta * 2e-2),
            )
            ratios.append(error / bound)
    assert max(ratios) > 0.5


def test_turns_of_a_discrete_runs_phase_give_its_map_period():
    # The angle of a symplectic Euler run's state in its map's eigenbasis turns by exactly
    # arg λ a step (|λ| = 1): read with atan2, unwrapped and timed by its turns, it gives the
    # discrete period 2πh/arg λ (not 2π/ω, 4e-6 away at ωh = 0.01) to rounding.
    h = 1e-3
    one_step, times, states = _discrete_run("symplectic_euler", h, 0.0, 12.0)
    mu, vectors = np.linalg.eig(one_step.increment)
    up = int(np.argmax(mu.imag))
    left = np.linalg.inv(vectors)[up]  # the coordinate along the eigenvector of λ = 1 + μ
    coordinate = states @ left
    angle = measure.unwrapped_series(0.0, np.arctan2(coordinate.imag, coordinate.real))
    step_angle = float(np.angle(1 + mu[up]))
    turns = measure.turn_times(times, angle, np.full_like(times, step_angle / h), angle[0])
    truth = 2 * np.pi * h / step_angle
    error = abs(measure.mean_period(turns) / truth - 1)
    assert error <= measure.period_resolution(truth / h, len(turns) - 1)
    assert abs(truth * OMEGA / (2 * np.pi) - 1) > 1e6 * error


# --- the unwrapped angle series ------------------------------------------------------


def test_unwrapped_series_of_the_exact_rotation_is_its_angle_to_rounding():
    # 60 turns of the exact rotating pendulum (θ up to ~380 rad), as atan2 reads it: every
    # turn counted, each value within measure.UNWRAP_RESOLUTION of the largest |θ|.
    m = pendulum.motion(0.5, 7.0, length=1.0, g=9.81)
    times = _sampled(Signal("", m.theta, m.theta_dot, m.period), 100, periods=60)
    theta = m.theta(times)
    read = np.arctan2(np.sin(theta), np.cos(theta))
    series = measure.unwrapped_series(theta[0], read)
    largest = np.max(np.abs(theta))
    error = np.max(np.abs(series - theta))
    assert error <= measure.UNWRAP_RESOLUTION * largest
    # The backwards sense, from a previous angle several turns away.
    back = measure.unwrapped_series(-theta[-1] + 0.01, -read[::-1])
    assert np.max(np.abs(back + theta[::-1])) <= measure.UNWRAP_RESOLUTION * largest


# --- largest drift and largest deviation ---------------------------------------------


def _energies(states):
    return 0.5 * (states[:, 1] ** 2 + OMEGA**2 * states[:, 0] ** 2)


@pytest.mark.parametrize("h", [1e-3, 1e-2], ids=["1ms", "10ms"])
def test_largest_drift_of_explicit_euler_is_its_exact_growth(h):
    # Explicit Euler scales ½(v² + ω²x²) by exactly 1 + (ωh)² a step: the drift over n steps
    # is (1 + (ωh)²)ⁿ − 1, reached at the last sample.
    _, times, states = _discrete_run("explicit_euler", h, 0.0, 2.0)
    energies = _energies(states)
    e0 = 0.5 * OMEGA**2
    exact = math.expm1((len(times) - 1) * math.log1p((OMEGA * h) ** 2))
    drift = measure.largest_drift(energies, e0, e0)
    assert abs(drift - exact) <= measure.SAMPLED_MAX_RESOLUTION * (1 + exact)
    largest = measure.deviation(times, np.abs(energies - e0) / e0)
    assert largest.measured == drift


@pytest.mark.parametrize("h", [1e-3, 1e-2], ids=["1ms", "10ms"])
def test_largest_drift_of_rk4_is_its_exact_decay(h):
    # RK4 on the undamped oscillator multiplies (ωx, v) by R(iωh), a scaled rotation: the
    # energy falls by |R|² = 1 − y⁶/72 + y⁸/576 a step (y = ωh), to 1 − |R|²ⁿ at the end.
    _, times, states = _discrete_run("rk4", h, 0.0, 2.0)
    y = OMEGA * h
    per_step = -(y**6) / 72 + y**8 / 576  # |R|² − 1
    exact = -math.expm1((len(times) - 1) * math.log1p(per_step))
    e0 = 0.5 * OMEGA**2
    drift = measure.largest_drift(_energies(states), e0, e0)
    # The samples' own rounding: M^n from the computed eigenvalue, whose ~ε error is raised
    # to the n-th power (2nε relative in |λ|²ⁿ); the estimator adds its own on top.
    samples = 2 * (len(times) - 1) * EPSILON
    assert abs(drift - exact) <= measure.SAMPLED_MAX_RESOLUTION * (1 + exact) + samples
    assert exact > 10 * samples  # RK4's own drift, resolved


@pytest.mark.parametrize("h", [1e-3, 1e-2], ids=["1ms", "10ms"])
def test_largest_drift_of_symplectic_euler_is_its_orbits_extreme_to_the_sampling(h):
    # Symplectic Euler's orbit is an ellipse s(φ) = Re(u e^{iφ}), sampled at φ = n arg λ:
    # E(φ) = ¼ u^H Q u + ¼ Re(u^T Q u e^{2iφ}), whose extremes are closed forms. The samples'
    # largest drift is the orbit's to the sampling resolution A (1 − cos arg λ) (A the
    # amplitude ¼|u^T Q u|: the peak is at most arg λ of phase from a sample), never above.
    one_step, times, states = _discrete_run("symplectic_euler", h, 0.0, 12.0)
    mu, vectors = np.linalg.eig(one_step.increment)
    up = int(np.argmax(mu.imag))
    u = 2 * np.linalg.solve(vectors, states[0].astype(complex))[up] * vectors[:, up]
    q = np.diag([OMEGA**2, 1.0])
    mean, amplitude = 0.25 * np.real(u.conj() @ q @ u), 0.25 * abs(u @ q @ u)
    e0 = 0.5 * OMEGA**2
    exact = max(mean + amplitude - e0, e0 - (mean - amplitude)) / e0
    drift = measure.largest_drift(_energies(states), e0, e0)
    sampling = amplitude * (1 - math.cos(float(np.angle(1 + mu[up])))) / e0
    rounding = measure.SAMPLED_MAX_RESOLUTION
    assert exact - sampling - rounding <= drift <= exact + rounding
    assert exact > 100 * sampling  # the drift (~ωh/2) resolved far above the sampling


# --- apexes of flights of known discrete error ---------------------------------------

G = 9.81


def _euler_flight(method, v0, h, steps=400):
    """A flight from z = 0 at v0 by semi-implicit (v first, then z += h v_new) or explicit
    Euler, in closed form: z_n = n h v0 − g h² n(n ± 1)/2, v_n = v0 − n g h; its samples lie
    exactly on the parabola n h (v0 ∓ gh/2) − g (nh)²/2, whose vertex is returned with them."""
    n = np.arange(steps)
    sign = 1 if method == "semi_implicit" else -1
    z = n * h * v0 - G * h * h * n * (n + sign) / 2
    v = v0 - n * G * h
    slope0 = v0 - sign * G * h / 2  # the samples' parabola's slope at t = 0
    return h * n, z, v, (slope0 / G, slope0**2 / (2 * G))


@pytest.mark.parametrize("v0", [2.0, 3.1, 4.437])
@pytest.mark.parametrize("h", [1e-3, 4e-3], ids=["1ms", "4ms"])
@pytest.mark.parametrize("method", ["semi_implicit", "explicit"])
def test_apex_of_an_euler_flight_is_off_its_parabola_by_half_a_step(method, h, v0):
    times, z, v, (vertex_time, vertex_height) = _euler_flight(method, v0, h, round(1.2 / h))
    (apex,) = measure.apexes(times, z, v)
    sign = 1 if method == "semi_implicit" else -1
    k = int(np.flatnonzero((v[:-1] > 0) & (v[1:] <= 0))[0])
    # Exactly h/2 late (semi-implicit) or early (explicit), and the height off by the
    # closed form ±v_k h/2 − g h²/8 (the samples' parabola's slope is v_k ∓ gh/2), to
    # rounding.
    assert apex.time - vertex_time == pytest.approx(sign * h / 2, rel=1e-9)
    offset = sign * v[k] * h / 2 - G * h * h / 8
    assert apex.value - vertex_height == pytest.approx(offset, rel=1e-6, abs=1e-15)
    assert abs(apex.value - vertex_height) <= measure.APEX_STAGGER_HEIGHT * G * h * h
    # The heights alone (the parabola through three samples) give the vertex to rounding.
    (top,) = measure.extrema(times, z)
    assert top.time == pytest.approx(vertex_time, rel=1e-12)
    assert top.value == pytest.approx(vertex_height, rel=1e-12)


@pytest.mark.parametrize("h", [1e-3, 2.5e-3, 4e-3], ids=["1ms", "2.5ms", "4ms"])
def test_landing_of_a_semi_implicit_euler_fall_is_its_parabolas_root_to_the_stated_bound(h):
    # A fall from 1 m at rest by semi-implicit Euler (closed form, as _euler_flight), its
    # velocity reversed in the step after the first sample below the floor, as a rigid
    # engine's impulse: the landing against the samples' parabola's root, z0 − (gh/2) t −
    # ½ g t² = 0, within g h²/(2|v|) (v the landing speed), late, never early.
    times, z, v, _ = _euler_flight("semi_implicit", 0.0, h, round(0.6 / h))
    z = z + 1.0
    hit = int(np.argmax(z < 0))
    v[hit + 1 :] = -v[hit]
    z[hit + 1 :] = z[hit] + v[hit + 1] * (times[hit + 1 :] - times[hit])
    (landing,) = measure.landing_times(times, z, v, G)
    root = (-G * h / 2 + math.sqrt((G * h / 2) ** 2 + 2 * G)) / G
    speed = math.sqrt(2 * G)
    assert 0.0 <= landing - root <= G * h * h / (2 * speed)
    # The samples' parabola leads the exact flight by about h/2: the bounce's prediction
    # adds that; the estimator's own share is a small part of it.
    assert math.sqrt(2 / G) - root == pytest.approx(h / 2, rel=0.01)
    assert G * h * h / (2 * speed) < 0.01 * h


# --- turning points: hermite_extrema and the three-sample parabola -------------------


@pytest.mark.parametrize("samples", SAMPLES_PER_PERIOD)
def test_extrema_of_an_exact_sinusoid_within_their_resolution(samples):
    signal = _sinusoid()
    times = _sampled(signal, samples)
    y, dy = signal.value(times), signal.rate(times)
    omega_h = 2 * np.pi * (times[1] - times[0]) / signal.period
    for maxima, top in ((True, 1.0), (False, -1.0)):
        found = measure.hermite_extrema(times, y, dy, maxima=maxima)
        error = max(abs(e.value - top) for e in found)
        assert error <= measure.HERMITE_EXTREMUM_RESOLUTION * omega_h**4 + 4 * EPSILON
        parabola = measure.extrema(times, y, maxima=maxima)
        error = max(abs(e.value - top) for e in parabola)
        assert error <= measure.PARABOLA_EXTREMUM_RESOLUTION * omega_h**4 + 4 * EPSILON


def _exact_discrete_extremum(one_step, states, near):
    """The extremum of the map's continuation x(t) = |c| e^{σt} cos(νt + arg c) nearest
    ``near`` (λ = e^{(σ + iν)h} the oscillating eigenvalue, c its x-component from s_0):
    at νt + arg c = 2πk + atan(σ/ν), value |c| e^{σt} cos atan(σ/ν). Returns it and |c|."""
    mu, vectors = np.linalg.eig(one_step.increment)
    up = int(np.argmax(mu.imag))
    c = 2 * np.linalg.solve(vectors, states[0].astype(complex))[up] * vectors[0, up]
    h = one_step.step
    sigma, nu = math.log(abs(1 + mu[up])) / h, float(np.angle(1 + mu[up])) / h
    turn = math.atan2(sigma, nu)
    k = round((nu * near + np.angle(c) - turn) / (2 * np.pi))
    t = (2 * np.pi * k + turn - np.angle(c)) / nu
    return abs(c) * math.exp(sigma * t) * math.cos(turn), abs(c)


@pytest.mark.parametrize("h", [1e-3, 5e-3, 2e-2], ids=["1ms", "5ms", "20ms"])
@pytest.mark.parametrize("method", ["rk4", "symplectic_euler"])
def test_extrema_of_a_discrete_run_against_its_maps_extrema(method, h):
    one_step, times, states = _discrete_run(method, h, 0.0, 12.0)
    x, v = states[:, 0], states[:, 1]
    omega_h = OMEGA * h
    hermite = measure.hermite_extrema(times, x, v)
    errors, amplitude = [], 1.0
    for e in hermite:
        exact, amplitude = _exact_discrete_extremum(one_step, states, e.time)
        errors.append(abs(e.value - exact) / amplitude)
    if method == "rk4":  # consistent: the cubic's own h⁴ term
        assert max(errors) <= measure.HERMITE_EXTREMUM_RESOLUTION * omega_h**4 + 8 * EPSILON
    else:  # symplectic Euler's staggered rate: as large as its own amplitude error
        assert max(errors) <= measure.STAGGERED_EXTREMUM_SHARE * omega_h**2
        assert max(errors) > 0.5 * abs(amplitude - 1)
    parabola = measure.extrema(times, x)
    errors = [
        abs(e.value - _exact_discrete_extremum(one_step, states, e.time)[0]) / amplitude
        for e in parabola
    ]
    assert max(errors) <= measure.PARABOLA_EXTREMUM_RESOLUTION * omega_h**4 + 8 * EPSILON
