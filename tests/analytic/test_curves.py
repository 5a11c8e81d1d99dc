"""Curves of analytic/curves.py: the cycloid's isochronism, the circle, parallel curves."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp
from scipy.special import ellipkm1

from mechval.analytic import curves as C

G = 9.81


def pendulum_period(theta0, length, g=G):
    """4 √(l/g) K(sin²(θ0/2)), 1 − k² = cos²(θ0/2) formed directly."""
    return 4.0 * math.sqrt(length / g) * ellipkm1(math.cos(theta0 / 2) ** 2)


# Frozen with mpmath at mp.dps = 40: 4*pi*sqrt(R/g) with R, g as mpf decimal strings.
CYCLOID_PERIODS = [
    # docs/physics.md §5's check value.
    pytest.param(1.0, G, 4.012133361421294882611346461853987, id="R=1-earth"),
    pytest.param(2.5, 1.62, 15.61069940231272531812527698489977, id="R=2.5-moon"),
]


@pytest.mark.parametrize(("radius", "g", "expected"), CYCLOID_PERIODS)
def test_cycloid_period_closed_form(radius, g, expected):
    assert_allclose(C.cycloid_period(radius, g), expected, rtol=1e-15, atol=0)


@pytest.mark.parametrize(
    "psi0",
    [1e-3, 0.3, 1.5, 2.8, 3.1, 3.14],
    ids=["small", "0.3", "1.5", "2.8", "near-cusp-3.1", "near-cusp-3.14"],
)
def test_cycloid_quadrature_is_isochronous(psi0):
    # docs/physics.md checks ψ0 = 0.3, 1.5, 2.8; near the cusp |r'| = 2R cos(ψ/2) → 0 and
    # the inertia vanishes at the ends, which the quadrature must survive.
    result = C.heavy_particle_period(C.cycloid_curve(1.0), psi0, g=G)
    assert_allclose(result.period, C.cycloid_period(1.0, G), rtol=1e-13, atol=0)
    assert_allclose(result.lower, -psi0, rtol=1e-12, atol=1e-13)


@settings(max_examples=30, deadline=None)
@given(radius=st.floats(0.1, 10.0), psi0=st.floats(1e-3, 3.1), speed_fraction=st.floats(0, 0.9))
def test_cycloid_isochronism_property(radius, psi0, speed_fraction):
    # Started with a speed as well: still the same period (any amplitude < 4R).
    s0 = 4 * radius * math.sin(psi0 / 2)
    omega = math.sqrt(G / (4 * radius))
    max_speed = omega * math.sqrt(max((4 * radius) ** 2 - s0**2, 0.0))
    result = C.heavy_particle_period(
        C.cycloid_curve(radius), psi0, g=G, speed0=speed_fraction * max_speed
    )
    assert_allclose(result.period, C.cycloid_period(radius, G), rtol=1e-12, atol=0)


@pytest.mark.parametrize("theta0", [0.1, 1.0, 2.0, 3.0], ids=["0.1", "1.0", "2.0", "3.0"])
def test_circle_is_the_pendulum(theta0):
    result = C.heavy_particle_period(C.circle_curve(2.0), theta0, g=G)
    assert_allclose(result.period, pendulum_period(theta0, 2.0), rtol=1e-13, atol=0)


@pytest.mark.parametrize(
    ("curve", "expected"),
    [
        pytest.param(C.cycloid_curve(1.5), math.sqrt(G / 6.0), id="cycloid-kappa=1/4R"),
        pytest.param(C.circle_curve(0.7), math.sqrt(G / 0.7), id="circle-kappa=1/rho"),
    ],
)
def test_small_oscillation_omega(curve, expected):
    omega = C.small_oscillation_omega(curve, 0.0, g=G)
    assert_allclose(omega, expected, rtol=1e-15, atol=0)
    # and it is the small-amplitude limit of the quadrature
    period = C.heavy_particle_period(curve, 1e-4, g=G).period
    assert_allclose(period, 2 * math.pi / omega, rtol=1e-8, atol=0)


def test_arc_length_and_curvature_of_the_cycloid():
    cycloid = C.cycloid_curve(1.3)
    psi = np.array([-3.0, -1.0, 0.5, 2.9])
    by_quad = [C.arc_length(cycloid, 0.0, p) for p in psi]
    assert_allclose(by_quad, C.cycloid_arc_length(1.3, psi), rtol=1e-14, atol=1e-15)
    # ρ = 4R cos(ψ/2) for the cycloid
    assert_allclose(C.curvature(cycloid, psi), 1 / (4 * 1.3 * np.cos(psi / 2)), rtol=1e-14)


def cycloid_ode(radius, g):
    """θ-free Lagrangian ODE in ψ: μ ψ̈ + ½ μ' ψ̇² = −g z', μ = 4R² cos²(ψ/2)."""

    def rhs(t, y):
        psi, w = y
        mu = 4 * radius**2 * math.cos(psi / 2) ** 2
        dmu = -2 * radius**2 * math.sin(psi)
        return [w, (-g * radius * math.sin(psi) - 0.5 * dmu * w * w) / mu]

    return rhs


@pytest.mark.parametrize(
    ("psi0", "s_dot0"), [(0.3, 0.0), (2.8, 0.0), (1.0, 1.5)], ids=["0.3", "2.8", "thrown"]
)
def test_cycloid_motion_against_dop853(psi0, s_dot0):
    radius = 1.0
    t = np.linspace(0, 6, 13)
    exact = C.cycloid_motion(radius, psi0, t, g=G, s_dot0=s_dot0)
    psi_dot0 = s_dot0 / (2 * radius * math.cos(psi0 / 2))
    sol = solve_ivp(
        cycloid_ode(radius, G),
        (0, 6),
        [psi0, psi_dot0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        t_eval=t,
    )
    # DOP853 at 1e-12 over 1.5 periods; near the cusp (2.8) μ is small: 1e-9.
    assert_allclose(exact.psi, sol.y[0], rtol=0, atol=1e-9)
    x, z = C.cycloid_point(radius, exact.psi)
    assert_allclose([exact.x, exact.z], [x, z], rtol=1e-15, atol=1e-15)


@settings(max_examples=30, deadline=None)
@given(
    radius=st.floats(0.2, 5.0),
    psi0=st.floats(-3.1, 3.1),
    t=st.lists(st.floats(0, 50), min_size=1, max_size=8),
)
def test_cycloid_motion_conserves_energy(radius, psi0, t):
    state = C.cycloid_motion(radius, psi0, np.array(t), g=G)
    energy = 0.5 * np.asarray(state.s_dot) ** 2 + G * np.asarray(state.z)
    initial = G * radius * (1 - math.cos(psi0))
    assert_allclose(energy, initial, rtol=1e-12, atol=1e-12 * G * radius)
    # the tangent angle θ = ψ/2 and s = 4R sin θ
    assert_allclose(state.s, 4 * radius * np.sin(state.theta), rtol=1e-13, atol=1e-13)


def cycloid_parallel(radius, offset):
    """Hand-derived centre curve of a ball of radius r in the cycloid, in ψ.

    X = (R(ψ + sin ψ) − r sin(ψ/2), R(1 − cos ψ) + r cos(ψ/2)), |X'| = 2R cos(ψ/2) − r/2.
    """

    def point(psi):
        return (
            radius * (psi + np.sin(psi)) - offset * np.sin(psi / 2),
            radius * (1 - np.cos(psi)) + offset * np.cos(psi / 2),
        )

    def rhs(t, y):
        psi, w = y
        speed = 2 * radius * math.cos(psi / 2) - offset / 2
        dmu = -2 * speed * radius * math.sin(psi / 2)
        dz = radius * math.sin(psi) - 0.5 * offset * math.sin(psi / 2)
        return [w, (-G * dz - 0.5 * dmu * w * w) / speed**2]

    return point, rhs


@pytest.mark.parametrize("psi0", [0.2, 1.0, 2.0], ids=["0.2", "1.0", "2.0"])
def test_parallel_cycloid_period_against_dop853(psi0):
    radius, offset = 1.0, 0.3
    point, rhs = cycloid_parallel(radius, offset)
    cycloid = C.cycloid_curve(radius)
    assert_allclose(
        C.parallel_curve_point(cycloid, offset, np.array([psi0, -psi0])),
        point(np.array([psi0, -psi0])),
        rtol=1e-14,
        atol=1e-15,
    )

    def back_at_start(t, y):
        return y[1]

    back_at_start.direction = -1
    sol = solve_ivp(
        rhs, (0, 10), [psi0, 0.0], method="DOP853", rtol=1e-12, atol=1e-12, events=back_at_start
    )
    # the start itself (ψ̇ = 0, then negative) counts as a crossing: skip it
    ode_period = next(t for t in sol.t_events[0] if t > 0.1)
    result = C.parallel_curve_period(cycloid, offset, psi0, g=G)
    # DOP853's event location at rtol 1e-12: ~1e-11 relative.
    assert_allclose(result.period, ode_period, rtol=1e-10, atol=0)


def test_parallel_cycloid_is_not_isochronous():
    cycloid = C.cycloid_curve(1.0)
    periods = [C.parallel_curve_period(cycloid, 0.3, p, g=G).period for p in (0.01, 1.0, 2.0)]
    assert periods[0] > periods[1] > periods[2]
    # Frozen: mp.dps = 40, 2*pi/sqrt(mpf('9.81')/(4 - mpf('0.3'))): ω² = g/(ρ − r) at the
    # bottom, ρ = 4R; the ψ0 = 0.01 quadrature is within O(ψ0²) of it.
    small = 3.858746305679152628344858106074108
    omega = C.parallel_curve_small_oscillation_omega(cycloid, 0.3, 0.0, g=G)
    assert_allclose(2 * math.pi / omega, small, rtol=1e-15, atol=0)
    assert_allclose(periods[0], small, rtol=1e-5, atol=0)


@pytest.mark.parametrize("theta0", [0.5, 2.5], ids=["0.5", "2.5"])
def test_parallel_curve_of_a_circle_is_a_circle(theta0):
    # Inside a circle of radius ρ the centre runs on a circle of radius ρ − r.
    result = C.parallel_curve_period(C.circle_curve(2.0), 0.5, theta0, g=G)
    assert_allclose(result.period, pendulum_period(theta0, 1.5), rtol=1e-13, atol=0)


def test_zero_offset_is_the_curve_itself():
    cycloid = C.cycloid_curve(1.0)
    plain = C.heavy_particle_period(cycloid, 1.2, g=G).period
    assert_allclose(C.parallel_curve_period(cycloid, 0.0, 1.2, g=G).period, plain, rtol=1e-15)


CYC = C.cycloid_curve(1.0)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        pytest.param(lambda: C.cycloid_curve(0.0), "radius", id="radius-zero"),
        pytest.param(lambda: C.circle_curve(-1.0), "radius", id="circle-radius"),
        pytest.param(lambda: C.cycloid_period(1.0, -9.81), "g", id="g-negative"),
        pytest.param(lambda: C.cycloid_point(1.0, 4.0), "psi", id="psi-outside"),
        pytest.param(lambda: C.cycloid_arc_length(1.0, math.nan), "psi", id="psi-nan"),
        pytest.param(lambda: C.cycloid_motion(1.0, math.pi, 0.0), "psi0", id="psi0-cusp"),
        pytest.param(lambda: C.cycloid_motion(1.0, 1.0, math.inf), "t", id="t-inf"),
        pytest.param(lambda: C.cycloid_motion(1.0, 1.0, 0.0, s_dot0=10.0), "s_dot0", id="fast"),
        pytest.param(lambda: C.PlaneCurve(*[math.sin] * 5, 3.0), "d2z", id="not-callable"),
        pytest.param(lambda: C.heavy_particle_period("cycloid", 1.0), "curve", id="not-curve"),
        pytest.param(lambda: C.heavy_particle_period(CYC, math.nan), "p0", id="p0-nan"),
        pytest.param(lambda: C.heavy_particle_period(CYC, 1.0, speed0=-1), "speed0", id="speed"),
        pytest.param(lambda: C.small_oscillation_omega(CYC, 1.0), "p_low", id="not-lowest"),
        pytest.param(lambda: C.arc_length(CYC, 0.0, math.inf), "p_end", id="p_end-inf"),
        pytest.param(lambda: C.curvature(CYC, math.nan), "p", id="curvature-p-nan"),
        pytest.param(lambda: C.parallel_curve_point(CYC, -0.1, 0.0), "offset", id="offset-neg"),
        pytest.param(lambda: C.parallel_curve_period(CYC, 5.0, 1.0), "offset", id="too-big"),
        pytest.param(
            lambda: C.parallel_curve_small_oscillation_omega(CYC, 4.0, 0.0), "offset", id="rho"
        ),
        pytest.param(
            lambda: C.small_oscillation_omega(C.PlaneCurve(*_cap()), 0.0), "p_low", id="maximum"
        ),
    ],
)
def test_invalid_inputs_raise(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def _cap():
    """An upside-down parabola z = −p², x = p: its top is not a minimum."""
    return (
        lambda p: p,
        lambda p: -p * p,
        lambda p: 1.0,
        lambda p: -2 * p,
        lambda p: 0.0,
        lambda p: -2.0,
    )
