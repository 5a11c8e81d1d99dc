"""The exact pendulum of analytic/pendulum.py against mpmath, DOP853 and its own identities."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from mechval.analytic import pendulum as P

G = 9.81
L = 1.0

# Frozen with mpmath at mp.dps = 40, g = mpf('9.81'), l = 1:
#   oscillation from rest: 4*sqrt(l/g)*ellipk(sin(theta0/2)**2)
#   rotation from theta = 0: e = l*w**2/(2g) - 1, k2 = 2/(e+1), 2*sqrt(k2)*ellipk(k2)/sqrt(g/l)
# theta0 enters as mpf(theta0) of the double the code evaluates at, not the decimal.
PERIOD_CASES = [
    # docs/physics.md's own check values, a moderate and a large amplitude.
    pytest.param(1.0, 0.0, 2.139137600558688844797731026662088, id="theta0=1.0"),
    pytest.param(3.0, 0.0, 5.158066754267865913204453616986581, id="theta0=3.0"),
    # Small-amplitude limit: T -> 2 pi sqrt(l/g) (1 + theta0^2/16).
    pytest.param(1e-4, 0.0, 2.006066681964439117468146149771383, id="small-amplitude"),
    # k -> 1: within 2.6e-6 rad of the top, K(k) grows like ln(4/k').
    pytest.param(3.14159, 0.0, 19.05312993714989503678681536906009, id="near-top-2.6e-6"),
    # Closer still: 1 - k^2 = cos^2(theta0/2) ~ 2.5e-13, where forming k^2 first loses digits.
    pytest.param(math.pi - 1e-6, 0.0, 20.29947056416000961317781990841302, id="near-top-1e-6"),
    # Rotation: docs/physics.md's check value, one full turn from theta = 0 at 10 rad/s.
    pytest.param(0.0, 10.0, 0.708914091785200412065337709281871, id="rotation-10"),
    # 1e-12 either side of the separatrix from theta0 = 0, omega0 = 2 sqrt(g/l)(1 + delta):
    # both terms of 1 - e are ~2 and their float difference kept 1.5e-6 of the period
    # (an outside audit's finding). Frozen at mp.dps = 40 from the doubles themselves,
    # g = mpf(9.81) and omega0 = mpf(w0), since 1 - e ~ 4e-12 is 2e-5 sensitive to g's
    # last bit: e = W^2/(2g) - 1; rotation k^2 = 2/(e+1), T = 2 k K(k^2)/sqrt(g);
    # oscillation k^2 = (1+e)/2, T = 4 K(k^2)/sqrt(g).
    pytest.param(
        0.0, 6.264183905352595, 9.485806560802892183853218180399201, id="separatrix+1e-12"
    ),
    pytest.param(
        0.0, 6.264183905340066, 18.97164141752843050415026114030412, id="separatrix-1e-12"
    ),
]


@pytest.mark.parametrize(("theta0", "omega0", "expected"), PERIOD_CASES)
def test_period_against_mpmath(theta0, omega0, expected):
    got = P.period(theta0, omega0, length=L, g=G)
    # Forming 1 - k^2 as cos^2(theta0/2) and calling ellipkm1 keeps full precision up
    # to the top (forming k^2 first would lose ~1e-10 at pi - 1e-6): a few ulps.
    assert_allclose(got, expected, rtol=1e-14, atol=0)


# Frozen with mpmath at mp.dps = 40 (g = mpf('9.81'), l = 1), t = mpf(t) of the double:
#   oscillation from rest at theta0 = 2: u = w t + ellipk(k^2), theta = 2 asin(k sn(u)),
#   theta_dot = 2 k w cn(u), k = sin(1), w = sqrt(g);
#   rotation from 0 at 10 rad/s: theta = 2 am(w t/k), am found as findroot of ellipf(phi, k^2) = u;
#   separatrix from 0: theta = 2 asin(tanh(w t)).
TRAJECTORY_CASES = [
    # Large oscillation, mid-period and after several periods (phase accumulates).
    pytest.param(2.0, 0.0, 1.3, -1.99516014149785269598372690044207, id="osc-t1.3"),
    pytest.param(2.0, 0.0, 7.77, 1.765258882288234509419233528591607, id="osc-t7.77"),
    # Rotation: theta unwrapped past three turns.
    pytest.param(0.0, 10.0, 2.5, 22.1377820405867193468263249911838, id="rotation-t2.5"),
    # Within 1e-6 rad of the top, where scipy's ellipj (m > 1 - 1e-9 expansion) put θ
    # 2π off at t = 10: mpmath with k = sin(mpf(theta0)/2) of the double theta0.
    pytest.param(
        math.pi - 1e-6, 0.0, 10.0, -3.141591541585957133682821855627282, id="top-1e-6-t10"
    ),
    pytest.param(math.pi - 1e-6, 0.0, 3.0, 3.1355709352915561801492404513225, id="top-1e-6-t3"),
    # 2e-8 from the top: once taken for the separatrix (crash); an oscillation of T = 25 s.
    pytest.param(math.pi - 2e-8, 0.0, 10.0, -3.141552694324803010883639692474339, id="top-2e-8"),
    # Separatrix: close to the top, where tanh saturates.
    pytest.param(0.0, 2 * math.sqrt(G), 0.8, 2.815832357908074673834664023010714, id="separatrix"),
]


@pytest.mark.parametrize(("theta0", "omega0", "t", "expected"), TRAJECTORY_CASES)
def test_theta_against_mpmath(theta0, omega0, t, expected):
    got = P.motion(theta0, omega0, length=L, g=G).theta(t)
    # Near the top the first Landen step of the AGM amplifies rounding by ~1/k' in the
    # fast part of the swing: ~1e-12 rad there, a few ulps elsewhere.
    assert_allclose(got, expected, rtol=0, atol=2e-12)


def test_near_the_top_from_rest_is_an_oscillation_that_starts_at_rest():
    # 1 - e = 2 cos²(θ0/2) is positive however small: never the separatrix from rest.
    for distance in (1e-6, 1e-7, 5e-8, 2e-8, 1.5e-8):
        motion = P.motion(math.pi - distance, length=L, g=G)
        assert motion.regime is P.PendulumRegime.OSCILLATION
        assert motion.theta_dot(0.0) == pytest.approx(0.0, abs=1e-12)
        assert motion.theta(motion.period / 2) == pytest.approx(-(math.pi - distance), abs=1e-12)


def test_theta_dot_against_mpmath():
    # Same point as "osc-t1.3" above: 2 k w cn(u) at mp.dps = 40.
    got = P.motion(2.0, 0.0, length=L, g=G).theta_dot(1.3)
    assert_allclose(got, -0.2940074429615812443573652662144548, rtol=1e-11, atol=1e-12)


def _dop853(theta0, omega0, t_end, times, length=L, g=G):
    solution = solve_ivp(
        lambda t, y: [y[1], -(g / length) * np.sin(y[0])],
        (0, t_end),
        [theta0, omega0],
        method="DOP853",
        # Tighter than the 1e-12 asked of the check: near the separatrix (case
        # "large-oscillation") DOP853 at 1e-12 itself drifts by 6e-10 over 10 s.
        rtol=1e-13,
        atol=1e-13,
        t_eval=times,
    )
    return solution.y


@pytest.mark.parametrize(
    ("theta0", "omega0", "t_end"),
    [
        pytest.param(0.3, 0.0, 10.0, id="small-oscillation"),
        pytest.param(0.5, -2.0, 10.0, id="oscillation-moving-start"),
        pytest.param(2.9, 0.7, 10.0, id="large-oscillation"),
        pytest.param(7.0, 1.0, 10.0, id="oscillation-about-2pi"),
        pytest.param(0.0, 10.0, 10.0, id="rotation"),
        pytest.param(1.0, -9.0, 10.0, id="rotation-backwards"),
        # The separatrix is unstable: DOP853's 1e-12 grows like exp(w t), so compare briefly.
        pytest.param(0.0, 2 * math.sqrt(G), 2.0, id="separatrix"),
    ],
)
def test_motion_against_dop853(theta0, omega0, t_end):
    times = np.linspace(0, t_end, 101)
    exact = P.motion(theta0, omega0, length=L, g=G)
    theta, theta_dot = _dop853(theta0, omega0, t_end, times)
    # DOP853 at rtol 1e-13 over ~5 periods accumulates ~1e-11 (rotation: on ~100 rad).
    assert_allclose(exact.theta(times), theta, rtol=1e-10, atol=1e-9)
    assert_allclose(exact.theta_dot(times), theta_dot, rtol=1e-10, atol=1e-9)


def test_compound_pendulum_is_the_simple_one_of_equivalent_length():
    # A bob with I_cm = rho m l^2 swings as length l(1 + rho); check against that ODE.
    rho = 0.05
    times = np.linspace(0, 8, 81)
    exact = P.motion(1.2, 0.0, length=L, g=G, inertia_ratio=rho)
    theta, _ = _dop853(1.2, 0.0, 8, times, length=L * (1 + rho))
    assert_allclose(exact.theta(times), theta, rtol=1e-10, atol=1e-10)
    assert_allclose(exact.period, P.period(1.2, length=L * (1 + rho), g=G), rtol=1e-15, atol=0)


@pytest.mark.parametrize(
    ("theta0", "omega0", "regime"),
    [
        (1.0, 0.0, P.PendulumRegime.OSCILLATION),
        (3.14, 0.0, P.PendulumRegime.OSCILLATION),
        (0.0, 10.0, P.PendulumRegime.ROTATION),
        (math.pi, 0.1, P.PendulumRegime.ROTATION),
        (0.0, 2 * math.sqrt(G), P.PendulumRegime.SEPARATRIX),
        (0.0, -2 * math.sqrt(G), P.PendulumRegime.SEPARATRIX),
    ],
)
def test_regime_is_chosen_from_initial_conditions(theta0, omega0, regime):
    assert P.classify(theta0, omega0, L, G) is regime
    assert P.motion(theta0, omega0, length=L, g=G).regime is regime


def test_separatrix_period_is_infinite():
    assert P.period(0.0, 2 * math.sqrt(G), length=L, g=G) == math.inf


def test_period_is_vectorised():
    amplitudes = np.array([0.1, 1.0, 3.0])
    expected = [P.period(a, length=L, g=G) for a in amplitudes]
    assert_allclose(P.period(amplitudes, length=L, g=G), expected, rtol=0, atol=0)


def test_series_converges_to_the_elliptic_period():
    # k = sin(0.5) ~ 0.48: terms fall like k^(2j), so 40 terms reach rounding.
    exact = P.period(1.0, length=L, g=G)
    assert_allclose(P.period_series(1.0, length=L, g=G, terms=40), exact, rtol=1e-14, atol=0)
    # And the partial sums approach it from below, monotonically.
    partial = [P.period_series(1.0, length=L, g=G, terms=n) for n in range(6)]
    assert all(a < b < exact for a, b in zip(partial, partial[1:], strict=False))
    assert partial[0] == pytest.approx(2 * math.pi / math.sqrt(G), rel=1e-15)


def test_tension_matches_the_energy_form():
    # docs/physics.md §6: m (l theta_dot^2 + g cos theta) = m g (3 cos theta + 2 e).
    exact = P.motion(2.0, 0.5, length=L, g=G)
    t = np.linspace(0, 5, 50)
    e = P.energy(exact.theta(t), exact.theta_dot(t), L, G)
    assert_allclose(
        exact.tension_over_weight(t), 3 * np.cos(exact.theta(t)) + 2 * e, rtol=1e-12, atol=1e-12
    )
    assert_allclose(P.rod_tension(0.0, 0.0, L, G, 2.0), 2.0 * G, rtol=1e-15, atol=0)


amplitude = st.floats(min_value=1e-3, max_value=math.pi - 1e-7, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(a=amplitude, b=amplitude)
def test_period_increases_with_amplitude(a, b):
    if a == b:
        return
    low, high = sorted((a, b))
    assert P.period(low, length=L, g=G) < P.period(high, length=L, g=G)


def test_tiny_swing_keeps_its_amplitude():
    # Found by hypothesis: at θ0 = 1.7e-9, 1 + e = 1 − cos θ0 rounds to 0, so k must come
    # from sin²(θ0/2); the swing is then harmonic: θ(t) = θ0 cos(ω0 t) to rounding.
    theta0 = 1.7255396003967132e-09
    t = np.linspace(0, 3, 7)
    got = P.motion(theta0, length=L, g=G).theta(t)
    assert_allclose(got, theta0 * np.cos(math.sqrt(G / L) * t), rtol=1e-12, atol=1e-24)


@settings(max_examples=40, deadline=None)
@given(
    theta0=st.floats(min_value=-6.0, max_value=6.0),
    omega0=st.floats(min_value=-12.0, max_value=12.0),
)
def test_energy_is_conserved_along_the_exact_motion(theta0, omega0):
    if P.is_upright_at_rest(theta0, omega0):
        return
    _check_energy_and_start(theta0, omega0)


@settings(max_examples=40, deadline=None)
@given(distance=st.floats(min_value=1e-14, max_value=1e-1), sign=st.sampled_from([-1, 1]))
def test_energy_is_conserved_next_to_the_top(distance, sign):
    # From rest within 1e-14..0.1 rad of π, where k -> 1 and scipy's ellipj failed.
    theta0 = sign * (math.pi - distance)
    if P.is_upright_at_rest(theta0, 0.0):
        return
    _check_energy_and_start(theta0, 0.0)


def _check_energy_and_start(theta0, omega0):
    exact = P.motion(theta0, omega0, length=L, g=G)
    t = np.linspace(0, 3, 31)
    e = P.energy(exact.theta(t), exact.theta_dot(t), L, G)
    # A few ulps of e ~ 1 and of θ ~ 6: the closed form is exact to rounding throughout
    # (a 4000-point scan including the top and the separatrix gave 5e-15 and 4e-15).
    assert_allclose(e, exact.energy, rtol=0, atol=1e-13)
    assert_allclose(exact.theta(0.0), theta0, rtol=0, atol=1e-13)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"theta0": 1.0, "length": -1.0, "g": G}, "length"),
        ({"theta0": 1.0, "length": 1.0, "g": 0.0}, "g"),
        ({"theta0": float("nan"), "length": 1.0, "g": G}, "theta0"),
        ({"theta0": 1.0, "omega0": float("inf"), "length": 1.0, "g": G}, "omega0"),
        ({"theta0": 1.0, "length": 1.0, "g": G, "inertia_ratio": -0.1}, "inertia_ratio"),
        ({"theta0": math.pi, "length": 1.0, "g": G}, "upright equilibrium"),
    ],
)
def test_bad_input_names_the_argument(kwargs, name):
    with pytest.raises(ValueError, match=name):
        P.motion(**kwargs)


def test_series_rejects_the_top():
    with pytest.raises(ValueError, match="theta0"):
        P.period_series(math.pi, length=L, g=G)
    with pytest.raises(ValueError, match="terms"):
        P.period_series(1.0, length=L, g=G, terms=-1)


# --- backward error analysis: what a step method makes of the pendulum ------------------


def _steps(method, theta0, omega0, dt, n):
    """θ, θ̇ of ``n`` steps of a textbook method on θ̈ = −(g/L) sin θ, plain floats."""
    w2, q, v = G / L, theta0, omega0
    out = [(q, v)]
    for _ in range(n):
        if method == "verlet":
            v += -0.5 * dt * w2 * math.sin(q)
            q += dt * v
            v += -0.5 * dt * w2 * math.sin(q)
        elif method == "euler":
            q, v = q + dt * v, v - dt * w2 * math.sin(q)
        else:
            y = P.rk4_step(P.pendulum_field(w2), [np.array(q), np.array(v)], dt)
            q, v = float(y[0]), float(y[1])
        out.append((q, v))
    return np.array(out)


def test_rk4_local_error_series_starts_at_h5_and_is_the_step():
    # Below h⁵ the coefficients vanish to rounding (RK4 is fourth order); to h⁷ they give
    # the step's local error at h = 0.05 to its O(h⁸) remainder, against DOP853 at 1e-14.
    q0, p0 = np.array([1.0, 0.3, 2.5]), np.array([0.0, 2.0, -1.0])
    series = P.local_error_series(P.rk4_step, P.pendulum_field(G / L), [q0, p0], 7)
    assert np.max(np.abs(series[:5])) < 1e-13
    assert np.max(np.abs(series[5])) > 0.1
    h = 0.05
    for j in range(3):
        numerical = _steps("rk4", q0[j], p0[j], h, 1)[-1]
        flow = solve_ivp(
            lambda t, y: [y[1], -G / L * math.sin(y[0])],
            (0, h),
            [q0[j], p0[j]],
            method="DOP853",
            rtol=2.3e-14,
            atol=1e-16,
        ).y[:, -1]
        predicted = sum(series[k][:, j] * h**k for k in range(8))
        assert_allclose(numerical - flow, predicted, rtol=2e-2, atol=1e-15)


def test_verlet_follows_its_modified_equation_to_h4():
    # Velocity Verlet's numbers are the modified flow's to O(t h⁴) and the exact flow's only
    # to O(t h²): at h = 0.01 over 2 s the first gap is over 500 times the smaller.
    h, n, theta0 = 0.01, 200, 1.0
    verlet = _steps("verlet", theta0, 0.0, h, n)
    times = h * np.arange(n + 1)
    modified = solve_ivp(
        P.verlet_modified_field(G / L, h),
        (0, times[-1]),
        [theta0, 0.0],
        method="DOP853",
        t_eval=times,
        rtol=1e-12,
        atol=1e-13,
    ).y.T
    motion = P.motion(theta0, 0.0, length=L, g=G)
    to_exact = np.max(np.abs(verlet[:, 0] - motion.theta(times)))
    to_modified = np.max(np.abs(verlet[:, 0] - modified[:, 0]))
    assert to_modified * 500 < to_exact


def test_explicit_euler_follows_its_modified_equation_to_h3():
    # Explicit Euler's numbers are the modified flow's (to h²) to O(t h³), the exact flow's
    # to O(t h): at h = 0.002 over 2 s the first gap is over 1000 times the smaller.
    h, n, theta0 = 0.002, 1000, 1.0
    euler = _steps("euler", theta0, 0.0, h, n)
    times = h * np.arange(n + 1)
    modified = solve_ivp(
        P.explicit_euler_modified_field(G / L, h),
        (0, times[-1]),
        [theta0, 0.0],
        method="DOP853",
        t_eval=times,
        rtol=1e-12,
        atol=1e-13,
    ).y.T
    motion = P.motion(theta0, 0.0, length=L, g=G)
    to_exact = np.max(np.abs(euler[:, 0] - motion.theta(times)))
    to_modified = np.max(np.abs(euler[:, 0] - modified[:, 0]))
    assert to_modified * 1000 < to_exact


@pytest.mark.parametrize(("theta0", "omega0"), [(1.0, 0.0), (3.0, 0.0), (0.0, 10.0)])
def test_sensitivity_keeps_area_and_carries_rk4s_local_error(theta0, omega0):
    # Φ(t) = ∂y(t)/∂y0 has unit determinant (the flow keeps area); the local error of
    # every RK4 step carried by it predicts RK4's global error at h = 0.02 over 4 s to 2 %
    # (the neglected terms are of second order in the error, ~1e-7 of it).
    h, n = 0.02, 200
    times = h * np.arange(n + 1)
    sensitivity = P.state_sensitivity(theta0, omega0, times, length=L, g=G)
    assert_allclose(np.linalg.det(sensitivity), 1.0, rtol=0, atol=1e-7)
    motion = P.motion(theta0, omega0, length=L, g=G)
    theta, rate = motion.theta(times), motion.theta_dot(times)
    series = P.local_error_series(P.rk4_step, P.pendulum_field(G / L), [theta[:-1], rate[:-1]], 7)
    local = sum(series[k] * h**k for k in range(5, 8))
    predicted = P.propagated_error(sensitivity, local)
    actual = _steps("rk4", theta0, omega0, h, n)[:, 0] - theta
    assert_allclose(predicted[:, 0], actual, rtol=0, atol=0.02 * np.max(np.abs(actual)))
