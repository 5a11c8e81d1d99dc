"""analytic/contact.py against mpmath, DOP853 and its own identities (docs/physics.md §3)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from mechval.analytic import contact as C

G = 9.81


# ---------------------------------------------------------------------------------------
# Bouncing ball


def _bounces_dop853(height, restitution, w0, times, impacts):
    """Event-driven DOP853: free fall until z = 0, then v -> -e v, ``impacts`` times."""

    def floor(t, y):
        return y[0]

    floor.terminal, floor.direction = True, -1
    z, v = np.full_like(times, np.nan), np.full_like(times, np.nan)
    t0, state = 0.0, [height, w0]
    for _ in range(impacts):
        solution = solve_ivp(
            lambda t, y: [y[1], -G],
            (t0, times[-1]),
            state,
            method="DOP853",
            rtol=1e-12,
            atol=1e-12,
            events=floor,
            dense_output=True,
        )
        hit = solution.t_events[0].size > 0
        t_hit = solution.t_events[0][0] if hit else np.inf
        inside = (times >= t0) & (times < t_hit)
        z[inside], v[inside] = solution.sol(times[inside])
        if not hit:
            break
        t0, state = t_hit, [0.0, -restitution * solution.y_events[0][0][1]]
    return z, v


@pytest.mark.parametrize(
    ("height", "restitution", "w0"),
    [
        pytest.param(1.0, 0.8, 0.0, id="dropped"),
        pytest.param(0.5, 0.6, 2.0, id="thrown-up"),
        pytest.param(0.5, 0.7, -2.0, id="thrown-down"),
        pytest.param(1.0, 1.0, 0.0, id="elastic"),
    ],
)
def test_bounce_against_dop853(height, restitution, w0):
    times = np.linspace(0.0, 3.0, 301)
    z_ref, v_ref = _bounces_dop853(height, restitution, w0, times, impacts=6)
    known = np.isfinite(z_ref)  # the first six flights
    result = C.bounce_trajectory(times, height, restitution, w0=w0, g=G)
    # Free fall is a parabola, so DOP853 is exact but for its event times (~1e-15).
    assert_allclose(result.z[known], z_ref[known], rtol=0, atol=1e-12)
    assert_allclose(result.v[known], v_ref[known], rtol=0, atol=1e-12)


# Frozen with mpmath at mp.dps = 40, g = mpf('9.81'): v1 = sqrt(w0^2 + 2 g h),
# t1 = (w0 + v1)/g, then impacts found by summing the flights 2 v1 e^n/g one by one in mpmath
# (not the module's closed-form index), z = v1 e^n s - g s^2/2, v = v1 e^n - g s.
BOUNCE_MPMATH_CASES = [
    # 26 impacts in: the closed-form index must not be one off late in the series.
    pytest.param(
        1.0,
        0.9,
        0.0,
        8.0,
        26,
        1.192658722772553806509630772603065e-3,
        0.2418777836201070041236977016548139,
        id="e0.9-t8",
    ),
    # Thrown down: t1 = 2h/(v1 - w0) avoids the cancellation of (w0 + v1)/g.
    pytest.param(
        0.5,
        0.7,
        -2.0,
        1.2,
        3,
        0.08260553395067840437102662663242650,
        0.06334124949579924247754950153714317,
        id="thrown-down-t1.2",
    ),
]


@pytest.mark.parametrize(
    ("height", "restitution", "w0", "t", "impacts", "z", "v"), BOUNCE_MPMATH_CASES
)
def test_bounce_against_mpmath(height, restitution, w0, t, impacts, z, v):
    result = C.bounce_trajectory(t, height, restitution, w0=w0, g=G)
    assert result.impacts == impacts
    # t's own ulp times the speed: ~1e-15 absolute.
    assert_allclose(result.z, z, rtol=0, atol=1e-14)
    assert_allclose(result.v, v, rtol=0, atol=1e-13)


def test_rest_time_near_elastic():
    # e -> 1: t_inf = t1 + 2 v1 e/(g(1 - e)) grows like 1/(1 - e). Frozen at mp.dps = 40:
    # v1 = sqrt(2*mpf('9.81')), t1 = v1/g, t1 + 2*v1*e/(g*(1 - e)) with e = mpf(0.999).
    assert_allclose(
        C.rest_time(1.0, 0.999, g=G), 902.5957583304752759300636216463233, rtol=1e-14, atol=0
    )
    assert C.rest_time(1.0, 1.0, g=G) == np.inf
    assert_allclose(C.rest_time(1.0, 0.0, g=G), np.sqrt(2 / G), rtol=1e-15, atol=0)
    # At and after t_inf the ball rests.
    t_inf = C.rest_time(1.0, 0.5, g=G)
    late = C.bounce_trajectory([t_inf, t_inf + 1.0], 1.0, 0.5, g=G)
    assert_allclose((late.z, late.v), 0.0, rtol=0, atol=0)
    assert np.all(np.isinf(late.impacts))
    # Just before t_inf the motion is a tiny hop (n large), still non-negative and finite.
    near = C.bounce_trajectory(t_inf * (1 - 1e-12), 1.0, 0.5, g=G)
    assert 0.0 <= near.z < 1e-20 and near.impacts > 30


def test_rebound_heights_and_impact_times():
    times = C.impact_times(1.0, 0.8, 8, g=G)
    # Consecutive impacts are the series' partial sums; each flight 2 v1 e^n/g.
    v1 = np.sqrt(2 * G)
    assert_allclose(times[0], v1 / G, rtol=1e-15, atol=0)
    assert_allclose(np.diff(times), 2 * v1 * 0.8 ** np.arange(1, 8) / G, rtol=1e-14, atol=0)
    # The apex of flight n (mid-flight) is e^{2n} h.
    mid = 0.5 * (times[:-1] + times[1:])
    apex = C.bounce_trajectory(mid, 1.0, 0.8, g=G).z
    assert_allclose(apex, C.rebound_heights(1.0, 0.8, np.arange(1, 8), g=G), rtol=1e-13, atol=0)
    assert_allclose(
        C.rebound_heights(1.0, 0.8, np.arange(4), g=G), 0.64 ** np.arange(4), rtol=1e-15, atol=0
    )
    # Elastic: impacts every 2 sqrt(2h/g); e = 0: one impact.
    assert_allclose(
        np.diff(C.impact_times(1.0, 1.0, 4, g=G)), 2 * np.sqrt(2 / G), rtol=1e-14, atol=0
    )
    assert np.all(C.impact_times(1.0, 0.0, 3, g=G) == np.sqrt(2 / G))


def test_elastic_bounce_is_periodic():
    period = 2 * np.sqrt(2 * 1.3 / G)
    times = np.linspace(0.0, 5 * period, 333)
    now = C.bounce_trajectory(times, 1.3, 1.0, g=G)
    later = C.bounce_trajectory(times + 3 * period, 1.3, 1.0, g=G)
    assert_allclose(later.z, now.z, rtol=0, atol=1e-13)


@settings(max_examples=50, deadline=None)
@given(
    height=st.floats(0.01, 10.0),
    w0=st.floats(-5.0, 5.0),
    t=st.floats(0.0, 20.0),
)
def test_elastic_bounce_conserves_energy(height, w0, t):
    # Away from impacts (within flights) ½v² + g z = ½w0² + g h for e = 1.
    state = C.bounce_trajectory(t, height, 1.0, w0=w0, g=G)
    energy = 0.5 * state.v**2 + G * state.z
    initial = 0.5 * w0**2 + G * height
    assert_allclose(energy, initial, rtol=1e-11, atol=0)
    assert state.z >= 0


@settings(max_examples=50, deadline=None)
@given(height=st.floats(0.01, 5.0), restitution=st.floats(0.05, 0.99), t=st.floats(0.0, 30.0))
def test_inelastic_bounce_energy_at_the_impact_count(height, restitution, t):
    # Between impacts n and n + 1, ½v² + g z = g h e^{2n}: each impact scales it by e².
    state = C.bounce_trajectory(t, height, restitution, g=G)
    if np.isinf(state.impacts):
        assert state.z == 0 and state.v == 0
        return
    energy = 0.5 * state.v**2 + G * state.z
    expected = G * height * restitution ** (2 * state.impacts)
    assert_allclose(energy, expected, rtol=1e-9, atol=1e-300)


# ---------------------------------------------------------------------------------------
# Oblique reflection


def test_reflect_velocity():
    v = np.array([3.0, -4.0, 1.0])
    n = np.array([0.0, 2.0, 0.0])  # not unit: normalised inside
    assert_allclose(C.reflect_velocity(v, n), [3.0, 4.0, 1.0], rtol=0, atol=1e-15)
    assert_allclose(C.reflect_velocity(v, n, 0.5), [3.0, 2.0, 1.0], rtol=0, atol=1e-15)
    assert_allclose(C.reflect_velocity(v, n, 0.0), [3.0, 0.0, 1.0], rtol=0, atol=1e-15)
    # Batch of velocities against one normal.
    batch = C.reflect_velocity(np.stack([v, 2 * v]), n)
    assert batch.shape == (2, 3)


@settings(max_examples=50, deadline=None)
@given(
    v=st.lists(st.floats(-10, 10), min_size=3, max_size=3),
    n=st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda n: np.linalg.norm(n) > 1e-2),
    e=st.floats(0.0, 1.0),
)
def test_reflection_keeps_tangential_and_scales_normal(v, n, e):
    v, n = np.asarray(v), np.asarray(n)
    unit = n / np.linalg.norm(n)
    out = C.reflect_velocity(v, n, e)
    scale = 1e-14 * (1 + np.linalg.norm(v))
    assert_allclose(out @ unit, -e * (v @ unit), rtol=0, atol=scale)
    assert_allclose(out - (out @ unit) * unit, v - (v @ unit) * unit, rtol=0, atol=scale)
    if e == 1.0:
        assert_allclose(np.linalg.norm(out), np.linalg.norm(v), rtol=1e-14, atol=1e-300)


# ---------------------------------------------------------------------------------------
# Restitution <-> damping ratio


# Frozen with mpmath at mp.dps = 40: exp(-z*pi/sqrt(1 - z**2)) and, for the inverse,
# -log(e)/sqrt(pi**2 + log(e)**2), with z, e the doubles given (mpf(0.999) etc.).
RESTITUTION_CASES = [
    # ζ -> 0: e = 1 - πζ to first order.
    pytest.param(1e-8, 0.9999999685840739575822802740308669, id="zeta-1e-8"),
    pytest.param(0.5, 0.1630335348215804648616403561098358, id="zeta-0.5"),
    # ζ -> 1: an exponential of large argument, e ~ 3e-31; √(1 − ζ²) formed as √((1−ζ)(1+ζ)).
    pytest.param(0.999, 3.269665424498227177622497773882802e-31, id="zeta-0.999"),
]


@pytest.mark.parametrize(("zeta", "expected"), RESTITUTION_CASES)
def test_restitution_against_mpmath(zeta, expected):
    assert_allclose(C.restitution_from_damping_ratio(zeta), expected, rtol=1e-13, atol=0)


DAMPING_CASES = [
    # e -> 0 (very inelastic).
    pytest.param(1e-6, 0.9751068593521606068762468267652261, id="e-1e-6"),
    pytest.param(0.5, 0.2154537619662467811916383940797009, id="e-0.5"),
    # e -> 1: ln e ~ -1e-12 must keep its digits (ζ ≈ 1e-12/π).
    pytest.param(1 - 1e-12, 3.183028446217357538163190915391167e-13, id="e-1-1e-12"),
]


@pytest.mark.parametrize(("restitution", "expected"), DAMPING_CASES)
def test_damping_ratio_against_mpmath(restitution, expected):
    assert_allclose(C.damping_ratio_from_restitution(restitution), expected, rtol=1e-13, atol=0)


def test_restitution_limits():
    assert C.restitution_from_damping_ratio(0.0) == 1.0
    assert C.damping_ratio_from_restitution(1.0) == 0.0
    both = C.damping_ratio_from_restitution(np.array([0.2, 0.9]))
    assert both.shape == (2,)


@settings(max_examples=50, deadline=None)
@given(zeta=st.floats(0.0, 0.99))
def test_damping_ratio_round_trip(zeta):
    e = C.restitution_from_damping_ratio(zeta)
    # dζ/de is bounded on this range except e -> 0 (ζ -> 1): a few ulps of e, amplified.
    assert_allclose(C.damping_ratio_from_restitution(e), zeta, rtol=1e-12, atol=1e-15)


@settings(max_examples=50, deadline=None)
@given(restitution=st.floats(1e-6, 1.0))
def test_restitution_round_trip(restitution):
    zeta = C.damping_ratio_from_restitution(restitution)
    assert_allclose(C.restitution_from_damping_ratio(zeta), restitution, rtol=1e-12, atol=0)


# ---------------------------------------------------------------------------------------
# Clipped (unilateral) spring-damper: the force max(0, k x + c ẋ) cannot pull


def _clipped_dop853(zeta):
    """ẍ = −max(0, x + 2ζẋ) (ω = 1) from x = 0, ẋ = 1 until the force falls to 0 moving
    out; the body then leaves at the speed it has (gravity neglected)."""

    def rhs(t, y):
        return [y[1], -max(y[0] + 2 * zeta * y[1], 0.0)]

    def released(t, y):
        return y[0] + 2 * zeta * y[1]

    released.terminal, released.direction = True, -1
    solution = solve_ivp(
        rhs, (0, 200), [0.0, 1.0], method="DOP853", rtol=1e-12, atol=1e-14, events=released
    )
    assert solution.t_events[0].size == 1
    return -solution.y_events[0][0][1]


@pytest.mark.parametrize("zeta", [0.01, 0.0744, 0.2553, 0.5, 0.9, 0.999, 1.0, 1.001, 1.5, 3, 10])
def test_clipped_restitution_against_dop853(zeta):
    # Under-, critically and overdamped: one closed form, θ/sin θ of ζ = cos θ (DOP853 at rtol
    # 1e-12 locates the release to ~1e-12).
    assert_allclose(C.clipped_restitution(zeta), _clipped_dop853(zeta), rtol=1e-10, atol=0)


CLIPPED_CASES = [
    # mpmath at 40 digits of exp(−2ζ arccos ζ/√(1−ζ²)) (ζ < 1), exp(−2ζ arccosh ζ/√(ζ²−1))
    # (ζ > 1), at the float ζ given. ζ → 0: 1 − πζ; ζ(0.8) of §3's law: the clipped law's
    # +1 % at e = 0.8; ζ = 1 ± 5e-5: the series branch on both sides of the 0/0.
    pytest.param(1e-8, 0.9999999685840741575822739908457001, id="zeta-1e-8"),
    pytest.param(0.070850300195368, 0.8080993352540084542358538338181953, id="zeta-of-0.8"),
    pytest.param(0.5, 0.2984360591922748865370356933801748, id="zeta-0.5"),
    pytest.param(0.99995, 0.1353443060249271062718286106486694, id="below-critical"),
    pytest.param(1.00005, 0.1353262613204589730864895883091759, id="above-critical"),
    pytest.param(3.0, 0.02376951406935785735512168795428263, id="overdamped"),
]


@pytest.mark.parametrize(("zeta", "expected"), CLIPPED_CASES)
def test_clipped_restitution_against_mpmath(zeta, expected):
    assert_allclose(C.clipped_restitution(zeta), expected, rtol=1e-13, atol=0)


INVERSE_CASES = [
    # mpmath.findroot of ln e_c(ζ) = ln e at 40 digits, e the float given.
    pytest.param(0.8, 0.07435509709764059471356488886728309, id="e-0.8"),
    pytest.param(0.5, 0.2552756376486518065897436522683529, id="e-0.5"),
    pytest.param(0.05, 1.945346184407707364589142508728982, id="e-0.05-overdamped"),
    pytest.param(0.999999, 3.183101098511364778554419409497536e-7, id="e-near-1"),
]


@pytest.mark.parametrize(("restitution", "expected"), INVERSE_CASES)
def test_clipped_damping_ratio_against_mpmath(restitution, expected):
    got = C.damping_ratio_from_clipped_restitution(restitution)
    assert_allclose(got, expected, rtol=1e-12, atol=0)


def test_clipped_law_rebounds_above_the_unclipped_one():
    # The finding the MuJoCo mapping corrects: at §3's ζ(e) the clipped law gives e + 1 %
    # at e = 0.8 and + 10 % at e = 0.5; its critically damped contact still rebounds (e^-2).
    for restitution, excess in ((0.8, 0.0101), (0.5, 0.1006)):
        clipped = C.clipped_restitution(C.damping_ratio_from_restitution(restitution))
        assert clipped / restitution - 1 == pytest.approx(excess, abs=1e-4)
    assert C.clipped_restitution(1.0) == pytest.approx(np.exp(-2), rel=1e-15)
    assert C.clipped_restitution(0.0) == 1.0 and C.damping_ratio_from_clipped_restitution(1.0) == 0
    assert C.damping_ratio_from_clipped_restitution(np.array([0.2, 0.9])).shape == (2,)


@settings(max_examples=50, deadline=None)
@given(restitution=st.floats(1e-6, 1.0))
def test_clipped_round_trip(restitution):
    zeta = C.damping_ratio_from_clipped_restitution(restitution)
    assert_allclose(C.clipped_restitution(zeta), restitution, rtol=1e-12, atol=0)


# ---------------------------------------------------------------------------------------
# Linear spring-damper contact


def _contact_dop853(v_in, mass, stiffness, zeta, g):
    """m ẍ = m g − k x − c ẋ from x = 0, ẋ = v_in until x returns to 0 (or t = 10/ω)."""
    omega = np.sqrt(stiffness / mass)

    def rhs(t, y):
        return [y[1], g - omega**2 * y[0] - 2 * zeta * omega * y[1]]

    def leaves(t, y):
        return y[0]

    def peak(t, y):
        return y[1]

    leaves.terminal, leaves.direction = True, -1
    peak.direction = -1
    solution = solve_ivp(
        rhs,
        (0.0, 10.0 / omega),
        [0.0, v_in],
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
        events=[leaves, peak],
    )
    assert solution.success
    peak_time, peak_depth = solution.t_events[1][0], solution.y_events[1][0][0]
    if solution.t_events[0].size == 0:
        return np.inf, peak_depth, peak_time, 0.0
    return solution.t_events[0][0], peak_depth, peak_time, -solution.y_events[0][0][1]


CONTACT_CASES = [
    pytest.param(2.0, 1.0, 1e4, 0.0, 0.0, id="undamped-no-gravity"),
    pytest.param(2.0, 1.0, 1e4, 0.3, 0.0, id="damped-no-gravity"),
    pytest.param(0.5, 2.0, 400.0, 0.0, G, id="undamped-gravity"),
    pytest.param(3.0, 1.0, 400.0, 0.2, G, id="damped-gravity"),
    pytest.param(0.5, 1.0, 100.0, 0.2, G, id="never-leaves"),
]


@pytest.mark.parametrize(("v_in", "mass", "stiffness", "zeta", "g"), CONTACT_CASES)
def test_linear_contact_against_dop853(v_in, mass, stiffness, zeta, g):
    result = C.linear_contact(v_in, mass=mass, stiffness=stiffness, damping_ratio=zeta, g=g)
    duration, depth, peak_time, exit_speed = _contact_dop853(v_in, mass, stiffness, zeta, g)
    # DOP853 event location at rtol 1e-12 over a few hundredths of a second.
    assert_allclose(result.duration, duration, rtol=1e-11, atol=0)
    assert_allclose(result.peak_penetration, depth, rtol=1e-11, atol=0)
    assert_allclose(result.peak_time, peak_time, rtol=1e-10, atol=0)
    assert_allclose(result.exit_speed, exit_speed, rtol=1e-10, atol=1e-12)
    assert_allclose(result.restitution, result.exit_speed / v_in, rtol=1e-15, atol=0)


def test_linear_contact_without_gravity_closed_forms():
    mass, stiffness, v_in = 0.5, 2e3, 1.5
    undamped = C.linear_contact(v_in, mass=mass, stiffness=stiffness)
    assert_allclose(undamped.peak_penetration, v_in * np.sqrt(mass / stiffness), rtol=1e-15, atol=0)
    assert_allclose(undamped.duration, np.pi * np.sqrt(mass / stiffness), rtol=1e-15, atol=0)
    for zeta in (0.1, 0.5, 0.9):
        damped = C.linear_contact(v_in, mass=mass, stiffness=stiffness, damping_ratio=zeta)
        assert_allclose(
            damped.restitution, C.restitution_from_damping_ratio(zeta), rtol=1e-15, atol=0
        )
        assert_allclose(
            damped.duration, np.pi / np.sqrt(stiffness / mass * (1 - zeta**2)), rtol=1e-14, atol=0
        )


def test_stiff_contact_tends_to_the_reflection():
    # docs/physics.md §3: as k grows, contact time -> 0 and the exit speed -> e v_in, gravity
    # or not (its effect on the duration is O(g/(ω v_in))).
    zeta, v_in = 0.2, 2.0
    e = C.restitution_from_damping_ratio(zeta)
    for stiffness in (1e4, 1e6, 1e8, 1e10):
        with_g = C.linear_contact(v_in, mass=1.0, stiffness=stiffness, damping_ratio=zeta, g=G)
        omega = np.sqrt(stiffness)
        assert abs(with_g.restitution - e) < 2 * G / (omega * v_in)
        assert with_g.duration < 4 / omega


# ---------------------------------------------------------------------------------------
# Input checks

BAD_INPUTS = [
    pytest.param(lambda: C.bounce_trajectory(1.0, -1.0, 0.5), "height", id="height"),
    pytest.param(lambda: C.bounce_trajectory(1.0, 1.0, 1.5), "restitution", id="e-above-1"),
    pytest.param(lambda: C.bounce_trajectory(1.0, 1.0, np.nan), "restitution", id="e-nan"),
    pytest.param(lambda: C.bounce_trajectory(-1.0, 1.0, 0.5), "t", id="t-negative"),
    pytest.param(lambda: C.bounce_trajectory(1.0, 1.0, 0.5, w0=np.inf), "w0", id="w0"),
    pytest.param(lambda: C.bounce_trajectory(1.0, 1.0, 0.5, g=-9.81), "g", id="g"),
    pytest.param(lambda: C.rebound_heights(1.0, 0.5, 1.5), "n", id="n-fractional"),
    pytest.param(lambda: C.rebound_heights(1.0, 0.5, -1), "n", id="n-negative"),
    pytest.param(lambda: C.impact_times(1.0, 0.5, 0), "count", id="count"),
    pytest.param(lambda: C.rest_time(1.0, -0.1), "restitution", id="rest-e"),
    pytest.param(lambda: C.reflect_velocity([1.0, 0.0], [0.0, 0.0]), "normal", id="normal-zero"),
    pytest.param(
        lambda: C.reflect_velocity([1.0, 0.0], [0.0, 1.0], 2.0), "restitution", id="reflect-e"
    ),
    pytest.param(lambda: C.reflect_velocity(1.0, [0.0, 1.0]), "velocity", id="velocity-scalar"),
    pytest.param(lambda: C.restitution_from_damping_ratio(1.0), "damping_ratio", id="zeta-1"),
    pytest.param(lambda: C.restitution_from_damping_ratio(-0.1), "damping_ratio", id="zeta-neg"),
    pytest.param(lambda: C.damping_ratio_from_restitution(0.0), "restitution", id="e-zero"),
    pytest.param(lambda: C.clipped_restitution(-0.1), "damping_ratio", id="clipped-zeta"),
    pytest.param(
        lambda: C.damping_ratio_from_clipped_restitution(0.0), "restitution", id="clipped-e-0"
    ),
    pytest.param(
        lambda: C.damping_ratio_from_clipped_restitution(1.5), "restitution", id="clipped-e-big"
    ),
    pytest.param(lambda: C.linear_contact(0.0, mass=1.0, stiffness=1.0), "v_in", id="v_in"),
    pytest.param(lambda: C.linear_contact(1.0, mass=0.0, stiffness=1.0), "mass", id="mass"),
    pytest.param(
        lambda: C.linear_contact(1.0, mass=1.0, stiffness=-1.0), "stiffness", id="stiffness"
    ),
    pytest.param(
        lambda: C.linear_contact(1.0, mass=1.0, stiffness=1.0, damping_ratio=1.0),
        "damping_ratio",
        id="contact-zeta",
    ),
    pytest.param(
        lambda: C.linear_contact(1.0, mass=1.0, stiffness=1.0, g=-1.0), "g", id="contact-g"
    ),
]


@pytest.mark.parametrize(("call", "name"), BAD_INPUTS)
def test_bad_inputs(call, name):
    with pytest.raises(ValueError, match=name):
        call()
