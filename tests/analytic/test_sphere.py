"""The spherical pendulum of analytic/sphere.py against DOP853, ellipk, mpmath and §1."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from mechval.analytic import onedim
from mechval.analytic import sphere as S

G = 9.81
R = 1.3


def spherical_ode(c, big_g):
    """θ̈ = sin θ cos θ φ̇² + (g/R) sin θ with φ̇ = c/sin²θ; state (θ, θ̇, φ)."""

    def rhs(t, y):
        theta, theta_dot, _ = y
        s = math.sin(theta)
        return [theta_dot, math.cos(theta) * c * c / s**3 + big_g * s, c / s**2]

    return rhs


def dop853_period(theta0, theta_dot0, phi_dot0, t_end=40.0):
    """T_θ and Δφ between two successive θ maxima of a DOP853 solve at rtol 1e-12."""
    c = phi_dot0 * math.sin(theta0) ** 2

    def at_theta_max(t, y):
        return y[1]

    at_theta_max.direction = -1
    sol = solve_ivp(
        spherical_ode(c, G / R),
        (0, t_end),
        [theta0, theta_dot0, 0.0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        events=at_theta_max,
        dense_output=True,
    )
    first, second = [t for t in sol.t_events[0] if t > 1e-6][:2]
    return second - first, sol.sol(second)[2] - sol.sol(first)[2]


# Frozen with mpmath at mp.dps = 40, R = mpf('1.3'), g = mpf('9.81') (the decimals, within
# 1e-16 of the doubles): u1 < u2 < u3 = polyroots of 2G u³ − a u² − 2G u + (a − c²),
# a = θ̇0² + φ̇0² sin²θ0 + 2G cos θ0, c = φ̇0 sin²θ0; T = 4 ellipk((u2−u1)/(u3−u1)) /
# sqrt(2G(u3−u1)) (mpmath.quad of the substituted integrand agrees to 40 digits);
# Δφ = 2 quad(c/((1−u²) sqrt(2G(u3−u))), φ in [−π/2, π/2]), u = (u1+u2)/2 + (u2−u1)/2 sin φ.
FROZEN = [
    # A generic motion below the equator, thrown in θ as well as in φ.
    pytest.param(
        2.0, 0.5, 1.2, 1.247967084700084840068494660334526, 3.679600167856873209251015929081893,
        1e-13, id="generic",
    ),
    # High above the equator, spun fast: u ranges over [−0.976, 0.955], nearly a whirl.
    pytest.param(
        0.3, 0.0, 20.0, 0.9052045474779638146121888759476923, 6.223546007939753748104056525156464,
        1e-13, id="fast-spin-high",
    ),
    # Small motion near the bottom: Δφ → π (the 2-D isotropic oscillator's ellipse). 1 + u
    # ~ 5e-5 there, so the ε absolute error of the roots costs ~4e-12 in 1 − u²: rtol 1e-11.
    pytest.param(
        math.pi - 0.01, 0.0, 3.0, 1.143649637075292664228446724171008,
        3.141721312529961775943940031275700, 1e-11, id="near-bottom",
    ),
]  # fmt: skip


@pytest.mark.parametrize(("theta0", "theta_dot0", "phi_dot0", "period", "advance", "rtol"), FROZEN)
def test_period_against_mpmath(theta0, theta_dot0, phi_dot0, period, advance, rtol):
    result = S.spherical_period(theta0, theta_dot0, phi_dot0, radius=R, g=G)
    assert_allclose(result.theta_period, period, rtol=1e-13, atol=0)
    assert_allclose(result.azimuth_advance, advance, rtol=rtol, atol=0)
    elliptic = S.theta_period_elliptic(theta0, theta_dot0, phi_dot0, radius=R, g=G)
    assert_allclose(elliptic, period, rtol=1e-13, atol=0)


@pytest.mark.parametrize(
    ("theta0", "theta_dot0", "phi_dot0"),
    [(2.0, 0.5, 1.2), (2.0, 0.0, 1.2), (1.0, 0.3, 4.0), (0.3, 0.0, 20.0), (2.8, -1.0, -0.7)],
    ids=["generic", "from-rest-in-theta", "above-equator", "fast-spin", "retrograde"],
)
def test_period_against_dop853(theta0, theta_dot0, phi_dot0):
    period, advance = dop853_period(theta0, theta_dot0, phi_dot0)
    result = S.spherical_period(theta0, theta_dot0, phi_dot0, radius=R, g=G)
    # DOP853 at rtol 1e-12 with event location: agreement is ~3e-13, allow 1e-10.
    assert_allclose(result.theta_period, period, rtol=1e-10, atol=0)
    assert_allclose(result.azimuth_advance, advance, rtol=1e-10, atol=0)


def test_period_matches_the_onedim_quadrature():
    # §4 on the effective potential W(θ) = c²/(2 sin²θ) + G cos θ, unit inertia: an
    # independent quadrature in θ (its own turning points, its own substitution).
    theta0, theta_dot0, phi_dot0 = 2.0, 0.5, 1.2
    c = phi_dot0 * math.sin(theta0) ** 2
    big_g = G / R

    def potential(theta):
        return c * c / (2 * math.sin(theta) ** 2) + big_g * math.cos(theta)

    def dpotential(theta):
        return -c * c * math.cos(theta) / math.sin(theta) ** 3 - big_g * math.sin(theta)

    energy = 0.5 * theta_dot0**2 + potential(theta0)
    by_theta = onedim.period(potential, 1.0, energy, theta0, dpotential=dpotential)
    result = S.spherical_period(theta0, theta_dot0, phi_dot0, radius=R, g=G)
    assert_allclose(result.theta_period, by_theta.period, rtol=1e-13, atol=0)
    assert_allclose(
        [result.turning.theta_min, result.turning.theta_max],
        [by_theta.lower, by_theta.upper],
        rtol=1e-12,
    )


@settings(max_examples=40, deadline=None)
@given(
    theta0=st.floats(0.05, math.pi - 0.05),
    theta_dot0=st.floats(-5.0, 5.0),
    phi_dot0=st.floats(0.1, 10.0) | st.floats(-10.0, -0.1),
)
def test_turning_angles_bracket_theta0_and_are_roots(theta0, theta_dot0, phi_dot0):
    turning = S.turning_angles(theta0, theta_dot0, phi_dot0, radius=R, g=G)
    assert turning.theta_min <= theta0 <= turning.theta_max
    assert -1 <= turning.u_low <= turning.u_high <= 1 < turning.u_third
    inv = S.spherical_invariants(theta0, theta_dot0, phi_dot0, radius=R, g=G)
    for u in (turning.u_low, turning.u_high, turning.u_third):
        residual = (2 * inv.reduced_energy - 2 * G / R * u) * (1 - u * u) - inv.c**2
        scale = (2 * abs(inv.reduced_energy) + 2 * G / R * abs(u)) * max(1.0, u * u) + inv.c**2
        assert abs(residual) <= 1e-13 * scale


@settings(max_examples=40, deadline=None)
@given(
    theta0=st.floats(0.05, math.pi - 0.05),
    theta_dot0=st.floats(-5.0, 5.0),
    phi_dot0=st.floats(0.1, 10.0),
)
def test_quadrature_period_equals_elliptic_closed_form(theta0, theta_dot0, phi_dot0):
    result = S.spherical_period(theta0, theta_dot0, phi_dot0, radius=R, g=G)
    elliptic = S.theta_period_elliptic(theta0, theta_dot0, phi_dot0, radius=R, g=G)
    assert_allclose(result.theta_period, elliptic, rtol=1e-12, atol=0)


@pytest.mark.parametrize("theta0", [1.7, 2.5, 3.1], ids=["near-equator", "mid", "near-bottom"])
def test_conical_pendulum(theta0):
    phi_dot = S.conical_phi_dot(theta0, radius=R, g=G)
    turning = S.turning_angles(theta0, 0.0, phi_dot, radius=R, g=G)
    assert turning.conical
    assert turning.theta_min == turning.theta_max == pytest.approx(theta0, rel=1e-15)
    # Period of small oscillations about the cone: ω² = φ̇² (1 + 3 cos²θ0).
    result = S.spherical_period(theta0, 0.0, phi_dot, radius=R, g=G)
    omega = phi_dot * math.sqrt(1 + 3 * math.cos(theta0) ** 2)
    assert_allclose(result.theta_period, 2 * math.pi / omega, rtol=1e-13, atol=0)
    assert_allclose(
        result.azimuth_advance, 2 * math.pi / math.sqrt(1 + 3 * math.cos(theta0) ** 2), rtol=1e-13
    )
    # DOP853: θ does stay at θ0 (to the solver's tolerance) for ten turns.
    c = phi_dot * math.sin(theta0) ** 2
    t_end = 20 * math.pi / phi_dot
    sol = solve_ivp(
        spherical_ode(c, G / R), (0, t_end), [theta0, 0.0, 0.0], method="DOP853",
        rtol=1e-12, atol=1e-12,
    )  # fmt: skip
    assert_allclose(sol.y[0], theta0, rtol=0, atol=1e-8)
    assert_allclose(sol.y[2][-1], 20 * math.pi, rtol=1e-10)


def test_nearly_conical_is_continuous():
    theta0 = 2.5
    phi_dot = S.conical_phi_dot(theta0, radius=R, g=G)
    exact = S.spherical_period(theta0, 0.0, phi_dot, radius=R, g=G)
    nudged = S.spherical_period(theta0, 1e-6, phi_dot, radius=R, g=G)
    assert not nudged.turning.conical
    assert_allclose(nudged.theta_period, exact.theta_period, rtol=1e-10, atol=0)


def cartesian_acceleration(theta, theta_dot, phi, c):
    """ẍ from the spherical ODE by the chain rule (independent of the λ formula)."""
    s, co = math.sin(theta), math.cos(theta)
    phi_dot = c / s**2
    theta_ddot = s * co * phi_dot**2 + G / R * s
    phi_ddot = -2 * c * co * theta_dot / s**3
    radial = co * theta_ddot - s * theta_dot**2
    return R * np.array(
        [
            radial * math.cos(phi)
            - 2 * co * theta_dot * math.sin(phi) * phi_dot
            - s * (math.sin(phi) * phi_ddot + math.cos(phi) * phi_dot**2),
            radial * math.sin(phi)
            + 2 * co * theta_dot * math.cos(phi) * phi_dot
            + s * (math.cos(phi) * phi_ddot - math.sin(phi) * phi_dot**2),
            -s * theta_ddot - co * theta_dot**2,
        ]
    )


@pytest.mark.parametrize(
    ("theta", "theta_dot", "phi", "phi_dot0"),
    [(2.0, 0.5, 0.3, 1.2), (1.0, -2.0, 2.0, 4.0), (3.0, 0.1, -1.0, 0.5)],
    ids=["below-equator", "above-equator", "near-bottom"],
)
def test_reaction_equals_m_a_minus_f(theta, theta_dot, phi, phi_dot0):
    mass = 0.7
    c = phi_dot0 * math.sin(theta) ** 2
    inv = S.spherical_invariants(theta, theta_dot, phi_dot0, radius=R, g=G, mass=mass)
    position = R * np.array(
        [math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta)]
    )
    reaction = mass * cartesian_acceleration(theta, theta_dot, phi, c) - np.array([0, 0, -mass * G])
    lam = S.reaction_multiplier(theta, inv.energy, radius=R, g=G, mass=mass)
    assert_allclose(reaction, lam * position, rtol=1e-13, atol=1e-13)
    tension = S.rod_tension(theta, inv.energy, radius=R, g=G, mass=mass)
    assert_allclose(tension, -lam * R, rtol=1e-15, atol=0)


def test_rod_tension_at_rest_at_the_bottom_is_the_weight():
    mass = 2.0
    energy = -mass * G * R
    assert_allclose(S.rod_tension(math.pi, energy, radius=R, g=G, mass=mass), mass * G, rtol=1e-15)


def test_geodesic_against_dop853():
    # Free motion: m ẍ = λ x with λ = −m|v|²/R² (§1 with F = 0): a DOP853 solve of that.
    x0 = np.array([1.0, 2.0, -0.5])
    v0 = np.cross(x0, [0.3, -1.0, 2.0])
    radius = np.linalg.norm(x0)
    t = np.linspace(0, 5, 11)

    def rhs(t, y):
        x, v = y[:3], y[3:]
        return np.concatenate([v, -(v @ v) / (x @ x) * x])

    sol = solve_ivp(
        rhs, (0, 5), np.concatenate([x0, v0]), method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t
    )
    state = S.geodesic_motion(x0, v0, t)
    assert state.position.shape == (11, 3)
    assert_allclose(state.position, sol.y[:3].T, rtol=0, atol=1e-9 * radius)
    assert_allclose(state.velocity, sol.y[3:].T, rtol=0, atol=1e-9 * np.linalg.norm(v0))


@settings(max_examples=30, deadline=None)
@given(
    x0=st.lists(st.floats(-3, 3), min_size=3, max_size=3),
    w=st.lists(st.floats(-3, 3), min_size=3, max_size=3),
    t=st.floats(-20, 20),
)
def test_geodesic_stays_on_the_great_circle_at_constant_speed(x0, w, t):
    x0 = np.array(x0)
    v0 = np.cross(x0, w)
    assume(np.linalg.norm(x0) > 0.1 and np.linalg.norm(v0) > 0.1)
    state = S.geodesic_motion(x0, v0, t)
    assert_allclose(np.linalg.norm(state.position), np.linalg.norm(x0), rtol=1e-13)
    assert_allclose(np.linalg.norm(state.velocity), np.linalg.norm(v0), rtol=1e-13)
    normal = np.cross(x0, v0)
    scale = np.linalg.norm(normal) * np.linalg.norm(x0)
    assert abs(state.position @ normal) <= 1e-13 * scale


def test_geodesic_at_rest_stays_put():
    state = S.geodesic_motion([0.0, 0.0, 2.0], [0.0, 0.0, 0.0], np.array([0.0, 1.0]))
    assert_allclose(state.position, [[0, 0, 2], [0, 0, 2]], rtol=0, atol=0)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        pytest.param(lambda: S.turning_angles(0.0, 0.0, 1.0, radius=R), "theta0", id="pole"),
        pytest.param(lambda: S.turning_angles(4.0, 0.0, 1.0, radius=R), "theta0", id="theta0>pi"),
        pytest.param(lambda: S.turning_angles(2.0, 0.0, 0.0, radius=R), "phi_dot0", id="planar"),
        pytest.param(
            lambda: S.turning_angles(2.0, math.nan, 1.0, radius=R), "theta_dot0", id="nan"
        ),
        pytest.param(lambda: S.turning_angles(2.0, 0.0, 1.0, radius=0.0), "radius", id="radius"),
        pytest.param(lambda: S.spherical_period(2.0, 0.0, 1.0, radius=R, g=0.0), "g", id="g=0"),
        pytest.param(
            lambda: S.spherical_invariants(2.0, 0.0, 1.0, radius=R, mass=-1.0), "mass", id="mass"
        ),
        pytest.param(lambda: S.conical_phi_dot(1.0, radius=R), "theta0", id="conical-above"),
        pytest.param(lambda: S.conical_phi_dot(math.pi / 2, radius=R), "theta0", id="equator"),
        pytest.param(lambda: S.conical_phi_dot(math.pi, radius=R), "theta0", id="bottom"),
        pytest.param(lambda: S.conical_phi_dot(2.0, radius=R, g=-1.0), "g", id="conical-g"),
        pytest.param(lambda: S.reaction_multiplier(math.nan, 0.0, radius=R), "theta", id="lam"),
        pytest.param(lambda: S.rod_tension(1.0, math.inf, radius=R), "energy", id="energy"),
        pytest.param(lambda: S.geodesic_motion([1, 0, 0], [1, 1, 0], 0.0), "velocity0", id="v0"),
        pytest.param(lambda: S.geodesic_motion([0, 0, 0], [0, 1, 0], 0.0), "position0", id="x0"),
        pytest.param(lambda: S.geodesic_motion([1, 0], [0, 1], 0.0), "position0", id="shape"),
        pytest.param(lambda: S.geodesic_motion([1, 0, 0], [0, 1, 0], math.nan), "t", id="t"),
    ],
)
def test_invalid_inputs_raise(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def _splitting_steps(theta0, theta_dot0, phi_dot0, h, n, radius=1.0, g=9.81):
    """θ (from the upward vertical) of ``n`` kick–drift–kick steps on the sphere, in the
    world frame: ω += (h/2)(r × g)/R², r turned about ω by h|ω|, ω += (h/2)(r × g)/R²."""
    sin, cos = math.sin(theta0), math.cos(theta0)
    r = radius * np.array([sin, 0.0, cos])
    v = radius * np.array([theta_dot0 * cos, sin * phi_dot0, -theta_dot0 * sin])
    omega = np.cross(r, v) / radius**2
    gravity = np.array([0.0, 0.0, -g])
    thetas = [theta0]
    for _ in range(n):
        omega = omega + 0.5 * h * np.cross(r, gravity) / radius**2
        rate = np.linalg.norm(omega)
        axis, angle = omega / rate, h * rate
        r = (
            r * math.cos(angle)
            + np.cross(axis, r) * math.sin(angle)
            + axis * (axis @ r) * (1 - math.cos(angle))
        )
        omega = omega + 0.5 * h * np.cross(r, gravity) / radius**2
        thetas.append(math.acos(r[2] / radius))
    return np.array(thetas)


def test_the_splitting_follows_its_modified_hamiltonian_to_h4():
    # The kick–drift–kick step's θ is its modified flow's to O(t h⁴) and the exact flow's
    # only to O(t h²): at h = 0.01 over 2 s (θ0 = 2 rad from the upward vertical, φ̇0 = 2)
    # the first gap is over 300 times the smaller.
    theta0, phi_dot0, h, n = 2.0, 2.0, 0.01, 200
    steps = _splitting_steps(theta0, 0.0, phi_dot0, h, n)
    times = h * np.arange(n + 1)
    c = phi_dot0 * math.sin(theta0) ** 2
    field = S.splitting_modified_field(h, radius=1.0, g=9.81, c=c)
    modified = solve_ivp(
        field,
        (0, times[-1]),
        [theta0, 0.0, 0.0],
        method="DOP853",
        t_eval=times,
        rtol=1e-12,
        atol=1e-13,
    ).y[0]
    exact = solve_ivp(
        S.splitting_modified_field(0.0, radius=1.0, g=9.81, c=c),
        (0, times[-1]),
        [theta0, 0.0, 0.0],
        method="DOP853",
        t_eval=times,
        rtol=1e-12,
        atol=1e-13,
    ).y[0]
    to_exact, to_modified = np.max(np.abs(steps - exact)), np.max(np.abs(steps - modified))
    assert to_modified * 300 < to_exact
