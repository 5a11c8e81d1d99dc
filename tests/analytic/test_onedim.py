"""The §4 quadrature of analytic/onedim.py against closed forms, mpmath and DOP853."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp
from scipy.special import ellipk, ellipkinc, ellipkm1, gamma

from mechval.analytic import onedim as O

G = 9.81


def pendulum(length=1.0, mass=1.0, g=G):
    """V(θ) = −m g l cos θ and its derivatives; the inertia about the pivot is m l²."""
    c = mass * g * length
    return (
        lambda s: -c * math.cos(s),
        lambda s: c * math.sin(s),
        lambda s: c * math.cos(s),
        mass * length**2,
    )


def pendulum_period(theta0, length=1.0, g=G):
    """4 √(l/g) K(sin²(θ0/2)), with 1 − k² = cos²(θ0/2) formed directly (ellipkm1)."""
    return 4.0 * math.sqrt(length / g) * ellipkm1(math.cos(theta0 / 2) ** 2)


# Frozen with mpmath at mp.dps = 40, g = mpf('9.81'), l = 1, t = mpf(theta0) (the exact
# double): 4/sqrt(g) * ellipk(sin(t/2)**2).
PENDULUM_CASES = [
    # docs/physics.md §6 check values (its 5.158066754267864 is this one rounded down an ulp).
    pytest.param(1.0, 2.139137600558688844797731026662088, id="theta0=1.0"),
    pytest.param(3.0, 5.158066754267865913204453616986581, id="theta0=3.0"),
    # Small-amplitude limit: E − V is ~5e-8 of V itself, where a naive E − V(s) loses 8 digits.
    pytest.param(1e-4, 2.006066681964439117468146149771383, id="small-amplitude"),
]


@pytest.mark.parametrize(("theta0", "expected"), PENDULUM_CASES)
def test_pendulum_period_against_mpmath(theta0, expected):
    V, dV, _, inertia = pendulum()
    result = O.period(V, inertia, V(theta0), theta0, dpotential=dV)
    # The quadrature itself is good to a few ulps; rtol 1e-13 leaves room for the
    # rounding of E = V(θ0) (the period's condition number in E is O(1) here).
    assert_allclose(result.period, expected, rtol=1e-13, atol=0)
    # The far root is fixed by E alone, to δs ≈ ε |V| / |V'| (3e-13 at θ0 = 1e-4).
    assert_allclose([result.lower, result.upper], [-theta0, theta0], rtol=1e-14, atol=1e-12)
    assert not result.asymptotic and result.bounded


def test_pendulum_near_the_top_with_exact_roots():
    # Frozen: mp.dps = 40, 4/sqrt(mpf('9.81')) * ellipk(sin(mpf(3.14159)/2)**2), the exact
    # double 3.14159: 2.6e-6 rad from the separatrix, K ~ ln(4/k') dominates.
    expected = 19.05312993714989503678681536906009
    V, dV, _, inertia = pendulum()
    period, error = O.period_between(V, -3.14159, 3.14159, mass=inertia, dpotential=dV)
    # Exact roots isolate the quadrature: the integrand peaks in a region of width
    # ~1e-3 in φ near both ends, quad still resolves it to ~5e-13.
    assert_allclose(period, expected, rtol=2e-12, atol=0)
    assert error < 1e-11 * period


def test_pendulum_near_the_top_is_as_good_as_the_energy_allows():
    # From the energy E = V(θ0) alone the period is ill-conditioned near the top:
    # δT/T ≈ δE / (2 (E_sep − E) ln(4/k')), and E_sep − E ≈ 3.4e-11 g here while E
    # carries ~1e-15 g of rounding, so ~1e-6... at worst; observed 2e-8.
    theta0 = 3.14159
    V, dV, _, inertia = pendulum()
    result = O.period(V, inertia, V(theta0), theta0, dpotential=dV)
    assert_allclose(result.period, pendulum_period(theta0), rtol=1e-6, atol=0)


@pytest.mark.parametrize("length", [0.25, 1.0, 4.0], ids=["l=0.25", "l=1", "l=4"])
def test_pendulum_length_enters_through_the_inertia(length):
    V, dV, _, inertia = pendulum(length=length, mass=0.3)
    result = O.period(V, inertia, V(2.0), 2.0, dpotential=dV)
    assert_allclose(result.period, pendulum_period(2.0, length), rtol=1e-13, atol=0)


@settings(max_examples=40, deadline=None)
@given(theta0=st.floats(1e-3, 3.1))
def test_pendulum_quadrature_equals_ellipk(theta0):
    V, dV, _, inertia = pendulum()
    result = O.period(V, inertia, V(theta0), theta0, dpotential=dV)
    # 1e-12: the brief's target; the energy conditioning at θ0 <= 3.1 costs < 1e-13.
    assert_allclose(result.period, pendulum_period(theta0), rtol=1e-12, atol=0)


@settings(max_examples=25, deadline=None)
@given(a=st.floats(0.01, 3.0), b=st.floats(0.01, 3.0))
def test_pendulum_period_increases_with_amplitude(a, b):
    small, large = sorted((a, b))
    if large - small < 1e-6:
        return
    V, dV, _, inertia = pendulum()
    t_small = O.period(V, inertia, V(small), small, dpotential=dV).period
    t_large = O.period(V, inertia, V(large), large, dpotential=dV).period
    assert t_large > t_small > 2 * math.pi / math.sqrt(G)


@settings(max_examples=30, deadline=None)
@given(
    k=st.floats(0.1, 10.0),
    m=st.floats(0.1, 10.0),
    amplitude=st.floats(1e-3, 1e3),
    fraction=st.floats(-1.0, 1.0),
)
def test_harmonic_period_is_independent_of_amplitude(k, m, amplitude, fraction):
    s0 = fraction * amplitude
    energy = 0.5 * k * amplitude**2
    if energy - 0.5 * k * s0**2 <= 0:
        s0 = 0.0
    result = O.period(lambda s: 0.5 * k * s * s, m, energy, s0, dpotential=lambda s: k * s)
    assert_allclose(result.period, 2 * math.pi * math.sqrt(m / k), rtol=1e-13, atol=0)
    assert_allclose([result.lower, result.upper], [-amplitude, amplitude], rtol=1e-13, atol=0)


def quartic_period(a, m, amplitude):
    """V = a s⁴: T = 4√(m/2a)/A ∫_0^1 du/√(1−u⁴) = Γ(1/4)² √m / (2 A √(π a))."""
    return gamma(0.25) ** 2 * math.sqrt(m) / (2 * amplitude * math.sqrt(math.pi * a))


def test_quartic_closed_form_against_mpmath():
    # Frozen: mp.dps = 40, a = mpf('2.5'), m = mpf('1.3'), A = 1:
    #   gamma(1/4)**2*sqrt(m)/(2*A*sqrt(pi*a)), which mpmath.quad of the raw integral
    #   2*quad(1/sqrt(2/m*a*(A**4-s**4)), [-A, 0, A]) confirms to 22 digits (the
    #   tanh-sinh rule's limit on the endpoint singularities).
    expected = 2.673984527019778351467870783946423
    assert_allclose(quartic_period(2.5, 1.3, 1.0), expected, rtol=1e-15, atol=0)


@pytest.mark.parametrize("amplitude", [1e-2, 1.0, 30.0], ids=["A=1e-2", "A=1", "A=30"])
def test_quartic_quadrature_against_closed_form(amplitude):
    a, m = 2.5, 1.3
    result = O.period(
        lambda s: a * s**4, m, a * amplitude**4, 0.0, dpotential=lambda s: 4 * a * s**3
    )
    # T ∝ 1/A: an anharmonic check of the amplitude dependence itself.
    assert_allclose(result.period, quartic_period(a, m, amplitude), rtol=1e-13, atol=0)


def cubic(s):
    """V = s² − s³: a well at 0 and a barrier (separatrix) at s = 2/3, V = 4/27."""
    return s * s - s**3


def dcubic(s):
    """V'(s) = 2s − 3s²."""
    return 2 * s - 3 * s * s


def test_asymmetric_cubic_well_against_mpmath():
    # Frozen: mp.dps = 40, E = mpf('0.1'): the roots s1 < s2 < s3 of s³ − s² + E
    # (mpmath.polyroots, extraprec=200); E − V = (s − s1)(s2 − s)(s3 − s), so
    # T = 4 ellipk((s2 − s1)/(s3 − s1)) / sqrt(2 (s3 − s1)). Chosen because the well is
    # lopsided (s1 = −0.28, s2 = 0.41) and the closed form is independent of §4.
    expected = 5.160503791464546023924508528237941
    result = O.period(cubic, 1.0, 0.1, 0.0, dpotential=dcubic)
    assert_allclose(result.period, expected, rtol=1e-13, atol=0)
    assert_allclose(result.lower, -0.2795568898506677582120990699901317689649, rtol=1e-14)


@pytest.mark.parametrize(
    ("energy", "asymptotic"),
    [
        pytest.param(4 / 27, True, id="on-separatrix"),
        pytest.param(4 / 27 * (1 - 1e-9), False, id="1e-9-below"),
    ],
)
def test_cubic_separatrix_is_asymptotic(energy, asymptotic):
    result = O.period(cubic, 1.0, energy, 0.1, dpotential=dcubic)
    assert result.asymptotic is asymptotic
    assert math.isinf(result.period) is asymptotic
    if asymptotic:
        assert_allclose(result.upper, 2 / 3, rtol=0, atol=1e-7)
    else:
        # Logarithmic divergence: T ~ (1/ω_top) ln(1/δE), ω_top² = |V''(2/3)| = 2.
        assert result.period > 10.0


def test_pendulum_separatrix_flags_both_ends():
    V, dV, _, inertia = pendulum()
    result = O.period(V, inertia, G, 0.0, dpotential=dV)
    assert result.asymptotic and result.bounded and math.isinf(result.period)
    assert_allclose([result.lower, result.upper], [-math.pi, math.pi], rtol=0, atol=1e-7)


def test_rotation_is_unbounded():
    V, dV, _, inertia = pendulum()
    result = O.period(V, inertia, 1.5 * G, 0.0, dpotential=dV)
    assert not result.bounded and math.isinf(result.period)


def morse(depth, width):
    """Morse potential D (1 − e^{−a s})² and V'."""
    return (
        lambda s: depth * (1 - math.exp(-width * s)) ** 2,
        lambda s: 2 * depth * width * math.exp(-width * s) * (1 - math.exp(-width * s)),
    )


@settings(max_examples=30, deadline=None)
@given(fraction=st.floats(1e-4, 0.999), m=st.floats(0.1, 5.0))
def test_morse_period_closed_form(fraction, m):
    # Morse: ω(E) = a √(2(D − E)/m), exact for every E < D; strongly asymmetric well.
    depth, width = 2.0, 1.5
    V, dV = morse(depth, width)
    energy = fraction * depth
    result = O.period(V, m, energy, 0.0, dpotential=dV)
    expected = 2 * math.pi * math.sqrt(m) / (width * math.sqrt(2 * (depth - energy)))
    assert_allclose(result.period, expected, rtol=1e-12, atol=0)


def test_morse_at_dissociation_is_unbounded():
    V, dV = morse(2.0, 1.5)
    result = O.period(V, 1.0, 2.0, 0.0, dpotential=dV)
    assert not result.bounded and math.isinf(result.period)


def test_time_to_against_incomplete_elliptic():
    # From rest at θ0: sin(θ/2) = k sn(ω0 (T/4 − t) ...), so the time from θ0 down to θ is
    # (K(k) − F(asin(sin(θ/2)/k), k)) / ω0.
    V, dV, _, inertia = pendulum()
    theta0 = 2.0
    targets = np.array([1.9, 1.0, 0.0, -1.0, -2.0])
    k2 = math.sin(theta0 / 2) ** 2
    expected = (
        ellipk(k2) - ellipkinc(np.arcsin(np.clip(np.sin(targets / 2) / math.sqrt(k2), -1, 1)), k2)
    ) / math.sqrt(G)
    got = O.time_to(V, inertia, V(theta0), theta0, targets, dpotential=dV)
    assert_allclose(got, expected, rtol=1e-13, atol=1e-15)


def test_time_to_on_the_separatrix():
    # sin(θ/2) = tanh(ω0 t) from θ = 0: t = atanh(sin(θ/2))/ω0, finite before π, inf at π.
    V, dV, _, inertia = pendulum()
    targets = np.array([0.5, 2.0, 3.0, -3.1])
    expected = np.arctanh(np.sin(np.abs(targets) / 2)) / math.sqrt(G)
    got = O.time_to(V, inertia, G, 0.0, targets, dpotential=dV)
    # Near the double root at π the integrand grows like 1/(π − s): rtol 1e-13.
    assert_allclose(got, expected, rtol=1e-13, atol=0)


def test_time_to_against_dop853():
    # A Morse particle thrown from s0 = 0.2 towards +s: DOP853 records when it reaches
    # each target on the outward branch and on the way back past s0.
    depth, width, m = 2.0, 1.5, 0.7
    V, dV = morse(depth, width)
    s0, v0 = 0.2, 2.0
    energy = O.energy_integral(V, m, s0, v0)
    targets = [0.5, 1.0, 1.3]

    def rhs(t, y):
        return [y[1], -dV(y[0]) / m]

    events = [(lambda t, y, x=x: y[0] - x) for x in targets]
    for event in events:
        event.direction = 1
    sol = solve_ivp(rhs, (0, 5), [s0, v0], method="DOP853", rtol=1e-12, atol=1e-12, events=events)
    expected = [times[0] for times in sol.t_events]
    got = O.time_to(V, m, energy, s0, np.array(targets), dpotential=dV)
    # DOP853 at rtol 1e-12 over a few time units: ~1e-11.
    assert_allclose(got, expected, rtol=1e-10, atol=1e-12)


def test_energy_integral_is_vectorised():
    got = O.energy_integral(lambda s: 0.5 * s**2, 2.0, np.array([0.0, 1.0]), np.array([1.0, 0.0]))
    assert_allclose(got, [1.0, 0.5], rtol=1e-15, atol=0)


def test_finite_difference_fallback():
    # Without V' the ends use a five-point difference: good to ~1e-12 at moderate amplitude.
    V, _, _, inertia = pendulum()
    result = O.period(V, inertia, V(1.0), 1.0)
    assert_allclose(result.period, pendulum_period(1.0), rtol=1e-11, atol=0)


def test_position_dependent_inertia_constant_case():
    # A callable μ(s) that happens to be constant reproduces the constant mass.
    V, dV, _, inertia = pendulum()
    by_value = O.period(V, inertia, V(1.2), 1.2, dpotential=dV).period
    by_function = O.period(V, lambda s: inertia, V(1.2), 1.2, dpotential=dV).period
    assert_allclose(by_function, by_value, rtol=1e-15, atol=0)


@pytest.mark.parametrize(("length", "g"), [(1.0, G), (2.5, 1.62)], ids=["earth-1m", "moon-2.5m"])
def test_small_oscillation_omega(length, g):
    V, dV, d2V, inertia = pendulum(length=length, mass=0.4, g=g)
    assert_allclose(O.small_oscillation_omega(d2V, inertia, 0.0), math.sqrt(g / length), rtol=1e-15)
    # and it is the small-amplitude limit of the quadrature period
    small = O.period(V, inertia, V(1e-5), 1e-5, dpotential=dV).period
    assert_allclose(small, 2 * math.pi * math.sqrt(length / g), rtol=1e-10, atol=0)


V0, DV0, D2V0, I0 = pendulum()


@pytest.mark.parametrize(
    ("call", "match"),
    [
        pytest.param(lambda: O.period(V0, I0, -2 * G, 0.0), "energy", id="energy-below-V"),
        pytest.param(lambda: O.period(V0, I0, math.nan, 0.0), "energy", id="energy-nan"),
        pytest.param(lambda: O.period(V0, -1.0, 0.0, 0.0), "mass", id="mass-negative"),
        pytest.param(lambda: O.period(V0, I0, 0.0, math.inf), "s0", id="s0-inf"),
        pytest.param(lambda: O.period(V0, I0, -G, 0.0, dpotential=DV0), "energy", id="at-rest"),
        pytest.param(lambda: O.period(1.0, I0, 0.0, 0.0), "potential", id="potential-not-callable"),
        pytest.param(
            lambda: O.turning_points(V0, 0.0, 0.0, dpotential=3), "dpotential", id="dV-not-callable"
        ),
        pytest.param(
            lambda: O.turning_points(V0, 0.0, 0.0, initial_step=0.0), "initial_step", id="step"
        ),
        pytest.param(
            lambda: O.turning_points(V0, 0.0, 0.0, max_distance=-1), "max_distance", id="distance"
        ),
        pytest.param(lambda: O.period_between(V0, 1.0, -1.0), "upper", id="unordered"),
        pytest.param(lambda: O.period_between(V0, math.nan, 1.0), "lower", id="lower-nan"),
        pytest.param(
            lambda: O.period_between(V0, -1.0, 1.0, breakpoints=[math.nan]),
            "breakpoints",
            id="breakpoint-nan",
        ),
        pytest.param(lambda: O.period_between(V0, -3.0, 0.5), "E < V", id="not-roots"),
        pytest.param(lambda: O.time_to(V0, I0, V0(1.0), 1.0, 1.5), "s must lie", id="s-outside"),
        pytest.param(lambda: O.time_to(V0, I0, V0(1.0), 1.0, math.nan), "s must", id="s-nan"),
        pytest.param(lambda: O.small_oscillation_omega(D2V0, I0, math.pi), "x0", id="maximum"),
        pytest.param(lambda: O.small_oscillation_omega(D2V0, 0.0, 0.0), "mass", id="mass-zero"),
        pytest.param(lambda: O.small_oscillation_omega(None, 1.0, 0.0), "d2potential", id="d2V"),
        pytest.param(
            lambda: O.energy_integral(V0, 1.0, math.nan, 0.0), "s must", id="energy-s-nan"
        ),
        pytest.param(lambda: O.energy_integral(V0, 1.0, 0.0, math.inf), "s_dot", id="energy-v-inf"),
    ],
)
@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
def test_invalid_inputs_raise(call, match):
    with pytest.raises(ValueError, match=match):
        call()
